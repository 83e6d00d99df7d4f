"""``limmt score``: Stage I over a corpus, through an executor, with a summary of what was kept and why."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import click
from rich.table import Column, Table

from limmt.cli.common import counted, err, executor_options, json_option, print_json, print_table, progress_bar
from limmt.plugins import get_registry


@click.command("score")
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
    from limmt.formats.corpus import Corpus
    from limmt.pipeline.executor import make_executor
    from limmt.pipeline.spec import load_stage
    from limmt.stages.score.run import checkpoint_path, score_corpus, score_summary
    from limmt.stages.score.scorer import make_scorer

    corpus = Corpus.open(store, writable=True)
    scorer = make_scorer(get_registry(), load_stage(config_file, "score") if config_file else None, corpus.robot)
    if executor_kind is None and config_file and (planned := load_stage(config_file, "executor", required=False)):
        executor_kind = planned.type
        workers = workers or getattr(planned, "workers", None)
        address = address or getattr(planned, "address", None)
    if not resume and checkpoint_path(store, scorer.name).exists():
        err.print(f"Discarding the checkpoint of an interrupted run ({checkpoint_path(store, scorer.name)}); "
                  f"--resume continues it instead", highlight=False)
    with make_executor(executor_kind or "local", workers=workers, address=address) as executor, progress_bar(
            f"score ({scorer.name})", "frames") as progress:

        def advance(clips: int, frames: int, total_clips: int, total_frames: int) -> None:
            # Counted in frames, not clips: clips differ in length by orders of magnitude, and so would the ETA.
            progress.update(frames, total_frames, note=f"{clips:,}/{total_clips:,} clips")

        try:
            run = score_corpus(corpus, scorer, executor, resume=resume, force=force, on_progress=advance)
        except KeyboardInterrupt:
            progress.stop()
            kept = checkpoint_path(store, scorer.name)
            err.print("Interrupted; " + (f"the clips scored so far are kept in {kept}: run the same command with "
                                         f"--resume to go on" if kept.exists() else "nothing was scored yet"),
                      highlight=False)
            sys.exit(130)
    summary = score_summary(corpus, scorer, run)
    if json_:
        print_json(summary)
        return
    rate = f", {run.frames / run.seconds:,.0f} frames/s" if run.frames and run.seconds else ""
    err.print(f"Scored {counted(run.scored, 'clip')} ({counted(run.frames, 'frame')}) in {run.seconds:.1f} s on "
              f"{counted(run.workers, 'worker')}{rate}; {run.reused:,} reused", highlight=False)
    _print_score_summary(summary)


def _print_score_summary(summary: dict[str, Any]) -> None:
    """The tables of a scorer's summary: counts, penalty terms, worst clips (those the scorer gives)."""
    counts = Table(show_header=False, box=None, title="clips", title_justify="left")
    for label, number in summary["counts"].items():
        counts.add_row(label, f"{number:,}")
    print_table(counts)
    if summary["terms"]:
        # A term's column path (scores/<scorer>/<term>, `corpus ls`'s column of that name) is left to --json, so
        # that the figures fit beside the name and unit.
        headers = [header for header in summary["terms"][0] if header != "column"]
        terms = Table(*(Column(header, justify="left" if header in ("term", "unit") else "right")
                        for header in headers), title="penalty terms", title_justify="left")
        for row in summary["terms"]:
            terms.add_row(*("-" if row[h] is None else f"{row[h]:.3g}" if isinstance(row[h], float) else str(row[h])
                            for h in headers))
        print_table(terms)
    if summary["worst"]:
        worst = Table(*summary["worst"][0], title="worst clips", title_justify="left")
        for row in summary["worst"]:
            worst.add_row(*(f"{v:.1f}" if isinstance(v, float) else str(v) for v in row.values()))
        print_table(worst)
