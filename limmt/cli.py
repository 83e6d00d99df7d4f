"""The ``limmt`` command line. Data goes to stdout (a table, or JSON with ``--json``); progress and messages go to
stderr. A user error exits with code 2 and a short message; ``--debug`` shows the traceback instead."""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

import click
import numpy as np
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

import limmt
from limmt.errors import LimmtError, SpecError
from limmt.plugins import get_plugin_manager, get_registry

out = Console(soft_wrap=True)
err = Console(stderr=True, soft_wrap=True)


class ListingGroup(click.Group):
    """A group that, run bare, lists its commands and exits 0 (Click's default is an error exit)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, invoke_without_command=True, no_args_is_help=False, **kwargs)

    def invoke(self, ctx: click.Context) -> Any:
        result = super().invoke(ctx)
        if ctx.invoked_subcommand is None:
            click.echo(ctx.get_help())
        return result


class LimmtGroup(ListingGroup):
    """The root group: turns a ``LimmtError`` into a message and exit code 2 unless ``--debug`` is given."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except LimmtError as error:
            if ctx.params.get("debug"):
                raise
            # A spec error is already one located line per problem.
            click.echo(str(error) if isinstance(error, SpecError) else f"Error: {error}", err=True)
            ctx.exit(2)


def json_option(f: Any) -> Any:
    return click.option("json_", "--json", is_flag=True, help="Print JSON instead of a table.")(f)


def print_json(data: Any) -> None:
    click.echo(json.dumps(data, indent=2, default=str))


def _settings(values: tuple[str, ...]) -> dict[str, Any]:
    """``--set KEY=VALUE`` options as a mapping, each value read as YAML (``--set alpha=0.9``, ``--set layout=x``)."""
    import yaml

    settings = {}
    for option in values:
        key, _, value = option.partition("=")
        if not value:
            raise click.BadParameter(f"expected KEY=VALUE, got {option!r}", param_hint="--set")
        settings[key] = yaml.safe_load(value)
    return settings


@click.group(cls=LimmtGroup)
@click.version_option(limmt.__version__, prog_name="limmt")
@click.option("--debug", is_flag=True, help="Show tracebacks instead of one-line errors.")
def cli(debug: bool) -> None:
    """Curate humanoid motion data for whole-body motion tracking (the LIMMT pipeline)."""


# ------------------------------------------------------------------------------------------------------ corpus


@cli.group(cls=ListingGroup)
def corpus() -> None:
    """Create, inspect and check corpus stores."""


@corpus.command("import")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--out", "store", required=True, type=click.Path(path_type=Path),
              help="The corpus store to create or append to.")
@click.option("--format", "format_name", help="Read every file as this format instead of detecting it.")
@click.option("--robot", "robot_name", default="g1", show_default=True, help="The robot the motions drive.")
@click.option("--source", help="Dataset label for the clips (default: each file's format name).")
@click.option("--split", default="train", show_default=True, help="Split label for the clips.")
@click.option("--strict", is_flag=True, help="Stop at the first bad file and keep nothing of this import.")
@click.option("--body-model", type=click.Path(path_type=Path, file_okay=False),
              help="A folder of licensed SMPL/SMPL+H/SMPL-X model files: human clips get each subject's exact "
                   "rest joints from its betas (default: the built-in mean shape).")
