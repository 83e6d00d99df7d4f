// limmt view: the 3D player of the chosen clip. The robot's meshes come once from /api/robot/mesh (one triangle mesh
// per body, in the body's frame; layout in limmt/view/scene.py), the clip's body poses from /api/clip/<i>/poses
// ((T, B, 7): position m, quaternion w,x,y,z, world frame with z up). Each frame draws every body's mesh at its pose
// with Lambert shading over a floor grid, seen by a camera that follows the root and turns by mouse drag. Plain
// WebGL, no library. It opens on view.js's `limmt:open` event ({index}), jumps on `limmt:seek` ({frame}) and
// announces each frame it shows (playing, scrubbed or sought) as `limmt:frame` ({frame}), all on document. A human
// store's clip is drawn as its skeleton (skeleton.js) from /api/clip/<i>/joints ((T, J, 3) m), and with `--beside` a
// robot clip's human source (/api/clip/<i>/beside, on the robot clip's timeline) stands beside the robot.
"use strict";

(() => {
  const $ = (id) => document.getElementById(id);
  const canvas = $("player-canvas");
  const LIGHT = normalize([0.4, -0.3, 0.85]); // from above and in front, so the top and the front are lit
  const AMBIENT = 0.35;
  const TARGET_HEIGHT = 0.7; // m: the camera looks at the root's ground point raised to about the G1's waist
  const GRID_HALF = 10; // m: the grid reaches this far from the root; it moves with the root in whole metres
  const GRID_STEP = 0.5; // m
  // m along -y: the human source stands beside the robot, clear of its arms; -y, as the camera starts on the +y side
  const BESIDE_OFFSET = 1;

  // What is shown: the clip's robot poses (null for a human store), its human joints (a human store's clip, or the
  // beside human; else null), the frame, and the clock that moves it while playing.
  const state = {
    index: null, poses: null, human: null, loaded: false, frames: 0, bodies: 0, fps: 30, frame: 0, time: 0,
    playing: false, speed: 1, last: null, pendingSeek: null, drawing: false,
    yaw: 0.6, pitch: 0.25, distance: 2.6, // rad, rad, m: the camera about its target
  };
  let gl = null;
  let scene = null; // the GPU side: program, locations, per-body buffers, the floor's buffers
  let ready = null; // the promise of the robot store check, the GL set-up and the meshes: done once

  function normalize(v) {
    const n = Math.hypot(v[0], v[1], v[2]) || 1;
    return [v[0] / n, v[1] / n, v[2] / n];
  }

  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  }

  // 4x4 matrices are column-major Float32Arrays, as WebGL takes them.
  function multiply(a, b) {
    const out = new Float32Array(16);
    for (let column = 0; column < 4; column++) {
      for (let row = 0; row < 4; row++) {
        let sum = 0;
        for (let k = 0; k < 4; k++) sum += a[k * 4 + row] * b[column * 4 + k];
        out[column * 4 + row] = sum;
      }
    }
    return out;
  }

  function perspective(fovy, aspect, near, far) {
    const f = 1 / Math.tan(fovy / 2);
    const out = new Float32Array(16);
    out[0] = f / aspect;
    out[5] = f;
    out[10] = (far + near) / (near - far);
    out[11] = -1;
    out[14] = (2 * far * near) / (near - far);
    return out;
  }

  function lookAt(eye, target, up) {
    const z = normalize([eye[0] - target[0], eye[1] - target[1], eye[2] - target[2]]);
    const x = normalize(cross(up, z));
    const y = cross(z, x);
    const dot = (a) => a[0] * eye[0] + a[1] * eye[1] + a[2] * eye[2];
    return new Float32Array([x[0], y[0], z[0], 0, x[1], y[1], z[1], 0, x[2], y[2], z[2], 0,
      -dot(x), -dot(y), -dot(z), 1]);
  }

  const VERTEX = `
    attribute vec3 a_position;
    attribute vec3 a_normal;
    attribute vec4 a_color;
    uniform mat4 u_view_projection;
    uniform vec3 u_body_position;
    uniform vec4 u_body_quat; // x, y, z, w
    uniform vec3 u_scale; // a shape's size along its own axes: 1 for the robot's meshes and the floor
    varying vec3 v_normal;
    varying vec4 v_color;
    vec3 rotate(vec4 q, vec3 v) {
      vec3 t = 2.0 * cross(q.xyz, v);
      return v + q.w * t + cross(q.xyz, t);
    }
    void main() {
      v_normal = rotate(u_body_quat, a_normal);
      v_color = a_color;
      gl_Position = u_view_projection * vec4(u_body_position + rotate(u_body_quat, u_scale * a_position), 1.0);
    }`;
  const FRAGMENT = `
    precision mediump float;
    uniform vec3 u_light;
    uniform float u_lit; // 1: Lambert shading (the robot), 0: flat colour (the floor)
    varying vec3 v_normal;
    varying vec4 v_color;
    void main() {
      float diffuse = max(dot(normalize(v_normal), u_light), 0.0);
      float shade = mix(1.0, ${AMBIENT.toFixed(2)} + ${(1 - AMBIENT).toFixed(2)} * diffuse, u_lit);
      gl_FragColor = vec4(v_color.rgb * shade, v_color.a);
    }`;

  function compile(kind, source) {
    const shader = gl.createShader(kind);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(shader));
    return shader;
  }

  function buffer(target, data) {
    const made = gl.createBuffer();
    gl.bindBuffer(target, made);
    gl.bufferData(target, data, gl.STATIC_DRAW);
    return made;
  }

  function setUpGl() {
    // preserveDrawingBuffer: the frame shown can be read back (a screenshot, the page's browser test).
    const options = { antialias: true, preserveDrawingBuffer: true };
    gl = canvas.getContext("webgl2", options) || canvas.getContext("webgl", options);
    if (!gl) throw new Error("this browser has no WebGL: the 3D player cannot draw");
    // Meshes index with uint32 (a body may pass 65,536 vertices): native in WebGL 2, an extension in WebGL 1.
    if (!(gl instanceof WebGL2RenderingContext) && !gl.getExtension("OES_element_index_uint")) {
      throw new Error("this browser's WebGL lacks 32-bit indices (OES_element_index_uint)");
    }
    const program = gl.createProgram();
    gl.attachShader(program, compile(gl.VERTEX_SHADER, VERTEX));
    gl.attachShader(program, compile(gl.FRAGMENT_SHADER, FRAGMENT));
    gl.linkProgram(program);
    if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program));
    const where = {};
    for (const name of ["a_position", "a_normal", "a_color"]) where[name] = gl.getAttribLocation(program, name);
    for (const name of ["u_view_projection", "u_body_position", "u_body_quat", "u_scale", "u_light", "u_lit"]) {
      where[name] = gl.getUniformLocation(program, name);
    }
    scene = { program, where, bodies: [], floor: floorBuffers(), skeleton: limmtSkeleton.upload(gl) };
  }

  // The floor: a quad and the lines of a grid on z = 0, about the origin; drawn shifted to the root's whole metre.
  // Each line is cut into one segment per cell: a line whose end lies behind the camera is dropped whole by some
  // rasterisers (SwiftShader's), so long lines through the camera's place vanish near it.
  function floorBuffers() {
    const lines = [];
    const cells = Math.round((2 * GRID_HALF) / GRID_STEP);
    for (let i = 0; i <= cells; i++) {
      const u = -GRID_HALF + i * GRID_STEP;
      for (let j = 0; j < cells; j++) {
        const v = -GRID_HALF + j * GRID_STEP;
        lines.push(u, v, 0, u, v + GRID_STEP, 0, v, u, 0, v + GRID_STEP, u, 0);
      }
    }
    const h = GRID_HALF;
    return {
      quad: buffer(gl.ARRAY_BUFFER, new Float32Array([-h, -h, 0, h, -h, 0, -h, h, 0, h, h, 0])),
      lines: buffer(gl.ARRAY_BUFFER, new Float32Array(lines)),
      lineVertices: lines.length / 3,
    };
  }

  // The mesh answer: uint32 header length, JSON header, then each body's arrays at the header's offsets.
  function uploadMeshes(bytes) {
    const length = new DataView(bytes).getUint32(0, true);
    const header = JSON.parse(new TextDecoder().decode(new Uint8Array(bytes, 4, length)));
    if (header.format !== "limmt-mesh/1") throw new Error(`unknown robot mesh format ${header.format}`);
    const base = 4 + length;
    scene.bodies = header.bodies.map((body) => body.triangles === 0 ? null : {
      position: buffer(gl.ARRAY_BUFFER, new Float32Array(bytes, base + body.position, body.vertices * 3)),
      normal: buffer(gl.ARRAY_BUFFER, new Float32Array(bytes, base + body.normal, body.vertices * 3)),
      color: buffer(gl.ARRAY_BUFFER, new Uint8Array(bytes, base + body.color, body.vertices * 4)),
      index: buffer(gl.ELEMENT_ARRAY_BUFFER, new Uint32Array(bytes, base + body.index, body.triangles * 3)),
      count: body.triangles * 3,
    });
  }

  async function fetchOk(url) {
    const response = await fetch(url);
    if (!response.ok) {
      const body = await response.json().catch(() => ({}));
      const error = new Error(body.message || `${response.status} ${response.statusText}`);
      error.status = response.status; // a 404 can be an answer in itself: a robot clip with no human source
      throw error;
    }
    return response;
  }

  // A binary frames answer: its float32 values and the shape and fps its headers give.
  async function fetchFrames(url) {
    const response = await fetchOk(url);
    return {
      shape: response.headers.get("X-Limmt-Shape").split(",").map(Number),
      fps: Number(response.headers.get("X-Limmt-Fps")),
      values: new Float32Array(await response.arrayBuffer()),
    };
  }

  // The store's description (/api/corpus), the GL set-up, and a robot store's meshes (a human store's clips are
  // drawn as skeletons).
  async function prepare() {
    const info = await (await fetchOk("/api/corpus")).json();
    setUpGl();
    if (info.kind === "robot") uploadMeshes(await (await fetchOk("/api/robot/mesh")).arrayBuffer());
    return info;
  }

  function showMessage(text) {
    $("player-message").textContent = text || "";
    $("player-message").hidden = !text;
  }

  function showNote(text) {
    $("player-note").textContent = text || "";
    $("player-note").hidden = !text;
  }

  // The robot clip's human source from the --beside store and the note saying what is shown; a 404 (that store has
  // no clip of the robot clip's name and file) leaves the robot alone, with the server's message as the note.
  async function besideOf(index, info, fps) {
    try {
      const frames = await fetchFrames(`/api/clip/${index}/beside`);
      return { frames, note: `Beside it, ${BESIDE_OFFSET} m to the side (\u2212y): the human clip of the same name and ` +
        `file in ${info.beside.name}, resampled to this clip's ${fps} fps (linearly between its nearest frames).` };
    } catch (error) {
      if (error.status !== 404) throw error;
      return { frames: null, note: error.message };
    }
  }

  async function open(index) {
    Object.assign(state, { index, poses: null, human: null, loaded: false, pendingSeek: null });
    showNote(null);
    try {
      ready = ready || prepare().catch((error) => {
        ready = null; // a failed set-up is tried again at the next clip
        throw error;
      });
      const info = await ready;
      $("player").hidden = false;
      const isHuman = info.kind === "human";
      const main = await fetchFrames(`/api/clip/${index}/${isHuman ? "joints" : "poses"}`);
      const beside = !isHuman && info.beside ? await besideOf(index, info, main.fps) : { frames: null, note: null };
      if (index !== state.index) return; // another clip was opened meanwhile: its frames are the ones to show
      if (!isHuman && main.shape[1] !== scene.bodies.length) {
        throw new Error(`the poses have ${main.shape[1]} bodies, the robot's meshes ${scene.bodies.length}`);
      }
      const human = isHuman ? main : beside.frames;
      const parents = human && (isHuman ? info.skeleton : info.beside.skeleton).parents;
      if (human && human.shape[1] !== parents.length) {
        throw new Error(`the clip has ${human.shape[1]} joints, the skeleton ${parents.length}`);
      }
      showMessage(null);
      showNote(beside.note);
      Object.assign(state, {
        poses: isHuman ? null : main.values, bodies: isHuman ? 0 : main.shape[1],
        human: human && {
          joints: human.values, count: human.shape[1], parents,
          offset: isHuman ? [0, 0, 0] : [0, -BESIDE_OFFSET, 0],
        },
        frames: main.shape[0], fps: main.fps, last: null, loaded: true,
      });
      $("player-scrub").max = String(state.frames - 1);
      seek(state.pendingSeek === null ? 0 : state.pendingSeek);
      setPlaying(state.pendingSeek === null); // a clip opens playing from its first frame
      state.pendingSeek = null;
    } catch (error) {
      if (index === state.index) {
        $("player").hidden = false;
        showMessage(error.message);
      }
    }
  }

  function seek(frame) {
    state.frame = Math.max(0, Math.min(state.frames - 1, Math.round(frame)));
    state.time = state.frame / state.fps;
    $("player-scrub").value = String(state.frame);
    $("player-frame").textContent =
      `frame ${state.frame} / ${state.frames - 1} \u00b7 ${state.time.toFixed(2)} s`;
    requestDraw();
    // Every way to a frame passes here, so whatever follows the clip (the traces' cursor) hears of each one.
    document.dispatchEvent(new CustomEvent("limmt:frame", { detail: { frame: state.frame } }));
  }

  function setPlaying(playing) {
    state.playing = playing && state.frames > 1;
    state.last = null;
    $("player-play").textContent = state.playing ? "Pause" : "Play";
    requestDraw();
  }

  function requestDraw() {
    if (state.drawing || !state.loaded) return;
    state.drawing = true;
    requestAnimationFrame(tick);
  }

  function tick(now) {
    state.drawing = false;
    if (!state.loaded) return; // a clip opened since this frame was asked for: nothing to draw until its frames come
    if (state.playing) {
      if (state.last !== null) {
        const duration = state.frames / state.fps;
        state.time = (state.time + ((now - state.last) / 1000) * state.speed) % duration; // loops at the end
        const frame = Math.min(state.frames - 1, Math.floor(state.time * state.fps));
        if (frame !== state.frame) {
          const time = state.time;
          seek(frame);
          state.time = time; // keep the clock's fraction of a frame, so slow speeds still advance
        }
      }
      state.last = now;
    }
    draw();
    if (state.playing) requestDraw();
  }

  function draw() {
    const { where } = scene;
    const ratio = window.devicePixelRatio || 1;
    const width = Math.max(1, Math.round(canvas.clientWidth * ratio));
    const height = Math.max(1, Math.round(canvas.clientHeight * ratio));
    if (canvas.width !== width || canvas.height !== height) {
      canvas.width = width;
      canvas.height = height;
    }
    gl.viewport(0, 0, width, height);
    gl.clearColor(0.875, 0.898, 0.918, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.useProgram(scene.program);

    gl.uniform3f(where.u_scale, 1, 1, 1); // the skeleton's shapes set their own sizes
    const { bodies } = state;
    const pose = state.poses && state.poses.subarray(state.frame * bodies * 7, (state.frame + 1) * bodies * 7);
    const { human } = state;
    const joints = human && human.joints.subarray(state.frame * human.count * 3, (state.frame + 1) * human.count * 3);
    // The camera looks at the robot's root (body 0), a human clip's root (joint 0), or halfway between the robot and
    // the human beside it, so that both stay in view.
    const roots = [pose && [pose[0], pose[1]], joints && [joints[0] + human.offset[0], joints[1] + human.offset[1]]]
      .filter(Boolean);
    const target = [(roots[0][0] + roots.at(-1)[0]) / 2, (roots[0][1] + roots.at(-1)[1]) / 2, TARGET_HEIGHT];
    const eye = [
      target[0] + state.distance * Math.cos(state.pitch) * Math.cos(state.yaw),
      target[1] + state.distance * Math.cos(state.pitch) * Math.sin(state.yaw),
      target[2] + state.distance * Math.sin(state.pitch),
    ];
    const view = lookAt(eye, target, [0, 0, 1]);
    gl.uniformMatrix4fv(where.u_view_projection, false,
      multiply(perspective(Math.PI / 4, width / height, 0.05, 100), view));
    gl.uniform3fv(where.u_light, LIGHT);

    // The floor: flat colours; the grid's lines 1 mm above the quad, so that the two do not fight over depth.
    const { floor } = scene;
    gl.disableVertexAttribArray(where.a_normal);
    gl.disableVertexAttribArray(where.a_color);
    gl.vertexAttrib3f(where.a_normal, 0, 0, 1);
    gl.uniform1f(where.u_lit, 0);
    gl.uniform3f(where.u_body_position, Math.round(target[0]), Math.round(target[1]), 0);
    gl.uniform4f(where.u_body_quat, 0, 0, 0, 1);
    gl.enableVertexAttribArray(where.a_position);
    gl.vertexAttrib4f(where.a_color, 0.95, 0.96, 0.97, 1);
    gl.bindBuffer(gl.ARRAY_BUFFER, floor.quad);
    gl.vertexAttribPointer(where.a_position, 3, gl.FLOAT, false, 0, 0);
    gl.drawArrays(gl.TRIANGLE_STRIP, 0, 4);
    gl.uniform3f(where.u_body_position, Math.round(target[0]), Math.round(target[1]), 0.001);
    gl.vertexAttrib4f(where.a_color, 0.7, 0.74, 0.78, 1);
    gl.bindBuffer(gl.ARRAY_BUFFER, floor.lines);
    gl.vertexAttribPointer(where.a_position, 3, gl.FLOAT, false, 0, 0);
    gl.drawArrays(gl.LINES, 0, floor.lineVertices);

    // The robot: each body's mesh at its pose, shaded.
    gl.uniform1f(where.u_lit, 1);
    gl.enableVertexAttribArray(where.a_normal);
    gl.enableVertexAttribArray(where.a_color);
    scene.bodies.forEach((body, b) => {
      if (!body) return;
      const at = b * 7;
      gl.uniform3f(where.u_body_position, pose[at], pose[at + 1], pose[at + 2]);
      gl.uniform4f(where.u_body_quat, pose[at + 4], pose[at + 5], pose[at + 6], pose[at + 3]);
      gl.bindBuffer(gl.ARRAY_BUFFER, body.position);
      gl.vertexAttribPointer(where.a_position, 3, gl.FLOAT, false, 0, 0);
      gl.bindBuffer(gl.ARRAY_BUFFER, body.normal);
      gl.vertexAttribPointer(where.a_normal, 3, gl.FLOAT, false, 0, 0);
      gl.bindBuffer(gl.ARRAY_BUFFER, body.color);
      gl.vertexAttribPointer(where.a_color, 4, gl.UNSIGNED_BYTE, true, 0, 0);
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, body.index);
      gl.drawElements(gl.TRIANGLES, body.count, gl.UNSIGNED_INT, 0);
    });
    if (joints) limmtSkeleton.draw(gl, where, scene.skeleton, joints, human.parents, human.offset);
  }

  // The camera turns about the root by dragging and comes nearer or goes further by the wheel.
  let drag = null;
  canvas.addEventListener("pointerdown", (event) => {
    drag = { x: event.clientX, y: event.clientY };
    canvas.setPointerCapture(event.pointerId);
  });
  canvas.addEventListener("pointermove", (event) => {
    if (!drag) return;
    state.yaw -= (event.clientX - drag.x) * 0.01;
    state.pitch = Math.max(-0.1, Math.min(1.5, state.pitch + (event.clientY - drag.y) * 0.01));
    drag = { x: event.clientX, y: event.clientY };
    requestDraw();
  });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("pointercancel", () => { drag = null; });
  canvas.addEventListener("wheel", (event) => {
    event.preventDefault(); // the page must not scroll while zooming
    state.distance = Math.max(1, Math.min(15, state.distance * Math.exp(event.deltaY * 0.001)));
    requestDraw();
  }, { passive: false });

  $("player-play").addEventListener("click", () => setPlaying(!state.playing));
  $("player-speed").addEventListener("change", (event) => { state.speed = Number(event.target.value); });
  $("player-scrub").addEventListener("input", (event) => {
    setPlaying(false); // scrubbing holds the frame the slider is on
    seek(Number(event.target.value));
  });
  document.addEventListener("limmt:open", (event) => open(event.detail.index));
  document.addEventListener("limmt:seek", (event) => {
    if (!state.loaded) {
      state.pendingSeek = event.detail.frame; // the clip's frames are on their way: jump when they come
      return;
    }
    setPlaying(false); // a trace was clicked to look at that frame: hold it there
    seek(event.detail.frame);
  });
})();
