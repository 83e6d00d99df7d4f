"""The sections of the report about Stage III: the selections, the embedding in 2-D, complexity against distance to
each selection, the ARS curve, the composition and the contact sheets of the most and least complex chosen clips.

The candidates are rebuilt as each selection's sampler saw them, through ``candidates_of`` with the scorer's
``roles`` (see :class:`~limmt.report.gather.Gathered`); complexity is Stage III's, read or computed without writing.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from limmt.errors import LimmtError
from limmt.report import markup
from limmt.report.figures import (
    Shown,
    ars_figure,
    composition_figure,
    contact_sheets,
    distance_figure,
    embedding_figure,
)
from limmt.report.gather import Chosen, Gathered, Skip, View, by_sampler
from limmt.report.numbers import ars_numbers, count_share, nearest_distance, principal_plane, quantiles, sample


def chosen_of(data: Gathered, summary: dict[str, Any]) -> list[Chosen]:
    """The sampler-made selections, their entries put in the summary (the sections fill them in)."""
    chosen = data.chosen
    summary["selections"] = [item.entry for item in chosen]
    return chosen


def _chosen_or_note(data: Gathered, summary: dict[str, Any]) -> list[Chosen]:
    """The sampler-made selections; missing scores or embeddings are the first thing to report."""
    _ = data.views
    return chosen_of(data, summary)


def _sized(entry: dict[str, Any]) -> str:
    """How a selection's size was decided: ARS, a ratio or a count."""
    if entry["ars"]:
        return "auto: d_eff {d_eff}/{dimension}, r* = {ratio:.3f}".format(**entry["ars"])
    if isinstance(entry["ratio"], float):
        return f"ratio {entry['ratio']:g}"
    return f"count {entry['count']}"


def selection_table(data: Gathered, summary: dict[str, Any]) -> str:
    """Every selection: its sampler, how it was sized, its candidates and size, whether its inputs changed since;
    selections made by other producers (e.g. ``limmt analyze calibrate``) are listed by size."""
    selections = data.corpus.selections()
    if not selections:
        raise Skip(f"No selections: run `limmt select {data.corpus.path}`.")
    body = ""
    if any(map(by_sampler, selections)):
        rows = []
        for item in chosen_of(data, summary):
            entry = item.entry
            notes = []
            if entry["stale_inputs"]:
                notes.append(f"inputs changed since: {', '.join(entry['stale_inputs'])}")
            if entry["outside_candidates"]:
                notes.append(f"{entry['outside_candidates']} chosen clips are no longer candidates")
            rows.append([markup.swatch(item.colour) + markup.escape(item.name), entry["sampler"],
                         entry["embedding"], item.view.among, _sized(entry), entry["candidates"], entry["size"],
                         f"{entry['size'] / max(entry['candidates'], 1):.1%}",
                         "; ".join(notes) + (" (re-run `limmt select`)" if notes else "")])
        body += markup.table(["selection", "sampler", "embedding", "among", "size from", "candidates", "chosen",
                              "share", "notes"], rows, "lllllrrrl", raw_first=True)
    others = [info for info in selections if not by_sampler(info)]
    if others:
        summary["other_selections"] = [{"name": info.name, "size": info.size, "producer": info.producer.get("name")}
                                       for info in others]
        body += "<p>Selections made by other producers (shown in the table only):</p>" + markup.table(
            ["selection", "producer", "clips"], [[i.name, i.producer.get("name", ""), i.size] for i in others], "llr")
    return body


def embedding(data: Gathered, summary: dict[str, Any]) -> str:
    """The candidates' embedding projected on its first two principal components (of the embedding as the sampler
    saw it, standardised when it was), one panel per selection with its chosen clips marked."""
    views = data.views
    try:
        chosen = chosen_of(data, summary)
    except Skip:
        chosen = []
    body = ""
    for view in views:
        mine = [item for item in chosen if item.view is view]
        assert view.candidates.embeddings is not None
        coords = principal_plane(view.candidates.embeddings)
        background = sample(len(coords))
        figure = data.figures.html(embedding_figure, view, coords, mine, background, alt=f"{view.label} in 2-D")
        body += (f"<h3>{markup.escape(view.label)}</h3>" + figure
                 + markup.caption(f"{view.candidates.clips.size:,} candidates (grey"
                                  + (f", {len(background):,} of them drawn" if len(background) < len(coords) else "")
                                  + ")" + (", the chosen clips in colour." if mine else
                                           "; no selection was made from them yet.")))
    if not chosen:
        body += markup.note(f"No selections made by a sampler: run `limmt select {data.corpus.path}`.")
    return body


