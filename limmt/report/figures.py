"""The report's figures, drawn by matplotlib's Agg renderer (no display): the score histogram, the per-term
distributions and the dropped clips' worst windows of Stage I, the embedding in 2-D, complexity against distance, the
ARS curve, the composition bars, the sweep's tracking curves, and the contact sheets of chosen clips (rendered
offscreen by :mod:`limmt.report.render`). Each returns a matplotlib figure (a contact sheet its PNG), for the sections
to draw through :class:`limmt.report.cache.FigureCache`, which makes it a PNG only when its inputs changed."""

from __future__ import annotations

import math
import tempfile
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.report.cache import FigureCache, data_url
from limmt.report.gather import COLOURS, FULL_SCORE, Chosen, StageOne, View
from limmt.report.numbers import sample, spans_decades

GREY = "#b8b8b8"
RED = "#d62728"
SHEET = {"frames": 6, "columns": 3, "width": 220, "height": 260}
"""Contact-sheet settings: six frames in two rows of three (the page shows them at full size), portrait panels a
standing robot fills, few enough that the report renders in a few seconds."""
SHEET_DISTANCE = 2.5
"""m: the contact sheets' follow camera, closer than a video's 3 m (the robot fills about 60 % of a panel's height,
with room above its head for the label); it rises and falls with the root, so that a jump's apex stays in the
picture."""
SCORE_SPAN = 3.0
"""With a threshold, the score histogram spans this many times ``top - threshold`` below it; lower scores pile up at
its left edge (the physics scorer's hard-constraint failures reach -100 and below, and would squeeze the interesting
range into one bin)."""
_OUTCOMES = {"kept": "#2ca02c", "below threshold": "#ff7f0e", "invalid or failed": RED, "dropped": "#ff7f0e"}


def new_figure(width: float, height: float) -> tuple[Figure, Axes]:
    figure = Figure(figsize=(width, height), layout="constrained")
    return figure, figure.subplots()


def _grid(panels: int, width: float, row_height: float, single_height: float, **share: bool) -> list[Axes]:
    """Up to three panels a row; the axes, flat (those past ``panels`` hidden)."""
    columns = min(max(panels, 1), 3)
    rows = math.ceil(max(panels, 1) / columns)
    figure = Figure(figsize=(width, row_height * rows if columns > 1 else single_height), layout="constrained")
    axes = list(figure.subplots(rows, columns, squeeze=False, **share).ravel())
    for ax in axes[max(panels, 1):]:
        ax.set_visible(False)
    return axes


# --------------------------------------------------------------------------------------------------- Stage I


def score_span(stage: StageOne) -> tuple[float, float]:
    """(floor, top) of the score histogram: up to ``FULL_SCORE`` for a scorer that weighs terms (when no score
    passes it), and down to ``SCORE_SPAN`` times the headroom below the threshold; the data's range otherwise."""
    assert stage.score is not None
    finite = stage.score[np.isfinite(stage.score)]
    lowest, highest = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    weighted = any(term.weight is not None for term in stage.terms)
    top = FULL_SCORE if weighted and highest <= FULL_SCORE else highest
    threshold = stage.threshold
    if threshold is None or threshold >= top:
        floor = lowest
    else:
        floor = min(threshold - 1.0, max(math.floor(lowest), threshold - SCORE_SPAN * (top - threshold)))
    return float(floor), float(top if top > floor else floor + 1.0)


def score_figure(stage: StageOne) -> Figure:
    """The score histogram (log count), stacked by outcome, with the threshold line where there is one."""
    assert stage.score is not None
    floor, top = score_span(stage)
    shown = np.isfinite(stage.score)
    values = np.clip(stage.score, floor, top)
    outcomes = stage.outcomes()
    if stage.valid is not None:
        groups = [("kept", outcomes == "kept"), ("below threshold", outcomes == "below threshold"),
                  ("invalid or failed", np.isin(outcomes, ["invalid", "failed", "dropped"]))]
    else:
        groups = [("kept", stage.keep), ("dropped", ~stage.keep)]
    figure, ax = new_figure(10, 3.4)
    span = top - floor
    bins = np.linspace(floor, top, round(span) + 1 if 10 <= span <= 200 else 51)
    ax.hist([values[mask & shown] for _, mask in groups], bins=bins, stacked=True, log=True,
            color=[_OUTCOMES[label] for label, _ in groups],
            label=[f"{label} ({int((mask & shown).sum()):,})" for label, mask in groups])
    if stage.threshold is not None:
        ax.axvline(stage.threshold, color="black", linestyle="--", linewidth=1, label=f"threshold {stage.threshold:g}")
    ax.set_xlabel(f"{stage.score_label} (below {floor:g} shown at {floor:g})")
    ax.set_ylabel("clips")
    ax.set_xlim(floor, top)
    ax.legend(loc="upper left", frameon=False)
    return figure


