"""The step runners of ``limmt apply``: one function per stage, each a call into that stage's API, returning the
outputs the lock records; and how a step's outputs are checked and copied between the runs of a sweep."""

from __future__ import annotations

import hashlib
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.pipeline.plan import CORPUS_STAGES, Run, Step, corpus_digest
from limmt.pipeline.spec import Export, Spec
from limmt.plugins.registry import Registry

Progress = Callable[[int, int | None, str], None]
"""Called during a long step with (done, total or None, what is being done)."""



def outputs_intact(step: Step, record: dict[str, Any], store: Path, run_dir: Path) -> bool:
    """Whether the outputs ``record`` lists are still there as that step left them."""
    outputs = record.get("outputs", {})
    try:
        if step.stage in CORPUS_STAGES:
            made = Path(step.config["store"])
            return made.exists() and corpus_digest(Corpus.open(made)) == outputs.get("digest")
        if step.stage == "split":
            return outputs.get("digest") == split_digest(Corpus.open(store))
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


def copy_outputs(step: Step, record: dict[str, Any], source: Path, corpus: Corpus) -> dict[str, Any]:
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


class Context:
    """What the steps of one apply share: the registry, one executor for the whole apply, progress."""

    def __init__(self, spec: Spec, registry: Registry, progress: Progress | None) -> None:
        self.registry = registry
        self.progress = progress
        self._executor_spec = spec.executor
        self._executor: Any = None

    @property
    def executor(self) -> Any:
        if self._executor is None:
            from limmt.pipeline.executor import make_executor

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


def _roles(run: Run, ctx: Context) -> dict[str, str]:
    """The column roles of the spec's scorer (the default scorer's for a spec without Stage I, whose selections
    read none of them)."""
    from limmt.stages.score.scorer import scorer_roles

    return scorer_roles(ctx.registry, run.spec.score.type if run.spec.score is not None else None)


