"""The 3D scene of ``limmt view``'s player: the robot's shape as triangle meshes per body, sent once, and a clip's
body poses per frame, sent per clip; the page places each body's mesh at its pose.

Shapes come from the MuJoCo model the replay and the exporters use (``load_mujoco(robot, scene=False)``): a mesh geom
as MuJoCo compiled it (``mesh_vert``, ``mesh_face``, already scaled and centred, the geom's pose making up for the
centring), a sphere, capsule, cylinder, ellipsoid or box tessellated here. The geoms drawn are those MuJoCo's viewer
shows by default (groups 0 to 2) and not fully transparent; planes, height fields and SDFs are left out (the page
draws its own floor). Each geom's vertices are moved into its body's frame, so a body is one mesh with one pose.

The mesh answer (``/api/robot/mesh``, :func:`encode_meshes`), little-endian::

    uint32 n                      the header's length in bytes, a multiple of 4
    n bytes                       JSON, UTF-8, padded with spaces:
                                  {"format": "limmt-mesh/1", "bodies": [{"name", "vertices": V, "triangles": F,
                                   "position", "normal", "color", "index"}, ...]}
                                  (the four are byte offsets from the end of the header)
    then per body, at its offsets: position float32 (V, 3), m, in the body frame; normal float32 (V, 3), unit;
                                   color uint8 (V, 4), RGBA; index uint32 (F, 3), into the body's own vertices

Every offset is a multiple of 4, so the page views each array in place. The bodies are the model's in MuJoCo order
without the world body (:func:`limmt.robot.kinematics.body_names`), the order of the poses' B axis; a body with no
drawn geom has V = F = 0.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from limmt.robot.kinematics import body_poses

MESH_FORMAT = "limmt-mesh/1"
"""The ``format`` the mesh answer's header names; a change of layout changes it."""
SEGMENTS = 16
"""Vertices around a round primitive's axis: a capsule 3 cm thick then shows no facets at the player's distance."""
RINGS = 8
"""Rings of latitude from a sphere's pole to its equator (a capsule's hemispheres have as many)."""
VISIBLE_GROUPS = 3
"""Geom groups below this are drawn, as MuJoCo's viewer shows groups 0 to 2 by default (models put collision-only
geoms in group 3 where they also have visual meshes)."""


@dataclass(frozen=True)
class BodyMesh:
    """One body's drawn geoms as a single triangle mesh in the body's frame.

    Attributes:
        name: the body's MuJoCo name.
        positions: (V, 3) float32 vertex positions, m, in the body frame.
        normals: (V, 3) float32 unit outward normals.
        colors: (V, 4) uint8 RGBA, each vertex its geom's ``rgba``.
        triangles: (F, 3) uint32 vertex indices into this body's vertices.
    """

    name: str
    positions: np.ndarray
    normals: np.ndarray
    colors: np.ndarray
    triangles: np.ndarray