def distance(data: Gathered, summary: dict[str, Any]) -> str:
    """Complexity against Euclidean distance (in the embedding as the sampler saw it), one panel per selection: each
    candidate not chosen at its distance to the nearest chosen clip (how well the selection covers it: a selection
    that covers the candidates leaves none far away), each chosen clip at its distance to the nearest other chosen
    clip (how far apart the selection spreads; its distance to the selection is 0 by construction). With a WFPS
    selection whose chosen clips are less complex in the median than its candidates, a note says why."""
    chosen = _chosen_or_note(data, summary)
    stage = data.stage_one
    key = stage.score_key
    nearest, spacing = [], []
    for item in chosen:
        candidates = item.view.candidates
        assert candidates.embeddings is not None and candidates.complexity is not None
        picked = candidates.embeddings[item.positions]
        distances = nearest_distance(candidates.embeddings, picked)
        nearest.append(distances)
        spacing.append(nearest_distance(picked, picked, among_themselves=True))
        others = np.setdiff1d(np.arange(candidates.clips.size), item.positions)
        item.entry["distance"] = quantiles(distances[others])
        item.entry["spacing"] = quantiles(spacing[-1])
        item.entry["complexity"] = {"chosen": quantiles(candidates.complexity[item.positions]),
                                    "candidates": quantiles(candidates.complexity)}
        if key is not None and candidates.score is not None:
            item.entry[key] = {"chosen": quantiles(candidates.score[item.positions]),
                               "candidates": quantiles(candidates.score)}
    rows = [[markup.swatch(item.colour) + markup.escape(item.name), item.entry["distance"]["p50"],
             item.entry["distance"]["p90"], item.entry["distance"]["max"], item.entry["spacing"]["p50"],
             item.entry["complexity"]["chosen"]["p50"],
             item.entry["complexity"]["candidates"]["p50"],
             *([item.entry[key]["chosen"]["p50"], item.entry[key]["candidates"]["p50"]] if key else [])]
            for item in chosen]
    label = stage.score_label
    headers = ["selection", "distance p50 (not chosen)", "p90", "max", "spacing p50 (chosen)",
               "complexity p50 chosen", "complexity p50 candidates",
               *([f"{label} p50 chosen", f"{label} p50 candidates"] if key else [])]
    figure = data.figures.html(distance_figure, chosen, nearest, spacing,
                               alt="complexity against distance: coverage and spacing of each selection")
    return (figure
            + markup.caption("A chosen clip's distance to its selection is 0 by construction, so each chosen clip "
                             "(in colour) is drawn at its distance to the nearest other chosen clip: how far apart "
                             "the selection spreads. Each candidate not chosen (grey) is drawn at its distance to "
                             "the nearest chosen clip: how well the selection covers it. Farthest point sampling "
                             "leaves every grey point left of every coloured one (no candidate is farther from the "
                             "selection than the chosen clips are from each other; WFPS at α < 1 nearly so), a "
                             "random selection leaves candidates far out. Distances are in each selection's "
                             "embedding as its sampler saw it (standardised over the candidates unless it said "
                             "otherwise); complexity is mean_t(‖q̇‖² + λ‖q̈‖²), Stage III's (scores/complexity).")
            + markup.table(headers, rows, "l" + "r" * (len(headers) - 1), raw_first=True) + _less_complex(chosen))


def _less_complex(chosen: list[Chosen]) -> str:
    """Why a weighted FPS selection may be less complex in the median than its candidates: a note naming those
    that are (nothing when none is)."""
    weighted = [item for item in chosen if item.entry.get("alpha") is not None
                and item.entry["complexity"]["chosen"]["p50"] < item.entry["complexity"]["candidates"]["p50"]]
    if not weighted:
        return ""
    named = ", ".join(f"{item.name} (α = {item.entry['alpha']:g})" for item in weighted)
    return markup.note(f"Chosen clips less complex in the median than their candidates: {named}. WFPS scores each "
                       f"candidate α·D̂ + (1 − α)·Ĉ, its distance to the selection and its complexity rank, both "
                       f"scaled to [0, 1]: with α near 1 (0.99 by default) complexity only breaks near-ties, so the "
                       f"selection spreads over the embedding like plain FPS, reaching its outskirts whatever their "
                       f"complexity, and only its first pick is sure to be the most complex candidate. Where the "
                       f"outskirts hold calm clips (standing, idling), the median falls below the candidates'; a "
                       f"lower α (`alpha: 0.9` in a spec, `--set alpha=0.9` on `limmt select`) favours complex clips "
                       f"at some cost in coverage.")


