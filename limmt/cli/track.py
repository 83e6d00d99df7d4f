"""``limmt track``: train a tracker on clips of a store and evaluate it, with SR, MPJPE and MPKPE."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click
from rich.table import Table

from limmt.cli.common import counted, err, json_option, out, parse_settings, print_json, print_table, progress_bar
from limmt.plugins import get_registry


@click.command("track")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--tracker", "tracker_name", default="pd-replay", show_default=True,
              help="The tracker (`limmt plugins` lists them); pd-replay replays the reference open loop in MuJoCo, "
                   "with --set root_assist=true holding the pelvis to it.")
@click.option("--selection", help="Train on this stored selection [default: every train-split clip Stage I kept; "
                                  "of an unscored store, every train-split clip].")
@click.option("--test", metavar="SEL|STORE", help="Evaluate on this selection of STORE, or on the kept clips of "
                                                  "another store [default: the kept clips of the --split split].")
@click.option("--split", default="test", show_default=True,
              help="Without --test, evaluate on the clips of this split (clips/split) that Stage I kept.")
@click.option("--allow-overlap", is_flag=True,
              help="Allow test clips that are training clips too (and, with no test split, evaluate on the training "
                   "clips): a feasibility probe, not a held-out evaluation.")
@click.option("--set", "settings", multiple=True, metavar="KEY=VALUE",
              help="A tracker setting, the value read as YAML, e.g. --set format=beyondmimic_npz; repeatable.")
@click.option("--seed", type=int, help="The tracker's seed setting [default: 0, for a tracker that has one].")
@click.option("--rule", default="phc", show_default=True,
              help="The termination rule that decides failure: phc, beyondmimic or twist2 (see "
                   "limmt.stages.track.metrics).")
@click.option("--workdir", type=click.Path(path_type=Path, file_okay=False),
              help="Where the tracker trains and evaluates (WORKDIR/seed-N/train, WORKDIR/seed-N/evaluate) and the "
                   "results go (WORKDIR/metrics.json) [default: STORE.track/TRACKER].")
@json_option
def track(store: Path, tracker_name: str, selection: str | None, test: str | None, split: str, allow_overlap: bool,
          settings: tuple[str, ...], seed: int | None, rule: str, workdir: Path | None, json_: bool) -> None:
    """Train a tracker on clips of STORE and evaluate it on held-out test clips (by default the test split's clips
    Stage I kept; never a training clip without --allow-overlap): per clip the frames tracked and whether it
    failed, and over the clips SR, MPJPE (rad) and MPKPE (mm). A tracker that does not learn is a feasibility probe,
    and its figures are labelled so."""
    from limmt.stages.score.scorer import scorer_roles
    from limmt.stages.track.run import prepare_track

    registry = get_registry()
    # "Stage I kept" is the default scorer's keep column: this command has no --scorer.
    job = prepare_track(registry, store, tracker_name, parse_settings(settings), keep=scorer_roles(registry)["keep"],
                        selection=selection, test=test, split=split, allow_overlap=allow_overlap, seed=seed,
                        rule=rule, workdir=workdir)
    err.print(f"Tracking with {tracker_name}: training on {counted(len(job.train), 'clip')} ({job.train_by}), "
              f"evaluating on {counted(len(job.test), 'clip')} ({job.test_by}), in {job.workdir}", highlight=False)
    with progress_bar("track") as progress:
        run = job.run(lambda stage, done, total, unit="steps": progress.update(done, total, what=stage, unit=unit))
    report = json.loads(run.results.read_text())  # what the results file holds, errors over no frames as null
    if json_:
        print_json(report)
    else:
        _print_tracking(report)


def _print_tracking(report: dict[str, Any]) -> None:
    """The per-clip table and the aggregate of ``limmt track``'s results (one seed)."""
    from limmt.plugins.builtin.trackers import ASSIST_KEYS

    def figure(value: float | None, digits: int) -> str:
        return "-" if value is None else f"{value:.{digits}f}"  # None: no frame to average (e.g. none succeeded)

    (seed,) = report["seeds"]
    table = Table(title=f"{report['tracker']} on {counted(report['test_clips'], 'test clip')}", title_justify="left")
    # pd-replay's root assistance (Rollout.info): the virtual wrench on the pelvis, time mean and maximum.
    assisted = [row["info"] for row in seed["clips"] if row.get("info", {}).get("root_assist")]
    headers = ("clip", "frames", "tracked", "failed", "MPJPE rad", "MPKPE mm", "MPKPE local mm",
               *(("assist force N", "assist torque N·m") if assisted else ()))
    for header in headers:
        table.add_column(header, justify="left" if header == "clip" else "right")
    for row in seed["clips"]:
        failed = f"at {row['failure_frame']}" if row["failed"] else "no"
        info = row.get("info", {})
        # ASSIST_KEYS: force mean, force max, torque mean, torque max.
        assist = [f"{figure(info.get(mean), 1)} / {figure(info.get(most), 1)}"
                  for mean, most in (ASSIST_KEYS[:2], ASSIST_KEYS[2:])] if assisted else []
        table.add_row(row["clip"], str(row["frames"]), str(row["tracked"]), failed, figure(row["mpjpe"], 4),
                      figure(row["mpkpe_global"], 1), figure(row["mpkpe_local"], 1), *assist)
    print_table(table)
    if assisted:
        weight = assisted[0].get("robot_weight_n")
        out.print(f"root assistance was on: a virtual force and torque on the pelvis held it to the reference "
                  f"(mean / max over each rollout; the robot weighs {figure(weight, 0)} N), so these clips were not "
                  f"tracked by the robot's motors alone", highlight=False)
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
