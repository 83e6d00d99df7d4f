"""Planning ``limmt apply``: a spec's steps in the paper's order, each keyed by the hash of its config and its
inputs' keys (equal keys give equal outputs), and the runs of a sweep."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import config_hash
from limmt.pipeline.spec import Spec
from limmt.plugins.registry import Registry
from limmt.stages.select.sampler import inputs_needed

STAGES = ("ingest", "retarget", "transform", "split", "score", "embed", "select", "export", "track", "report")
"""The stages in the order they run (the paper's: filter before embedding, complexity last)."""

CORPUS_STAGES = ("ingest", "retarget", "transform")
"""The stages that make a store (``config["store"]``) the later ones read."""

@dataclass
class Step:
    """One unit of work: a stage, or one named selection or export of it.

    Attributes:
        name: unique within a run, e.g. ``score``, ``transform.0``, ``select.main``, ``export.0``.
        stage: one of ``STAGES``.
        config: the JSON form of what the step is asked to do.
        inputs: names of the steps whose outputs it reads.
        key: hash of ``stage``, ``config`` and the inputs' keys: equal keys give equal outputs.
    """

    name: str
    stage: str
    config: dict[str, Any]
    inputs: tuple[str, ...] = ()
    key: str = ""


@dataclass
class Run:
    """A run being planned or executed: one point of a sweep, or the whole spec."""

    label: str | None
    values: dict[str, Any]
    spec: Spec
    run_dir: Path
    store: Path
    base: Path | None  # the store this run's store is a view of, in a sweep
    steps: list[Step]
    lock: dict[str, Any] = field(default_factory=dict)
    keys: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.keys = {step.name: step.key for step in self.steps}



def corpus_digest(corpus: Corpus) -> str:
    """A digest of which clips a store holds (their ids and frame count): what every later stage depends on."""
    ids = "\n".join(corpus.clip_column("clip_id").tolist())
    return hashlib.sha256(f"{corpus.n_frames}\n{ids}".encode()).hexdigest()[:16]



def _dump(model: Any) -> dict[str, Any]:
    return model.model_dump(mode="json")


def _source_config(spec: Spec, store: Path, registry: Registry) -> dict[str, Any]:
    """What ingest is asked to do, including the listing of the source files (paths, sizes, modification times),
    so that a file added to a source folder is seen as a change."""
    source = spec.corpus.source
    if source is None:
        if not store.exists():
            raise LimmtError(f"corpus store {store} does not exist and the spec's corpus has no source to build it "
                             f"from; add corpus.source (files or synthetic) or point corpus.store at a store")
        return {"store": str(store), "clips": corpus_digest(Corpus.open(store))}
    config = {"store": str(store), **_dump(source)}
    if source.type == "files":
        from limmt.formats.discover import discover

        found = discover(source.paths, registry.objects("formats"), None if source.format == "auto" else source.format)
        config["files"] = [[str(p), p.stat().st_size, p.stat().st_mtime_ns] for p, _ in found.files]
    return config


def _requires(spec: Spec, stage: str, why: str, needed: str) -> None:
    if getattr(spec, needed) is None:
        raise LimmtError(f"the spec's {stage} stage {why}, so it needs a {needed!r} stage; add one "
                         f"(e.g. '{needed}: {{type: ...}}')")


def corpus_steps(spec: Spec, store: Path, registry: Registry) -> list[Step]:
    """The steps that make the robot corpus at ``store``: ingest, and with a ``retarget`` stage, ingest of the human
    files into the human store and their retargeting into ``store``; keyed."""
    if spec.retarget is None:
        steps = [Step("ingest", "ingest", _source_config(spec, store, registry))]
    else:
        human = spec.retarget.human_store or store.with_name("human.zarr")
        steps = [Step("ingest", "ingest", _source_config(spec, human, registry)),
                 Step("retarget", "retarget", {**_dump(spec.retarget), "human_store": str(human),
                                               "store": str(store)}, ("ingest",))]
    keys: dict[str, str] = {}
    for step in steps:
        step.key = keys[step.name] = _key(step, keys)
    return steps


def transform_steps(spec: Spec, source: Path, run_dir: Path, after: str) -> list[Step]:
    """The steps of the spec's ``transform`` list, each reading the store the one before made (the first
    ``source``, which step ``after`` makes) and writing its own store in ``run_dir``; not yet keyed."""
    steps = []
    for index, block in enumerate(spec.transform or []):
        out = run_dir / block.store_name
        steps.append(Step(f"transform.{index}", "transform", {**_dump(block), "source": str(source),
                                                              "store": str(out)}, (after,)))
        source, after = out, steps[-1].name
    return steps


def made_store(steps: list[Step]) -> Path | None:
    """The store the last corpus-making step of ``steps`` writes (None when there is none)."""
    return next((Path(step.config["store"]) for step in reversed(steps) if step.stage in CORPUS_STAGES), None)


def plan_steps(spec: Spec, store: Path, run_dir: Path, registry: Registry, *,
               upstream: list[Step] | None = None) -> list[Step]:
    """The steps of one run, in order, with their keys. A run of a sweep that shares the base run's corpus passes
    that run's corpus steps as ``upstream``: the run does not repeat them (their keys are its first inputs), and makes
    its own transforms when they are not among them."""
    made = corpus_steps(spec, store, registry) if upstream is None else upstream
    steps = list(made) if upstream is None else []
    if not any(step.stage == "transform" for step in made):
        steps += transform_steps(spec, made_store(made), run_dir, made[-1].name)
    corpus = [*made, *steps][-1].name
    if spec.split is not None:  # each run's own: a sweep's views have their own clip tables
        steps.append(Step("split", "split", _dump(spec.split), (corpus,)))
        corpus = "split"
    if spec.score is not None:
        steps.append(Step("score", "score", _dump(spec.score), (corpus,)))
    if spec.embed is not None:
        _requires(spec, "embed", "trains on the clips Stage I keeps", "score")
        steps.append(Step("embed", "embed", _dump(spec.embed), ("score",)))
    for name, block in (spec.select or {}).items():
        # Among all clips, a sampler that reads no score (random, all) needs no Stage I: the raw-data baselines.
        if (getattr(block, "candidates", "kept") != "all"
                or "score" in inputs_needed(registry.get("samplers", block.type).obj, block)):
            _requires(spec, "select", "chooses among the clips Stage I keeps", "score")
        uses = tuple(stage for stage in ("score", "embed") if getattr(spec, stage) is not None) or (corpus,)
        steps.append(Step(f"select.{name}", "select", _dump(block), uses))
    for index, entry in enumerate(spec.export or []):
        _requires(spec, "export", "writes the clips Stage I kept (or a selection of them)", "score")
        source = f"select.{entry.selection}" if entry.selection else "score"
        steps.append(Step(f"export.{index}", "export", {**_dump(entry), "out": str(entry.folder)}, (source,)))
    if spec.track is not None:
        _requires(spec, "track", "trains on selections", "select")
        block = spec.track
        settings = {k: v for k, v in _dump(block).items() if k != "selections"}
        for name in block.selections or list(spec.select):
            uses = tuple(dict.fromkeys((f"select.{name}", f"select.{block.test or name}")))
            config = {**settings, "selection": name, "test": block.test}
            steps.append(Step(f"track.{name}", "track", config, uses))
    if spec.report is not None:
        _requires(spec, "report", "shows Stage I's results", "score")
        before = (corpus, *(s.name for s in steps if s.stage not in (*CORPUS_STAGES, "split")))
        steps.append(Step("report", "report", _dump(spec.report), before))
    _key_all(steps, {step.name: step.key for step in made})
    return steps


def _key_all(steps: list[Step], keys: dict[str, str]) -> None:
    """Key every step of ``steps`` not yet keyed, in order; ``keys`` holds those of the steps before them."""
    for step in steps:
        step.key = step.key or _key(step, keys)
        keys[step.name] = step.key


def _key(step: Step, keys: dict[str, str]) -> str:
    inputs = {name: keys[name] for name in step.inputs}
    return config_hash({"stage": step.stage, "config": step.config, "inputs": inputs})


def run_directory(spec: Spec, spec_path: Path, override: Path | None = None) -> Path:
    """Where a spec's run goes: ``--run-dir``, else the spec's ``run_dir``, else ``runs/<spec file stem>``."""
    return override or spec.run_dir or Path("runs") / spec_path.stem


def plan_runs(spec: Spec, spec_path: Path, run_dir: Path, registry: Registry) -> tuple[Run | None, list[Run]]:
    """The base run (the shared ingest of a sweep, or None) and the runs to execute."""
    store = spec.corpus.store or run_dir / "corpus.zarr"
    if not spec.sweep_points:
        steps = plan_steps(spec, store, run_dir, registry)
        return None, [Run(None, {}, spec, run_dir, made_store(steps), None, steps)]
    made = corpus_steps(spec, store, registry)
    sharing = [point for point in spec.sweep_points
               if (point.spec.corpus, point.spec.retarget) == (spec.corpus, spec.retarget)]
    if all(point.spec.transform == spec.transform for point in sharing):
        # The sweep leaves the transforms alone too: the base run makes them once.
        made += transform_steps(spec, store, run_dir, made[-1].name)
        _key_all(made, {})
    base = Run(None, {}, spec, run_dir, made_store(made), None, made)
    runs = []
    for point in spec.sweep_points:
        point_dir = run_dir / point.label
        if point in sharing:
            steps = plan_steps(point.spec, store, point_dir, registry, upstream=made)
            own = made_store(steps)  # the run's own transforms' store, when the sweep changes them
            if own is None:  # each run writes into a view of the shared corpus
                runs.append(Run(point.label, point.values, point.spec, point_dir, point_dir / "corpus.zarr",
                                base.store, steps))
            else:
                runs.append(Run(point.label, point.values, point.spec, point_dir, own, None, steps))
            runs[-1].keys.update({step.name: step.key for step in made})
        else:  # a swept corpus: the run builds its own
            own_store = point.spec.corpus.store if point.spec.corpus.store != spec.corpus.store else None
            own_store = own_store or point_dir / "corpus.zarr"
            steps = plan_steps(point.spec, own_store, point_dir, registry)
            runs.append(Run(point.label, point.values, point.spec, point_dir, made_store(steps), None, steps))
    return base, runs