def ars(data: Gathered, summary: dict[str, Any]) -> str:
    """The cumulative share of the candidates' embedding variance explained by the first k principal components,
    with the variance line (95 %) and d_eff, the components it takes, from which ARS sizes a selection as
    r* = c·(d_eff/D)²."""
    views: list[View] = data.views
    numbers = [{"embedding": view.config.embedding, "pool": view.pool, "split": view.config.split,
                "standardize": view.config.standardize, "variance": view.config.ars_variance,
                **ars_numbers(view.ars), "explained": view.explained.tolist()} for view in views]
    summary["embeddings"] = numbers
    rows = [[f"embeddings/{n['embedding']}", view.among, n["n"], n["dimension"], n["d_eff"], n["edr"], n["ratio"],
             n["count"]] for n, view in zip(numbers, views, strict=True)]
    return (data.figures.html(ars_figure, views, alt="ARS explained variance curve")
            + markup.caption("Dotted: d_eff, the fewest components that explain the dashed share of the variance.")
            + markup.table(["embedding", "candidates", "n", "D", "d_eff", "EDR", "r*", "count"], rows, "llrrrrrr"))


def composition(data: Gathered, summary: dict[str, Any]) -> str:
    """Each grouping (source, and the behaviour and artifact labels when the store has them): the share of every
    value among all clips, among the candidates and in each selection, as bars and as a table."""
    chosen = _chosen_or_note(data, summary)
    # Labelled with a space, which no selection name has, so a selection called "kept" stays apart.
    pools = {item.view.among: item.view.candidates.clips for item in chosen}
    body = ""
    shown: list[Shown] = []
    for grouping, values in data.groupings.items():
        columns = {"all clips": np.arange(values.size), **pools, **{item.name: item.clips for item in chosen}}
        counts = {column: Counter(values[rows].tolist()) for column, rows in columns.items()}
        categories = sorted(counts["all clips"], key=lambda value: (-counts["all clips"][value], value))
        for item in chosen:
            pool = Counter(values[item.view.candidates.clips].tolist())
            item.entry[f"by_{grouping}"] = {value: {"chosen": counts[item.name].get(value, 0),
                                                    "candidates": pool.get(value, 0)} for value in categories}
        rows = [[value, *(count_share(counts[column].get(value, 0), len(columns[column])) for column in columns)]
                for value in categories]
        body += f"<h3>by {markup.escape(grouping)}</h3>" + markup.table([grouping, *columns], rows,
                                                                         "l" + "r" * len(columns))
        if len(categories) > 1:
            shown.append((grouping, categories, columns, counts))
    if shown:
        body = (data.figures.html(composition_figure, shown, chosen, alt="composition")
                + markup.caption("Share of each value among all clips, the candidates and each selection.") + body)
    return body


def gallery(data: Gathered, summary: dict[str, Any]) -> str:
    """Contact sheets (the frames at the motion's extremes: start, end, highest and lowest root, fastest, farthest
    from its median pose) of each selection's most and least complex chosen clip, with its complexity as its sampler
    computed it and (where the scorer has one) its score."""
    chosen = _chosen_or_note(data, summary)
    stage = data.stage_one
    key = stage.score_key
    picks = []
    for item in chosen:
        complexity = data.complexity(item.view.config.complexity_lambda)
        order = item.clips[np.argsort(complexity[item.clips], kind="stable")]
        for role, index in (("most complex", int(order[-1])), ("least complex", int(order[0]))):
            pick = {"clip": str(data.names[index]), "complexity": float(complexity[index])}
            if key is not None and stage.score is not None:
                pick[key] = float(stage.score[index])
            item.entry[role.replace(" ", "_")] = pick
            picks.append((item, role, index, pick))
    behaviour = data.label("behaviour")
    try:
        sheets = contact_sheets(data.corpus, sorted({index for *_, index, _ in picks}), data.figures)
    except LimmtError as error:  # no OpenGL backend on this machine; the picks are in the summary
        raise Skip(f"Contact sheets need offscreen rendering, which failed here: {error}") from None
    body = markup.caption("Each clip at its motion's extremes, each frame labelled with its time and what it is the "
                          "extreme of (start, end, the root's highest and lowest, the fastest joint motion, the pose "
                          "farthest from the clip's median; frames left over fill the longest gaps), the camera "
                          "following the robot up and down as well as along.")
    for item, role, index, pick in picks:
        label = f" ({behaviour[index]})" if behaviour is not None else ""
        score = f", {stage.score_label} {pick[key]:.1f}" if key in pick else ""
        body += (f"<figure><figcaption>{markup.swatch(item.colour)}<b>{markup.escape(item.name)}</b>, {role}: "
                 f"{markup.escape(data.names[index])}{markup.escape(label)}, complexity "
                 f"{pick['complexity']:.4g}{markup.escape(score)}</figcaption>"
                 f'<img src="{sheets[index]}" alt="{markup.escape(f"{item.name}: {role} clip")}"></figure>')
    return body