def terms_figure(stage: StageOne) -> Figure:
    """Each term of the summary that names a column: its distribution over the scored clips."""
    terms = [term for term in stage.terms if term.values is not None]
    columns = 3
    rows = max(1, math.ceil(len(terms) / columns))
    figure = Figure(figsize=(10, 2.6 * rows), layout="constrained")
    axes = figure.subplots(rows, columns, squeeze=False).ravel()
    for ax, term in zip(axes, terms):
        assert term.values is not None
        scored = np.isfinite(term.values)  # a clip whose scoring failed has NaN
        term_histogram(ax, f"{term.name} ({term.unit})" if term.unit else term.name, term.values[scored],
                       stage.keep[scored], term.drops_alone_at(stage.threshold), stage.hard_limits.get(term.name))
    for ax in axes[len(terms):]:
        ax.set_visible(False)
    legend = {}
    for ax in axes:
        handles, labels = ax.get_legend_handles_labels()
        legend.update(zip(labels, handles, strict=True))
    if legend:
        figure.legend(list(legend.values()), list(legend), loc="outside upper center", ncols=len(legend),
                      frameon=False, fontsize=9)
    return figure


def term_histogram(ax: Axes, title: str, values: np.ndarray, kept: np.ndarray, alone: float | None,
                   hard: float | None) -> None:
    """One term's distribution, kept and dropped clips stacked, on log-spaced bins of its positive values when they
    span decades (the share of zeros under the axis), with the value that alone drops a clip and the
    hard-constraint limit when the term has one."""
    ax.set_title(title, fontsize=10)
    positive = values > 0
    if not positive.any():
        ax.text(0.5, 0.5, f"0 for all {values.size:,} clips", ha="center", va="center", transform=ax.transAxes)
        ax.set_yticks([])
        return
    notes = []
    if spans_decades(values[positive]):
        bins = np.geomspace(values[positive].min(), values[positive].max(), 31)
        shown = positive
        ax.set_xscale("log")
        if not positive.all():
            notes.append(f"{(~positive).mean():.0%} at 0, not shown")
    else:
        bins = np.linspace(0.0, values.max(), 31)
        shown = np.ones(values.size, dtype=bool)
    ax.hist([values[shown & kept], values[shown & ~kept]], bins=bins, stacked=True, color=["#1f77b4", "#ff7f0e"],
            label=["kept", "dropped"])
    for value, label, style, colour in ((alone, "alone drops a clip", "--", "black"),
                                        (hard, "hard constraint", ":", "#d62728")):
        if value is None:
            continue
        if bins[0] <= value <= bins[-1]:
            ax.axvline(value, color=colour, linestyle=style, linewidth=1.2, label=label)
        else:
            notes.append(f"{label} at {value:.3g}")
    ax.set_xlabel("; ".join(notes), fontsize=8, color="#555")
    ax.set_ylabel("clips")