@json_option
def corpus_import(paths: tuple[Path, ...], store: Path, format_name: str | None, robot_name: str,
                  source: str | None, split: str, strict: bool, body_model: Path | None, json_: bool) -> None:
    """Import motion files and folders (searched recursively) into a corpus store.

    A file that cannot be read is reported with its reason and skipped; the other files are imported. Motions the
    store already holds are not added twice, so re-running an interrupted import finishes it. Human motion (AMASS,
    LaFAN1 BVH, PHUMA SMPL-X) goes into a human store, for `limmt retarget`; one import takes files of one kind.
    """
    from limmt.formats.importer import import_files
    from limmt.robot import load_robot

    with Progress(TextColumn("[bold]Importing"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TextColumn("{task.description}"), console=err, transient=True) as progress:
        task = progress.add_task("", total=None)

        def advance(path: Path, done: int, total: int) -> None:
            progress.update(task, completed=done, total=total, description=path.name)

        report = import_files(
            paths, store, registry=get_registry(), robot=load_robot(robot_name), format_name=format_name,
            source=source, split=split, strict=strict, body_model=body_model, on_file=advance,
            provenance={"command": "limmt " + " ".join(sys.argv[1:])},
        )
    if json_:
        print_json(report.to_json())
    else:
        err.print(f"Imported {report.clips_added} clips ({report.frames_added} frames) from {report.files} files "
                  f"into {store}" + (f"; {report.clips_skipped} already there" if report.clips_skipped else "")
                  + (f"; ignored {report.ignored} files no format reads" if report.ignored else ""))
        for path, reason in report.failures:
            err.print(f"[red]failed[/red] {path}: {reason}", highlight=False)
        if report.failures:
            err.print(f"{len(report.failures)} files failed.")
    if report.failures:
        sys.exit(1)


@corpus.command("synth")
@click.option("--clips", type=click.IntRange(min=1), required=True, help="How many clips to make.")
@click.option("--seed", type=int, required=True, help="Seed: the same seed gives the same clips.")
@click.option("--out", "store", required=True, type=click.Path(path_type=Path), help="The corpus store to create.")
@click.option("--fps", type=click.FloatRange(min=1.0), default=30.0, show_default=True, help="Frame rate.")
@click.option("--artifact-share", type=click.FloatRange(0.0, 1.0), default=0.3, show_default=True,
              help="Share of clips with one labelled artifact.")
def corpus_synth(clips: int, seed: int, store: Path, fps: float, artifact_share: float) -> None:
    """Create a store of synthetic G1 clips (standing, squats, steps, walks, turns, jumps, dances), a share of them
    with one labelled artifact each, in the columns labels/artifact, labels/artifact_magnitude and labels/behaviour."""
    from limmt.synthetic import write_corpus

    with Progress(TextColumn("[bold]Synthesizing"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=err, transient=True) as progress:
        task = progress.add_task("", total=clips)
        corpus = write_corpus(store, clips, seed, fps=fps, artifact_share=artifact_share,
                              provenance={"command": "limmt " + " ".join(sys.argv[1:])},
                              on_clip=lambda done: progress.update(task, completed=done))
    err.print(f"Wrote {corpus.n_clips} synthetic clips ({corpus.n_frames} frames) to {store}", highlight=False)


def _open(store: Path) -> Any:
    from limmt.formats.corpus import Corpus

    return Corpus.open(store)


@corpus.command("info")
@click.argument("store", type=click.Path(path_type=Path))
@json_option
def corpus_info(store: Path, json_: bool) -> None:
    """Summarise a corpus: clips, frames, duration, frame rates, sources, columns and selections."""
    from limmt.formats.metadata import read_root_attrs, summarize

    summary = summarize(store, read_root_attrs(store))
    if json_:
        print_json(summary)
        return
    table = Table(show_header=False, box=None)
    table.add_row("store", summary["path"])
    subject = (f"{summary['skeleton']['name']} skeleton, {summary['skeleton']['joints']} joints"
               if summary["kind"] == "human" else summary["robot"])
    table.add_row("format", f"limmt corpus {summary['format_version']} ({summary['kind']}: {subject})")
    table.add_row("clips", f"{summary['clips']:,}")
    table.add_row("frames", f"{summary['frames']:,}")
    table.add_row("duration", f"{summary['duration_s'] / 3600:.2f} h ({summary['duration_s']:.1f} s)")
    table.add_row("fps", ", ".join(f"{fps} ({n} clips)" for fps, n in summary["fps"].items()) or "-")
    table.add_row("sources", ", ".join(f"{s} ({n})" for s, n in summary["sources"].items()) or "-")
    table.add_row("columns", "\n".join(f"{c['path']} {tuple(c['shape'])} {c['dtype']}"
                                       for c in summary["columns"]) or "-")
    table.add_row("selections", "\n".join(f"{s['name']} ({s['size']} clips)" for s in summary["selections"]) or "-")
    out.print(table)


@corpus.command("ls")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--limit", type=click.IntRange(min=0), help="Show at most this many clips.")
@json_option
def corpus_ls(store: Path, limit: int | None, json_: bool) -> None:
    """List clips, one row each, with every per-clip scalar column in the store."""
    corpus = _open(store)
    count = corpus.n_clips if limit is None else min(limit, corpus.n_clips)
    names = ("clip_id", "name", "source", "fps", "length") + (("height", "gender") if corpus.kind == "human" else ())
    fields = {name: corpus.clip_column(name)[:count] for name in names}
    for column in corpus.columns():
        if len(column.shape) == 1 and column.shape[0] == corpus.n_clips:
            fields[column.path] = corpus.read_column(column.path)[:count]
    listed = {name: values.tolist() for name, values in fields.items()}
    rows = [dict(zip(listed, values)) for values in zip(*listed.values())]
    if json_:
        print_json(rows)
        return
    table = Table(*fields)
    for row in rows:
        table.add_row(*(f"{v:.4g}" if isinstance(v, float) else str(v) for v in row.values()))
    out.print(table)
    if count < corpus.n_clips:
        err.print(f"{count} of {corpus.n_clips} clips shown")


@corpus.command("validate")
@click.argument("store", type=click.Path(path_type=Path))
@json_option
def corpus_validate(store: Path, json_: bool) -> None:
    """Check a store: clip table against frames, finite values, unit quaternions, joint count (a robot's, or a human
    skeleton's). Exit 1 on problems."""
    from limmt.formats.validate import validate_corpus

    corpus = _open(store)
    problems = validate_corpus(corpus)
    if json_:
        print_json({"store": str(store), "ok": not problems, "problems": problems})
    elif problems:
        err.print(f"{store}: {len(problems)} problems", highlight=False)
        for problem in problems:
            click.echo(f"  {problem}")
    else:
        err.print(f"{store}: sound ({corpus.n_clips} clips, {corpus.n_frames} frames)", highlight=False)
    if problems:
        sys.exit(1)


@corpus.command("show")
@click.argument("store", type=click.Path(path_type=Path))
@click.argument("clip")
@click.option("--out", "out_file", required=True, type=click.Path(path_type=Path, dir_okay=False),
              help="The picture to write: .png for a contact sheet, .gif or .mp4 for a video.")
@click.option("--width", type=click.IntRange(min=1), help="Frame width in pixels [default: 320 a sheet, 640 a video].")
@click.option("--height", type=click.IntRange(min=1),
              help="Frame height in pixels [default: 320 a sheet, 480 a video].")
@click.option("--frames", type=click.IntRange(min=1), default=8, show_default=True,
              help="Frames in a contact sheet, evenly spaced, first and last included.")
@click.option("--fps", type=click.FloatRange(min=0, min_open=True),
              help="Video frame rate [default: 30 for .mp4, 15 for .gif; at most the clip's].")
@click.option("--beside", "robot_store", type=click.Path(path_type=Path),
              help="A robot store: draw the human clip above the robot clip of the same name and file from it (PNG).")
def corpus_show(store: Path, clip: str, out_file: Path, width: int | None, height: int | None, frames: int,
                fps: float | None, robot_store: Path | None) -> None:
    """Render clip CLIP (an index, clip_id or name) of a store as a contact sheet or a video.

    The camera follows the pelvis. Rendering is offscreen with MuJoCo's OpenGL backend from MUJOCO_GL (egl when
    unset; osmesa for pure software rendering). A human store's clip is drawn as stick figures (PNG only); with
    --beside, above its retargeted robot clip at the same times.
    """
    from limmt import render

    suffix = out_file.suffix.lower()
    if suffix not in (".png", *render.VIDEO_SUFFIXES):
        raise LimmtError(f"{out_file}: cannot tell what to write from suffix {suffix or '(none)'!r}; choose one of: "
                         f".png (contact sheet), {', '.join(render.VIDEO_SUFFIXES)} (video)")
    corpus = _open(store)
    index = corpus.index_of(clip)
    if corpus.kind == "human":
        _show_human(corpus, index, out_file, robot_store, frames=frames, width=width or 320, height=height or 320)
        return
    if robot_store is not None:
        raise LimmtError(f"--beside draws a human clip above its robot clip, but {store} holds robot clips; give the "
                         f"human store as STORE and the robot store as --beside")
    motion = corpus.read_clip(index)
    if suffix == ".png":
        render.contact_sheet(motion, out_file, frames=frames, width=width or 320, height=height or 320,
                             robot=corpus.robot_name)
        err.print(f"Wrote a contact sheet of clip {index} ({motion.name}) to {out_file}", highlight=False)
        return
    with Progress(TextColumn("[bold]Rendering"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=err, transient=True) as progress:
        task = progress.add_task("", total=None)
        count = render.write_video(motion, out_file, fps=fps, width=width or 640, height=height or 480,
                                   robot=corpus.robot_name,
                                   progress=lambda done, total: progress.update(task, completed=done, total=total))
    err.print(f"Wrote {count} frames of clip {index} ({motion.name}) to {out_file}", highlight=False)


def _show_human(corpus: Any, index: int, out_file: Path, robot_store: Path | None, *, frames: int, width: int,
                height: int) -> None:
    """``corpus show`` of clip ``index`` of a human store: its stick-figure sheet, or with ``robot_store`` the
    sheet above the robot clip with the same name and file."""
    from limmt import render

    if out_file.suffix.lower() != ".png":
        # A stick-figure video would be drawn by matplotlib at a few frames a second: minutes for one clip.
        raise LimmtError(f"{out_file}: {corpus.path} holds human motion, drawn as a .png contact sheet only; "
                         f"retarget it with `limmt retarget` for a video of the robot")
    motion = corpus.read_human(index)
    if robot_store is None:
        render.human_sheet(motion, out_file, frames=frames, width=width, height=height)
        err.print(f"Wrote a contact sheet of human clip {index} ({motion.name}) to {out_file}", highlight=False)
        return
    robots = _open(robot_store)
    if robots.kind != "robot":
        raise LimmtError(f"--beside {robot_store} holds human motion; give the robot store `limmt retarget` wrote")
    hits = np.flatnonzero((robots.clip_column("name") == motion.name) & (robots.clip_column("file") == motion.file))
    if not hits.size:
        raise LimmtError(f"{robot_store} has no robot clip named {motion.name!r} from file {motion.file!r} (human clip "
                         f"{index} of {corpus.path}); retarget it with `limmt retarget`")
    robot_clip = robots.read_clip(int(hits[0]))
    render.side_by_side(motion, robot_clip, out_file, frames=frames, width=width, height=height,
                        robot=robots.robot_name)
    err.print(f"Wrote human clip {index} ({motion.name}) above robot clip {int(hits[0])} of {robot_store} to "
              f"{out_file}", highlight=False)


@corpus.command("export")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--format", "format_name", required=True, help="The format to write (`limmt plugins` lists them).")
@click.option("--selection", help="A stored selection to export [default: every clip Stage I kept; every clip of an "
                                  "unscored store].")
@click.option("--fps", type=click.FloatRange(min=0, min_open=True),
              help="Resample to this rate [default: the format's (50 beyondmimic_npz, 30 unitree_csv), else each "
                   "clip's own].")
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=Path, file_okay=False),
              help="The folder to write; an earlier export there is replaced once the new one is complete.")
@click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
              help="A write option of the format, e.g. --set layout=beyondmimic for beyondmimic_npz; repeatable.")
