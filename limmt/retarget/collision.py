"""Self-collision avoidance for the whole-body IK: placo's self-collision constraint over the robot's own collision
primitives, on only the body pairs that are close.

The geometry is the robot's MuJoCo collision model (the one Stage I replays), given to placo's Pinocchio model as
native Coal shapes (capsules, boxes, cylinders, spheres), so the IK keeps apart exactly what the scorer would count.
A URDF cannot carry capsules, which is why the shapes are added here rather than written into the generated URDF.

Placo computes a distance for every pair it is given at every solver step (about 3 µs a geom pair), too much to pay
on every frame for the few hundred pairs a humanoid has; so the retargeter solves a clip without the constraint
first, replays it, and solves again only the stretches where links touch, with only the pairs that touched (see
:meth:`limmt.retarget.retargeter.WholeBodyIK.solve`).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import mujoco
import numpy as np

from limmt.robot.model import load_mujoco

_SHAPES = {
    mujoco.mjtGeom.mjGEOM_CAPSULE: lambda coal, size: coal.Capsule(size[0], 2.0 * size[1]),
    mujoco.mjtGeom.mjGEOM_CYLINDER: lambda coal, size: coal.Cylinder(size[0], 2.0 * size[1]),
    mujoco.mjtGeom.mjGEOM_BOX: lambda coal, size: coal.Box(*(2.0 * size)),
    mujoco.mjtGeom.mjGEOM_SPHERE: lambda coal, size: coal.Sphere(size[0]),
}


COLLISION_WEIGHT = 1e4
"""Weight of the self-collision constraint, per m² of missing clearance: soft, so a frame whose links cannot come
apart within the velocity limits (legs crossed deep) is solved as well as it can be instead of failing, and far above
the targets' weights (5-100) so that otherwise it holds."""


class CollisionAvoidance:
    """A self-collision constraint in a placo solver on a chosen set of body pairs, over the robot's MuJoCo
    collision geoms. With no pairs the constraint is out of the problem and costs nothing; a body's geoms enter
    placo's geometry model the first time one of its pairs is chosen, so distances are computed for those alone.

    Args:
        robot: the placo robot (its Pinocchio frames carry the MuJoCo body names).
        solver: the placo kinematics solver to constrain.
        robot_name: the robot whose MuJoCo model gives the geoms.
        margin: m, the distance the constraint keeps between two geoms.
        trigger: m, the distance below which a pair enters the solver's problem.
    """

    def __init__(self, robot: Any, solver: Any, robot_name: str, *, margin: float, trigger: float) -> None:
        self._robot, self._solver = robot, solver
        self._model = load_mujoco(robot_name, scene=False)
        self._margin, self._trigger = margin, trigger
        self._geoms: dict[str, list[tuple[int, int, int]]] = {}  # body: (index in placo, contype, conaffinity)
        self._constraint: Any = None
        self.body_pairs: frozenset[tuple[str, str]] = frozenset()

    def avoid(self, body_pairs: Iterable[tuple[str, str]]) -> None:
        """Constrain the geoms of these (body, body) pairs, and no others, from now on."""
        import pinocchio

        pairs = frozenset(tuple(sorted(pair)) for pair in body_pairs)
        if pairs == self.body_pairs:
            return
        collision_model = self._robot.collision_model
        collision_model.removeAllCollisionPairs()
        for a, b in sorted(pairs):
            for index_a, type_a, affinity_a in self._body_geoms(a):
                for index_b, type_b, affinity_b in self._body_geoms(b):
                    if type_a & affinity_b or type_b & affinity_a:
                        collision_model.addCollisionPair(pinocchio.CollisionPair(index_a, index_b))
        if pairs and self._constraint is None:
            self._constraint = self._solver.add_avoid_self_collisions_constraint()
            self._constraint.configure("self_collisions", "soft", COLLISION_WEIGHT)
            self._constraint.self_collisions_margin = self._margin
            self._constraint.self_collisions_trigger = self._trigger
        elif not pairs and self._constraint is not None:
            self._solver.remove_constraint(self._constraint)
            self._constraint = None
        self.body_pairs = pairs

    def _body_geoms(self, body: str) -> list[tuple[int, int, int]]:
        """The (placo index, contype, conaffinity) of the body's geoms that collide with more than the floor, added
        to placo's geometry model on first use."""
        if body in self._geoms:
            return self._geoms[body]
        import coal
        import pinocchio

        model, pin_model = self._model, self._robot.model
        frame = pin_model.getFrameId(body)
        placement = pin_model.frames[frame].placement
        geoms = []
        for geom in np.flatnonzero(model.geom_bodyid == model.body(body).id):
            contype, conaffinity = int(model.geom_contype[geom]), int(model.geom_conaffinity[geom])
            if not (contype | conaffinity) & ~1:
                continue  # the floor's bit alone
            rotation = np.zeros(9)
            mujoco.mju_quat2Mat(rotation, model.geom_quat[geom])
            local = pinocchio.SE3(rotation.reshape(3, 3), model.geom_pos[geom].copy())
            shape = _SHAPES[mujoco.mjtGeom(int(model.geom_type[geom]))](coal, model.geom_size[geom])
            index = self._robot.collision_model.addGeometryObject(pinocchio.GeometryObject(
                model.geom(geom).name or f"{body}_geom{geom}", pin_model.frames[frame].parentJoint, frame,
                placement * local, shape))
            geoms.append((index, contype, conaffinity))
        self._geoms[body] = geoms
        return geoms
