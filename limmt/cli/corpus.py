"""``limmt corpus``: create, inspect and check corpus stores (import, synth, split, segment, subset, merge, trim,
mirror, info, ls, validate, upgrade, show, export)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click
from rich.table import Column, Table

from limmt.cli.common import (
    ListingGroup,
    counted,
    err,
    figure,
    json_option,
    parse_settings,
    print_json,
    print_table,
    progress_bar,
    provenance,
)
from limmt.errors import LimmtError
from limmt.plugins import get_registry

if TYPE_CHECKING:
    from limmt.formats.corpus import Corpus


@click.group(cls=ListingGroup)
def corpus() -> None:
    """Create, inspect and check corpus stores."""


def _open(store: Path) -> Corpus:
    from limmt.formats.corpus import Corpus

    return Corpus.open(store)


@corpus.command("import")
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--out", "store", required=True, type=click.Path(path_type=Path),
              help="The corpus store to create or append to.")
@click.option("--format", "format_name", help="Read every file as this format instead of detecting it.")
@click.option("--robot", "robot_name", default="g1", show_default=True, help="The robot the motions drive.")
@click.option("--source", help="Dataset label for the clips (default: each file's format name).")
@click.option("--split", default="train", show_default=True, help="Split label for the clips.")
@click.option("--strict", is_flag=True, help="Stop at the first bad file and keep nothing of this import.")
@click.option("--trust-pickles", is_flag=True,
              help="Unpickle motion pickles (GMR pkl, PHUMA npy) whatever they hold; unpickling can run code. By "
                   "default a pickle holding more than plain data and numpy arrays is refused as that file's failure.")
@click.option("--body-model", type=click.Path(path_type=Path, file_okay=False),
              help="A folder of licensed SMPL/SMPL+H/SMPL-X model files: human clips get each subject's exact "
                   "rest joints from its betas (default: the built-in mean shape).")
@json_option
def corpus_import(paths: tuple[Path, ...], store: Path, format_name: str | None, robot_name: str,
                  source: str | None, split: str, strict: bool, trust_pickles: bool, body_model: Path | None,
                  json_: bool) -> None:
    """Import motion files and folders (searched recursively) into a corpus store.

    A file that cannot be read is reported with its reason and skipped; the other files are imported. Motions the
    store already holds are not added twice, so re-running an interrupted import finishes it. Human motion (AMASS,
    LaFAN1 BVH, PHUMA SMPL-X) goes into a human store, for `limmt retarget`; one import takes files of one kind.
    """
    from limmt.formats.importer import import_files
    from limmt.robot.spec import load_robot

    with progress_bar("import", "files") as progress:

        def advance(path: Path, done: int, total: int) -> None:
            progress.update(done, total, note=path.name)

        report = import_files(
            paths, store, formats=get_registry().objects("formats"), robot=load_robot(robot_name),
            format_name=format_name, source=source, split=split, strict=strict, trust_pickles=trust_pickles,
            body_model=body_model, on_file=advance, provenance=provenance(),
        )
    if json_:
        print_json(report.to_json())
    else:
        err.print(f"Imported {counted(report.clips_added, 'clip')} ({counted(report.frames_added, 'frame')}) from "
                  f"{counted(report.files, 'file')} into {store}"
                  + (f"; {report.clips_skipped:,} already there" if report.clips_skipped else "")
                  + (f"; ignored {counted(report.ignored, 'file')} no format reads" if report.ignored else ""))
        for path, reason in report.failures:
            err.print(f"[red]failed[/red] {path}: {reason}", highlight=False)
        if report.failures:
            err.print(f"{counted(len(report.failures), 'file')} failed.")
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
    from limmt.formats.synthetic import write_corpus

    with progress_bar("synthesize", "clips") as progress:
        written = write_corpus(store, clips, seed, fps=fps, artifact_share=artifact_share, provenance=provenance(),
                               on_clip=lambda done: progress.update(done, clips))
    err.print(f"Wrote {counted(written.n_clips, 'synthetic clip')} ({counted(written.n_frames, 'frame')}) to {store}",
              highlight=False)


@corpus.command("split")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--test", "test_share", type=click.FloatRange(0, 1, min_open=True, max_open=True), required=True,
              help="Share of the clips to hold out as test, e.g. 0.2.")
@click.option("--by", type=click.Choice(["file", "source", "clip"]), default="file", show_default=True,
              help="What stays together: every clip of one source file (segments of one take, a clip and its mirror), "
                   "of one source, or one clip with its segments and mirrored copy.")
@click.option("--seed", type=int, default=0, show_default=True, help="The same seed holds out the same groups.")
@click.option("--force", is_flag=True, help="Replace a split the store holds already (e.g. AMASS's official one).")
@json_option
def corpus_split(store: Path, test_share: float, by: str, seed: int, force: bool, json_: bool) -> None:
    """Hold out a share of STORE's clips as the test split (clips/split: train or test), whole groups at a time.
    The embedder then trains on train clips, samplers choose among them, and `limmt track` evaluates on the test
    clips Stage I keeps."""
    from limmt.formats.corpus import Corpus
    from limmt.formats.splits import split_corpus

    done = split_corpus(Corpus.open(store, writable=True), test_share, by=by, seed=seed, force=force)
    summary = {"store": str(store), "by": by, "seed": seed, "clips": done.counts, "test_groups": done.test_groups,
               "groups": done.groups}
    if json_:
        print_json(summary)
        return
    total = sum(done.counts.values())
    err.print(f"{store}: " + ", ".join(f"{count:,} {name} ({count / total:.1%})" for name, count in done.counts.items())
              + f"; {done.test_groups:,} of {done.groups:,} groups (by {by}) held out", highlight=False)


@corpus.command("segment")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--frames", type=click.IntRange(min=1), required=True,
              help="Frames per segment (the paper's LaFAN1 clips: 576 at 30 fps; PHUMA's chunks: 4 s).")
@click.option("--overlap", type=click.IntRange(min=0), default=0, show_default=True,
              help="Frames each segment shares with the one before.")
@click.option("--min-frames", type=click.IntRange(min=1),
              help="Keep a clip's last, shorter segment when it has this many frames [default: half of --frames].")
@click.option("--out", "out_store", required=True, type=click.Path(path_type=Path),
              help="The segment store to create.")
@json_option
def corpus_segment(store: Path, frames: int, overlap: int, min_frames: int | None, out_store: Path,
                   json_: bool) -> None:
    """Cut every clip of STORE into segments of --frames frames, as a new store whose clips are the segments. Its
    frames are a link to STORE's (nothing is copied); each segment records its parent (clips/parent, the parent's
    clip_id) and its first frame there (clips/parent_start). Score, select and export it like any store."""
    from limmt.formats.segments import segment_corpus

    parent = _open(store)
    with progress_bar("segment", "clips") as progress:
        made = segment_corpus(parent, out_store, frames, overlap=overlap, min_frames=min_frames,
                              provenance=provenance(), on_clip=lambda done: progress.update(done, parent.n_clips))
    summary = {"store": str(out_store), "of": str(store), "segments": made.n_clips,
               "frames": int(made.clip_column("length").sum())}
    if json_:
        print_json(summary)
        return
    err.print(f"Wrote {counted(made.n_clips, 'segment')} ({counted(summary['frames'], 'frame')}, shared with {store}) "
              f"to {out_store}", highlight=False)


@corpus.command("subset")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--selection", help="Take the clips of this stored selection.")
@click.option("--where", "expr", metavar="EXPR",
              help="Take the clips for which EXPR holds, e.g. 'source == \"amass\" and scores/physics/s_phy >= 95': "
                   "clip columns and (N,) derived columns by path; and, or, not, == != < <= > >=, in (...).")
@click.option("--out", "out_store", required=True, type=click.Path(path_type=Path), help="The store to create.")
@json_option
def corpus_subset(store: Path, selection: str | None, expr: str | None, out_store: Path, json_: bool) -> None:
    """Copy some of STORE's clips, in its order, into a new store: those of --selection NAME or those --where EXPR
    selects (exactly one of the two). Frames are copied (a segment store's subset shares its frames, as STORE does),
    derived columns sliced with their producers, selections narrowed to the subset's clips and renumbered."""
    from limmt.formats.subset import subset_corpus
    from limmt.formats.where import clips_where

    if (selection is None) == (expr is None):
        raise click.UsageError("give exactly one of --selection NAME and --where EXPR")
    parent = _open(store)
    if selection is not None:
        clips, chosen_by = parent.read_selection(selection), {"selection": selection}
    else:
        clips, chosen_by = clips_where(parent, expr), {"where": expr}
        if not clips.size:
            raise LimmtError(f"--where {expr!r} holds for none of the {counted(parent.n_clips, 'clip')} of {store}; "
                             f"nothing written")
    with progress_bar("subset", "clips") as progress:
        made = subset_corpus(parent, clips, out_store, provenance={**provenance(), **chosen_by},
                             on_clip=lambda done, total: progress.update(done, total))
    record = made.provenance[-1]
    summary = {"store": str(out_store), "of": str(store), **chosen_by, "clips": made.n_clips,
               "of_clips": parent.n_clips, "frames": int(made.clip_column("length").sum()),
               "shares_frames_with": made.attrs.get("segments_of"), "columns": [c.path for c in made.columns()],
               "selections": [s.name for s in made.selections()], "dropped_columns": record["dropped_columns"],
               "dropped_selections": record["dropped_selections"]}
    if json_:
        print_json(summary)
        return
    frames = counted(summary["frames"], "frame") + (f", shared with {made.attrs['segments_of']}" if made.is_segments
                                                    else "")
    err.print(f"Wrote {made.n_clips:,} of {counted(parent.n_clips, 'clip')} ({frames}) of {store} to {out_store}; "
              f"derived columns: {len(summary['columns'])}, selections: {len(summary['selections'])}", highlight=False)
    for path, why in summary["dropped_columns"].items():
        err.print(f"  dropped column {path}: {why}", highlight=False)
    if summary["dropped_selections"]:
        err.print(f"  dropped selections with no clip in the subset: {', '.join(summary['dropped_selections'])}",
                  highlight=False)


@corpus.command("merge")
@click.argument("stores", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--out", "out_store", required=True, type=click.Path(path_type=Path), help="The store to create.")
@json_option
def corpus_merge(stores: tuple[Path, ...], out_store: Path, json_: bool) -> None:
    """Copy the clips of STORES, one store after another, into a new store; a clip an earlier store already gave
    (the same clip_id: the same motion) is skipped. The stores must hold one kind of motion of one robot or skeleton.
    A derived column is kept where every store has it from the same producer; selections are not kept."""
    from limmt.formats.merge import merge_corpora

    inputs = [_open(store) for store in stores]
    with progress_bar("merge", "clips") as progress:
        result = merge_corpora(inputs, out_store, provenance=provenance(),
                               on_clip=lambda done, total: progress.update(done, total))
    summary = result.to_json()
    if json_:
        print_json(summary)
        return
    skipped = f"; skipped {summary['skipped']:,} already given" if summary["skipped"] else ""
    sources = f"{len(stores)} stores" if len(stores) > 1 else str(stores[0])
    err.print(f"Wrote {counted(result.clips, 'clip')} ({counted(summary['frames'], 'frame')}) of {sources} to "
              f"{out_store}; derived columns: {len(result.columns)}{skipped}", highlight=False)

    for path, why in result.dropped_columns.items():
        err.print(f"  dropped column {path}: {why}", highlight=False)
    for store, names in result.dropped_selections.items():
        err.print(f"  dropped the selections of {store}: {', '.join(names)}", highlight=False)


@corpus.command("trim")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--out", "out_store", required=True, type=click.Path(path_type=Path), help="The store to create.")
@click.option("--min-frames", type=click.IntRange(min=1),
              help="Keep a good stretch with at least this many frames [default: one window, 4 s].")
@json_option
def corpus_trim(store: Path, out_store: Path, min_frames: int | None, json_: bool) -> None:
    """Cut STORE's clips where the physics scorer's 4 s windows fall below its threshold, and keep the good
    stretches as the clips of a new store (its frames a link to STORE's; clips/parent and clips/parent_start say
    where each came from). A clip with no failing window comes through whole."""
    from limmt.stages.score.trim import trim_corpus

    parent = _open(store)
    with progress_bar("trim", "clips") as progress:
        made = trim_corpus(parent, out_store, min_frames=min_frames, provenance=provenance(),
                           on_clip=lambda done: progress.update(done, parent.n_clips))
    summary = {"store": str(out_store), "of": str(store), "clips": parent.n_clips, "stretches": made.n_clips,
               "frames": int(made.clip_column("length").sum()), "of_frames": parent.n_frames}
    if json_:
        print_json(summary)
        return
    err.print(f"Kept {counted(made.n_clips, 'stretch', 'stretches')} ({summary['frames']:,} of "
              f"{counted(parent.n_frames, 'frame')}) of {counted(parent.n_clips, 'clip')} in {out_store}",
              highlight=False)


@corpus.command("mirror")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--out", "out_store", required=True, type=click.Path(path_type=Path), help="The store to create.")
@json_option
def corpus_mirror(store: Path, out_store: Path, json_: bool) -> None:
    """Write a new robot store holding every clip of STORE, then its mirror image (reflected in the x-z plane, left
    and right swapped, named <name>~mirror, with its original's split). clips/mirrored flags the copies and
    clips/parent names each copy's original (an original's is its own id)."""
    from limmt.formats.mirror import check_mirrorable, mirror_corpus

    parent = _open(store)
    check_mirrorable(parent, out_store)
    with progress_bar("mirror", "clips") as progress:
        made = mirror_corpus(parent, out_store, provenance=provenance(),
                             on_clip=lambda done: progress.update(done, 2 * parent.n_clips))
    mirrored = int(made.clip_column("mirrored").sum())
    summary = {"store": str(out_store), "of": str(store), "clips": made.n_clips, "originals": made.n_clips - mirrored,
               "mirrored": mirrored, "frames": made.n_frames}
    if json_:
        print_json(summary)
        return
    err.print(f"Wrote {counted(made.n_clips, 'clip')} ({summary['originals']:,} of {store} and "
              f"{counted(mirrored, 'mirrored copy', 'mirrored copies')}, {counted(made.n_frames, 'frame')}) to "
              f"{out_store}", highlight=False)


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
    table.add_row("fps", ", ".join(f"{fps} ({counted(n, 'clip')})" for fps, n in summary["fps"].items()) or "-")
    table.add_row("sources", ", ".join(f"{s} ({n})" for s, n in summary["sources"].items()) or "-")
    table.add_row("columns", "\n".join(f"{c['path']} {tuple(c['shape'])} {c['dtype']}"
                                       for c in summary["columns"]) or "-")
    table.add_row("selections", "\n".join(f"{s['name']} ({counted(s['size'], 'clip')})"
                                          for s in summary["selections"]) or "-")
    print_table(table)


@corpus.command("ls")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--columns", metavar="A,B,...",
              help="Show these columns, in this order, by path or by the table's short name (s_phy) [default: "
                   "clip_id, name, source, fps, length (and a human, segment or mirror store's own), every (N,) "
                   "derived column, then a column per selection: whether each clip is in it].")
@click.option("--where", "expr", metavar="EXPR",
              help="Only the clips for which EXPR holds, e.g. 'keep == false and s_phy < 95' (the language of "
                   "`corpus subset --where`; columns by path or short name).")
@click.option("--sort", metavar="COL[:desc]", help="Sort the clips by this column, ascending or :desc (NaN last).")
@click.option("--limit", type=click.IntRange(min=0), help="Show at most this many clips (after --where and --sort).")
@click.option("--format", "format_name", type=click.Choice(["table", "csv", "json"]),
              help="table (short headers), or csv or json (columns by path) [default: table].")
@json_option
def corpus_ls(store: Path, columns: str | None, expr: str | None, sort: str | None, limit: int | None,
              format_name: str | None, json_: bool) -> None:
    """List clips, one row each, with their per-clip columns: the clip table's, each derived (N,) column (scores,
    labels) and each selection's; --where, --sort, --limit and --columns make it a query."""
    from limmt.formats.listing import list_clips

    if json_ and format_name not in (None, "json"):
        raise click.UsageError(f"--json prints JSON; it cannot be given with --format {format_name}")
    listing = list_clips(_open(store), columns=columns.split(",") if columns is not None else None, where=expr,
                         sort=sort, limit=limit)
    if json_ or format_name == "json":
        print_json(listing.rows())
        return
    if format_name == "csv":
        click.echo(listing.csv(), nl=False)
        return
    table = Table(*(Column(listing.headers[path], justify="right" if values.dtype.kind in "iuf" else "left")
                    for path, values in listing.columns.items()))
    for row in listing.rows():
        table.add_row(*map(figure, row.values()))
    print_table(table)
    hidden = listing.count < listing.matched
    if expr is not None:
        err.print(f"{listing.matched:,} of {counted(listing.total, 'clip')} match --where"
                  + (f"; {listing.count:,} shown" if hidden else ""), highlight=False)
    elif hidden:
        err.print(f"{listing.count:,} of {counted(listing.total, 'clip')} shown", highlight=False)


@corpus.command("validate")
@click.argument("store", type=click.Path(path_type=Path))
@json_option
def corpus_validate(store: Path, json_: bool) -> None:
    """Check a store: clip table against frames, finite values, unit quaternions, joint count (a robot's, or a human
    skeleton's). Exit 1 on problems."""
    from limmt.formats.validate import unchecksummed_arrays, validate_corpus

    opened = _open(store)
    problems = validate_corpus(opened)
    unchecksummed = unchecksummed_arrays(opened)
    if json_:
        print_json({"store": str(store), "ok": not problems, "problems": problems, "unchecksummed": unchecksummed})
    elif problems:
        err.print(f"{store}: {counted(len(problems), 'problem')}", highlight=False)
        for problem in problems:
            click.echo(f"  {problem}")
    else:
        err.print(f"{store}: sound ({counted(opened.n_clips, 'clip')}, {counted(opened.n_frames, 'frame')})",
                  highlight=False)
    if unchecksummed and not json_:
        err.print(f"{store}: no checksums on {counted(len(unchecksummed), 'array')} (written before corpus format "
                  f"1.2), so damage there can go unseen: {', '.join(unchecksummed[:5])}"
                  f"{', ...' if len(unchecksummed) > 5 else ''}; `limmt corpus upgrade {store}` adds them",
                  highlight=False)
    if problems:
        sys.exit(1)


@corpus.command("upgrade")
@click.argument("store", type=click.Path(path_type=Path))
@json_option
def corpus_upgrade(store: Path, json_: bool) -> None:
    """Give every array of STORE that lacks them crc32c checksums (stores written before corpus format 1.2), so that
    damage is reported on read instead of read as data. Safe to interrupt: each array is swapped in whole, and a
    second run finishes the work. Run it while nothing else reads the store."""
    from limmt.formats.upgrade import upgrade_store

    with progress_bar("upgrade", "arrays") as progress:
        done = upgrade_store(store, on_array=lambda name, finished, total: progress.update(finished, total,
                                                                                            note=name))
    if json_:
        print_json({"store": str(store), "upgraded": done.upgraded, "shared": done.shared,
                    "format_version": done.format_version})
        return
    err.print(f"{store}: checksums added to {counted(len(done.upgraded), 'array')}; corpus format {done.format_version}"
              if done.upgraded else f"{store}: every array of its own already carries checksums", highlight=False)
    if done.shared:
        err.print(f"{store}: its frames are shared with the store it was made from ({', '.join(done.shared)}); "
                  f"upgrade that store to check them", highlight=False)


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
    from limmt.report import render
    suffix = out_file.suffix.lower()
    if suffix not in (".png", *render.VIDEO_SUFFIXES):
        raise LimmtError(f"{out_file}: cannot tell what to write from suffix {suffix or '(none)'!r}; choose one of: "
                         f".png (contact sheet), {', '.join(render.VIDEO_SUFFIXES)} (video)")
    opened = _open(store)
    index = opened.index_of(clip)
    if opened.kind == "human":
        _show_human(opened, index, out_file, robot_store, frames=frames, width=width or 320, height=height or 320)
        return
    if robot_store is not None:
        raise LimmtError(f"--beside draws a human clip above its robot clip, but {store} holds robot clips; give the "
                         f"human store as STORE and the robot store as --beside")
    motion = opened.read_clip(index)
    if suffix == ".png":
        render.contact_sheet(motion, out_file, frames=frames, width=width or 320, height=height or 320,
                             robot=opened.robot_name)
        err.print(f"Wrote a contact sheet of clip {index} ({motion.name}) to {out_file}", highlight=False)
        return
    with progress_bar("show", "frames") as progress:
        count = render.write_video(motion, out_file, fps=fps, width=width or 640, height=height or 480,
                                   robot=opened.robot_name,
                                   progress=lambda done, total: progress.update(done, total, what="rendering"))
    err.print(f"Wrote {counted(count, 'frame')} of clip {index} ({motion.name}) to {out_file}", highlight=False)


def _show_human(human: Corpus, index: int, out_file: Path, robot_store: Path | None, *, frames: int, width: int,
                height: int) -> None:
    """``corpus show`` of clip ``index`` of a human store: its stick-figure sheet, or with ``robot_store`` the
    sheet above the robot clip with the same name and file."""
    from limmt.report import render
    if out_file.suffix.lower() != ".png":
        # A stick-figure video would be drawn by matplotlib at a few frames a second: minutes for one clip.
        raise LimmtError(f"{out_file}: {human.path} holds human motion, drawn as a .png contact sheet only; "
                         f"retarget it with `limmt retarget` for a video of the robot")
    motion = human.read_human(index)
    if robot_store is None:
        render.human_sheet(motion, out_file, frames=frames, width=width, height=height)
        err.print(f"Wrote a contact sheet of human clip {index} ({motion.name}) to {out_file}", highlight=False)
        return
    robots = _open(robot_store)
    if robots.kind != "robot":
        raise LimmtError(f"--beside {robot_store} holds human motion; give the robot store `limmt retarget` wrote")
    hit = robots.find_clip(motion.name, motion.file)
    if hit is None:
        raise LimmtError(f"{robot_store} has no robot clip named {motion.name!r} from file {motion.file!r} (human clip "
                         f"{index} of {human.path}); retarget it with `limmt retarget`")
    render.side_by_side(motion, robots.read_clip(hit), out_file, frames=frames, width=width, height=height,
                        robot=robots.robot_name)
    err.print(f"Wrote human clip {index} ({motion.name}) above robot clip {hit} of {robot_store} to {out_file}",
              highlight=False)


@corpus.command("export")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--format", "format_name", required=True, help="The format to write (`limmt plugins` lists them).")
@click.option("--selection", help="A stored selection to export [default: every clip Stage I kept; every clip of an "
                                  "unscored store].")
@click.option("--fps", type=click.FloatRange(min=0, min_open=True),
              help="Resample to this rate [default: the format's (50 beyondmimic_npz, 30 unitree_csv), else each "
                   "clip's own].")
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=Path, file_okay=False),
              help="The folder to write; an earlier export of the same format, selection and store there is "
                   "replaced once the new one is complete.")