@json_option
def corpus_export(store: Path, format_name: str, selection: str | None, fps: float | None, out_dir: Path,
                  settings: tuple[str, ...], json_: bool) -> None:
    """Export clips of a store as the files a tracker reads: one file per clip, export.json (format, quaternion
    order, joint and body names, one entry per clip), and motions.yaml (TWIST2's library index) for gmr_pkl."""

    from limmt.export import export_clips

    options: dict[str, Any] = {**({} if fps is None else {"fps": fps}), **_settings(settings)}
    with Progress(TextColumn("[bold]Exporting"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  console=err, transient=True) as progress:
        task = progress.add_task("", total=None)
        run = export_clips(_open(store), format_name, out_dir, selection=selection,
                           options=options, registry=get_registry(),
                           on_progress=lambda done, total: progress.update(task, completed=done, total=total))
    if json_:
        print_json(run.to_json())
    else:
        err.print(f"Exported {run.clips} clips as {run.format} to {run.out} in {run.seconds:.1f} s", highlight=False)


# ------------------------------------------------------------------------------------------------------ score


def executor_options(f: Any) -> Any:
    """``--workers``, ``--executor`` and ``--address``: where per-clip work runs."""
    from limmt.executor import EXECUTORS

    f = click.option("--address", help="The Dask scheduler, e.g. tcp://10.0.0.5:8786 (with --executor dask).")(f)
    f = click.option("--executor", "executor_kind", type=click.Choice(EXECUTORS),
                     help="local (default): a process pool here; dask: a Dask cluster; inline: this process. "
                          "Without it, a --config spec's executor: block decides.")(f)
    return click.option("--workers", type=click.IntRange(min=1),
                        help="Worker processes of the local pool (default: one per core).")(f)


@cli.command("score")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--config", "config_file", type=click.Path(path_type=Path),
              help="A YAML file with a 'score:' block (a spec will do); default: physics with the paper's settings.")
@executor_options
@click.option("--resume", is_flag=True, help="Continue the run an interruption stopped.")
@click.option("--force", is_flag=True, help="Score every clip again, even those scored with the same settings.")
@json_option
def score(store: Path, config_file: Path | None, workers: int | None, executor_kind: str | None,
          address: str | None, resume: bool, force: bool, json_: bool) -> None:
    """Score every clip of a corpus (Stage I) and write the scorer's columns, e.g. scores/physics/s_phy and keep.

    Prints kept and dropped counts, the distribution of each penalty term and the worst clips with their reasons.
    Clips scored before with the same settings are not scored again."""
    from limmt.executor import make_executor
    from limmt.formats.corpus import Corpus
    from limmt.scorer import make_scorer
    from limmt.scoring import checkpoint_path, score_corpus
    from limmt.spec import load_stage

    corpus = Corpus.open(store, writable=True)
    scorer = make_scorer(load_stage(config_file, "score") if config_file else None, corpus.robot)
    if executor_kind is None and config_file and (planned := load_stage(config_file, "executor", required=False)):
        executor_kind = planned.type
        workers = workers or getattr(planned, "workers", None)
        address = address or getattr(planned, "address", None)
    if not resume and checkpoint_path(store, scorer.name).exists():
        err.print(f"Discarding the checkpoint of an interrupted run ({checkpoint_path(store, scorer.name)}); "
                  f"--resume continues it instead", highlight=False)
    with make_executor(executor_kind or "local", workers=workers, address=address) as executor, Progress(
            TextColumn(f"[bold]Scoring ({scorer.name})"), BarColumn(), MofNCompleteColumn(),
            TextColumn("clips"), TimeElapsedColumn(), console=err, transient=True) as progress:
        task = progress.add_task("", total=None)

        def advance(clips: int, frames: int, total_clips: int, total_frames: int) -> None:
            progress.update(task, completed=clips, total=total_clips)

        try:
            run = score_corpus(corpus, scorer, executor, resume=resume, force=force, on_progress=advance)
        except KeyboardInterrupt:
            progress.stop()
            kept = checkpoint_path(store, scorer.name)
            err.print("Interrupted; " + (f"the clips scored so far are kept in {kept}: run the same command with "
                                         f"--resume to go on" if kept.exists() else "nothing was scored yet"),
                      highlight=False)
            sys.exit(130)
    values = {path: corpus.read_column(path) for path in scorer.columns()}
    summary = {"run": {**dataclasses.asdict(run), "seconds": round(run.seconds, 2)},
               **scorer.summary(values, corpus.clip_column("name"))}
    if json_:
        print_json(summary)
        return
    rate = f", {run.frames / run.seconds:,.0f} frames/s" if run.frames and run.seconds else ""
    err.print(f"Scored {run.scored} clips ({run.frames:,} frames) in {run.seconds:.1f} s on {run.workers} "
              f"worker(s){rate}; {run.reused} reused", highlight=False)
    _print_score_summary(summary)