def _ingest(run: Run, step: Step, ctx: Context, forced: bool) -> dict[str, Any]:
    source = run.spec.corpus.source
    store = Path(step.config["store"])
    problems: list[list[str]] = []
    if source is not None and source.type == "synthetic":
        if store.exists():
            _remove_generated_store(store, "synthetic")
        from limmt.formats.synthetic import write_corpus

        write_corpus(store, source.clips, source.seed, fps=source.fps, artifact_share=source.artifact_share,
                     provenance={"command": "limmt apply", "spec_step": step.name},
                     on_clip=lambda done: ctx.tell(done, source.clips, "synthesizing clips"))
    elif source is not None:
        from limmt.formats.importer import import_files
        from limmt.robot.spec import load_robot

        report = import_files(source.paths, store, formats=ctx.registry.objects("formats"), robot=load_robot("g1"),
                              format_name=None if source.format == "auto" else source.format, source=source.source,
                              split=source.split, strict=source.strict, trust_pickles=source.trust_pickles,
                              body_model=source.body_model,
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


_MAKERS = {"synthetic": "the synthetic source", "retarget_of": "a retarget", "segments": "a segment transform",
           "mirrored": "a mirror transform"}
"""The key of the provenance record each step that makes a store leaves, and what it is."""
_TRANSFORM_RECORDS = {"segment": "segments", "mirror": "mirrored"}
"""Per transform type, the key of ``_MAKERS`` its store's provenance record has."""


def _remove_generated_store(store: Path, maker: str) -> None:
    """Delete a store that ``maker`` (a key of ``_MAKERS``) made before, as the step makes it again, refusing any
    other store."""
    try:
        records = Corpus.open(store).provenance
    except LimmtError:
        records = []
    if not any(maker in record for record in records):
        what = _MAKERS[maker]
        raise LimmtError(f"{store} exists and was not generated by {what}; the spec would replace it, so remove it "
                         f"by hand or point the spec elsewhere")
    for path in (store, store.with_name(store.name + ".models"), store.with_name(store.name + ".partial")):
        shutil.rmtree(path, ignore_errors=True)


def _retarget(run: Run, step: Step, ctx: Context, forced: bool) -> dict[str, Any]:
    from limmt.retarget.retargeter import RetargetConfig
    from limmt.retarget.run import journal_path, retarget_corpus
    from limmt.robot.spec import load_robot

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


def _transform(run: Run, step: Step, ctx: Context, forced: bool) -> dict[str, Any]:
    from limmt.formats.mirror import mirror_corpus
    from limmt.formats.segments import segment_corpus

    block = run.spec.transform[int(step.name.removeprefix("transform."))]
    store = Path(step.config["store"])
    if store.exists():
        _remove_generated_store(store, _TRANSFORM_RECORDS[block.type])
    source = Corpus.open(Path(step.config["source"]))
    provenance = {"command": "limmt apply", "spec_step": step.name}
    if block.type == "segment":
        corpus = segment_corpus(source, store, block.frames, overlap=block.overlap, min_frames=block.min_frames,
                                provenance=provenance,
                                on_clip=lambda done: ctx.tell(done, source.n_clips, "cutting segments"))
    else:
        corpus = mirror_corpus(source, store, provenance=provenance,
                               on_clip=lambda done: ctx.tell(done, 2 * source.n_clips, "mirroring clips"))
    return {"digest": corpus_digest(corpus), "clips": corpus.n_clips, "of_clips": source.n_clips,
            "frames": int(corpus.clip_column("length").sum())}


def split_digest(corpus: Corpus) -> str:
    """A digest of which clips are in which split."""
    ids, split = corpus.clip_column("clip_id").tolist(), corpus.clip_column("split").tolist()
    return hashlib.sha256("\n".join(f"{a} {b}" for a, b in zip(ids, split, strict=True)).encode()).hexdigest()[:16]


def _split(run: Run, step: Step, ctx: Context, forced: bool) -> dict[str, Any]:
    from limmt.formats.splits import split_corpus

    block = run.spec.split
    corpus = Corpus.open(run.store, writable=True)
    # A split an earlier run of this step wrote is replaced freely; one the import wrote only with `force`.
    ours = any(record.get("action") == "split" for record in corpus.provenance)
    done = split_corpus(corpus, block.test, by=block.by, seed=block.seed, force=block.force or ours)
    return {"digest": split_digest(Corpus.open(run.store)), "clips": done.counts, "test_groups": done.test_groups,
            "groups": done.groups}


def _score(run: Run, step: Step, ctx: Context, forced: bool) -> dict[str, Any]:
    from limmt.stages.score.run import checkpoint_matches, score_corpus
    from limmt.stages.score.scorer import make_scorer

    corpus = Corpus.open(run.store, writable=True)
    scorer = make_scorer(ctx.registry, run.spec.score, corpus.robot)
    result = score_corpus(corpus, scorer, ctx.executor, resume=checkpoint_matches(run.store, scorer), force=forced,
                          on_progress=lambda clips, frames, total, _: ctx.tell(clips, total, "scoring clips"))
    stamp = scorer.producer.config_hash
    return {"columns": {path: stamp for path in scorer.columns()}, "scored": result.scored, "reused": result.reused,
            "failed": result.failed, "frames": result.frames}


def _embed(run: Run, step: Step, ctx: Context, forced: bool) -> dict[str, Any]:
    from limmt.pipeline.spec import EmbedSection
    from limmt.stages.embed.embedder import make_embedder
    from limmt.stages.embed.run import embed_corpus

    corpus = Corpus.open(run.store, writable=True)
    block = run.spec.embed
    embedder = make_embedder(ctx.registry, block.model_dump(exclude=set(EmbedSection.model_fields)), corpus.robot)
    result = embed_corpus(corpus, embedder, _roles(run, ctx), retrain=forced,
                          split=block.split,
                          on_fit_progress=lambda stage, done, total, loss, unit="steps": ctx.tell(
                              done, total, f"training: {stage} ({unit})"),
                          on_embed_progress=lambda done, total: ctx.tell(done, total, "embedding clips"))
    corpus.refresh()
    stamp = next(info.producer["config_hash"] for info in corpus.columns() if info.path == result.column)
    return {"columns": {result.column: stamp}, "model": result.model, "trained": result.trained}


def _select(run: Run, step: Step, ctx: Context, forced: bool) -> dict[str, Any]:
    from limmt.stages.select.sampler import make_sampler, select_clips

    name = step.name.removeprefix("select.")
    corpus = Corpus.open(run.store, writable=True)
    result = select_clips(corpus, make_sampler(ctx.registry, run.spec.select[name]), name,
                          _roles(run, ctx))
    corpus.refresh()
    stamp = next(info.producer["config_hash"] for info in corpus.selections() if info.name == name)
    return {"selection": name, "producer": stamp, "size": int(result.clips.size),
            "candidates": int(result.candidates.size), "ars_ratio": result.ars.ratio if result.ars else None}


def _export(run: Run, step: Step, ctx: Context, forced: bool) -> dict[str, Any]:
    from limmt.stages.export import export_clips

    entry = run.spec.export[int(step.name.removeprefix("export."))]
    options = entry.model_dump(exclude=set(Export.model_fields))  # the format's write options, beside the entry's
    out = run.run_dir / entry.folder
    keep = _roles(run, ctx)["keep"]
    result = export_clips(Corpus.open(run.store), entry.type, out, selection=entry.selection, keep=keep,
                          options=options, registry=ctx.registry,
                          on_progress=lambda done, total: ctx.tell(done, total, "exporting"), force=entry.force)
    return {"file": str(Path(entry.folder) / "export.json"), "out": str(out), "clips": result.clips}


def _track(run: Run, step: Step, ctx: Context, forced: bool) -> dict[str, Any]:
    from limmt.jsonable import jsonable
    from limmt.pipeline.spec import TrackSection
    from limmt.stages.track.run import evaluation_clips, track

    block = run.spec.track
    corpus = Corpus.open(run.store)
    name, test = step.config["selection"], step.config["test"]
    chosen = corpus.read_selection(name)
    keep = _roles(run, ctx)["keep"]
    _, tested, test_by = evaluation_clips(corpus, chosen, keep, test=test, split=block.split,
                                          allow_overlap=block.allow_overlap)
    settings = block.model_dump(mode="json", exclude=set(TrackSection.model_fields))
    folder = run.run_dir / "track" / name
    ctx.tell(0, None, f"tracking {name}")
    done = track(ctx.registry, settings, corpus.read_clips(chosen), tested, folder, corpus.robot, seeds=block.seeds,
                 rule=block.rule, labels={"selection": name, "test": test or f"{block.split} split",
                                          "test_chosen_by": test_by},
                 on_progress=lambda stage, done, total, unit="steps": ctx.tell(
                     done, total, f"tracking {name}: {stage} ({unit})"))
    return jsonable({"file": str(done.results.relative_to(run.run_dir)), "learns": done.learns,
                     **{figure: stat.mean for figure, stat in done.summary.items()}})


def _report(run: Run, step: Step, ctx: Context, forced: bool) -> dict[str, Any]:
    from limmt.report.page import build_report
    from limmt.stages.score.scorer import stored_scorer

    out = run.run_dir / run.spec.report.out
    title = run.spec.report.title or (f"limmt run {run.run_dir}" + (f" ({run.label})" if run.label else ""))
    ctx.tell(0, None, "writing the report")
    # The report's own record is still "running" while it is written; the page shows the steps before it.
    done = {**run.lock, "stages": {name: record for name, record in run.lock["stages"].items() if name != step.name}}
    corpus = Corpus.open(run.store)
    scorer = stored_scorer(ctx.registry, corpus, run.spec.score.type, or_defaults=True)  # as `limmt report` reads it
    build_report(corpus, out, scorer=scorer, title=title, lock=done, cache_figures=True,
                 on_progress=lambda made, total, heading: ctx.tell(
                     made, total, f"writing the report: {heading}" if heading else "writing the report"))
    return {"file": str(run.spec.report.out)}


RUNNERS = {"ingest": _ingest, "retarget": _retarget, "transform": _transform, "split": _split, "score": _score,
           "embed": _embed, "select": _select, "export": _export, "track": _track, "report": _report}
