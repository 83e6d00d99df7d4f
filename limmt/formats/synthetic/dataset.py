"""The synthetic dataset itself: labelled clips drawn per (seed, index), and a corpus store of them.

See :mod:`limmt.formats.synthetic` for what the clips hold and how they depend on the seed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.formats.synthetic.artifacts import ARTIFACTS, Artifacts
from limmt.formats.synthetic.motions import BEHAVIOURS, Motions
from limmt.robot.replay import Replayer
from limmt.robot.spec import RobotSpec, load_robot

VERSION = "2"
"""Bump when the same seed would give other clips."""


@dataclass(frozen=True)
class SyntheticClip:
    """A synthetic clip with its labels.

    Attributes:
        clip: the motion (source ``synthetic``).
        behaviour: one of :data:`BEHAVIOURS`.
        artifact: one of :data:`ARTIFACTS`, or ``none``.
        magnitude: the artifact's size, in the unit :mod:`limmt.formats.synthetic` gives; 0 for ``none``.
        stretch: frames ``[start, stop)`` the artifact affects at full size; ``(0, 0)`` for ``none``.
    """

    clip: Clip
    behaviour: str
    artifact: str
    magnitude: float
    stretch: tuple[int, int]


class Synthesizer(Motions, Artifacts):
    """Builds synthetic clips of one robot at one frame rate; build once and reuse (it holds a replayer)."""

    def __init__(self, fps: float = 30.0, robot: RobotSpec | str = "g1") -> None:
        self.robot = load_robot(robot) if isinstance(robot, str) else robot
        self.fps = float(fps)
        self.replayer = Replayer(self.robot)
        self.limits = self.robot.position_limits
        self.speed_limits = self.robot.velocity_limits

    def clip(self, seed: int, index: int, *, behaviour: str | None = None, artifact: str | None = None,
             artifact_share: float = 0.3) -> SyntheticClip:
        """Clip ``index`` of ``seed``.

        Args:
            behaviour: force a behaviour instead of drawing one.
            artifact: force an artifact (or ``"none"``) instead of the one :func:`has_artifact` calls for.
            artifact_share: the share of clips with an artifact, when ``artifact`` is not given.
        """
        motion_rng = np.random.default_rng([seed, index, 0])
        artifact_rng = np.random.default_rng([seed, index, 1])
        behaviour = behaviour or str(motion_rng.choice(BEHAVIOURS))
        if behaviour not in BEHAVIOURS:
            raise ValueError(f"unknown behaviour {behaviour!r}; choose one of: {', '.join(BEHAVIOURS)}")
        qpos, lowest_sole = self.motion(motion_rng, behaviour)
        if artifact is None:
            artifact = str(artifact_rng.choice(ARTIFACTS)) if has_artifact(index, artifact_share) else "none"
        magnitude, stretch = 0.0, (0, 0)
        if artifact != "none":
            qpos, magnitude, stretch = self.inject(artifact_rng, artifact, qpos, lowest_sole)
        clip = Clip(name=f"synth_{index:06d}_{behaviour}", fps=self.fps, qpos=qpos, source="synthetic")
        return SyntheticClip(clip, behaviour, artifact, magnitude, stretch)


def has_artifact(index: int, share: float) -> bool:
    """Whether clip ``index`` carries an artifact: spread evenly, so any first N clips hold ``round(N * share)``
    of them give or take one, and clip ``index`` does not depend on N."""
    return math.floor((index + 1) * share) > math.floor(index * share)


def synthesize(clips: int, seed: int, *, fps: float = 30.0, artifact_share: float = 0.3) -> Iterator[SyntheticClip]:
    """Clips ``0 .. clips - 1`` of ``seed``, one at a time."""
    if not 0.0 <= artifact_share <= 1.0:
        raise ValueError(f"artifact share must lie in [0, 1], got {artifact_share}")
    synthesizer = Synthesizer(fps)
    for index in range(clips):
        yield synthesizer.clip(seed, index, artifact_share=artifact_share)


def write_corpus(path: str | Path, clips: int, seed: int, *, fps: float = 30.0, artifact_share: float = 0.3,
                 provenance: dict[str, Any] | None = None, on_clip: Callable[[int], None] | None = None) -> Corpus:
    """A new corpus store at ``path`` of synthetic clips with the columns ``labels/artifact`` (str),
    ``labels/artifact_magnitude`` (float, units in :mod:`limmt.formats.synthetic`) and ``labels/behaviour`` (str).

    ``on_clip`` is called with the number of clips made so far, for progress display."""
    config = {"clips": clips, "seed": seed, "fps": fps, "artifact_share": artifact_share}
    corpus = Corpus.create(path, load_robot("g1"))
    artifacts, magnitudes, behaviours = [], [], []
    with corpus.writer(provenance={**(provenance or {}), "synthetic": config}) as writer:
        for done, item in enumerate(synthesize(clips, seed, fps=fps, artifact_share=artifact_share), start=1):
            if writer.append(item.clip):  # a repeat of a stored motion is skipped; its labels must be too
                artifacts.append(item.artifact)
                magnitudes.append(item.magnitude)
                behaviours.append(item.behaviour)
            if on_clip is not None:
                on_clip(done)
    producer = Producer(name="synthetic", version=VERSION, config=config)
    corpus.write_column("labels/artifact", artifacts, producer)
    corpus.write_column("labels/artifact_magnitude", np.array(magnitudes, dtype=np.float64), producer)
    corpus.write_column("labels/behaviour", behaviours, producer)
    return corpus