def _print_score_summary(summary: dict[str, Any]) -> None:
    counts = Table(show_header=False, box=None, title="clips", title_justify="left")
    for label, number in summary["counts"].items():
        counts.add_row(label, f"{number:,}")
    out.print(counts)
    if summary["terms"]:
        terms = Table(title="penalty terms", title_justify="left")
        for header in summary["terms"][0]:
            terms.add_column(header, justify="left" if header in ("term", "unit") else "right",
                             no_wrap=header == "term")
        for row in summary["terms"]:
            terms.add_row(*(f"{v:.3g}" if isinstance(v, float) else str(v) for v in row.values()))
        out.print(terms)
    if summary["worst"]:
        worst = Table(title="worst clips", title_justify="left")
        for header in summary["worst"][0]:
            worst.add_column(header, overflow="fold")
        for row in summary["worst"]:
            worst.add_row(*(f"{v:.1f}" if isinstance(v, float) else str(v) for v in row.values()))
        out.print(worst)


# ------------------------------------------------------------------------------------------------------ embed


@cli.command("embed")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--config", "config_file", type=click.Path(path_type=Path),
              help="A YAML file with an 'embed:' block (a spec will do); default: pae with the paper's settings.")
@click.option("--checkpoint", "model", type=click.Path(path_type=Path),
              help="The model file to reuse, or to write after training (default: beside the store).")
@click.option("--retrain", is_flag=True, help="Train even when the model file exists, and overwrite it.")
@json_option
def embed(store: Path, config_file: Path | None, model: Path | None, retrain: bool, json_: bool) -> None:
    """Embed every clip of a scored corpus (Stage II) into embeddings/<embedder>, training the model on the clips
    Stage I kept, or reusing a saved one.

    Prints how many clips were embedded and trained on, the training's final loss and the embedding's statistics."""
    from limmt.embedder import make_embedder
    from limmt.embedding import embed_corpus
    from limmt.formats.corpus import Corpus
    from limmt.spec import load_stage

    corpus = Corpus.open(store, writable=True)
    embedder = make_embedder(load_stage(config_file, "embed") if config_file else None, corpus.robot)
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.fields[loss]}"), TimeElapsedColumn(), console=err, transient=True) as progress:
        task = progress.add_task(f"Training ({embedder.name})", total=None, loss="")

        def fitting(stage: str, done: int, total: int, loss: float | None) -> None:
            progress.update(task, description=f"Training ({embedder.name}): {stage}", completed=done, total=total,
                            loss="" if loss is None else f"loss {loss:.4g}")

        def embedding(done: int, total: int) -> None:
            progress.update(task, description=f"Embedding ({embedder.name})", completed=done, total=total, loss="")

        run = embed_corpus(corpus, embedder, model=model, retrain=retrain, on_fit_progress=fitting,
                           on_embed_progress=embedding)
    summary = {"run": dataclasses.asdict(run), "embedding": _embedding_statistics(corpus.read_column(run.column))}
    if json_:
        print_json(summary)
        return
    action = "trained on" if run.trained else "loaded (trained on"
    err.print(f"Embedded {run.clips:,} clips into {run.column} in {run.embed_seconds:.1f} s; model {action} "
              f"{run.trained_on:,} kept clips{'' if run.trained else ')'} in {run.fit_seconds:.1f} s: {run.model}",
              highlight=False)
    table = Table(show_header=False, box=None)
    for label, value in {**run.fit, **summary["embedding"]}.items():
        table.add_row(label.replace("_", " "), _figure(value))
    out.print(table)


def _embedding_statistics(values: np.ndarray) -> dict[str, Any]:
    """What to know of an (N, D) embedding at a glance: its size, spread, and how many principal directions carry
    95 % of its variance once each dimension is standardised (amplitudes are in latent units, frequencies in Hz)."""
    from limmt.ars import effective_dimension

    return {"clips": int(values.shape[0]), "dimension": int(values.shape[1]),
            "std_per_dimension_min": float(values.std(axis=0).min()),
            "std_per_dimension_max": float(values.std(axis=0).max()),
            "components_for_95_percent": effective_dimension(values)}


def _figure(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return ", ".join(_figure(v) for v in value)
    return str(value)


# ------------------------------------------------------------------------------------------------------ select


def _ratio(value: str | None) -> float | str | None:
    if value is None or value == "auto":
        return value
    try:
        return float(value)
    except ValueError:
        raise click.BadParameter(f"expected a share in (0, 1] or auto, got {value!r}") from None


@cli.command("select")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--sampler", "sampler_name", default="wfps", show_default=True,
              help="wfps, fps, complexity, random, cluster-wfps, physics-top, all (see `limmt plugins`).")
@click.option("--ratio", help="Share of the candidates to choose, or auto (Adaptive Ratio Selection); default 0.1.")
@click.option("--count", type=click.IntRange(min=1), help="How many clips to choose, instead of a ratio.")
@click.option("--name", "selection", help="The selection to write (default: the sampler's name).")
@click.option("--embedding", default="pae", show_default=True, help="Use embeddings/<EMBEDDING>.")
@click.option("--no-filter", is_flag=True, help="Ablation: choose among every valid clip, not only the kept ones.")
@click.option("--set", "options", multiple=True, metavar="KEY=VALUE",
              help="A sampler setting, e.g. --set alpha=0.9 or --set seed=3; repeatable.")
@click.option("--config", "config_file", type=click.Path(path_type=Path),
              help="Run every selection of a spec's 'select:' block instead (other options are then not used).")
@json_option
def select(store: Path, sampler_name: str, ratio: str | None, count: int | None, selection: str | None,
           embedding: str, no_filter: bool, options: tuple[str, ...], config_file: Path | None, json_: bool) -> None:
    """Choose a subset of the kept clips (Stage III) and write it as selections/<NAME>.

    Prints how many clips were chosen, by source and by behaviour label when the store has one, and their
    complexity and S_phy next to those of all candidates."""

    from limmt.formats.corpus import Corpus
    from limmt.sampler import make_sampler, select_clips
    from limmt.spec import load_stage

    corpus = Corpus.open(store, writable=True)
    if config_file:
        plans = {name: make_sampler(block) for name, block in load_stage(config_file, "select").items()}
    else:
        settings = {"type": sampler_name, "embedding": embedding, "physics_filter": not no_filter}
        settings.update({"ratio": _ratio(ratio)} if ratio is not None else {})
        settings.update({"count": count} if count is not None else {})
        settings.update(_settings(options))
        try:
            plans = {selection or sampler_name: make_sampler(settings)}
        except ValueError as error:  # the settings' own validation: one line, as for a spec
            raise LimmtError(f"sampler {sampler_name!r}: {error}") from None
    reports = {}
    for name, sampler in plans.items():
        run = select_clips(corpus, sampler, name)
        reports[name] = _selection_report(corpus, run)
    if json_:
        print_json(reports)
        return
    for report in reports.values():
        _print_selection(report)


