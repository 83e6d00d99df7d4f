"""``limmt apply``: run a spec end to end, each step only when its inputs changed."""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

import click
from rich.table import Table

from limmt.cli.common import err, json_option, print_json, print_table, progress_bar


@click.command("apply")
@click.argument("spec_file", type=click.Path(path_type=Path))
@click.option("--run-dir", type=click.Path(path_type=Path),
              help="Where the run goes (default: the spec's run_dir, else runs/<spec name>).")
@click.option("--force", is_flag=True, help="Run every step again, even those whose inputs did not change.")
@click.option("--from", "from_stage", metavar="STAGE",
              help="Run this stage (ingest, retarget, transform, score, embed, select, export, track, report) or "
                   "step (e.g. select.main) and every step after it again.")
@click.option("--dry-run", is_flag=True, help="Print what would run, and why; run nothing.")
@json_option
def apply_spec(spec_file: Path, run_dir: Path | None, force: bool, from_stage: str | None, dry_run: bool,
               json_: bool) -> None:
    """Run a spec end to end: ingest, retarget, transform, score, embed, select, export, track, report (the stages
    the spec has).

    Each step is keyed by the hash of its config and inputs, so a re-run does only what changed: a changed
    select ratio re-runs that selection, its exports and the report. Each run writes limmt.lock (spec hash,
    versions, each step's config hash, inputs and timings) in its run directory. Ctrl-C keeps every finished step;
    run the same command again to go on."""
    from limmt.pipeline.apply import OnStep, apply

    current: dict[str, Any] = {}
    with progress_bar("apply") as progress:

        def begin(run: Any, step: Any, action: str, reason: str) -> None:
            current["step"] = step.name
            current["label"] = f"{run.label}: {step.name}" if run.label else step.name
            if action == "cached":
                progress.hide()
            else:
                progress.update(0, None, what=current["label"], note=reason)

        def end(run: Any, outcome: Any) -> None:
            label = f"[dim]{run.label}[/dim] " if run.label else ""
            timing = f" {outcome.seconds:6.1f} s" if outcome.action != "cached" else ""
            err.print(f"{label}{outcome.name:<14} {outcome.action:<7}{timing}  [dim]{outcome.reason}[/dim]")

        def advance(done: int, total: int | None, what: str) -> None:
            # The steps count clips, files, windows..., which ``what`` names ("scoring clips").
            progress.update(done, total, what=f"{current['label']}: {what}" if what else current["label"])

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
        # A run column only for a sweep's runs: a spec's one run has no label, and the column would stay empty.
        sweep = any(o.label for o in outcomes)
        table = Table(*(["run"] if sweep else []), "step", "action", "reason", title="plan", title_justify="left")
        for o in outcomes:
            for step in o.steps:
                table.add_row(*([o.label or ""] if sweep else []), step.name, step.action, step.reason)
        print_table(table)
        return
    where = ", ".join(sorted({str(o.run_dir) for o in outcomes}))
    err.print(f"Done in {seconds:.1f} s: {steps_done([step.action for o in outcomes for step in o.steps])}; "
              f"results in {where}", highlight=False)


NOT_RUN = {"shared": "copied from another run of the sweep", "cached": "up to date"}
"""What a step that did not run was instead, by its action."""


def steps_done(actions: list[str]) -> str:
    """What the steps of an apply did, given each one's action (``ran``, or one of :data:`NOT_RUN`): "all 4 steps
    ran", "1 of 4 steps ran, 3 were up to date", "no step ran, all 4 were up to date"."""
    total, ran = len(actions), actions.count("ran")
    rest = [(actions.count(action), what) for action, what in NOT_RUN.items() if action in actions]
    if total == 1:
        return "its one step ran" if ran else f"its one step was {rest[0][1]}"
    if ran == total:
        return f"all {total} steps ran"
    head = "no step ran" if ran == 0 else f"{ran} of {total} steps ran"
    if len(rest) == 1 and rest[0][0] == total:
        return f"{head}, all {total} were {rest[0][1]}"
    return ", ".join([head, *(f"{count} {'was' if count == 1 else 'were'} {what}" for count, what in rest)])
