"""The report of a curated corpus (DESIGN "Report"): what Stages I-III found and chose, as one self-contained HTML
file (plots as embedded PNG drawn by matplotlib's Agg renderer; one inline script, for the per-clip table; nothing
fetched, no outside links) with a JSON summary of the numbers it shows beside it. Where it is asked to, it keeps its
figures beside it too, and a later report draws only those whose inputs changed (:mod:`limmt.report.cache`).

Sections, each replaced by a one-line note naming the command that produces its inputs when they are missing:

* overview: clips, frames, hours, frame rates and sources;
* kept and dropped: the scorer summary's counts (kept, dropped, and for physics invalid, below threshold and failed),
  and the drop reasons grouped by what decided them (the hard constraint, or the term with the largest loss of a
  clip below the threshold);
* Stage I: the score histogram (S_phy for physics) with the threshold, and each term's distribution in its unit;
* selections: every selection with its sampler, size and candidates;
* the embedding in 2-D, complexity against distance (each candidate's to the selection, each chosen clip's to the
  nearest other chosen clip), the ARS variance curve, the composition by source and label, and contact sheets of the
  most and least complex chosen clips at their motion's extremes, for the selections a sampler made
  (``limmt select``);
* exports: the export folders of a ``limmt apply`` run, with their format, selection and clips;
* every clip: a table of each clip's source, length, Stage I outcome, score, reason and terms, complexity and
  selections, sorted and filtered in the page (:mod:`limmt.report.clips`);
* the run: the stages of a ``limmt apply`` run record, with their status and time.

Each stage is read through its own contract (:mod:`limmt.report.gather`): Stage I through the scorer it is given
(``Scorer.roles`` and ``Scorer.summary``), Stage III through ``candidates_of`` and Stage III's complexity, the rest
through the corpus API and the run record. The sections live in :mod:`limmt.report.sections`,
:mod:`limmt.report.selections` and :mod:`limmt.report.clips`, the figures in :mod:`limmt.report.figures`, the HTML in
:mod:`limmt.report.markup`.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import limmt
from limmt.formats.corpus import Corpus
from limmt.jsonable import jsonable
from limmt.report import clips, markup, sections, selections
from limmt.report.cache import FigureCache
from limmt.report.figures import sweep_figure
from limmt.report.gather import Gathered, Skip
from limmt.stages.score.scorer import Scorer

SectionMaker = Callable[[Gathered, dict[str, Any]], str]
"""Builds one section's HTML from the gathered inputs, adding its numbers to the summary."""

SectionProgress = Callable[[int, int, str], None]
"""Called before each section with the sections made so far, the sections in all and the heading of the one begun,
and once at the end with both counts equal and the heading ""."""


def plan(scorer: Scorer) -> list[tuple[str, str, SectionMaker]]:
    """(key, heading, maker) of every section, in page order."""
    return [
        ("overview", "Overview", sections.overview),
        ("drops", "Kept and dropped", sections.drops),
        ("physics", f"Stage I: {scorer.name} scores", sections.stage_one),
        ("selections", "Selections", selections.selection_table),
        ("embedding", "The embedding in 2-D", selections.embedding),
        ("distance", "Complexity against distance to the selection", selections.distance),
        ("ars", "Adaptive Ratio Selection: explained variance", selections.ars),
        ("composition", "Composition", selections.composition),
        ("gallery", "Most and least complex chosen clips", selections.gallery),
        ("exports", "Exports", sections.exports),
        ("tracking", "Tracking", sections.tracking),
        ("clips", "Every clip", clips.clip_table),
        ("run", "Run stages", sections.run),
    ]


def build_sections(data: Gathered, summary: dict[str, Any],
                   on_progress: SectionProgress | None = None) -> list[markup.Section]:
    """Every section of the report, a section whose inputs are missing as its note (also in
    ``summary["skipped"]``), telling ``on_progress`` how far it got."""
    made = []
    skipped = summary.setdefault("skipped", {})
    sections_planned = plan(data.scorer)
    for key, heading, make in sections_planned:
        if on_progress is not None:
            on_progress(len(made), len(sections_planned), heading)
        try:
            body = make(data, summary)
        except Skip as skip:
            skipped[key] = str(skip)
            body = markup.note(str(skip))
        made.append((key, heading, body))
    if on_progress is not None:
        on_progress(len(made), len(made), "")
    return made