def _selection_report(corpus: Any, run: Any) -> dict[str, Any]:
    """The counts and distributions ``limmt select`` prints for one selection."""
    from collections import Counter

    from limmt.sampler import COMPLEXITY, S_PHY

    columns = {info.path for info in corpus.columns()}
    candidates = run.candidates
    report: dict[str, Any] = {"selection": run.name, "sampler": run.sampler, "candidates": int(candidates.size),
                              "chosen": int(run.clips.size), "ars": dataclasses.asdict(run.ars) if run.ars else None}
    groups = {"source": corpus.clip_column("source")}
    if "labels/behaviour" in columns:
        groups["behaviour"] = corpus.read_column("labels/behaviour")
    for label, values in groups.items():
        chosen, pool = Counter(values[run.clips].tolist()), Counter(values[candidates].tolist())
        report[f"by_{label}"] = {key: {"chosen": chosen.get(key, 0), "candidates": pool[key]} for key in sorted(pool)}
    for label, path in (("complexity", COMPLEXITY), ("s_phy", S_PHY)):
        values = corpus.read_column(path)
        report[label] = {group: dict(zip(("p10", "p50", "p90"), map(float, np.percentile(values[rows], [10, 50, 90]))))
                         for group, rows in (("chosen", run.clips), ("candidates", candidates))}
    return report


def _print_selection(report: dict[str, Any]) -> None:
    ars = report["ars"]
    sized = (f" (ARS: d_eff {ars['d_eff']}/{ars['dimension']}, EDR {ars['edr']:.2f}, ratio {ars['ratio']:.3f})"
             if ars else "")
    err.print(f"selections/{report['selection']}: {report['chosen']:,} of {report['candidates']:,} candidates by "
              f"{report['sampler']}{sized}", highlight=False)
    for key in [k for k in report if k.startswith("by_")]:
        table = Table(title=key.replace("_", " "), title_justify="left")
        for header in ("", "chosen", "candidates", "share chosen"):
            table.add_column(header, justify="left" if not header else "right")
        for value, row in report[key].items():
            table.add_row(str(value), f"{row['chosen']:,}", f"{row['candidates']:,}",
                          f"{row['chosen'] / row['candidates']:.1%}")
        out.print(table)
    table = Table(title="chosen vs candidates", title_justify="left")
    for header in ("", "p10", "p50", "p90"):
        table.add_column(header, justify="left" if not header else "right")
    for label in ("complexity", "s_phy"):
        for group in ("chosen", "candidates"):
            table.add_row(f"{label} ({group})", *(f"{v:.4g}" for v in report[label][group].values()))
    out.print(table)


# ------------------------------------------------------------------------------------------------------ analyze


@cli.group(cls=ListingGroup)
def analyze() -> None:
    """Study a scored corpus: calibrate the physics weights, estimate the selection ratio."""


def _role(value: str) -> tuple[str, str]:
    term, _, role = value.partition("=")
    if not role:
        raise click.BadParameter(f"expected TERM=ROLE, e.g. jerk=friendly; got {value!r}")
    return term, role


@analyze.command("ars")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--embedding", default="pae", show_default=True, help="Use embeddings/<EMBEDDING>.")
@click.option("--no-filter", is_flag=True, help="Over every valid clip, not only the kept ones.")
@json_option
def analyze_ars(store: Path, embedding: str, no_filter: bool, json_: bool) -> None:
    """Adaptive Ratio Selection: d_eff (principal components for 95 % of the variance of the candidates'
    standardised embeddings), EDR = d_eff/D, and the ratio r* = 0.5·EDR² with the count it selects."""
    from limmt.ars import adaptive_ratio
    from limmt.formats.corpus import Corpus
    from limmt.sampler import SamplerConfig, candidates_of

    config = SamplerConfig(embedding=embedding, physics_filter=not no_filter, ratio="auto")
    candidates = candidates_of(Corpus.open(store), config)
    result = adaptive_ratio(candidates.embeddings, c=config.ars_c, variance=config.ars_variance, standardize=False)
    if json_:
        print_json(dataclasses.asdict(result))
        return
    table = Table(show_header=False, box=None)
    for key, value in dataclasses.asdict(result).items():
        table.add_row(key, f"{value:.4g}" if isinstance(value, float) else f"{value:,}")
    out.print(table)


@analyze.command("calibrate")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--percentile", type=click.FloatRange(0, 100, min_open=True), default=95.0, show_default=True,
              help="The percentile of each term over the valid clips taken as its boundary.")
@click.option("--role", "roles", multiple=True, metavar="TERM=ROLE",
              help="A term's role (toxic, neutral or friendly) instead of the paper's; repeatable.")
@click.option("--clusters", type=click.IntRange(min=1), default=20, show_default=True,
              help="Clusters to slice S_phy within (k-means over --clusters-from).")
@click.option("--clusters-from", "cluster_column",
              help="An (N, D) column to cluster by, e.g. an embedding (default: joint position and speed statistics).")
@click.option("--selections/--no-selections", default=True, show_default=True,
              help="Write the sensitivity subsets and the S_phy slices as named selections.")
@json_option
def analyze_calibrate(store: Path, percentile: float, roles: tuple[str, ...], clusters: int,
                      cluster_column: str | None, selections: bool, json_: bool) -> None:
    """Calibrate the physics weights from a scored corpus (paper §4.5) and print them as a block for a spec.

    Each term's boundary is a percentile of it over the clips that passed the hard constraints; the weight is
    10/boundary for toxic terms and 1/boundary for the others. Also writes, as selections, the sensitivity subsets
    (calib-<term>-best90: the best 90 % by each term alone) and the §4.4 slices (sphy-slice-00-10 ... 90-100: S_phy
    deciles within clusters of similar motion), so a tracker can be trained on each."""
    from limmt.calibrate import calibrate, clip_descriptors, score_slices, sensitivity_subsets, write_selections
    from limmt.formats.corpus import Corpus
    from limmt.kmeans import kmeans

    corpus = Corpus.open(store, writable=selections)
    result = calibrate(corpus, percentile=percentile, roles=dict(_role(r) for r in roles))
    written: dict[str, int] = {}
    if selections:
        features = corpus.read_column(cluster_column) if cluster_column else clip_descriptors(corpus)
        if features.ndim == 1:
            features = features[:, None]
        labels, _ = kmeans(np.asarray(features, dtype=np.float64), min(clusters, corpus.n_clips))
        subsets = {**sensitivity_subsets(corpus), **score_slices(corpus, labels)}
        write_selections(corpus, subsets, {"percentile": percentile, "keep_share": 0.9, "clusters": clusters,
                                           "clusters_from": cluster_column or "joint statistics"})
        written = {name: int(indices.size) for name, indices in subsets.items()}
    if json_:
        print_json({**result.to_dict(), "weights_block": result.weights_block(), "selections": written})
        return
    table = Table(title=f"penalty terms over {result.valid:,} valid clips", title_justify="left")
    for header in ("term", "unit", "role", "p50", "p90", "p95", "p99", "max", "boundary", "weight", "default"):
        table.add_column(header, justify="left" if header in ("term", "unit", "role") else "right",
                         no_wrap=header == "term")
    for term in result.terms.values():
        numbers = [term.percentiles["p50"], term.percentiles["p90"], term.percentiles["p95"],
                   term.percentiles["p99"], term.max, term.boundary, term.weight, term.default_weight]
        table.add_row(term.name, term.unit, term.role, *("-" if v is None else f"{v:.4g}" for v in numbers))
    out.print(table)
    click.echo(result.weights_block())
    if written:
        err.print(f"Wrote {len(written)} selections: " + ", ".join(f"{n} ({k})" for n, k in written.items()),
                  highlight=False)


