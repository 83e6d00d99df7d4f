"""Everything a third-party limmt plugin imports: one surface over the packages that define it.

A format, penalty term, scorer, embedder, sampler or tracker plugin needs only ``from limmt.plugin_api import ...``;
the packages behind these names may move between releases, this module's names stay (``__plugin_api__`` is bumped
on an incompatible change). Names are imported on first use, so a plugin that imports this module at registration
does not slow down ``limmt --help`` with MuJoCo, Zarr or torch.

- Hooks: ``hookimpl``, ``Register`` (the type of the ``register`` argument), ``__plugin_api__``, ``__version__``.
- Errors: ``LimmtError``, ``MotionFileError``, ``PluginError``, ``UnknownChoiceError``, ``CorpusError``.
- Formats: ``MotionFormat``, ``HumanFormat``, ``WriteOptions``, ``ExportEntry``, ``clip_from_file``, ``Clip``,
  ``robot_clip``, ``HumanMotion``, ``Skeleton``; the corpus: ``Corpus``, ``Producer``.
- The robot: ``RobotSpec``, ``load_robot``, ``ROOT_DIM``; kinematic replay ``Replay``, ``Replayer``; FK helpers
  ``body_names``, ``body_poses``, ``forward_kinematics``, ``BodyMotion``.
- Stage I: ``Scorer``, ``ROLES`` (the column roles a scorer declares), ``PenaltyTerm``, ``TermConfig``, and
  ``PhysicsScorer`` (which weighs registered penalty terms).
- Stage II: ``Embedder``, ``FitProgress``. Stage III: ``Sampler``, ``SamplerConfig``, ``Candidates``.
- Tracking: ``Tracker``, ``Rollout``.
- Building and checking components: ``get_registry``, ``make_scorer``, ``make_embedder``, ``make_sampler``,
  ``make_tracker``, ``parse_spec``. ``limmt.testing`` has pytest fixtures and small data makers for plugin tests.
"""

from __future__ import annotations

from limmt.lazy import lazy_names

_EXPORTS = {
    "__plugin_api__": "limmt",
    "__version__": "limmt",
    "hookimpl": "limmt",
    "Register": "limmt.plugins.hookspecs",
    "get_registry": "limmt.plugins",
    "LimmtError": "limmt.errors",
    "MotionFileError": "limmt.errors",
    "PluginError": "limmt.errors",
    "UnknownChoiceError": "limmt.errors",
    "CorpusError": "limmt.errors",
    "MotionFormat": "limmt.formats.base",
    "HumanFormat": "limmt.formats.base",
    "WriteOptions": "limmt.formats.base",
    "ExportEntry": "limmt.formats.base",
    "clip_from_file": "limmt.formats.base",
    "Clip": "limmt.formats.clip",
    "robot_clip": "limmt.formats.clip",
    "Corpus": "limmt.formats.corpus",
    "Producer": "limmt.formats.producer",
    "HumanMotion": "limmt.human.motion",
    "Skeleton": "limmt.human.motion",
    "RobotSpec": "limmt.robot.spec",
    "load_robot": "limmt.robot.spec",
    "ROOT_DIM": "limmt.robot.spec",
    "Replay": "limmt.robot.replay",
    "Replayer": "limmt.robot.replay",
    "BodyMotion": "limmt.robot.kinematics",
    "body_names": "limmt.robot.kinematics",
    "body_poses": "limmt.robot.kinematics",
    "forward_kinematics": "limmt.robot.kinematics",
    "Scorer": "limmt.stages.score.scorer",
    "ROLES": "limmt.stages.score.scorer",
    "make_scorer": "limmt.stages.score.scorer",
    "PenaltyTerm": "limmt.stages.score.penalty",
    "TermConfig": "limmt.stages.score.penalty",
    "PhysicsScorer": "limmt.stages.score.physics",
    "Embedder": "limmt.stages.embed.embedder",
    "FitProgress": "limmt.stages.embed.embedder",
    "make_embedder": "limmt.stages.embed.embedder",
    "Sampler": "limmt.stages.select.sampler",
    "SamplerConfig": "limmt.stages.select.sampler",
    "Candidates": "limmt.stages.select.sampler",
    "make_sampler": "limmt.stages.select.sampler",
    "Tracker": "limmt.stages.track.tracker",
    "Rollout": "limmt.stages.track.tracker",
    "make_tracker": "limmt.stages.track.tracker",
    "parse_spec": "limmt.pipeline.spec",
}

__all__ = tuple(sorted(_EXPORTS))


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS)
