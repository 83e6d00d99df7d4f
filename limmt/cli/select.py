"""``limmt select``: Stage III, choosing a subset of the candidate clips (by default the kept clips of the train
split), with how the chosen clips compare to all candidates."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
from rich.table import Table

from limmt.cli.common import counted, err, json_option, parse_settings, print_json, print_table, scorer_option
from limmt.errors import LimmtError
from limmt.plugins import get_registry


def _ratio(value: str | None) -> float | str | None:
    if value is None or value == "auto":
        return value
    try:
        return float(value)
    except ValueError:
        raise click.BadParameter(f"expected a share in (0, 1] or auto, got {value!r}") from None


@click.command("select")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--sampler", "sampler_name", default="wfps", show_default=True,
              help="wfps, fps, complexity, random, cluster-wfps, physics-top, all (see `limmt plugins`).")
@click.option("--ratio", help="Share of the candidates to choose, or auto (Adaptive Ratio Selection); default 0.1.")
@click.option("--count", type=click.IntRange(min=1), help="How many clips to choose, instead of a ratio.")
@click.option("--name", "selection", help="The selection to write (default: the sampler's name).")
@click.option("--embedding", help="Use embeddings/<EMBEDDING> [default: the store's only embedding]")
@click.option("--candidates", type=click.Choice(["kept", "valid", "all"]), default="kept", show_default=True,
              help="Choose among the clips Stage I kept (GQS), those that passed its hard constraints (the filter "
                   "ablated), or all clips (no Stage I needed, with a sampler that reads no score).")
@click.option("--set", "options", multiple=True, metavar="KEY=VALUE",
              help="A sampler setting, e.g. --set alpha=0.9 or --set seed=3; repeatable.")
@click.option("--config", "config_file", type=click.Path(path_type=Path),
              help="Run every selection of a spec's 'select:' block instead (other options but --scorer are then not "
                   "used).")
@scorer_option
@json_option
def select(store: Path, sampler_name: str, ratio: str | None, count: int | None, selection: str | None,
           embedding: str | None, candidates: str, options: tuple[str, ...], config_file: Path | None,
           scorer_name: str, json_: bool) -> None:
    """Choose a subset of the candidate clips (Stage III) and write it as selections/<NAME>.

    The candidates are the --candidates clips of the train split (--set split=test, or split=null for any) that no
    exclusion list names (--set 'exclude={names_file: FILE}'). Prints how many clips were chosen, by source and by
    behaviour label when the store has one, and their complexity and score next to those of all candidates."""
    from limmt.formats.corpus import Corpus
    from limmt.pipeline.spec import load_stage
    from limmt.stages.score.scorer import scorer_roles
    from limmt.stages.select.sampler import make_sampler, select_clips, selection_summary

    registry = get_registry()
    roles = scorer_roles(registry, scorer_name)  # an unknown scorer fails before the store is opened for writing
    corpus = Corpus.open(store, writable=True)
    if config_file:
        plans = {name: make_sampler(registry, block) for name, block in load_stage(config_file, "select").items()}
    else:
        settings = {"type": sampler_name, "embedding": embedding, "candidates": candidates}
        settings.update({"ratio": _ratio(ratio)} if ratio is not None else {})
        settings.update({"count": count} if count is not None else {})
        settings.update(parse_settings(options))
        try:
            plans = {selection or sampler_name: make_sampler(registry, settings)}
        except ValueError as error:  # the settings' own validation: one line, as for a spec
            raise LimmtError(f"sampler {sampler_name!r}: {error}") from None
    reports = {}
    for name, sampler in plans.items():
        run = select_clips(corpus, sampler, name, roles)
        reports[name] = selection_summary(corpus, run, sampler.config, roles)
    if json_:
        print_json(reports)
        return
    for report in reports.values():
        _print_selection(report)


def _print_selection(report: dict[str, Any]) -> None:
    ars = report["ars"]
    sized = (f" (ARS: d_eff {ars['d_eff']}/{ars['dimension']}, EDR {ars['edr']:.2f}, ratio {ars['ratio']:.3f})"
             if ars else "")
    split = f" {report['split']}" if report["split"] is not None else ""
    err.print(f"selections/{report['selection']}: {report['chosen']:,} of {counted(report['candidates'], 'candidate')} "
              f"({report['pool']}{split} clips) by {report['sampler']}{sized}", highlight=False)
    if report["small_sample"]:
        err.print(f"[yellow]warning[/yellow]: {report['small_sample']}", highlight=False)
    if (exclusion := report["exclusion"]) is not None:
        unmatched = (f"; {exclusion['unmatched']:,} name no clip, e.g. {', '.join(exclusion['unmatched_first'][:3])}"
                     if exclusion["unmatched"] else "")
        err.print(f"excluded {counted(exclusion['excluded'], 'clip')} named in {exclusion['names_file']} "
                  f"({counted(exclusion['entries'], 'name')}{unmatched})", highlight=False)
    for key in [k for k in report if k.startswith("by_")]:
        table = Table(title=key.replace("_", " "), title_justify="left")
        for header in ("", "chosen", "candidates", "share chosen"):
            table.add_column(header, justify="left" if not header else "right")
        for value, row in report[key].items():
            table.add_row(str(value), f"{row['chosen']:,}", f"{row['candidates']:,}",
                          f"{row['chosen'] / row['candidates']:.1%}")
        print_table(table)
    table = Table(title="chosen vs candidates", title_justify="left")
    for header in ("", *report["complexity"]["chosen"]):  # the percentiles the summary gives
        table.add_column(header, justify="left" if not header else "right")
    for label in [k for k in ("complexity", "score") if k in report]:
        for group in ("chosen", "candidates"):
            table.add_row(f"{label} ({group})", *(f"{v:.4g}" for v in report[label][group].values()))
    print_table(table)
