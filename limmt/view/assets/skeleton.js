// limmt view: a human skeleton as the 3D player (player.js) draws it, with the player's own shader program: each
// bone a thin cylinder from a joint's parent to the joint, each joint a small sphere, shaded as the robot is. The
// player gives one frame's joints ((J, 3) m, z up, as /api/clip/<i>/joints sends them) and the skeleton's parents
// (/api/corpus); a bone's placement follows from its two joints alone, so it is found here rather than sent.
"use strict";

const limmtSkeleton = (() => {
  const BONE_RADIUS = 0.018; // m: thinner than the G1's links, thick enough to see from the camera's distance
  const JOINT_RADIUS = 0.03; // m
  const SLICES = 12; // around a bone or a joint: round enough at that size
  const STACKS = 8; // from a joint sphere's pole to pole
  const BONE_COLOR = [0.2, 0.45, 0.8, 1]; // blue, apart from the robot's grey and the floor's white
  const JOINT_COLOR = [0.12, 0.3, 0.65, 1];

  // A sphere of radius 1 about the origin; its normals are its positions.
  function sphere() {
    const positions = [];
    const indices = [];
    for (let i = 0; i <= STACKS; i++) {
      const polar = (Math.PI * i) / STACKS;
      for (let j = 0; j <= SLICES; j++) {
        const around = (2 * Math.PI * j) / SLICES;
        positions.push(Math.sin(polar) * Math.cos(around), Math.sin(polar) * Math.sin(around), Math.cos(polar));
      }
    }
    for (let i = 0; i < STACKS; i++) {
      for (let j = 0; j < SLICES; j++) {
        const a = i * (SLICES + 1) + j;
        const b = a + SLICES + 1;
        indices.push(a, b, a + 1, a + 1, b, b + 1);
      }
    }
    return { positions, normals: positions, indices };
  }

  // A cylinder of radius 1 from z = 0 to z = 1, open at the ends: the joints' spheres cover them.
  function cylinder() {
    const positions = [];
    const normals = [];
    const indices = [];
    for (let j = 0; j <= SLICES; j++) {
      const around = (2 * Math.PI * j) / SLICES;
      const x = Math.cos(around);
      const y = Math.sin(around);
      positions.push(x, y, 0, x, y, 1);
      normals.push(x, y, 0, x, y, 0);
    }
    for (let j = 0; j < SLICES; j++) indices.push(2 * j, 2 * j + 2, 2 * j + 1, 2 * j + 1, 2 * j + 2, 2 * j + 3);
    return { positions, normals, indices };
  }

  // The GPU buffers of the two shapes, made once with the player's GL context.
  function upload(gl) {
    const made = (target, data) => {
      const buffer = gl.createBuffer();
      gl.bindBuffer(target, buffer);
      gl.bufferData(target, data, gl.STATIC_DRAW);
      return buffer;
    };
    const shape = ({ positions, normals, indices }) => ({
      position: made(gl.ARRAY_BUFFER, new Float32Array(positions)),
      normal: made(gl.ARRAY_BUFFER, new Float32Array(normals)),
      index: made(gl.ELEMENT_ARRAY_BUFFER, new Uint16Array(indices)),
      count: indices.length,
    });
    return { sphere: shape(sphere()), cylinder: shape(cylinder()) };
  }

  // The rotation (x, y, z, w) that turns +z onto the unit vector d: about z × d by the angle between them (the
  // half-angle form, q = (z × d, 1 + z·d) normalised), or half a turn about x for d straight down.
  function turnFromZ(d) {
    const w = 1 + d[2];
    if (w < 1e-6) return [1, 0, 0, 0];
    const n = Math.hypot(d[1], d[0], w);
    return [-d[1] / n, d[0] / n, 0, w / n];
  }

  function bind(gl, where, shape) {
    gl.bindBuffer(gl.ARRAY_BUFFER, shape.position);
    gl.vertexAttribPointer(where.a_position, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ARRAY_BUFFER, shape.normal);
    gl.vertexAttribPointer(where.a_normal, 3, gl.FLOAT, false, 0, 0);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, shape.index);
  }

  // One frame of a skeleton: `joints` the frame's (J, 3) positions, m, flat; `parents` (J) the parent of each joint,
  // -1 for the root; `offset` (3) m added to every joint (the beside human's place next to the robot). Leaves the
  // shader's u_scale at the last joint's size: the player sets it again before drawing anything else.
  function draw(gl, where, shapes, joints, parents, offset) {
    const at = (j) => [joints[3 * j] + offset[0], joints[3 * j + 1] + offset[1], joints[3 * j + 2] + offset[2]];
    gl.uniform1f(where.u_lit, 1);
    gl.enableVertexAttribArray(where.a_position);
    gl.enableVertexAttribArray(where.a_normal);
    gl.disableVertexAttribArray(where.a_color); // one colour per shape, as a constant attribute
    gl.vertexAttrib4f(where.a_color, ...BONE_COLOR);
    bind(gl, where, shapes.cylinder);
    parents.forEach((parent, j) => {
      if (parent < 0) return;
      const from = at(parent);
      const to = at(j);
      const d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
      const length = Math.hypot(d[0], d[1], d[2]);
      if (length < 1e-6) return; // a joint on its parent (an end site at rest): no bone to see
      gl.uniform3f(where.u_body_position, from[0], from[1], from[2]);
      gl.uniform4fv(where.u_body_quat, turnFromZ([d[0] / length, d[1] / length, d[2] / length]));
      gl.uniform3f(where.u_scale, BONE_RADIUS, BONE_RADIUS, length);
      gl.drawElements(gl.TRIANGLES, shapes.cylinder.count, gl.UNSIGNED_SHORT, 0);
    });
    gl.vertexAttrib4f(where.a_color, ...JOINT_COLOR);
    bind(gl, where, shapes.sphere);
    gl.uniform4f(where.u_body_quat, 0, 0, 0, 1);
    gl.uniform3f(where.u_scale, JOINT_RADIUS, JOINT_RADIUS, JOINT_RADIUS);
    for (let j = 0; j < parents.length; j++) {
      gl.uniform3fv(where.u_body_position, at(j));
      gl.drawElements(gl.TRIANGLES, shapes.sphere.count, gl.UNSIGNED_SHORT, 0);
    }
  }

  return { upload, draw };
})();
