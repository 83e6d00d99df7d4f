"""``limmt retarget``: human store to robot store with whole-body IK, with the quality of the result."""

from __future__ import annotations

import sys
from pathlib import Path

import click
from rich.table import Table

from limmt.cli.common import counted, err, executor_options, json_option, print_json, print_table, progress_bar


@click.command("retarget")
@click.argument("human_store", type=click.Path(path_type=Path))
@click.option("--robot", "robot_name", default="g1", show_default=True, help="The robot to retarget to.")
@click.option("--out", "store", required=True, type=click.Path(path_type=Path), help="The robot store to write.")
@click.option("--fps", type=click.FloatRange(min=1.0), default=30.0, show_default=True,
              help="Frame rate of the robot clips.")
@executor_options
@click.option("--resume", is_flag=True, help="Continue an interrupted retarget into --out.")
@json_option
def retarget(human_store: Path, robot_name: str, store: Path, fps: float, workers: int | None,
             executor_kind: str | None, address: str | None, resume: bool, json_: bool) -> None:
    """Retarget a human store (AMASS, LaFAN1 BVH, PHUMA SMPL-X imported with `limmt corpus import`) to the robot
    with whole-body IK, into a robot store with the quality columns retarget/<figure>.

    A clip that cannot be retargeted is reported with its file and reason; the others are written. Ctrl-C keeps the
    clips done so far: run the same command with --resume to go on."""
    from limmt.formats.corpus import Corpus
    from limmt.pipeline.executor import make_executor
    from limmt.retarget.retargeter import RetargetConfig
    from limmt.retarget.run import retarget_corpus, retarget_summary
    from limmt.robot.spec import load_robot

    human = Corpus.open(human_store)
    with make_executor(executor_kind or "local", workers=workers, address=address) as executor, progress_bar(
            "retarget", "source frames") as progress:

        def advance(clips: int, frames: int, total_clips: int, total_frames: int) -> None:
            # Counted in frames, not clips: clips differ in length by orders of magnitude, and so would the ETA.
            progress.update(frames, total_frames, note=f"{clips:,}/{total_clips:,} clips")

        try:
            run = retarget_corpus(human, store, load_robot(robot_name), executor, config=RetargetConfig(fps=fps),
                                  resume=resume, on_progress=advance)
        except KeyboardInterrupt:
            progress.stop()
            err.print(f"Interrupted; the clips done so far are in {store}: run the same command with --resume to go "
                      f"on", highlight=False)
            sys.exit(130)
    summary = retarget_summary(Corpus.open(store), run)
    if json_:
        print_json(summary)
    else:
        rate = f", {run.source_frames / run.seconds:,.0f} source frames/s" if run.seconds else ""
        err.print(f"Retargeted {counted(run.retargeted, 'clip')} ({counted(run.frames, 'robot frame')}) in "
                  f"{run.seconds:.1f} s on {counted(run.workers, 'worker')}{rate}"
                  + (f"; {run.resumed:,} from the interrupted run" if run.resumed else ""), highlight=False)
        table = Table(title="retarget quality", title_justify="left")
        for header in ("figure", "unit", "p50", "p90", "max"):
            table.add_column(header, justify="left" if header in ("figure", "unit") else "right")
        for figure, row in summary["quality"].items():
            table.add_row(figure, row["unit"], *(f"{row[k]:.4g}" for k in ("p50", "p90", "max")))
        print_table(table)
        for file, name, reason in run.failures:
            err.print(f"[red]failed[/red] {file} ({name}): {reason}", highlight=False)
    if run.failures:
        sys.exit(1)

