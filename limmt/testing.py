"""Helpers and pytest fixtures for testing limmt plugins; installed as a pytest plugin, so the fixtures are there
in any test suite once limmt is installed.

Fixtures:
    limmt_plugin_manager: a fresh plugin manager with only the built-in plugins, installed as the process-wide one
        for the test. Register the plugin under test with ``limmt_plugin_manager.register(MyPlugin())``.
    limmt_tiny_corpus: a corpus store of a few short, smooth G1 clips (two frame rates, two sources) in a temporary
        folder.

The command line: ``invoke(["corpus", "info", store, "--json"])`` runs ``limmt`` in the test's process.

Older stores: inside ``with legacy_layout():`` new stores are laid out as corpus format 1.1 wrote them (no
checksums), for a plugin that must read those too.

Human motion: ``make_human_motion`` (a smooth clip on a human skeleton), ``write_bvh`` (a clip as a LaFAN1-style
BVH file) and ``write_body_model`` (a stand-in SMPL-family model file for ``--body-model``).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from limmt import quaternion
from limmt.formats import layout
from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.human.fk import forward_kinematics, rest_positions, to_local
from limmt.human.motion import HumanMotion, Skeleton
from limmt.human.skeletons import LAFAN1, Y_UP_TO_Z_UP
from limmt.plugins.manager import LimmtPluginManager, build_plugin_manager, set_plugin_manager
from limmt.robot.spec import RobotSpec, load_robot


def make_clip(robot: RobotSpec | None = None, *, frames: int = 60, fps: float = 30.0, seed: int = 0,
              name: str | None = None, source: str = "test") -> Clip:
    """A smooth, deterministic clip: joints swing sinusoidally inside their ranges, the root walks forward at
    0.75 m height turning slowly about z. Different seeds give different motions."""
    robot = robot or load_robot()
    rng = np.random.default_rng(seed)
    t = np.arange(frames)[:, None] / fps
    limits = robot.position_limits
    middle, half_range = limits.mean(axis=1), np.diff(limits, axis=1)[:, 0] / 2
    joints = middle + 0.3 * half_range * np.sin(2 * np.pi * rng.uniform(0.3, 1.5, robot.ndof) * t
                                                 + rng.uniform(0, 2 * np.pi, robot.ndof))
    yaw = 0.2 * t[:, 0] + rng.uniform(-np.pi, np.pi)
    root_pos = np.stack([0.5 * t[:, 0], np.zeros(frames), np.full(frames, 0.75)], axis=1)
    quat = np.stack([np.cos(yaw / 2), np.zeros(frames), np.zeros(frames), np.sin(yaw / 2)], axis=1)
    qpos = np.concatenate([root_pos, quat, joints], axis=1)
    return Clip(name=name or f"clip_{seed}", fps=fps, qpos=qpos, source=source)


def make_corpus(path: Path, clips: list[Clip], robot: RobotSpec | None = None) -> Corpus:
    """A new store at ``path`` holding ``clips``."""
    corpus = Corpus.create(path, robot or load_robot())
    with corpus.writer() as writer:
        for clip in clips:
            writer.append(clip)
    return corpus


def make_human_motion(skeleton: Skeleton | None = None, *, frames: int = 60, fps: float = 30.0, seed: int = 0,
                      name: str = "human") -> HumanMotion:
    """A smooth, deterministic human clip on ``skeleton`` (LaFAN1's T-pose skeleton by default): every joint swings
    up to 0.3 rad about a random axis away from the rest pose, and the root moves forward at 0.5 m/s with the rest
    pose's lowest joint 5 cm above the floor. Different seeds give different motions."""
    skeleton = skeleton or LAFAN1
    rng = np.random.default_rng(seed)
    count = len(skeleton.joints)
    t = np.arange(frames)[:, None] / fps
    axes = rng.normal(size=(count, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = 0.3 * np.sin(2 * np.pi * rng.uniform(0.3, 1.5, count) * t + rng.uniform(0, 2 * np.pi, count))
    rest = rest_positions(skeleton)
    root = np.stack([0.5 * t[:, 0], np.zeros(frames), np.full(frames, 0.05 - np.min(rest[:, 2] - rest[0, 2]))],
                    axis=1)
    positions, rotations = forward_kinematics(skeleton, axes * angles[..., None], root)
    return HumanMotion(skeleton=skeleton, positions=positions, rotations=rotations, fps=fps, name=name,
                       source="test")


def write_bvh(path: Path, motion: HumanMotion, rest_rotations: np.ndarray | None = None,
              joint_names: Sequence[str] | None = None) -> None:
    """Write ``motion`` as a BVH file laid out as LaFAN1's: y up, centimetres, ``Xposition Yposition Zposition
    Zrotation Yrotation Xrotation`` on the root and ``Zrotation Yrotation Xrotation`` on every other joint (degrees),
    an End Site under each leaf, Frame Time 1/fps.

    Args:
        path: the file to write.
        motion: the clip; its skeleton's rest pose and global rotations are written as they are, unless
            ``rest_rotations`` is given.
        rest_rotations: (J, 4) w,x,y,z, z up: each joint's frame at the file's zero pose relative to the skeleton's
            rest frame (the file's offsets are the skeleton's turned back by the parent's, its rotations the motion's
            times these); e.g. frames that lay every bone along its parent's local +x, as LaFAN1's files do.
        joint_names: the names to write (default: the skeleton's), to test name matching.
    """
    skeleton = motion.skeleton
    count = len(skeleton.joints)
    rest = np.tile([1.0, 0.0, 0.0, 0.0], (count, 1)) if rest_rotations is None else np.asarray(rest_rotations)
    names = list(joint_names or skeleton.joints)
    to_file = quaternion.conjugate(Y_UP_TO_Z_UP)
    offsets = skeleton.offsets.copy()
    offsets[1:] = quaternion.rotate(quaternion.conjugate(rest[skeleton.parents[1:]]), offsets[1:])
    offsets = quaternion.rotate(to_file, offsets) * 100.0
    local = to_local(skeleton, quaternion.multiply(motion.rotations, rest))
    local = quaternion.multiply(quaternion.multiply(to_file, local), Y_UP_TO_Z_UP)
    m = quaternion.to_matrix(local)
    zyx = np.degrees(np.stack([np.arctan2(m[..., 1, 0], m[..., 0, 0]), np.arcsin(np.clip(-m[..., 2, 0], -1, 1)),
                               np.arctan2(m[..., 2, 1], m[..., 2, 2])], axis=-1))
    root = quaternion.rotate(to_file, motion.positions[:, 0]) * 100.0
    lines = ["HIERARCHY"]

    def joint(j: int, depth: int) -> None:
        pad = "\t" * depth
        lines.append(f"{pad}{'ROOT' if j == 0 else 'JOINT'} {names[j]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {' '.join(f'{v:.6f}' for v in offsets[j])}")
        position = "Xposition Yposition Zposition " if j == 0 else ""
        lines.append(f"{pad}\tCHANNELS {6 if j == 0 else 3} {position}Zrotation Yrotation Xrotation")
        children = np.flatnonzero(skeleton.parents == j)
        for child in children:
            joint(int(child), depth + 1)
        if not children.size:
            lines.extend([f"{pad}\tEnd Site", f"{pad}\t{{", f"{pad}\t\tOFFSET 0.000000 5.000000 0.000000",
                          f"{pad}\t}}"])
        lines.append(f"{pad}}}")

    joint(0, 0)
    lines += ["MOTION", f"Frames: {motion.length}", f"Frame Time: {1.0 / motion.fps:.8f}"]
    values = np.concatenate([root, zyx.reshape(motion.length, -1)], axis=1)
    lines += [" ".join(f"{v:.6f}" for v in row) for row in values]
    path.write_text("\n".join(lines) + "\n")


def write_body_model(path: Path, rest_joints: np.ndarray, parents: np.ndarray, shapedirs: np.ndarray) -> None:
    """Write a stand-in SMPL-family model file (npz) whose mesh is its joints: ``v_template`` = ``rest_joints``
    (J, 3) (native y-up, m), ``J_regressor`` the identity, ``shapedirs`` (J, 3, S), ``kintree_table`` from
    ``parents`` (J,) with the root's as 2**32 - 1, as the real files store it. Licensed models cannot ship with tests;
    this one has the same keys and shapes' meaning, so rest joints from betas are exactly
    ``rest_joints + shapedirs @ betas``."""
    count = len(parents)
    kintree = np.stack([np.where(parents < 0, 2**32 - 1, parents), np.arange(count)]).astype(np.uint32)
    np.savez(path, v_template=rest_joints, shapedirs=shapedirs, J_regressor=np.eye(count), kintree_table=kintree,
             f=np.zeros((0, 3), dtype=np.uint32))


@contextmanager
def legacy_layout() -> Iterator[None]:
    """Inside, new stores are laid out as corpus format 1.1 wrote them: no checksums, and chunks of fill values only
    not stored."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(layout, "NUMBER_CODECS", (layout.CODEC,))
        patch.setattr(layout, "STRING_CODECS", ())
        patch.setattr(layout, "WRITE_CONFIG", {"write_empty_chunks": False})
        patch.setattr(layout, "FORMAT_VERSION", "1.1")
        yield


def invoke(args: Sequence[str]) -> Any:
    """Run ``limmt ARGS...`` in this process (with the process-wide plugin manager, so a plugin the test registered
    is there) and return Click's result: ``exit_code``, ``stdout``, ``stderr``, ``output``."""
    from click.testing import CliRunner

    from limmt.cli import cli

    return CliRunner().invoke(cli, [str(arg) for arg in args])


@pytest.fixture
def limmt_plugin_manager() -> Iterator[LimmtPluginManager]:
    pm = build_plugin_manager(load_entrypoints=False)
    previous = set_plugin_manager(pm)
    try:
        yield pm
    finally:
        set_plugin_manager(previous)


@pytest.fixture
def limmt_tiny_corpus(tmp_path: Path) -> Corpus:
    clips = [make_clip(frames=45 + 15 * i, fps=30.0 if i % 2 else 50.0, seed=i,
                       source="alpha" if i < 3 else "beta") for i in range(5)]
    return make_corpus(tmp_path / "tiny.zarr", clips)