def _lathe(profile: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A surface of revolution about z: each (radius, z, normal radial, normal z) row of the (R, 4) profile becomes
    a ring of :data:`SEGMENTS` vertices, neighbouring rings joined by quads. Gives (V, 3) positions, (V, 3) normals,
    (F, 3) triangles; rings of radius 0 (poles, cap centres) give degenerate triangles, which draw nothing."""
    angle = np.arange(SEGMENTS) * (2 * np.pi / SEGMENTS)
    cos, sin = np.cos(angle)[None, :], np.sin(angle)[None, :]  # (1, S)
    radius, z, normal_r, normal_z = (np.broadcast_to(profile[:, i, None], (len(profile), SEGMENTS)) for i in range(4))
    positions = np.stack([radius * cos, radius * sin, z], axis=2).reshape(-1, 3)
    normals = np.stack([normal_r * cos, normal_r * sin, normal_z], axis=2).reshape(-1, 3)
    ring, k = np.meshgrid(np.arange(len(profile) - 1), np.arange(SEGMENTS), indexing="ij")
    a, b = ring * SEGMENTS + k, ring * SEGMENTS + (k + 1) % SEGMENTS
    c, d = a + SEGMENTS, b + SEGMENTS
    triangles = np.stack([np.stack([a, c, b], -1), np.stack([b, c, d], -1)], axis=2).reshape(-1, 3)
    return positions, normals, triangles


def _hemisphere_profile(radius: float, centre: float, upper: bool) -> np.ndarray:
    """(RINGS + 1, 4) lathe rows of a hemisphere about z = ``centre``, from the equator to the pole (``upper``) or
    from the pole to the equator (lower)."""
    polar = np.linspace(0.0, np.pi / 2, RINGS + 1)  # 0: equator
    if not upper:
        polar = -polar[::-1]
    return np.stack([radius * np.cos(polar), centre + radius * np.sin(polar), np.cos(polar), np.sin(polar)], axis=1)


def _primitive(kind: mujoco.mjtGeom, size: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(V, 3) positions, (V, 3) normals, (F, 3) triangles of a primitive geom of MuJoCo ``kind`` and ``size``, in the
    geom's frame (round primitives about z, as MuJoCo places them)."""
    if kind in (mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_ELLIPSOID):
        positions, normals, triangles = _lathe(np.concatenate([_hemisphere_profile(1.0, 0.0, False)[:-1],
                                                               _hemisphere_profile(1.0, 0.0, True)]))
        radii = np.full(3, size[0]) if kind == mujoco.mjtGeom.mjGEOM_SPHERE else size[:3]
        # An ellipsoid is a stretched unit sphere; its normals stretch by the inverse radii.
        normals = normals / radii
        return positions * radii, normals / np.linalg.norm(normals, axis=1, keepdims=True), triangles
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        radius, half = size[0], size[1]
        # The two equator rings, one per hemisphere, bound the cylindrical middle.
        return _lathe(np.concatenate([_hemisphere_profile(radius, -half, False),
                                      _hemisphere_profile(radius, half, True)]))
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        radius, half = size[0], size[1]
        # Each rim twice: once with the cap's normal, once with the side's, so the edge stays sharp.
        return _lathe(np.array([[0, -half, 0, -1], [radius, -half, 0, -1], [radius, -half, 1, 0],
                                [radius, half, 1, 0], [radius, half, 0, 1], [0, half, 0, 1]], dtype=np.float64))
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return _box(size[:3])
    raise ValueError(f"no tessellation for geom type {kind.name}")


def _box(half: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A box of ``half`` extents about its centre: four vertices per face, so each face keeps its own normal."""
    positions, normals, triangles = [], [], []
    for axis in range(3):
        u, v = (axis + 1) % 3, (axis + 2) % 3
        for sign in (-1.0, 1.0):
            normal = np.zeros(3)
            normal[axis] = sign
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                corner = np.zeros(3)
                corner[axis], corner[u], corner[v] = sign * half[axis], du * half[u], dv * half[v]
                positions.append(corner)
                normals.append(normal)
            first = len(positions) - 4
            triangles += [[first, first + 1, first + 2], [first, first + 2, first + 3]]
    return np.array(positions), np.array(normals), np.array(triangles)


def _mesh(model: mujoco.MjModel, mesh: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The compiled mesh ``mesh`` of ``model`` with its own vertices (so as many as ``mesh_vertnum`` says) and
    vertex normals averaged over the faces around each vertex, weighted by their area."""
    vert, face = model.mesh_vertadr[mesh], model.mesh_faceadr[mesh]
    positions = model.mesh_vert[vert:vert + model.mesh_vertnum[mesh]].astype(np.float64)
    triangles = model.mesh_face[face:face + model.mesh_facenum[mesh]].astype(np.int64)
    corners = positions[triangles]
    area_normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])  # |n| = 2 x area
    normals = np.zeros_like(positions)
    for i in range(3):
        np.add.at(normals, triangles[:, i], area_normal)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return positions, normals / np.where(length > 0, length, 1.0), triangles


