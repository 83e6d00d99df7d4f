"""``limmt analyze``: study a scored corpus: Adaptive Ratio Selection (``ars``) and the calibration of the physics
weights (``calibrate``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import click
from rich.table import Table

from limmt.cli.common import (
    ListingGroup,
    counted,
    err,
    json_option,
    print_json,
    print_table,
    progress_bar,
    scorer_option,
)
from limmt.plugins import get_registry


@click.group(cls=ListingGroup)
def analyze() -> None:
    """Study a scored corpus: calibrate the physics weights, estimate the selection ratio."""


def _term_role(value: str) -> tuple[str, str]:
    term, _, role = value.partition("=")
    if not role:
        raise click.BadParameter(f"expected TERM=ROLE, e.g. jerk=friendly; got {value!r}")
    return term, role


@analyze.command("ars")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--embedding", help="Use embeddings/<EMBEDDING> [default: the store's only embedding]")
@click.option("--candidates", type=click.Choice(["kept", "valid", "all"]), default="kept", show_default=True,
              help="Over the clips Stage I kept, those that passed its hard constraints, or all clips.")
@scorer_option
@json_option
def analyze_ars(store: Path, embedding: str | None, candidates: str, scorer_name: str, json_: bool) -> None:
    """Adaptive Ratio Selection: d_eff (principal components for 95 % of the variance of the candidates'
    standardised embeddings), EDR = d_eff/D, and the ratio r* = 0.5·EDR² with the count it selects."""
    from limmt.formats.corpus import Corpus
    from limmt.stages.score.scorer import scorer_roles
    from limmt.stages.select.ars import small_sample
    from limmt.stages.select.sampler import SamplerConfig, corpus_ars

    roles = scorer_roles(get_registry(), scorer_name)
    config = SamplerConfig(embedding=embedding, candidates=candidates, ratio="auto")
    result = corpus_ars(Corpus.open(store), config, roles)
    warning = small_sample(result.n)
    if json_:
        print_json({**dataclasses.asdict(result), "small_sample": warning})
        return
    table = Table(show_header=False, box=None)
    for key, value in dataclasses.asdict(result).items():
        table.add_row(key, f"{value:.4g}" if isinstance(value, float) else f"{value:,}")
    print_table(table)
    if warning:
        err.print(f"[yellow]warning[/yellow]: {warning}", highlight=False)


@analyze.command("calibrate")
@click.argument("store", type=click.Path(path_type=Path))
@click.option("--percentile", type=click.FloatRange(0, 100, min_open=True), default=95.0, show_default=True,
              help="The percentile of each term over the valid clips (or their windows) taken as its boundary.")
@click.option("--per", type=click.Choice(["clip", "window"]), default="clip", show_default=True,
              help="Take each term's distribution over the valid clips' stored values, or over every window of "
                   "them (replays the clips with the scorer's settings as stored; the subsets and slices stay per "
                   "clip).")
@click.option("--role", "term_roles", multiple=True, metavar="TERM=ROLE",
              help="A term's role (toxic, neutral or friendly) instead of the paper's; repeatable.")
@click.option("--clusters", type=click.IntRange(min=1), default=20, show_default=True,
              help="Clusters to slice S_phy within (k-means over --clusters-from).")
@click.option("--clusters-from", "cluster_column",
              help="An (N, D) column to cluster by, e.g. an embedding (default: joint position and speed statistics).")
@click.option("--selections/--no-selections", default=True, show_default=True,
              help="Write the sensitivity subsets and the S_phy slices as named selections.")
@scorer_option
@json_option
def analyze_calibrate(store: Path, percentile: float, per: str, term_roles: tuple[str, ...], clusters: int,
                      cluster_column: str | None, selections: bool, scorer_name: str, json_: bool) -> None:
    """Calibrate the physics weights from a scored corpus (paper §4.5) and print them as a block for a spec.

    Each term's boundary is a percentile of it over the clips that passed the hard constraints; the weight is
    10/boundary for toxic terms and 1/boundary for the others. With --per window the distributions are over every
    window of the valid clips that the scorer scored (4 s every 1 s by default, so they overlap), where a bad stretch
    of a long clip is not diluted by the rest of it. Also writes, as selections, the sensitivity subsets
    (calib-<term>-best90: the best 90 % of the clips by each term alone) and the §4.4 slices (sphy-slice-00-10 ...
    90-100: S_phy deciles within clusters of similar motion), both per clip, so a tracker can be trained on each."""
    from limmt.errors import LimmtError
    from limmt.formats.corpus import Corpus
    from limmt.stages.score.calibrate import calibrate_store
    from limmt.stages.score.physics import PhysicsScorer
    from limmt.stages.score.scorer import scorer_roles, stored_scorer

    registry = get_registry()
    column_roles = scorer_roles(registry, scorer_name)
    corpus = Corpus.open(store, writable=selections)
    scorer = None
    if per == "window":  # the windows and term settings the store was scored with
        scorer = stored_scorer(registry, corpus, scorer_name)
        if not isinstance(scorer, PhysicsScorer):
            raise LimmtError(f"--per window replays clips with a physics scorer; the {scorer_name!r} scorer has no "
                             f"windows")
    # Only --per window replays clips and reports them; the bar appears at the first report.
    with progress_bar("calibrate", "valid clips") as progress:
        done = calibrate_store(corpus, percentile=percentile, roles=dict(_term_role(r) for r in term_roles),
                               column_roles=column_roles, per=per, scorer=scorer,
                               on_clip=lambda replayed, total: progress.update(replayed, total, what="replaying"),
                               selections=selections, clusters=clusters, cluster_column=cluster_column)
    if json_:
        print_json(done.to_dict())
        return
    result, written = done.calibration, done.selections
    table = Table(title=f"penalty terms over {result.population()}", title_justify="left")
    for header in ("term", "unit", "role", "p50", "p90", "p95", "p99", "max", "boundary", "weight", "default"):
        table.add_column(header, justify="left" if header in ("term", "unit", "role") else "right")
    for term in result.terms.values():
        numbers = [term.percentiles["p50"], term.percentiles["p90"], term.percentiles["p95"],
                   term.percentiles["p99"], term.max, term.boundary, term.weight, term.default_weight]
        table.add_row(term.name, term.unit, term.role, *("-" if v is None else f"{v:.4g}" for v in numbers))
    print_table(table)
    click.echo(result.weights_block())
    if written:
        err.print(f"Wrote {counted(len(written), 'selection')}: " + ", ".join(f"{n} ({k})" for n, k in written.items()),
                  highlight=False)
