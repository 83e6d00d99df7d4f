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

import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from limmt.errors import LimmtError, StepError, UnknownChoiceError
from limmt.formats.corpus import Corpus
from limmt.formats.lock import WriterLock
from limmt.formats.producer import config_hash
from limmt.pipeline.lock import new_lock, read_lock, write_lock
from limmt.pipeline.plan import STAGES, Run, Step, corpus_digest, plan_runs, run_directory
from limmt.pipeline.steps import RUNNERS, Context, Progress, copy_outputs, outputs_intact
from limmt.plugins import get_registry
from limmt.plugins.registry import Registry

if TYPE_CHECKING:
    from limmt.pipeline.spec import Spec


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


def _find_shared(step: Step, runs: list[Run], current: Run,
                 fresh: set[tuple[Path, str]] | None = None) -> tuple[Run, dict[str, Any]] | None:
    """Another run of the sweep whose lock has this step's key done, with its outputs intact (and, when ``fresh``
    is given, computed in this apply)."""
    if step.stage not in ("score", "embed", "select"):
        return None  # exports and reports are files of their own run
    for other in runs:
        if other is current or (fresh is not None and (other.run_dir, step.name) not in fresh):
            continue
        record = read_lock(other.run_dir).get("stages", {}).get(step.name)
        if record and record.get("key") == step.key and record.get("status") == "done" and outputs_intact(
                step, record, other.store, other.run_dir):
            return other, record
    return None


def _decide(step: Step, run: Run, runs: list[Run], forced: bool,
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
    elif not outputs_intact(step, record, run.store, run.run_dir):
        reason = "outputs missing or changed since"
    else:
        return "cached", "unchanged", None
    shared = _find_shared(step, runs, run)
    if shared is not None:
        return "shared", f"same key as run {shared[0].label or shared[0].run_dir}", shared
    return "ran", reason, None


def _ensure_view(run: Run, base_digest: str) -> None:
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

    begin: Callable[[Run, Step, str, str], None] = lambda run, step, action, reason: None
    end: Callable[[Run, StepOutcome], None] = lambda run, outcome: None


def _execute(run: Run, runs: list[Run], ctx: Context, from_step: str | None, force: bool, dry_run: bool,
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
            write_lock(run)
            try:
                if action == "shared":
                    corpus = Corpus.open(run.store, writable=True)
                    outputs = copy_outputs(step, shared[1], shared[0].store, corpus)
                else:
                    outputs = RUNNERS[step.stage](run, step, ctx, forcing)
            except KeyboardInterrupt:
                run.lock["stages"][step.name]["status"] = "interrupted"
                write_lock(run)
                raise
            except BaseException as error:
                run.lock["stages"][step.name].update(status="failed", error=f"{type(error).__name__}: {error}")
                write_lock(run)
                if isinstance(error, LimmtError):
                    raise StepError(step.name, error) from error
                # Anything else keeps its type (the command line words a refused write by its errno); the note names
                # the step wherever the error is shown whole.
                error.add_note(f"in step {step.name} of limmt apply")
                raise
            record.update(status="done", action=action, outputs=outputs,
                          seconds=round(time.perf_counter() - started, 3),
                          finished=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
        run.lock["stages"][step.name] = record
        write_lock(run)
        if action == "ran":
            fresh.add((run.run_dir, step.name))
        done = StepOutcome(step.name, step.stage, action, reason, time.perf_counter() - started)
        outcome.steps.append(done)
        hooks.end(run, done)
    # Steps the spec no longer has are dropped from the record.
    run.lock["stages"] = {name: value for name, value in run.lock["stages"].items()
                          if any(step.name == name for step in run.steps)}
    if not dry_run:
        write_lock(run)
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

    One apply runs in a run directory at a time: it holds the directory's writer lock (``<run dir>.lock`` beside it,
    as a corpus store's), and a second is refused naming the holder.

    Raises:
        CorpusLockedError: another apply is running in the run directory.
        SpecError: the spec has problems (all of them, located).
        LimmtError: a stage cannot run (missing inputs); finished steps are kept.
        StepError: a step stopped on a ``LimmtError`` (bad files, an export folder holding another export), named
            in the message; finished steps are kept. Another exception of a step carries a note naming the step.
    """
    from limmt.pipeline.spec import load_spec

    spec_path = Path(spec_path)
    registry = registry or get_registry()
    hooks = hooks or OnStep()
    spec = load_spec(spec_path, registry)
    text = spec_path.read_text(encoding="utf-8")
    if from_stage is not None and from_stage not in STAGES and not from_stage.startswith(("transform.", "select.",
                                                                                          "export.", "track.")):
        raise UnknownChoiceError("stage", from_stage, STAGES)
    top = run_directory(spec, spec_path, run_dir)
    if dry_run:
        return _apply(spec, spec_path, text, top, registry, force, from_stage, dry_run, progress, hooks)
    # One apply per run directory: a second would re-run the steps the first is running and rewrite its lock.
    top.parent.mkdir(parents=True, exist_ok=True)
    with WriterLock(top):
        return _apply(spec, spec_path, text, top, registry, force, from_stage, dry_run, progress, hooks)


def _apply(spec: Spec, spec_path: Path, text: str, top: Path, registry: Registry, force: bool, from_stage: str | None,
           dry_run: bool, progress: Progress | None, hooks: OnStep) -> list[RunOutcome]:
    base, runs = plan_runs(spec, spec_path, top, registry)
    if from_stage is not None and not any(step.name == from_stage or step.stage == from_stage
                                          for r in [*([base] if base else []), *runs] for step in r.steps):
        raise LimmtError(f"--from {from_stage}: the spec has no such step; its steps: "
                         f"{', '.join(step.name for step in runs[0].steps)}")
    ctx = Context(spec, registry, progress)
    outcomes: list[RunOutcome] = []
    fresh: set[tuple[Path, str]] = set()
    try:
        every = [*([base] if base else []), *runs]
        for run in every:
            run.lock = new_lock(run, spec_path, text)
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
            from limmt.report.page import build_sweep_report

            # Cheap (it reads the runs' results), so written every time rather than cached.
            build_sweep_report([(run.label, run.values, run.lock) for run in runs], top / "sweep.html",
                               title=spec.report.title or f"limmt sweep {top}")
    finally:
        ctx.close()
    return outcomes