def _drawn(model: mujoco.MjModel, geom: int) -> bool:
    kind = mujoco.mjtGeom(int(model.geom_type[geom]))
    shaped = kind not in (mujoco.mjtGeom.mjGEOM_PLANE, mujoco.mjtGeom.mjGEOM_HFIELD, mujoco.mjtGeom.mjGEOM_SDF)
    return shaped and model.geom_group[geom] < VISIBLE_GROUPS and model.geom_rgba[geom, 3] > 0


def body_meshes(model: mujoco.MjModel) -> list[BodyMesh]:
    """One :class:`BodyMesh` per body of ``model`` but the world body, in MuJoCo order: its drawn geoms (see the
    module's docstring) moved by their pose in the body (``geom_pos``, ``geom_quat``) into the body's frame."""
    parts: dict[int, list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]] = {}
    for geom in range(model.ngeom):
        if not _drawn(model, geom):
            continue
        kind = mujoco.mjtGeom(int(model.geom_type[geom]))
        positions, normals, triangles = (_mesh(model, model.geom_dataid[geom]) if kind == mujoco.mjtGeom.mjGEOM_MESH
                                         else _primitive(kind, model.geom_size[geom]))
        rotation = np.empty(9)
        mujoco.mju_quat2Mat(rotation, model.geom_quat[geom])
        rotation = rotation.reshape(3, 3)
        rgba = np.round(np.clip(model.geom_rgba[geom], 0.0, 1.0) * 255).astype(np.uint8)
        parts.setdefault(int(model.geom_bodyid[geom]), []).append(
            (positions @ rotation.T + model.geom_pos[geom], normals @ rotation.T, rgba, triangles))
    meshes = []
    for body in range(1, model.nbody):
        found = parts.get(body, [])
        firsts = np.cumsum([0] + [len(positions) for positions, *_ in found])
        meshes.append(BodyMesh(
            name=model.body(body).name,
            positions=np.concatenate([p for p, *_ in found] or [np.empty((0, 3))]).astype(np.float32),
            normals=np.concatenate([n for _, n, _, _ in found] or [np.empty((0, 3))]).astype(np.float32),
            colors=np.concatenate([np.tile(c, (len(p), 1)) for p, _, c, _ in found] or
                                  [np.empty((0, 4))]).astype(np.uint8),
            triangles=np.concatenate([t + first for (*_, t), first in zip(found, firsts)] or
                                     [np.empty((0, 3))]).astype(np.uint32),
        ))
    return meshes


def encode_meshes(meshes: Sequence[BodyMesh]) -> bytes:
    """The mesh answer of the module's docstring for ``meshes``."""
    bodies, blocks, offset = [], [], 0
    for mesh in meshes:
        entry: dict[str, object] = {"name": mesh.name, "vertices": len(mesh.positions),
                                    "triangles": len(mesh.triangles)}
        for key, array, dtype in (("position", mesh.positions, "<f4"), ("normal", mesh.normals, "<f4"),
                                  ("color", mesh.colors, "u1"), ("index", mesh.triangles, "<u4")):
            block = np.ascontiguousarray(array, dtype=dtype).tobytes()  # colours: 4 bytes a vertex, still aligned
            entry[key] = offset
            blocks.append(block)
            offset += len(block)
        bodies.append(entry)
    header = json.dumps({"format": MESH_FORMAT, "bodies": bodies}).encode()
    header += b" " * (-len(header) % 4)
    return len(header).to_bytes(4, "little") + header + b"".join(blocks)


def clip_poses(qpos: np.ndarray, robot: str) -> np.ndarray:
    """(T, B, 7) float32 pose of every body of :func:`body_meshes`' order in each frame of a (T, nq) qpos track:
    position of the body frame's origin, m, world frame (z up), then its orientation quaternion w,x,y,z; forward
    kinematics of the robot's model without its floor scene."""
    positions, quaternions = body_poses(qpos, robot)
    return np.concatenate([positions, quaternions], axis=2).astype(np.float32)
