"""``limmt apply``: run a spec end to end, each step only when its inputs changed."""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path
from typing import Any

import click
from rich.progress import TextColumn
from rich.table import Table

from limmt.cli.common import err, json_option, out, print_json, progress_bar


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
    with progress_bar("[bold]{task.description}", TextColumn("{task.fields[what]}")) as progress:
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