@click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
              help="A write option of the format, e.g. --set layout=beyondmimic for beyondmimic_npz; repeatable.")
@click.option("--force", is_flag=True, help="Replace the export --out holds even when it is another one (another "
                                            "format, selection or store).")
@json_option
def corpus_export(store: Path, format_name: str, selection: str | None, fps: float | None, out_dir: Path,
                  settings: tuple[str, ...], force: bool, json_: bool) -> None:
    """Export clips of a store as the files a tracker reads: one file per clip, export.json (format, quaternion
    order, joint and body names, one entry per clip), and motions.yaml (TWIST2's library index) for gmr_pkl."""
    from limmt.stages.export import export_clips
    from limmt.stages.score.scorer import scorer_roles

    registry = get_registry()
    options: dict[str, Any] = {**({} if fps is None else {"fps": fps}), **parse_settings(settings)}
    with progress_bar("export", "clips") as progress:
        # "Stage I kept" is the default scorer's keep column: this command has no --scorer.
        run = export_clips(_open(store), format_name, out_dir, selection=selection,
                           keep=scorer_roles(registry)["keep"], options=options, registry=registry,
                           on_progress=lambda done, total: progress.update(done, total), force=force)
    if json_:
        print_json(run.to_json())
    else:
        err.print(f"Exported {counted(run.clips, 'clip')} as {run.format} to {run.out} in {run.seconds:.1f} s",
                  highlight=False)

