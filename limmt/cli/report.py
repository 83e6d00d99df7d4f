"""``limmt report``: the HTML report of a run directory of ``limmt apply`` or of a corpus store."""

from __future__ import annotations

from pathlib import Path

import click

from limmt.cli.common import err, print_json, progress_bar, scorer_option
from limmt.plugins import get_registry


@click.command("report")
@click.argument("run", type=click.Path(path_type=Path))
@click.option("--out", "out_file", type=click.Path(path_type=Path, dir_okay=False),
              help="The HTML file to write; its JSON summary goes beside it [default: RUN/report.html for a run "
                   "directory, <store>.report.html beside a store].")
@scorer_option
@click.option("json_", "--json", is_flag=True, help="Print the summary on stdout as well.")
def report(run: Path, out_file: Path | None, scorer_name: str, json_: bool) -> None:
    """Write an HTML report of RUN, a run directory of `limmt apply` (it holds limmt.lock) or a corpus store: Stage I
    counts, drop reasons and score distributions, the embedding and each selection, with its JSON summary beside it
    and its figures in a folder beside it (report.figures/), from which the next report reuses those whose inputs
    did not change."""
    from limmt.formats.corpus import Corpus
    from limmt.pipeline.lock import locate_run
    from limmt.report.page import build_report
    from limmt.stages.score.scorer import stored_scorer

    store, lock, default_out = locate_run(run)
    out_file = out_file or default_out
    corpus = Corpus.open(store)
    # A store Stage I has not scored yet gets the scorer's defaults: the report shows the rest, noting what to run.
    scorer = stored_scorer(get_registry(), corpus, scorer_name, or_defaults=True)
    with progress_bar("report", "sections") as progress:
        summary = build_report(corpus, out_file, scorer=scorer, lock=lock, cache_figures=True,
                               on_progress=lambda done, total, heading: progress.update(done, total, what=heading))
    err.print(f"Wrote {out_file} (summary: {out_file.with_suffix('.json')})", highlight=False)
    if json_:
        print_json(summary)

