"""``limmt apply``: a spec's stages run in the paper's order, each step keyed by the hash of its config and inputs.

A run lives in a directory: ``limmt.lock`` (JSON: the spec's hash, limmt and plugin versions, each step's config
hash, input keys, outputs and timings), the exports and the report; the corpus store is ``corpus.zarr`` there
unless the spec names one. A step whose key and outputs are unchanged since the last run is not run again, so a
re-run with nothing changed only reports, and a changed select ratio re-runs that selection, the exports that read
it and the report, nothing upstream.

A ``sweep:`` runs each combination of its values in a sub-directory of the run directory. The runs share the ingested
corpus (each writes its columns into a view of it, see ``Corpus.create_view``), and a step whose key another run of
the sweep already computed is copied from that run's store instead of run again: sweeping the ratio scores and
embeds once.

The lock is rewritten after every step, and a step writes its outputs in one commit, so an interrupted run (Ctrl-C)
keeps every finished step; the next ``limmt apply`` goes on from the interrupted one (scoring resumes from its
checkpoint).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import limmt
from limmt.errors import LimmtError, UnknownChoiceError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer, config_hash
from limmt.plugins import get_plugin_manager, get_registry
from limmt.plugins.registry import Registry
from limmt.spec import Spec

LOCK_NAME = "limmt.lock"
STAGES = ("ingest", "retarget", "score", "embed", "select", "export", "track", "report")
"""The stages in the order they run (the paper's: filter before embedding, complexity last)."""

Progress = Callable[[int, int | None, str], None]
"""Called during a long step with (done, total or None, what is being done)."""


@dataclass
class Step:
    """One unit of work: a stage, or one named selection or export of it.

    Attributes:
        name: unique within a run, e.g. ``score``, ``select.main``, ``export.0``.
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


@dataclass(frozen=True)
class StepOutcome:
    """What happened to one step: ``ran``, ``cached`` (outputs kept from an earlier run), ``shared`` (copied from
    another run of the sweep) or, in a dry run, ``would run``; ``reason`` says why."""

    name: str
    stage: str
    action: str
    reason: str
    seconds: float = 0.0


@dataclass
class RunOutcome:
    """One run of a spec (one point of a sweep): its directory, store, lock and step outcomes."""

    label: str | None
    run_dir: Path
    store: Path
    steps: list[StepOutcome] = field(default_factory=list)

    @property
    def ran(self) -> list[str]:
        return [step.name for step in self.steps if step.action == "ran"]


@dataclass
class _Run:
    """A run being planned or executed."""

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


# ------------------------------------------------------------------------------------------------ hashing


def corpus_digest(corpus: Corpus) -> str:
    """A digest of which clips a store holds (their ids and frame count): what every later stage depends on."""
    ids = "\n".join(corpus.clip_column("clip_id").tolist())
    return hashlib.sha256(f"{corpus.n_frames}\n{ids}".encode()).hexdigest()[:16]


# ------------------------------------------------------------------------------------------------ planning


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

        found = discover(source.paths, registry, None if source.format == "auto" else source.format)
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


def plan_steps(spec: Spec, store: Path, registry: Registry, *, upstream: list[Step] | None = None) -> list[Step]:
    """The steps of one run, in order, with their keys. A run of a sweep that shares the base run's corpus passes
    that run's corpus steps as ``upstream``: their keys are then the inputs of this run's score."""
    own = upstream is None
    made = corpus_steps(spec, store, registry) if own else upstream
    steps = list(made) if own else []
    corpus = made[-1].name
    if spec.score is not None:
        steps.append(Step("score", "score", _dump(spec.score), (corpus,)))
    if spec.embed is not None:
        _requires(spec, "embed", "trains on the clips Stage I keeps", "score")
        steps.append(Step("embed", "embed", _dump(spec.embed), ("score",)))
    for name, block in (spec.select or {}).items():
        _requires(spec, "select", "chooses among the clips Stage I keeps", "score")
        uses = ("score", "embed") if spec.embed is not None else ("score",)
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
            test = block.test or name
            uses = tuple(dict.fromkeys((f"select.{name}", f"select.{test}")))
            config = {**settings, "selection": name, "test": test}
            steps.append(Step(f"track.{name}", "track", config, uses))
    if spec.report is not None:
        _requires(spec, "report", "shows Stage I's results", "score")
        before = (corpus, *(s.name for s in steps if s.stage not in ("ingest", "retarget")))
        steps.append(Step("report", "report", _dump(spec.report), before))
    keys = {step.name: step.key for step in made}
    for step in steps[len(made) if own else 0:]:
        step.key = _key(step, keys)
        keys[step.name] = step.key
    return steps


def _key(step: Step, keys: dict[str, str]) -> str:
    inputs = {name: keys[name] for name in step.inputs}
    return config_hash({"stage": step.stage, "config": step.config, "inputs": inputs})


def run_directory(spec: Spec, spec_path: Path, override: Path | None = None) -> Path:
    """Where a spec's run goes: ``--run-dir``, else the spec's ``run_dir``, else ``runs/<spec file stem>``."""
    return override or spec.run_dir or Path("runs") / spec_path.stem


def _plan(spec: Spec, spec_path: Path, run_dir: Path, registry: Registry) -> tuple[_Run | None, list[_Run]]:
    """The base run (the shared ingest of a sweep, or None) and the runs to execute."""
    store = spec.corpus.store or run_dir / "corpus.zarr"
    if not spec.sweep_points:
        return None, [_Run(None, {}, spec, run_dir, store, None, plan_steps(spec, store, registry))]
    made = corpus_steps(spec, store, registry)
    base = _Run(None, {}, spec, run_dir, store, None, made)
    runs = []
    for point in spec.sweep_points:
        point_dir = run_dir / point.label
        if (point.spec.corpus, point.spec.retarget) == (spec.corpus, spec.retarget):
            # The sweep leaves the corpus alone: each run writes into a view of the shared one.
            steps = plan_steps(point.spec, store, registry, upstream=made)
            runs.append(_Run(point.label, point.values, point.spec, point_dir, point_dir / "corpus.zarr", store,
                             steps))
            runs[-1].keys.update({step.name: step.key for step in made})
        else:  # a swept corpus: the run builds its own
            own = point.spec.corpus.store if point.spec.corpus.store != spec.corpus.store else None
            own = own or point_dir / "corpus.zarr"
            runs.append(_Run(point.label, point.values, point.spec, point_dir, own, None,
                             plan_steps(point.spec, own, registry)))
    return base, runs


# ------------------------------------------------------------------------------------------------ the lock


def read_lock(run_dir: Path) -> dict[str, Any]:
    """The run record in ``run_dir`` (an empty one when there is none or it cannot be read)."""
    path = run_dir / LOCK_NAME
    try:
        lock = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return lock if isinstance(lock, dict) else {}


def _write_lock(run: _Run) -> None:
    run.run_dir.mkdir(parents=True, exist_ok=True)
    run.lock["updated"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    temporary = run.run_dir / (LOCK_NAME + ".tmp")
    temporary.write_text(json.dumps(run.lock, indent=2, default=str) + "\n")
    os.replace(temporary, run.run_dir / LOCK_NAME)  # a reader never sees half a record


def _plugin_versions() -> list[dict[str, str]]:
    pm = get_plugin_manager()
    return [{"plugin": name, "package": package, "version": version}
            for name, (package, version) in sorted(pm.origins.items())]


def _new_lock(run: _Run, spec_path: Path, text: str) -> dict[str, Any]:
    old = read_lock(run.run_dir)
    return {"limmt_version": limmt.__version__,
            "spec": {"path": str(spec_path), "sha256": hashlib.sha256(text.encode()).hexdigest()},
            "run_dir": str(run.run_dir), "store": str(run.store), "view_of": str(run.base) if run.base else None,
            "sweep": {"label": run.label, "values": run.values} if run.label else None,
            "plugins": _plugin_versions(), "stages": old.get("stages", {})}


# ------------------------------------------------------------------------------------------------ outputs


def _intact(step: Step, record: dict[str, Any], store: Path, run_dir: Path) -> bool:
    """Whether the outputs ``record`` lists are still there as that step left them."""
    outputs = record.get("outputs", {})
    try:
        if step.stage in ("ingest", "retarget"):
            made = Path(step.config["store"])
            return made.exists() and corpus_digest(Corpus.open(made)) == outputs.get("digest")
        if step.stage in ("score", "embed"):
            present = {info.path: info.producer.get("config_hash") for info in Corpus.open(store).columns()}
            return bool(outputs.get("columns")) and all(present.get(path) == stamp
                                                        for path, stamp in outputs["columns"].items())
        if step.stage == "select":
            present = {info.name: info.producer.get("config_hash") for info in Corpus.open(store).selections()}
            return present.get(outputs.get("selection")) == outputs.get("producer")
        return (run_dir / outputs.get("file", "\0")).exists()
    except LimmtError:
        return False


def _copy_outputs(step: Step, record: dict[str, Any], source: Path, corpus: Corpus) -> dict[str, Any]:
    """Copy a step's columns or selection from another run's store (same key, so the same values)."""
    other = Corpus.open(source)
    outputs = record["outputs"]
    stamp = {info.path: info.producer for info in other.columns()}
    if step.stage == "select":
        info = next(info for info in other.selections() if info.name == outputs["selection"])
        corpus.write_selection(info.name, other.read_selection(info.name), _producer(info.producer))
        return outputs
    groups: dict[str, dict[str, Any]] = {}
    for path in outputs["columns"]:
        groups.setdefault(stamp[path]["config_hash"], {})[path] = other.read_column(path)
    for columns in groups.values():
        corpus.write_columns(columns, _producer(stamp[next(iter(columns))]))
    return outputs


def _producer(stamp: dict[str, Any]) -> Producer:
    return Producer(name=stamp["name"], version=stamp["version"], config=stamp["config"])


# ------------------------------------------------------------------------------------------------ running


class _Context:
    """What the steps of one apply share: the registry, one executor for the whole apply, progress."""

    def __init__(self, spec: Spec, registry: Registry, progress: Progress | None) -> None:
        self.registry = registry
        self.progress = progress
        self._executor_spec = spec.executor
        self._executor: Any = None

    @property
    def executor(self) -> Any:
        if self._executor is None:
            from limmt.executor import make_executor

            plan = self._executor_spec
            self._executor = make_executor(plan.type if plan else "local", workers=getattr(plan, "workers", None),
                                           address=getattr(plan, "address", None))
        return self._executor

    def close(self) -> None:
        if self._executor is not None:
            self._executor.close()

    def tell(self, done: int, total: int | None, text: str = "") -> None:
        if self.progress is not None:
            self.progress(done, total, text)


def _ingest(run: _Run, step: Step, ctx: _Context, forced: bool) -> dict[str, Any]:
    source = run.spec.corpus.source
    store = Path(step.config["store"])
    problems: list[list[str]] = []
    if source is not None and source.type == "synthetic":
        if store.exists():
            _remove_generated_store(store, "synthetic")
        from limmt.synthetic import write_corpus

        write_corpus(store, source.clips, source.seed, fps=source.fps, artifact_share=source.artifact_share,
                     provenance={"command": "limmt apply", "spec_step": step.name},
                     on_clip=lambda done: ctx.tell(done, source.clips, "synthesizing clips"))
    elif source is not None:
        from limmt.formats.importer import import_files
        from limmt.robot import load_robot

        report = import_files(source.paths, store, registry=ctx.registry, robot=load_robot("g1"),
                              format_name=None if source.format == "auto" else source.format, source=source.source,
                              split=source.split, strict=source.strict, body_model=source.body_model,
                              provenance={"command": "limmt apply"},
                              on_file=lambda path, done, total: ctx.tell(done, total, path.name))
        problems = [list(problem) for problem in report.failures]
        if not store.exists():
            raise LimmtError(f"no motion file was read from {', '.join(source.paths)}"
                             + (f"; {len(problems)} failed, the first: {problems[0][0]}: {problems[0][1]}"
                                if problems else ""))
    corpus = Corpus.open(store)
    return {"digest": corpus_digest(corpus), "clips": corpus.n_clips, "frames": corpus.n_frames,
            "failed_files": problems}


def _remove_generated_store(store: Path, maker: str) -> None:
    """Delete a store that ``maker`` (the synthetic source, or a retarget) made before, as the step makes it again,
    refusing any other store."""
    try:
        records = Corpus.open(store).provenance
    except LimmtError:
        records = []
    if not any(maker in record for record in records):
        what = "the synthetic source" if maker == "synthetic" else "a retarget"
        raise LimmtError(f"{store} exists and was not generated by {what}; the spec would replace it, so remove it "
                         f"by hand or point the spec elsewhere")
    for path in (store, store.with_name(store.name + ".models"), store.with_name(store.name + ".partial")):
        shutil.rmtree(path, ignore_errors=True)


def _retarget(run: _Run, step: Step, ctx: _Context, forced: bool) -> dict[str, Any]:
    from limmt.retarget.retargeter import RetargetConfig
    from limmt.retargeting import journal_path, retarget_corpus
    from limmt.robot import load_robot

    section = run.spec.retarget
    store = Path(step.config["store"])
    # An interrupted retarget of the same key goes on; anything else in the store is replaced (apply made it).
    last = run.lock["stages"].get(step.name, {})
    resume = journal_path(store).exists() and not forced and last.get("key") == step.key
    if store.exists() and not resume:
        _remove_generated_store(store, "retarget_of")
    done = retarget_corpus(Corpus.open(Path(step.config["human_store"])), store, load_robot(section.robot),
                           ctx.executor, config=RetargetConfig(**section.model_dump(exclude={"robot", "human_store"})),
                           resume=resume, on_progress=lambda clips, frames, total, _: ctx.tell(clips, total,
                                                                                                "retargeting"))
    corpus = Corpus.open(store)
    return {"digest": corpus_digest(corpus), "clips": corpus.n_clips, "frames": corpus.n_frames,
            "failed": [list(failure) for failure in done.failures]}


def _score(run: _Run, step: Step, ctx: _Context, forced: bool) -> dict[str, Any]:
    from limmt.scorer import make_scorer
    from limmt.scoring import checkpoint_matches, score_corpus

    corpus = Corpus.open(run.store, writable=True)
    scorer = make_scorer(run.spec.score, corpus.robot)
    result = score_corpus(corpus, scorer, ctx.executor, resume=checkpoint_matches(run.store, scorer), force=forced,
                          on_progress=lambda clips, frames, total, _: ctx.tell(clips, total, "scoring clips"))
    stamp = scorer.producer.config_hash
    return {"columns": {path: stamp for path in scorer.columns()}, "scored": result.scored, "reused": result.reused,
            "failed": result.failed, "frames": result.frames}


def _embed(run: _Run, step: Step, ctx: _Context, forced: bool) -> dict[str, Any]:
    from limmt.embedder import make_embedder
    from limmt.embedding import embed_corpus

    corpus = Corpus.open(run.store, writable=True)
    embedder = make_embedder(run.spec.embed, corpus.robot)
    result = embed_corpus(corpus, embedder, retrain=forced,
                          on_fit_progress=lambda stage, done, total, loss: ctx.tell(done, total, f"training: {stage}"),
                          on_embed_progress=lambda done, total: ctx.tell(done, total, "embedding clips"))
    corpus.refresh()
    stamp = next(info.producer["config_hash"] for info in corpus.columns() if info.path == result.column)
    return {"columns": {result.column: stamp}, "model": result.model, "trained": result.trained}


def _select(run: _Run, step: Step, ctx: _Context, forced: bool) -> dict[str, Any]:
    from limmt.sampler import make_sampler, select_clips

    name = step.name.removeprefix("select.")
    corpus = Corpus.open(run.store, writable=True)
    result = select_clips(corpus, make_sampler(run.spec.select[name]), name)
    corpus.refresh()
    stamp = next(info.producer["config_hash"] for info in corpus.selections() if info.name == name)
    return {"selection": name, "producer": stamp, "size": int(result.clips.size),
            "candidates": int(result.candidates.size), "ars_ratio": result.ars.ratio if result.ars else None}


def _export(run: _Run, step: Step, ctx: _Context, forced: bool) -> dict[str, Any]:
    from limmt.export import export_clips

    entry = run.spec.export[int(step.name.removeprefix("export."))]
    options = entry.model_dump(exclude={"type", "out", "selection"})
    out = run.run_dir / entry.folder
    result = export_clips(Corpus.open(run.store), entry.type, out, selection=entry.selection, options=options,
                          registry=ctx.registry, on_progress=lambda done, total: ctx.tell(done, total, "exporting"))
    return {"file": str(Path(entry.folder) / "export.json"), "out": str(out), "clips": result.clips}


def _track(run: _Run, step: Step, ctx: _Context, forced: bool) -> dict[str, Any]:
    from limmt.jsonable import jsonable
    from limmt.spec import TrackSection
    from limmt.tracking import track

    block = run.spec.track
    corpus = Corpus.open(run.store)
    name, test = step.config["selection"], step.config["test"]
    train = corpus.read_clips(corpus.read_selection(name))
    tested = train if test == name else corpus.read_clips(corpus.read_selection(test))
    settings = block.model_dump(mode="json", exclude=set(TrackSection.model_fields))
    folder = run.run_dir / "track" / name
    ctx.tell(0, None, f"tracking {name}")
    done = track(settings, train, tested, folder, corpus.robot, seeds=block.seeds, rule=block.rule,
                 labels={"selection": name, "test": test})
    return jsonable({"file": str(done.results.relative_to(run.run_dir)), "learns": done.learns,
                     **{figure: stat.mean for figure, stat in done.summary.items()}})


def _report(run: _Run, step: Step, ctx: _Context, forced: bool) -> dict[str, Any]:
    from limmt.report import build_report

    out = run.run_dir / run.spec.report.out
    title = run.spec.report.title or (f"limmt run {run.run_dir}" + (f" ({run.label})" if run.label else ""))
    ctx.tell(0, None, "writing the report")
    # The report's own record is still "running" while it is written; the page shows the steps before it.
    done = {**run.lock, "stages": {name: record for name, record in run.lock["stages"].items() if name != step.name}}
    build_report(Corpus.open(run.store), out, title=title, lock=done)
    return {"file": str(run.spec.report.out)}


_RUNNERS = {"ingest": _ingest, "retarget": _retarget, "score": _score, "embed": _embed, "select": _select,
            "export": _export, "track": _track, "report": _report}


def _find_shared(step: Step, runs: list[_Run], current: _Run,
                 fresh: set[tuple[Path, str]] | None = None) -> tuple[_Run, dict[str, Any]] | None:
    """Another run of the sweep whose lock has this step's key done, with its outputs intact (and, when ``fresh``
    is given, computed in this apply)."""
    if step.stage not in ("score", "embed", "select"):
        return None  # exports and reports are files of their own run
    for other in runs:
        if other is current or (fresh is not None and (other.run_dir, step.name) not in fresh):
            continue
        record = read_lock(other.run_dir).get("stages", {}).get(step.name)
        if record and record.get("key") == step.key and record.get("status") == "done" and _intact(
                step, record, other.store, other.run_dir):
            return other, record
    return None


def _decide(step: Step, run: _Run, runs: list[_Run], forced: bool,
            fresh: set[tuple[Path, str]]) -> tuple[str, str, Any]:
    """(action, reason, shared-from) for a step before it runs; ``fresh`` holds the (run, step) pairs this apply
    ran, which a forced step may still share."""
    if forced:
        shared = _find_shared(step, runs, run, fresh)
        if shared is not None:
            return "shared", f"forced; run {shared[0].label} just computed it", shared
        return "ran", "forced", None
    record = run.lock.get("stages", {}).get(step.name)
    if record is None:
        reason = "new"
    elif record.get("key") != step.key:
        reason = "config or inputs changed"
    elif record.get("status") != "done":
        reason = f"the last run was {record.get('status', 'not finished')}"
    elif not _intact(step, record, run.store, run.run_dir):
        reason = "outputs missing or changed since"
    else:
        return "cached", "unchanged", None
    shared = _find_shared(step, runs, run)
    if shared is not None:
        return "shared", f"same key as run {shared[0].label or shared[0].run_dir}", shared
    return "ran", reason, None


def _ensure_view(run: _Run, base_digest: str) -> None:
    """Make (or remake, when the shared corpus changed) the view a sweep run writes its columns into."""
    if run.base is None:
        return
    if run.store.exists():
        try:
            current = Corpus.open(run.store)
            if current.attrs.get("view_of") and corpus_digest(current) == base_digest:
                return
        except LimmtError:
            pass
        shutil.rmtree(run.store)
    run.run_dir.mkdir(parents=True, exist_ok=True)
    Corpus.create_view(run.store, Corpus.open(run.base), provenance={"command": "limmt apply", "sweep": run.label})


@dataclass(frozen=True)
class OnStep:
    """Hooks the command line uses to show what happens: ``begin`` before a step, ``end`` after it."""

    begin: Callable[[_Run, Step, str, str], None] = lambda run, step, action, reason: None
    end: Callable[[_Run, StepOutcome], None] = lambda run, outcome: None


def _execute(run: _Run, runs: list[_Run], ctx: _Context, from_step: str | None, force: bool, dry_run: bool,
             hooks: OnStep, fresh: set[tuple[Path, str]]) -> RunOutcome:
    outcome = RunOutcome(run.label, run.run_dir, run.store)
    forcing = force
    for step in run.steps:
        forcing = forcing or step.name == from_step or step.stage == from_step
        action, reason, shared = _decide(step, run, runs, forcing, fresh)
        if dry_run:
            outcome.steps.append(StepOutcome(step.name, step.stage, "would run" if action == "ran" else action,
                                             reason))
            continue
        hooks.begin(run, step, action, reason)
        started = time.perf_counter()
        record = {"stage": step.stage, "key": step.key, "config_hash": config_hash(step.config),
                  "inputs": {name: run.keys[name] for name in step.inputs}}
        if action == "cached":
            record = {**run.lock["stages"][step.name], "action": "cached"}
        else:
            run.lock["stages"][step.name] = {**record, "status": "running"}
            _write_lock(run)
            try:
                if action == "shared":
                    corpus = Corpus.open(run.store, writable=True)
                    outputs = _copy_outputs(step, shared[1], shared[0].store, corpus)
                else:
                    outputs = _RUNNERS[step.stage](run, step, ctx, forcing)
            except KeyboardInterrupt:
                run.lock["stages"][step.name]["status"] = "interrupted"
                _write_lock(run)
                raise
            except BaseException as error:
                run.lock["stages"][step.name].update(status="failed", error=f"{type(error).__name__}: {error}")
                _write_lock(run)
                raise
            record.update(status="done", action=action, outputs=outputs,
                          seconds=round(time.perf_counter() - started, 3),
                          finished=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
        run.lock["stages"][step.name] = record
        _write_lock(run)
        if action == "ran":
            fresh.add((run.run_dir, step.name))
        done = StepOutcome(step.name, step.stage, action, reason, time.perf_counter() - started)
        outcome.steps.append(done)
        hooks.end(run, done)
    # Steps the spec no longer has are dropped from the record.
    run.lock["stages"] = {name: value for name, value in run.lock["stages"].items()
                          if any(step.name == name for step in run.steps)}
    if not dry_run:
        _write_lock(run)
    return outcome


def apply(spec_path: str | Path, *, run_dir: Path | None = None, force: bool = False, from_stage: str | None = None,
          dry_run: bool = False, registry: Registry | None = None, progress: Progress | None = None,
          hooks: OnStep | None = None) -> list[RunOutcome]:
    """Run the spec at ``spec_path``: every step whose key or outputs changed, in order; one outcome per run (a
    sweep's base run, with the shared ingest, comes first).

    Args:
        run_dir: the run directory (default: the spec's ``run_dir``, else ``runs/<spec file stem>``).
        force: run every step again.
        from_stage: run this stage (or step, e.g. ``select.main``) and every step after it again.
        dry_run: decide what would run, run nothing, write nothing.

    Raises:
        SpecError: the spec has problems (all of them, located).
        LimmtError: a stage cannot run (missing inputs, bad files); finished steps are kept.
    """
    from limmt.spec import load_spec

    spec_path = Path(spec_path)
    registry = registry or get_registry()
    hooks = hooks or OnStep()
    spec = load_spec(spec_path, registry)
    text = spec_path.read_text(encoding="utf-8")
    if from_stage is not None and from_stage not in STAGES and not from_stage.startswith(("select.", "export.",
                                                                                          "track.")):
        raise UnknownChoiceError("stage", from_stage, STAGES)
    top = run_directory(spec, spec_path, run_dir)
    base, runs = _plan(spec, spec_path, top, registry)
    if from_stage is not None and not any(step.name == from_stage or step.stage == from_stage
                                          for r in [*([base] if base else []), *runs] for step in r.steps):
        raise LimmtError(f"--from {from_stage}: the spec has no such step; its steps: "
                         f"{', '.join(step.name for step in runs[0].steps)}")
    ctx = _Context(spec, registry, progress)
    outcomes: list[RunOutcome] = []
    fresh: set[tuple[Path, str]] = set()
    try:
        every = [*([base] if base else []), *runs]
        for run in every:
            run.lock = _new_lock(run, spec_path, text)
        if base is not None:
            base.lock["sweep"] = {"runs": [{"label": r.label, "dir": str(r.run_dir), "values": r.values}
                                           for r in runs]}
            outcomes.append(_execute(base, every, ctx, from_stage, force, dry_run, hooks, fresh))
            digest = None if dry_run else base.lock["stages"][base.steps[-1].name]["outputs"]["digest"]
        for run in runs:
            if base is not None and not dry_run:
                _ensure_view(run, digest)
            outcomes.append(_execute(run, every, ctx, from_stage, force, dry_run, hooks, fresh))
        if base is not None and not dry_run and spec.report is not None and spec.track is not None:
            from limmt.report import build_sweep_report

            # Cheap (it reads the runs' results), so written every time rather than cached.
            build_sweep_report([(run.label, run.values, run.lock) for run in runs], top / "sweep.html",
                               title=spec.report.title or f"limmt sweep {top}")
    finally:
        ctx.close()
    return outcomes