# ------------------------------------------------------------------------------------------------------ track


@cli.command("track")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--tracker", "tracker_name", required=True, help="The tracker (`limmt plugins` lists them).")
@click.option("--selection", help="Train on this stored selection [default: every clip Stage I kept; every clip of an "
                                  "unscored store].")
@click.option("--test", metavar="SEL|STORE", help="Evaluate on this selection of STORE, or on the kept clips of "
                                                  "another store [default: the training clips].")
@click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
              help="A tracker setting, the value read as YAML, e.g. --set format=beyondmimic_npz; repeatable.")
@click.option("--seed", type=int, help="The tracker's seed setting [default: 0, for a tracker that has one].")
@click.option("--rule", default="phc", show_default=True,
              help="The termination rule that decides failure: phc, beyondmimic or twist2 (see limmt.metrics).")
@click.option("--workdir", type=click.Path(path_type=Path, file_okay=False),
              help="Where the tracker trains and evaluates (WORKDIR/seed-N/train, WORKDIR/seed-N/evaluate) and the "
                   "results go (WORKDIR/metrics.json) [default: STORE.track/TRACKER].")
@json_option
def track(store: Path, tracker_name: str, selection: str | None, test: str | None, settings: tuple[str, ...],
          seed: int | None, rule: str, workdir: Path | None, json_: bool) -> None:
    """Train a tracker on clips of STORE and evaluate it on test clips: per clip the frames tracked and whether it
    failed, and over the clips SR, MPJPE (rad) and MPKPE (mm). A tracker that does not learn is a feasibility probe,
    and its figures are labelled so."""
    from pydantic import ValidationError

    from limmt.export import chosen_clips
    from limmt.formats.corpus import Corpus
    from limmt.metrics import termination_rule
    from limmt.tracker import make_tracker
    from limmt.tracking import track as run_tracker

    termination = termination_rule(rule)  # an unknown rule fails before anything trains
    component = get_registry().get("trackers", tracker_name)
    config: dict[str, Any] = {"type": tracker_name, **_settings(settings)}
    if seed is not None and "seed" not in component.obj.Config.model_fields:
        raise LimmtError(f"tracker {tracker_name!r} has no seed setting")
    corpus = Corpus.open(store)
    try:
        tracker = make_tracker(config, corpus.robot)  # checked here, so that bad settings fail before any export
    except ValidationError as error:  # the settings' own validation: one line per problem, as for a spec
        problems = "; ".join(f"{'.'.join(map(str, e['loc'])) or 'settings'}: {e['msg']}" for e in error.errors())
        raise LimmtError(f"tracker {tracker_name!r}: {problems}") from None
    indices, train_by = chosen_clips(corpus, selection)
    train_clips = corpus.read_clips(indices)
    test_store, test_clips, test_by = _test_clips(corpus, test, train_clips, train_by)
    if not train_clips or not test_clips:
        raise LimmtError(f"no clips to {'train on' if not train_clips else 'evaluate on'} "
                         f"({train_by if not train_clips else test_by})")
    workdir = workdir or store.with_name(f"{store.name}.track") / tracker_name
    err.print(f"Tracking with {tracker_name}: training on {len(train_clips)} clips ({train_by}), evaluating on "
              f"{len(test_clips)} clips ({test_by}), in {workdir}", highlight=False)
    labels = {"store": str(corpus.path), "workdir": str(workdir), "package": component.package,
              "figures": "policy" if tracker.learns else "feasibility probe",
              "train": {"store": str(corpus.path), "chosen_by": train_by},
              "test": {"store": str(test_store), "chosen_by": test_by},
              "threshold_m": termination.threshold}
    run = run_tracker(config, train_clips, test_clips, workdir, corpus.robot, seeds=(0 if seed is None else seed,),
                      rule=termination.name, labels=labels)
    report = json.loads(run.results.read_text())  # what the results file holds, errors over no frames as null
    if json_:
        print_json(report)
    else:
        _print_tracking(report)


def _test_clips(corpus: Any, test: str | None, train_clips: list[Any], train_by: str) -> tuple[Path, list[Any], str]:
    """The store, clips and description of ``limmt track --test``: a selection of ``corpus``, another store's kept
    clips, or (None) the training clips."""
    from limmt.export import chosen_clips
    from limmt.formats.corpus import Corpus

    if test is None:
        return corpus.path, train_clips, train_by
    if test in {info.name for info in corpus.selections()}:
        indices, chosen_by = chosen_clips(corpus, test)
        return corpus.path, corpus.read_clips(indices), chosen_by
    if not Path(test).exists():
        names = ", ".join(info.name for info in corpus.selections()) or "(none)"
        raise LimmtError(f"--test {test!r} is neither a selection of {corpus.path} (selections: {names}) nor a store")
    other = Corpus.open(test)
    if other.robot_name != corpus.robot_name:
        raise LimmtError(f"--test {test} holds {other.robot_name} clips; {corpus.path} holds {corpus.robot_name} clips")
    indices, chosen_by = chosen_clips(other, None)
    return other.path, other.read_clips(indices), f"{other.path}: {chosen_by}"


def _print_tracking(report: dict[str, Any]) -> None:
    """The per-clip table and the aggregate of ``limmt track``'s results (one seed)."""
    def figure(value: float | None, digits: int) -> str:
        return "-" if value is None else f"{value:.{digits}f}"  # None: no frame to average (e.g. none succeeded)

    (seed,) = report["seeds"]
    table = Table(title=f"{report['tracker']} on {report['test_clips']} test clips", title_justify="left")
    for header in ("clip", "frames", "tracked", "failed", "MPJPE rad", "MPKPE mm", "MPKPE local mm"):
        table.add_column(header, justify="left" if header == "clip" else "right")
    for row in seed["clips"]:
        failed = f"at {row['failure_frame']}" if row["failed"] else "no"
        table.add_row(row["clip"], str(row["frames"]), str(row["tracked"]), failed, figure(row["mpjpe"], 4),
                      figure(row["mpkpe_global"], 1), figure(row["mpkpe_local"], 1))
    out.print(table)
    total = seed["aggregate"]
    out.print(f"SR {total['success_rate']:.3f} ({total['successes']}/{total['clips']}; termination rule "
              f"{report['rule']}, threshold {report['threshold_m']:g} m)", highlight=False)
    for over in ("success", "all"):
        out.print(f"over {'successful' if over == 'success' else 'all'} rollouts: MPJPE "
                  f"{figure(total[f'mpjpe_{over}'], 4)} rad, MPKPE {figure(total[f'mpkpe_global_{over}'], 1)} mm "
                  f"(root-relative {figure(total[f'mpkpe_local_{over}'], 1)} mm)", highlight=False)
    if not report["learns"]:
        out.print(f"{report['tracker']} does not learn: these figures are a feasibility probe, not a tracking "
                  f"policy's performance.", highlight=False)


