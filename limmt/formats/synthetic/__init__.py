"""Synthetic G1 motion: the embedded default dataset of the demo and the tests, with labelled artifacts.

Every clip is one behaviour, built as joint trajectories with numpy, then put on the floor with one forward-kinematics
replay: the root height puts the lowest sole point at 0 (jumps leave the floor on a ballistic root height), and the
root moves horizontally exactly as far as keeps the lower foot, the stance foot, from sliding. Walking therefore
advances only by what the legs push.

Behaviours: ``stand`` (arm and waist motion), ``squat``, ``step`` (stepping in place), ``walk``, ``turn`` (stepping
while the root yaws, the stance foot turned back by its hip yaw), ``jump`` (crouch, push, 0.25-0.4 s of flight,
landing; 1-3 jumps), ``dance`` (bounce, sway and arm motion at mixed frequencies).

A share of the clips carries exactly one artifact, labelled with its size. The artifacts are sized as a curation
filter should catch them with its default settings: each lies past the boundary of its physics term (paper §4.5),
and since the terms are means or medians over a clip, each lasts for a stretch of at least 70 % of it.
``labels/artifact_magnitude`` units:

    ``none``            0
    ``floating``        m: how far the root is lifted (the whole clip, or a stretch of it)
    ``penetration``     m: how far the root is lowered into the floor
    ``foot_sliding``    m/s: horizontal root drift while the feet are down, 0.7-1.5 m/s (a treadmill clip whose
                        root stands still slides its feet at walking speed)
    ``velocity_spike``  rad/s: by how much the spiked joint's speed (central differences) exceeds its limit
    ``jitter``          rad: standard deviation of white noise on the waist and arm joints, 0.15-0.3 rad (legs
                        untouched, so the feet stay put; the hands may brush the thighs)
    ``self_collision``  m: the largest summed self-penetration depth of a frame while the arms are buried in the
                        torso and each other
    ``too_short``       s: the clip's duration, under 0.5 s

Clip ``i`` of seed ``s`` depends only on ``(s, i)``: its motion comes from ``numpy.random.default_rng([s, i, 0])`` and
its artifact from ``default_rng([s, i, 1])``, so a clip's motion is the same with or without its artifact.

The package: :mod:`~limmt.formats.synthetic.motions` (the behaviours), :mod:`~limmt.formats.synthetic.artifacts`
(the artifacts) and :mod:`~limmt.formats.synthetic.dataset` (:class:`Synthesizer`, the labelled clips and
:func:`write_corpus`); import the names below from here.
"""

from __future__ import annotations

from limmt.formats.synthetic.artifacts import (
    ARTIFACT_SHARE,
    ARTIFACTS,
    BURIED_DEPTH,
    DOWN_HEIGHT,
    JITTER_BRUSH,
    RAMP_S,
)
from limmt.formats.synthetic.dataset import VERSION, Synthesizer, SyntheticClip, has_artifact, synthesize, write_corpus
from limmt.formats.synthetic.motions import (
    BEHAVIOURS,
    GRAVITY,
    JOINT_MARGIN,
    MAX_DRAWS,
    PROVISIONAL_HEIGHT,
    STANCE_SHARE,
    SWING_HOLD,
)

__all__ = [
    "ARTIFACT_SHARE",
    "ARTIFACTS",
    "BEHAVIOURS",
    "BURIED_DEPTH",
    "DOWN_HEIGHT",
    "GRAVITY",
    "JITTER_BRUSH",
    "JOINT_MARGIN",
    "MAX_DRAWS",
    "PROVISIONAL_HEIGHT",
    "RAMP_S",
    "STANCE_SHARE",
    "SWING_HOLD",
    "VERSION",
    "Synthesizer",
    "SyntheticClip",
    "has_artifact",
    "synthesize",
    "write_corpus",
]