def build_report(corpus: Corpus, out: Path, *, scorer: Scorer, title: str | None = None,
                 lock: dict[str, Any] | None = None, on_progress: SectionProgress | None = None,
                 cache_figures: bool = False) -> dict[str, Any]:
    """Write the HTML report of ``corpus`` to ``out`` and its JSON summary to ``out.with_suffix(".json")``.

    Args:
        corpus: a store after some or all of Stages I-III.
        out: the HTML file to write (its folder is created).
        scorer: the scorer that scored the store, as it did (``stored_scorer(registry, corpus, name)``): the report
            reads its columns through ``scorer.roles`` and its counts, per-term rows and threshold from
            ``scorer.summary``. A role it does not declare (``valid``, ``score``, ``reason``) leaves those parts
            out, with a note.
        title: the page's heading; default ``limmt report: <store name>``.
        lock: the run record of ``limmt apply`` (``limmt.lock``), whose stages the report lists.
        on_progress: told before each section and at the end (see :data:`SectionProgress`).
        cache_figures: keep each figure's PNG in the folder ``out.with_suffix(".figures")`` (``report.figures/``
            beside ``report.html``) by the hash of its inputs (:mod:`limmt.report.cache`), and draw only the
            figures that are not there; the folder then holds this report's figures only.

    Returns:
        The summary: the numbers the page shows (counts, drop reasons, quantiles, selection sizes and composition,
        d_eff, ...), ready for JSON (a number that does not exist is None); ``skipped`` maps each section left out to
        its note.
    """
    out = Path(out)
    title = title or f"limmt report: {corpus.path.name}"
    summary: dict[str, Any] = {"skipped": {}}
    figures = FigureCache(out.with_suffix(".figures") if cache_figures else None)
    made = build_sections(Gathered(corpus, scorer, lock, figures), summary, on_progress)
    figures.prune()
    summary = jsonable({"title": title, "store": str(corpus.path), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                        "limmt_version": limmt.__version__, **summary})
    _write(out, markup.page(title, summary, made), summary)
    return summary


def build_sweep_report(runs: Sequence[tuple[str, dict[str, Any], dict[str, Any]]], out: Path, *,
                       title: str) -> dict[str, Any]:
    """The page of a sweep's tracking results: per run (its label, swept values and lock), the SR, MPJPE and MPKPE of
    each tracked selection, in a table, and plotted against the swept value when one numeric key was swept (e.g.
    SR and MPJPE against the data ratio). Writes ``out`` and its JSON beside it; returns the summary."""
    from limmt.stages.track import metrics

    rows: list[dict[str, Any]] = []
    series: dict[str, list[tuple[float, dict[str, Any]]]] = {}
    keys = sorted({key for _, values, _ in runs for key in values})
    for label, values, lock in runs:
        for step, record in lock.get("stages", {}).items():
            if record.get("stage") != "track" or record.get("status") != "done":
                continue
            result = json.loads((Path(lock["run_dir"]) / record["outputs"]["file"]).read_text())
            stats = metrics.over_seeds([metrics.Aggregate(**seed["aggregate"]) for seed in result["seeds"]])
            row = {"run": label, **values, "selection": step.removeprefix("track."), "tracker": result["tracker"],
                   **{name: dataclasses.asdict(stat) for name, stat in stats.items()}}
            rows.append(row)
            if len(keys) == 1 and isinstance(values[keys[0]], (int, float)):
                series.setdefault(row["selection"], []).append((values[keys[0]], stats))
    summary = jsonable({"title": title, "swept": keys, "rows": rows})
    figures = FigureCache(None).html(sweep_figure, series, keys[0], alt=f"SR and MPJPE against {keys[0]}") \
        if series else ""
    table = markup.table(
        ["run", *keys, "selection", "tracker", *metrics.COLUMNS],
        [[row["run"], *(row.get(key) for key in keys), row["selection"], row["tracker"],
          metrics.Stat(**row["success_rate"]).format(3), metrics.Stat(**row["mpjpe_success"]).format(3),
          metrics.Stat(**row["mpkpe_global_success"]).format(2)] for row in rows],
        "l" * (len(keys) + 3) + "rrr") if rows else markup.note("No run of the sweep has tracking results yet.")
    meta = {"store": f"{len(runs)} runs", "limmt_version": limmt.__version__,
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    _write(Path(out), markup.page(title, meta, [("tracking", "Tracking across the sweep", figures + table)]), summary)
    return summary


def _write(out: Path, page: str, summary: dict[str, Any]) -> None:
    """The page at ``out`` and its summary beside it (``.json``)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page, encoding="utf-8")
    out.with_suffix(".json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