# ------------------------------------------------------------------------------------------------------ report


@cli.command("report")
@click.argument("run", type=click.Path(path_type=Path))
@click.option("--out", "out_file", type=click.Path(path_type=Path, dir_okay=False),
              help="The HTML file to write; its JSON summary goes beside it [default: RUN/report.html for a run "
                   "directory, <store>.report.html beside a store].")
@click.option("json_", "--json", is_flag=True, help="Print the summary on stdout as well.")
def report(run: Path, out_file: Path | None, json_: bool) -> None:
    """Write an HTML report of RUN, a run directory of `limmt apply` (it holds limmt.lock) or a corpus store: Stage I
    counts, drop reasons and score distributions, the embedding and each selection, with its JSON summary beside it."""
    from limmt.formats.corpus import Corpus
    from limmt.report import build_report, locate_run

    store, lock, default_out = locate_run(run)
    out_file = out_file or default_out
    summary = build_report(Corpus.open(store), out_file, lock=lock)
    err.print(f"Wrote {out_file} (summary: {out_file.with_suffix('.json')})", highlight=False)
    if json_:
        print_json(summary)


# ------------------------------------------------------------------------------------------------------ robot


@cli.group(cls=ListingGroup)
def robot() -> None:
    """The robots limmt knows: joints, limits, bodies and model files."""


@robot.command("info")
@click.argument("name", default="g1")
@click.option("--variant", help="A reduced joint set, e.g. 23dof.")
@json_option
def robot_info(name: str, variant: str | None, json_: bool) -> None:
    """Show a robot's model file, joints with their limits, bodies, feet and mass."""
    from limmt.robot import load_robot
    from limmt.robot_model import load_mujoco

    spec = load_robot(name)
    model = load_mujoco(name, variant=variant, scene=False)
    joints = set(spec.joint_names if variant is None else spec.variant_joint_names(variant))
    info = {
        "name": spec.name,
        "description": spec.description,
        "variant": variant,
        "mjcf": str((spec.folder / spec.mjcf).resolve()),
        "scene": str((spec.folder / spec.scene).resolve()),
        "nq": int(model.nq),
        "mass": float(model.body_mass.sum()),
        "joints": [{"name": j.name, "range": [j.lower, j.upper], "velocity_limit": j.velocity_limit,
                    "effort_limit": j.effort_limit} for j in spec.joints if j.name in joints],
        "bodies": [model.body(b).name for b in range(1, model.nbody)],
        "feet": {side: foot.model_dump() for side, foot in spec.feet.items()},
        "key_bodies": list(spec.key_bodies),
        "variants": {v: list(spec.variant_joint_names(v)) for v in spec.variants},
    }
    if json_:
        print_json(info)
        return
    out.print(f"[bold]{spec.name}[/bold]{f' ({variant})' if variant else ''}: {spec.description}; "
              f"{len(info['joints'])} joints, {len(info['bodies'])} bodies, {info['mass']:.2f} kg", highlight=False)
    out.print(f"model: {info['mjcf']}", highlight=False)
    table = Table("joint", "range (rad)", "velocity (rad/s)", "effort (N·m)")
    for j in info["joints"]:
        table.add_row(j["name"], f"{j['range'][0]:+.3f} .. {j['range'][1]:+.3f}", f"{j['velocity_limit']:g}",
                      f"{j['effort_limit']:g}")
    out.print(table)
    out.print("feet: " + ", ".join(f"{side} ({foot['body']})" for side, foot in info["feet"].items()),
              highlight=False)


# ------------------------------------------------------------------------------------------------------ plugins


@cli.command("plugins")
@json_option
def plugins(json_: bool) -> None:
    """List the registered components: name, kind, plugin, package and version."""
    rows = [{"name": c.name, "kind": c.kind, "plugin": c.plugin, "package": c.package, "version": c.version,
             "description": c.description} for c in get_registry().components()]
    if json_:
        print_json(rows)
        return
    table = Table("kind", "name", "package", "version", "description")
    for row in rows:
        table.add_row(row["kind"], row["name"], row["package"], row["version"], row["description"])
    out.print(table)


# ------------------------------------------------------------------------------------------------------ spec


# ------------------------------------------------------------------------------------------------------ retarget


@cli.command("retarget")
@click.argument("human_store", type=click.Path(path_type=Path))
@click.option("--robot", "robot_name", default="g1", show_default=True, help="The robot to retarget to.")
@click.option("--out", "store", required=True, type=click.Path(path_type=Path), help="The robot store to write.")
@click.option("--fps", type=click.FloatRange(min=1.0), default=30.0, show_default=True,
              help="Frame rate of the robot clips.")