def worst_window_figure(clips: Sequence[str], duration: np.ndarray, start: np.ndarray, end: np.ndarray,
                        window_score: np.ndarray, label: str, window_s: float) -> Figure:
    """One horizontal bar per clip, top to bottom in the order given: its (n,) ``duration`` (s) in grey, with its
    worst window, ``start`` to ``end`` (s, (n,) each), in red and labelled with its (n,) ``window_score`` (the score
    ``label`` names)."""
    figure, ax = new_figure(10, 0.9 + 0.26 * len(clips))
    y = np.arange(len(clips))
    ax.barh(y, duration, height=0.7, color=GREY, label="clip")
    ax.barh(y, end - start, left=start, height=0.7, color=RED, label=f"worst {window_s:g} s window")
    for row, (right, value) in enumerate(zip(duration.tolist(), window_score.tolist(), strict=True)):
        ax.text(right, row, f"  {label} {value:.1f}", va="center", fontsize=7)
    ax.set_yticks(y, list(clips), fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(0, float(duration.max()) * 1.15)  # room for the labels right of the longest bar
    ax.set_xlabel("s")
    figure.legend(loc="outside upper center", ncols=2, frameon=False, fontsize=8)  # clear of the bars and labels
    return figure


# --------------------------------------------------------------------------------------------------- Stage III


def embedding_figure(view: View, coords: np.ndarray, mine: Sequence[Chosen], background: np.ndarray) -> Figure:
    """The candidates on their principal plane (``coords``; the ``background`` sample of them in grey), one panel
    per selection of ``mine`` with its chosen clips in its colour."""
    share = np.diff(np.concatenate([[0.0], view.explained[:2]]))
    axes = _grid(len(mine), 10, 3.4, 5.0, sharex=True, sharey=True)
    for number, ax in enumerate(axes[: max(1, len(mine))]):
        ax.scatter(*coords[background].T, s=6, color=GREY, linewidths=0, label="candidates", rasterized=True)
        if mine:
            item = mine[number]
            ax.scatter(*coords[item.positions].T, s=22, color=item.colour, edgecolors="black", linewidths=0.4,
                       label=f"{item.name} ({item.clips.size:,})")
            ax.set_title(item.name, fontsize=10)
        ax.set_xlabel(f"PC 1 ({share[0]:.0%} of variance)")
        ax.set_ylabel(f"PC 2 ({share[1]:.0%})" if share.size > 1 else "PC 2")
        ax.legend(loc="best", frameon=False, fontsize=8)
    return axes[0].figure


def distance_figure(chosen: Sequence[Chosen], nearest: Sequence[np.ndarray], spacing: Sequence[np.ndarray]) -> Figure:
    """Per selection, complexity against distance: each candidate not chosen at its (n,) ``nearest`` distance to the
    selection (grey), each chosen clip at its (k,) ``spacing``, the distance to the nearest other chosen clip (in the
    selection's colour), since its distance to the selection is 0."""
    axes = _grid(len(chosen), 10, 3.3, 4.5, sharey=True)
    for ax, item, distance, apart in zip(axes, chosen, nearest, spacing):
        candidates = item.view.candidates
        assert candidates.complexity is not None
        others = np.setdiff1d(np.arange(candidates.clips.size), item.positions)
        drawn = others[sample(others.size)]
        ax.scatter(distance[drawn], candidates.complexity[drawn], s=6, color=GREY, linewidths=0,
                   label="not chosen: to the nearest chosen clip", rasterized=True)
        spaced = np.isfinite(apart)  # a lone chosen clip has no other
        ax.scatter(apart[spaced], candidates.complexity[item.positions][spaced], s=22, color=item.colour,
                   edgecolors="black", linewidths=0.4,
                   label=f"chosen ({item.positions.size:,}): to the nearest other chosen clip")
        if spans_decades(candidates.complexity):
            ax.set_yscale("log")
        ax.set_title(item.name, fontsize=10)
        ax.set_xlabel("distance")
        ax.legend(loc="best", frameon=False, fontsize=8)
    axes[0].set_ylabel("complexity (rad²/s²)")
    return axes[0].figure


def ars_figure(views: Sequence[View]) -> Figure:
    """The cumulative explained variance of each view's embedding, with d_eff and the variance line."""
    figure, ax = new_figure(10, 3.8)
    for number, view in enumerate(views):
        colour = COLOURS[number % len(COLOURS)]
        k = np.arange(1, view.explained.size + 1)
        ax.plot(k, view.explained, marker="o", markersize=4, color=colour,
                label=f"{view.label}: d_eff {view.ars.d_eff} of {view.ars.dimension}, r* = {view.ars.ratio:.3f}")
        ax.axvline(view.ars.d_eff, color=colour, linestyle=":", linewidth=1.2)
    for variance in sorted({view.config.ars_variance for view in views}):
        ax.axhline(variance, color="black", linestyle="--", linewidth=1, label=f"{variance:.0%} of the variance")
    ax.set_xlabel("principal components")
    ax.set_ylabel("cumulative explained variance")
    ax.set_ylim(0, 1.02)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.legend(loc="lower right", frameon=False, fontsize=8)
    return figure


Shown = tuple[str, list[Any], dict[str, np.ndarray], dict[str, Counter]]
"""(grouping, its values in order, clips of each column, counts of each column) of one composition panel."""


def composition_figure(shown: Sequence[Shown], chosen: Sequence[Chosen]) -> Figure:
    """Bars of each value's share among all clips, the candidates and each selection, a panel per grouping."""
    tallest = max(len(categories) for _, categories, _, _ in shown)
    figure = Figure(figsize=(10, 1.0 + 0.32 * tallest * (1 + len(chosen) / 3)), layout="constrained")
    axes = figure.subplots(1, len(shown), squeeze=False).ravel()
    colours = {"all clips": "#d0d0d0", "kept clips": "#808080", "valid clips": "#a0a0a0",
               **{item.name: item.colour for item in chosen}}
    for ax, (grouping, categories, columns, counts) in zip(axes, shown):
        height = 0.8 / len(columns)
        y = np.arange(len(categories))
        for number, (column, rows) in enumerate(columns.items()):
            shares = [counts[column].get(value, 0) / max(len(rows), 1) for value in categories]
            ax.barh(y + (number - (len(columns) - 1) / 2) * height, shares, height=height,
                    color=colours.get(column, "#909090"), label=column)
        ax.set_yticks(y, categories)
        ax.invert_yaxis()
        ax.set_title(f"by {grouping}", fontsize=10)
        ax.set_xlabel("share")
        ax.xaxis.set_major_formatter(lambda value, _: f"{value:.0%}")
    axes[-1].legend(loc="lower right", frameon=False, fontsize=8)
    return figure


def contact_sheets(corpus: Corpus, indices: Sequence[int], cache: FigureCache) -> dict[int, str]:
    """A contact sheet of each clip as a PNG data URL (the frames at the motion's extremes, see
    ``render.extreme_frames``); each clip rendered once, however many selections show it (WFPS anchors every selection
    at the most complex candidate), and not at all where ``cache`` holds its sheet. Raises a ``LimmtError`` where a
    sheet must be rendered and no OpenGL backend renders."""
    return {index: data_url(cache.png(contact_sheet, clip, corpus.robot_name, SHEET, SHEET_DISTANCE))
            for index, clip in zip(indices, corpus.iter_clips(indices), strict=True)}


def contact_sheet(clip: Clip, robot: str, sheet: dict[str, int], distance: float) -> bytes:
    """The PNG of one clip's contact sheet, laid out as ``sheet`` says, the camera ``distance`` m away."""
    from limmt.report import render  # imports MuJoCo's OpenGL backend: a RenderError where there is none

    with tempfile.TemporaryDirectory(prefix="limmt-report-") as folder:
        path = Path(folder) / "sheet.png"
        render.contact_sheet(clip, path, robot=robot, camera=render.Follow(distance, vertical=True), extremes=True,
                             **sheet)
        return path.read_bytes()


# --------------------------------------------------------------------------------------------------- sweeps


def sweep_figure(series: dict[str, list[tuple[float, dict[str, Any]]]], key: str) -> Figure:
    """SR and MPJPE (mean ± std over seeds) of each tracked selection against the swept value ``key``."""
    figure = Figure(figsize=(10, 3.6), layout="constrained")
    axes = figure.subplots(1, 2)
    for number, (selection, points) in enumerate(sorted(series.items())):
        points = sorted(points, key=lambda point: point[0])
        x = [point[0] for point in points]
        for ax, name, label in ((axes[0], "success_rate", "SR"), (axes[1], "mpjpe_success", "MPJPE (rad)")):
            mean = [point[1][name].mean for point in points]
            spread = [point[1][name].std or 0.0 for point in points]
            ax.errorbar(x, mean, yerr=spread, marker="o", capsize=3, color=COLOURS[number % len(COLOURS)],
                        label=selection)
            ax.set_xlabel(key)
            ax.set_ylabel(label)
            if all(value > 0 for value in x) and max(x) / min(x) > 20:
                ax.set_xscale("log")
    axes[0].legend(fontsize=8)
    return figure
