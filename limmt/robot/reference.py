"""Self contacts of any MJCF robot model, as an independent reference for limmt's own collision model.

limmt's robot descriptions collide primitives (capsules, boxes, cylinders) fitted to the vendor's link meshes, so
Stage I's self-collision term stays fast. To check that those primitives see what the real link shapes see, the same
poses are replayed on a reference model, e.g. Unitree's G1 MJCF with its meshes (which MuJoCo collides as convex
hulls), and the per-frame penetration of both is compared. :func:`self_contacts` takes either model: the reference
loaded by :func:`reference_model`, or limmt's own (``limmt.robot.model.load_mujoco("g1", scene=False)``), so one
function measures both the same way.

Only the model's own filters apply: MuJoCo drops parent-child pairs and whatever the model's ``<contact>`` section
excludes; contype/conaffinity bits decide the rest. Floor contact is not a self contact: :func:`reference_model`
takes plane geoms out of collision, and a model without a floor has none to begin with.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from limmt.errors import LimmtError


@dataclass(frozen=True)
class SelfContacts:
    """The self contacts of T frames of one model. Depths in metres, positive into the other geom.

    Attributes:
        summed: (T,) summed penetration depth of the frame's self contacts, 0 when none.
        deepest: (T,) deepest single contact of the frame, 0 when none.
        pairs: (body_a, body_b) with the two body names sorted -> (T,) deepest contact of that body pair in each
            frame, 0 where it does not touch; only pairs that touch in at least one frame are listed.
    """

    summed: np.ndarray
    deepest: np.ndarray
    pairs: dict[tuple[str, str], np.ndarray]

    @property
    def length(self) -> int:
        return int(self.summed.shape[0])


def reference_model(path: Path) -> mujoco.MjModel:
    """The compiled MJCF model at ``path`` (mesh files resolved as the file says), with its plane geoms (a floor, if
    the file has one) out of collision so that only self contacts remain.

    Raises:
        LimmtError: the file is missing or MuJoCo cannot load it; the message names the file.
    """
    path = Path(path)
    if not path.is_file():
        raise LimmtError(f"reference robot model {str(path)!r} does not exist")
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as error:  # MuJoCo's parse and compile errors
        raise LimmtError(f"cannot load reference robot model {str(path)!r}: {error}") from error
    planes = model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE
    model.geom_contype[planes] = 0
    model.geom_conaffinity[planes] = 0
    return model


def self_contacts(model: mujoco.MjModel, qpos: np.ndarray) -> SelfContacts:
    """The self contacts of (T, nq) MuJoCo ``qpos`` (root quaternion w,x,y,z) on ``model``.

    Each frame runs ``mj_kinematics`` + ``mj_collision`` (no dynamics); a contact counts when its signed distance is
    below zero (MuJoCo also reports near misses within a geom's margin, which are not penetration). Contacts with a
    plane geom are left out, so a scene model with its floor still in collision gives the same answer. The model is
    only read.
    """
    qpos = np.asarray(qpos, dtype=np.float64)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise ValueError(f"qpos must be (T, {model.nq}), got {qpos.shape}")
    frames = qpos.shape[0]
    data = mujoco.MjData(model)
    plane = model.geom_type == mujoco.mjtGeom.mjGEOM_PLANE
    summed, deepest = np.zeros(frames), np.zeros(frames)
    # Body pair -> deepest depth per frame, filled as contacts appear (most frames of most clips have none).
    by_body: dict[tuple[int, int], np.ndarray] = {}
    for t in range(frames):
        data.qpos[:] = qpos[t]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        if not data.ncon:
            continue
        contact = data.contact
        geoms, depth = contact.geom, -contact.dist
        keep = (depth > 0) & ~plane[geoms].any(axis=1)
        if not keep.any():
            continue
        geoms, depth = geoms[keep], depth[keep]
        summed[t], deepest[t] = depth.sum(), depth.max()
        bodies = np.sort(model.geom_bodyid[geoms], axis=1)
        for (a, b), d in zip(bodies.tolist(), depth.tolist(), strict=True):
            row = by_body.setdefault((a, b), np.zeros(frames))
            row[t] = max(row[t], d)
    pairs = {}
    for (a, b), row in by_body.items():
        names = sorted((model.body(a).name, model.body(b).name))
        pairs[(names[0], names[1])] = row
    return SelfContacts(summed=summed, deepest=deepest, pairs=dict(sorted(pairs.items())))