@executor_options
@click.option("--resume", is_flag=True, help="Continue an interrupted retarget into --out.")
@json_option
def retarget_command(human_store: Path, robot_name: str, store: Path, fps: float, workers: int | None,
                     executor_kind: str | None, address: str | None, resume: bool, json_: bool) -> None:
    """Retarget a human store (AMASS, LaFAN1 BVH, PHUMA SMPL-X imported with `limmt corpus import`) to the robot
    with whole-body IK, into a robot store with the quality columns retarget/<figure>.

    A clip that cannot be retargeted is reported with its file and reason; the others are written. Ctrl-C keeps the
    clips done so far: run the same command with --resume to go on."""
    from limmt.executor import make_executor
    from limmt.formats.corpus import Corpus
    from limmt.retarget.retargeter import QUALITY_UNITS, RetargetConfig
    from limmt.retargeting import retarget_corpus
    from limmt.robot import load_robot

    human = Corpus.open(human_store)
    started = time.perf_counter()
    with make_executor(executor_kind or "local", workers=workers, address=address) as executor, Progress(
            TextColumn("[bold]Retargeting"), BarColumn(), MofNCompleteColumn(), TextColumn("clips"),
            TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), console=err, transient=True) as progress:
        task = progress.add_task("", total=None, rate="")

        def advance(clips: int, frames: int, total_clips: int, total_frames: int) -> None:
            elapsed = time.perf_counter() - started
            rate = f"{frames / elapsed:,.0f} frames/s" if frames and elapsed > 0 else ""
            progress.update(task, completed=clips, total=total_clips, rate=rate)

        try:
            run = retarget_corpus(human, store, load_robot(robot_name), executor, config=RetargetConfig(fps=fps),
                                  resume=resume, on_progress=advance)
        except KeyboardInterrupt:
            progress.stop()
            err.print(f"Interrupted; the clips done so far are in {store}: run the same command with --resume to go "
                      f"on", highlight=False)
            sys.exit(130)
    corpus = Corpus.open(store)
    figures = {}
    for figure, unit in QUALITY_UNITS.items():
        values = corpus.read_column(f"retarget/{figure}")
        values = values[np.isfinite(values)]
        if values.size:
            figures[figure] = {"unit": unit, **{f"p{q}": float(np.percentile(values, q)) for q in (50, 90)},
                               "max": float(values.max())}
    summary = {"run": dataclasses.asdict(run), "quality": figures}
    if json_:
        print_json(summary)
    else:
        rate = f", {run.source_frames / run.seconds:,.0f} source frames/s" if run.seconds else ""
        err.print(f"Retargeted {run.retargeted} clips ({run.frames:,} robot frames) in {run.seconds:.1f} s on "
                  f"{run.workers} worker(s){rate}" + (f"; {run.resumed} from the interrupted run" if run.resumed
                                                      else ""), highlight=False)
        table = Table(title="retarget quality", title_justify="left")
        for header in ("figure", "unit", "p50", "p90", "max"):
            table.add_column(header, justify="left" if header in ("figure", "unit") else "right")
        for figure, row in figures.items():
            table.add_row(figure, row["unit"], *(f"{row[k]:.4g}" for k in ("p50", "p90", "max")))
        out.print(table)
        for file, name, reason in run.failures:
            err.print(f"[red]failed[/red] {file} ({name}): {reason}", highlight=False)
    if run.failures:
        sys.exit(1)


# ------------------------------------------------------------------------------------------------------ apply


@cli.command("apply")
@click.argument("spec_file", type=click.Path(path_type=Path))
@click.option("--run-dir", type=click.Path(path_type=Path),
              help="Where the run goes (default: the spec's run_dir, else runs/<spec name>).")
@click.option("--force", is_flag=True, help="Run every step again, even those whose inputs did not change.")
@click.option("--from", "from_stage", metavar="STAGE",
              help="Run this stage (ingest, score, embed, select, export, report) or step (e.g. select.main) "
                   "and every step after it again.")
@click.option("--dry-run", is_flag=True, help="Print what would run, and why; run nothing.")
@json_option
def apply_spec(spec_file: Path, run_dir: Path | None, force: bool, from_stage: str | None, dry_run: bool,
               json_: bool) -> None:
    """Run a spec end to end: ingest, score, embed, select, export, report.

    Each step is keyed by the hash of its config and inputs, so a re-run does only what changed: a changed
    select ratio re-runs that selection, its exports and the report. Each run writes limmt.lock (spec hash,
    versions, each step's config hash, inputs and timings) in its run directory. Ctrl-C keeps every finished step;
    run the same command again to go on."""
    from limmt.pipeline import OnStep, apply

    current: dict[str, Any] = {}
    with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("{task.fields[what]}"), TimeElapsedColumn(), console=err, transient=True) as progress:
        task = progress.add_task("", total=None, what="", visible=False)

        def begin(run: Any, step: Any, action: str, reason: str) -> None:
            current["step"] = step.name
            label = f"{run.label}: " if run.label else ""
            progress.update(task, description=f"{label}{step.name}", completed=0, total=None, what=reason,
                            visible=action != "cached")

        def end(run: Any, outcome: Any) -> None:
            label = f"[dim]{run.label}[/dim] " if run.label else ""
            timing = f" {outcome.seconds:6.1f} s" if outcome.action != "cached" else ""
            err.print(f"{label}{outcome.name:<14} {outcome.action:<7}{timing}  [dim]{outcome.reason}[/dim]")

        def advance(done: int, total: int | None, what: str) -> None:
            progress.update(task, completed=done, total=total, what=what)

        started = time.perf_counter()
        try:
            outcomes = apply(spec_file, run_dir=run_dir, force=force, from_stage=from_stage, dry_run=dry_run,
                             progress=advance, hooks=OnStep(begin, end))
        except KeyboardInterrupt:
            progress.stop()
            err.print(f"Interrupted during {current.get('step', 'planning')}; every finished step is kept. Run the "
                      f"same command again to go on.", highlight=False)
            sys.exit(130)
    seconds = time.perf_counter() - started
    summary = [{"run": o.label, "run_dir": str(o.run_dir), "store": str(o.store),
                "steps": [dataclasses.asdict(step) for step in o.steps]} for o in outcomes]
    if json_:
        print_json({"seconds": round(seconds, 3), "runs": summary})
        return
    if dry_run:
        table = Table(title="plan", title_justify="left")
        for header in ("run", "step", "action", "reason"):
            table.add_column(header)
        for o in outcomes:
            for step in o.steps:
                table.add_row(o.label or "", step.name, step.action, step.reason)
        out.print(table)
        return
    ran = sum(len(o.ran) for o in outcomes)
    steps = sum(len(o.steps) for o in outcomes)
    where = ", ".join(sorted({str(o.run_dir) for o in outcomes}))
    err.print(f"Done in {seconds:.1f} s: {ran} of {steps} steps ran, the rest were up to date; results in {where}",
              highlight=False)


@cli.group(cls=ListingGroup)
def spec() -> None:
    """Check spec files and print their schema."""


@spec.command("validate")
@click.argument("file", type=click.Path(path_type=Path))
def spec_validate(file: Path) -> None:
    """Check a spec file; print every problem as FILE:LINE:COL: message and exit 2, or exit 0 when valid."""
    from limmt.spec import load_spec

    load_spec(file)
    err.print(f"{file}: valid", highlight=False)


@spec.command("reference")
def spec_reference() -> None:
    """Print every spec key and every option of the installed plugins as Markdown (README's spec reference)."""
    from limmt.spec_reference import spec_reference as reference

    click.echo(reference(), nl=False)


@spec.command("schema")
def spec_schema() -> None:
    """Print the JSON Schema of spec files, for the plugins installed now."""
    from limmt.spec import spec_json_schema

    print_json(spec_json_schema())


def _add_plugin_commands(group: click.Group) -> None:
    pm = get_plugin_manager()
    for impl in pm.hook.register_commands.get_hookimpls():
        package, version = pm.origins.get(impl.plugin_name, ("(unknown)", ""))
        try:
            impl.function(cli=group)
        except Exception as error:  # a plugin's broken command must not take the CLI down
            pm.fail(impl.plugin_name, package, version, error)


_add_plugin_commands(cli)


def main() -> None:
    cli(prog_name="limmt")
