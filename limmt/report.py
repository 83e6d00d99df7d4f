"""The report of a curated corpus (DESIGN "Report"): what Stages I-III found and chose, as one self-contained HTML
file (plots as embedded PNG drawn by matplotlib's Agg renderer; no scripts, no outside links) with a JSON summary of
the numbers it shows beside it.

Sections, each replaced by a one-line note naming the command that produces its inputs when they are missing:

* overview: clips, frames, hours, frame rates and sources;
* kept and dropped: kept, dropped and invalid counts, and the drop reasons grouped by what decided them (the hard
  constraint, or the term with the largest loss of a clip below the threshold);
* Stage I: the S_phy histogram with the threshold, and each penalty term's distribution in its unit;
* selections: every selection with its sampler, size and candidates;
* the embedding in 2-D, complexity against the distance to the selection, the ARS variance curve, the composition
  by source and label, and contact sheets of the most and least complex chosen clips, for the selections a sampler
  made (``limmt select``);
* the run: the stages of a ``limmt apply`` run record, with their status and time.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import json
import math
import re
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

import limmt
from limmt.ars import AdaptiveRatio, adaptive_ratio, explained_variance
from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus, SelectionInfo
from limmt.jsonable import jsonable
from limmt.pipeline import LOCK_NAME
from limmt.plugins.builtin.physics import COLUMN_PREFIX, FAILED, registered_terms
from limmt.sampler import COMPLEXITY, KEEP, S_PHY, VALID, Candidates, SamplerConfig, candidates_of

REASON = COLUMN_PREFIX + "reason"
LABELS = ("behaviour", "artifact")
"""The ``labels/<name>`` columns whose composition the report shows, when the store has them."""
SHEET = {"frames": 4, "columns": 4, "width": 200, "height": 150}
"""Contact-sheet settings: small, so that the report renders in a few seconds."""
MAX_POINTS = 20_000
"""Scatter plots draw at most this many candidates (a seeded sample), so a million-clip corpus plots quickly."""
_DISTANCE_BLOCK = 1 << 22
"""Entries of one (candidates, chosen) block of squared distances: bounds the memory of the nearest-distance pass."""
_SPHY_SPAN = 3.0
"""The S_phy histogram spans this many times ``100 - threshold`` below the threshold; lower scores pile up at its
left edge (hard-constraint failures reach -100 and below, and would squeeze the interesting range into one bin)."""
_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
_GREY = "#b8b8b8"


class _Skip(Exception):
    """A section's inputs are missing; the message says which command produces them."""


@dataclass(frozen=True)
class _Physics:
    """Stage I's columns, for every clip."""

    threshold: float
    velocity_margin: float
    s_phy: np.ndarray
    keep: np.ndarray
    valid: np.ndarray
    failed: np.ndarray
    reason: list[str]
    complexity: np.ndarray
    terms: list[tuple[str, str, float, np.ndarray]]
    """(name, unit, weight, values) of each penalty term."""


@dataclass(frozen=True)
class _View:
    """The candidates one or more selections were chosen from, as their sampler saw them, with ARS over them."""

    config: SamplerConfig
    candidates: Candidates
    ars: AdaptiveRatio
    explained: np.ndarray
    """Cumulative explained variance of the first 1, 2, ... principal components."""

    @property
    def label(self) -> str:
        return f"embeddings/{self.config.embedding} over the {_pool(self.config)} clips"


@dataclass(frozen=True)
class _Chosen:
    """A selection a sampler made, with its place among its candidates."""

    name: str
    colour: str
    view: _View
    clips: np.ndarray
    positions: np.ndarray
    """Positions of the chosen clips among the view's candidates (those still candidates)."""
    entry: dict[str, Any]
    """Its part of the summary, filled in by the sections."""


def build_report(corpus: Corpus, out: Path, *, title: str | None = None,
                 lock: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write the HTML report of ``corpus`` to ``out`` and its JSON summary to ``out.with_suffix(".json")``.

    Args:
        corpus: a store after some or all of Stages I-III.
        out: the HTML file to write (its folder is created).
        title: the page's heading; default ``limmt report: <store name>``.
        lock: the run record of ``limmt apply`` (``limmt.lock``), whose stages the report lists.

    Returns:
        The summary: the numbers the page shows (counts, drop reasons, quantiles, selection sizes and composition,
        d_eff, ...), ready for JSON (a number that does not exist is None); ``skipped`` maps each section left out to
        its note.
    """
    out = Path(out)
    title = title or f"limmt report: {corpus.path.name}"
    report = _Report(corpus, lock)
    sections = report.sections()
    summary = jsonable({"title": title, "store": str(corpus.path), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                         "limmt_version": limmt.__version__, **report.summary})
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(_page(title, summary, sections), encoding="utf-8")
    out.with_suffix(".json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return summary


def build_sweep_report(runs: Sequence[tuple[str, dict[str, Any], dict[str, Any]]], out: Path, *,
                       title: str) -> dict[str, Any]:
    """The page of a sweep's tracking results: per run (its label, swept values and lock), the SR, MPJPE and MPKPE of
    each tracked selection, in a table, and plotted against the swept value when one numeric key was swept (e.g.
    SR and MPJPE against the data ratio). Writes ``out`` and its JSON beside it; returns the summary."""
    from limmt import metrics

    rows, series = [], {}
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
    figures = ""
    if series:
        figure = Figure(figsize=(10, 3.6), layout="constrained")
        axes = figure.subplots(1, 2)
        for number, (selection, points) in enumerate(sorted(series.items())):
            points.sort(key=lambda point: point[0])
            x = [point[0] for point in points]
            for ax, name, label in ((axes[0], "success_rate", "SR"), (axes[1], "mpjpe_success", "MPJPE (rad)")):
                mean = [point[1][name].mean for point in points]
                spread = [point[1][name].std or 0.0 for point in points]
                ax.errorbar(x, mean, yerr=spread, marker="o", capsize=3, color=_COLOURS[number % len(_COLOURS)],
                            label=selection)
                ax.set_xlabel(keys[0])
                ax.set_ylabel(label)
                if all(value > 0 for value in x) and max(x) / min(x) > 20:
                    ax.set_xscale("log")
        axes[0].legend(fontsize=8)
        figures = _figure_html(figure, f"SR and MPJPE against {keys[0]}")
    table = _table(["run", *keys, "selection", "tracker", *metrics.COLUMNS],
                   [[row["run"], *(row.get(key) for key in keys), row["selection"], row["tracker"],
                     metrics.Stat(**row["success_rate"]).format(3), metrics.Stat(**row["mpjpe_success"]).format(3),
                     metrics.Stat(**row["mpkpe_global_success"]).format(2)] for row in rows],
                   "l" * (len(keys) + 3) + "rrr") if rows else _note("No run of the sweep has tracking results yet.")
    meta = {"store": f"{len(runs)} runs", "limmt_version": limmt.__version__,
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(_page(title, meta, [("tracking", "Tracking across the sweep", figures + table)]), encoding="utf-8")
    out.with_suffix(".json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return summary


def locate_run(run: Path) -> tuple[Path, dict[str, Any] | None, Path]:
    """What ``limmt report RUN`` reads: ``(store, lock, default out)`` for a run directory of ``limmt apply``
    (holding ``limmt.lock``) or for a corpus store (no lock; the report goes beside it as ``<store>.report.html``)."""
    run = Path(run)
    lock_file = run / LOCK_NAME
    if lock_file.is_file():
        try:
            lock = json.loads(lock_file.read_text(encoding="utf-8"))
            store = Path(lock["store"])
        except (ValueError, KeyError, TypeError) as error:
            raise LimmtError(f"{lock_file}: not a limmt run record (JSON with a 'store' key): {error}") from None
        # apply records the store relative to where it ran; from elsewhere, try it relative to the run directory.
        if not store.is_absolute() and not store.exists() and (run / store).exists():
            store = run / store
        return store, lock, run / "report.html"
    if (run / "zarr.json").is_file():
        return run, None, run.with_name(run.name + ".report.html")
    if not run.exists():
        raise LimmtError(f"{run}: no such run directory or corpus store")
    raise LimmtError(f"{run} is neither a run directory of `limmt apply` (it holds no {LOCK_NAME}) nor a corpus store "
                     f"(no zarr.json)")


# --------------------------------------------------------------------------------------------------- the sections


class _Report:
    """Builds the sections of one report and the summary they show."""

    def __init__(self, corpus: Corpus, lock: dict[str, Any] | None) -> None:
        self.corpus = corpus
        self.lock = lock
        self.columns = {info.path: info for info in corpus.columns()}
        self.names = corpus.clip_column("name")
        self.summary: dict[str, Any] = {"skipped": {}}

    def sections(self) -> list[tuple[str, str, str]]:
        """(key, heading, HTML) of every section, in page order; a section whose inputs are missing is its note."""
        plan: list[tuple[str, str, Callable[[], str]]] = [
            ("overview", "Overview", self.overview),
            ("drops", "Kept and dropped", self.drops),
            ("physics", "Stage I: physics scores", self.physics_plots),
            ("selections", "Selections", self.selection_table),
            ("embedding", "The embedding in 2-D", self.embedding),
            ("distance", "Complexity against distance to the selection", self.distance),
            ("ars", "Adaptive Ratio Selection: explained variance", self.ars),
            ("composition", "Composition", self.composition),
            ("gallery", "Most and least complex chosen clips", self.gallery),
            ("tracking", "Tracking", self.tracking),
            ("run", "Run stages", self.run),
        ]
        made = []
        for key, heading, make in plan:
            try:
                body = make()
            except _Skip as skip:
                self.summary["skipped"][key] = str(skip)
                body = _note(str(skip))
            made.append((key, heading, body))
        return made

    # ------------------------------------------------------------------------------------------ inputs

    @cached_property
    def physics(self) -> _Physics:
        required = (S_PHY, KEEP, VALID, REASON, COMPLEXITY)
        if any(path not in self.columns for path in required):
            raise _Skip(f"No Stage I scores: run `limmt score {self.corpus.path}`.")
        config = self.columns[S_PHY].producer["config"]
        units = {name: term.unit for name, term in registered_terms().items()}
        terms = [(name, units.get(name, ""), float(settings["weight"]),
                  self.corpus.read_column(COLUMN_PREFIX + name).astype(np.float64))
                 for name, settings in config["terms"].items() if COLUMN_PREFIX + name in self.columns]
        reason = self.corpus.read_column(REASON).tolist()
        return _Physics(float(config["threshold"]), float(config["velocity_margin"]),
                        self.corpus.read_column(S_PHY).astype(np.float64),
                        self.corpus.read_column(KEEP).astype(bool), self.corpus.read_column(VALID).astype(bool),
                        np.array([text.startswith(FAILED) for text in reason], dtype=bool), reason,
                        self.corpus.read_column(COMPLEXITY).astype(np.float64), terms)

    @cached_property
    def chosen(self) -> list[_Chosen]:
        """The selections a sampler made (their producer config names an embedding), with their candidates."""
        self.physics  # without Stage I there are no candidates: say so first
        made = [info for info in self.corpus.selections() if _by_sampler(info)]
        if not made:
            raise _Skip(f"No selections made by a sampler: run `limmt select {self.corpus.path}`.")
        views: dict[str, _View] = {}
        chosen = []
        for number, info in enumerate(made):
            config = info.producer["config"]
            view_config = SamplerConfig(**{key: config[key] for key in
                                           ("embedding", "physics_filter", "standardize", "ars_c", "ars_variance")
                                           if key in config})
            key = view_config.model_dump_json()
            if key not in views:
                views[key] = self._view(view_config)
            view = views[key]
            clips = self.corpus.read_selection(info.name)
            inside = np.isin(clips, view.candidates.clips)
            stale = [path for path, digest in config.get("inputs", {}).items()
                     if path not in self.columns or self.columns[path].producer.get("config_hash") != digest]
            entry = {"name": info.name, "sampler": info.producer["name"], "size": int(clips.size),
                     "candidates": int(view.candidates.clips.size), "embedding": view_config.embedding,
                     "physics_filter": view_config.physics_filter, "ratio": config.get("ratio"),
                     "count": config.get("count"), "ars": _ars_numbers(view.ars) if config.get("ratio") == "auto"
                     else None, "stale_inputs": stale, "outside_candidates": int((~inside).sum())}
            chosen.append(_Chosen(info.name, _COLOURS[number % len(_COLOURS)], view, clips,
                                  np.searchsorted(view.candidates.clips, clips[inside]), entry))
        self.summary["selections"] = [item.entry for item in chosen]
        return chosen

    @cached_property
    def views(self) -> list[_View]:
        """The candidate sets to plot: those of the sampler-made selections, else one per embedding column."""
        try:
            return list({id(item.view): item.view for item in self.chosen}.values())
        except _Skip:
            self.physics  # the candidates need Stage I
            embeddings = [path.removeprefix("embeddings/") for path in self.columns if path.startswith("embeddings/")]
            if not embeddings:
                raise _Skip(f"No embeddings: run `limmt embed {self.corpus.path}`.") from None
            return [self._view(SamplerConfig(embedding=name)) for name in embeddings]

    def _view(self, config: SamplerConfig) -> _View:
        try:
            candidates = candidates_of(self.corpus, config)
        except LimmtError as error:  # its message says what to run
            raise _Skip(str(error)) from None
        # The sampler standardised the candidates already when its config says so; ARS must not do it again.
        ars = adaptive_ratio(candidates.embeddings, c=config.ars_c, variance=config.ars_variance, standardize=False)
        return _View(config, candidates, ars, explained_variance(candidates.embeddings, standardize=False))

    @cached_property
    def groupings(self) -> dict[str, np.ndarray]:
        """Per clip, its source and each of its ``LABELS`` the store has."""
        groupings = {"source": self.corpus.clip_column("source")}
        for label in LABELS:
            if f"labels/{label}" in self.columns:
                groupings[label] = self.corpus.read_column(f"labels/{label}")
        return groupings

    def _chosen_or_note(self) -> list[_Chosen]:
        """The sampler-made selections; when there are none, the embedding sections say so."""
        self.views  # missing scores or embeddings are the first thing to report
        return self.chosen

    # ------------------------------------------------------------------------------------------ overview

    def overview(self) -> str:
        """The corpus at a glance: store, clips, frames, hours, frame rates, clips and hours per source (and, in the
        summary, the clips per label value)."""
        info = self.corpus.summary()
        robot = self.corpus.robot_name  # a human store raises here, naming `limmt retarget`
        source = self.corpus.clip_column("source")
        seconds = self.corpus.clip_column("length") / self.corpus.clip_column("fps")
        sources = {name: {"clips": int((source == name).sum()), "hours": float(seconds[source == name].sum() / 3600)}
                   for name in sorted(set(source.tolist()))}
        self.summary["overview"] = {"clips": info["clips"], "frames": info["frames"],
                                    "hours": info["duration_s"] / 3600, "fps": info["fps"], "sources": sources,
                                    "robot": robot,
                                    "labels": {grouping: dict(Counter(values.tolist()).most_common())
                                               for grouping, values in self.groupings.items() if grouping != "source"}}
        rates = ", ".join(f"{rate} fps: {count:,}" for rate, count in sorted(info["fps"].items(), key=_by_number))
        facts = _table(None, [["store", str(self.corpus.path)], ["robot", robot], ["clips", info["clips"]],
                              ["frames", info["frames"]], ["hours", info["duration_s"] / 3600],
                              ["frame rates", rates or "-"]], "ll")
        by_source = _table(["source", "clips", "hours"],
                           [[name, row["clips"], row["hours"]] for name, row in sources.items()], "lrr")
        return facts + by_source

    def drops(self) -> str:
        """Kept, dropped, invalid (a hard constraint) and failed (scoring raised) counts, and the drop reasons
        grouped by what decided them, each with its lowest-scoring clip as an example."""
        physics = self.physics
        keep, valid, failed = physics.keep, physics.valid, physics.failed
        counts = {"clips": int(keep.size), "kept": int(keep.sum()), "dropped": int((~keep).sum()),
                  "invalid": int((~valid & ~failed).sum()), "below_threshold": int((valid & ~keep).sum()),
                  "failed": int(failed.sum())}
        groups: dict[tuple[str, str], list[int]] = {}
        for index in np.flatnonzero(~keep).tolist():
            groups.setdefault(_reason_group(physics.reason[index]), []).append(index)
        reasons = []
        for (kind, group), members in sorted(groups.items(), key=lambda item: (-len(item[1]), item[0])):
            worst = min(members, key=lambda i: (np.nan_to_num(physics.s_phy[i], nan=-np.inf), i))
            reasons.append({"kind": kind, "group": group, "clips": len(members),
                            "example": {"clip": str(self.names[worst]), "s_phy": float(physics.s_phy[worst]),
                                        "reason": physics.reason[worst]}})
        self.summary.setdefault("physics", {}).update({"threshold": physics.threshold, "counts": counts,
                                                       "reasons": reasons})
        shares = [[label.replace("_", " "), value, f"{value / max(counts['clips'], 1):.1%}"]
                  for label, value in counts.items()]
        body = _table(["", "clips", "share"], shares, "lrr")
        if not reasons:
            return body + "<p>Every clip was kept.</p>"
        rows = [[r["kind"], r["group"], r["clips"], r["example"]["clip"], r["example"]["s_phy"],
                 r["example"]["reason"]] for r in reasons]
        return (body + f"<p>Why clips were dropped (S_phy &lt; {physics.threshold:g}: the term with the largest "
                       f"loss; invalid: the hard constraints a clip failed):</p>"
                + _table(["kind", "decided by", "clips", "example (lowest S_phy)", "S_phy", "its reason"], rows,
                         "llrlrl"))

    def physics_plots(self) -> str:
        """The S_phy histogram with the threshold line (kept, below threshold and invalid clips stacked), each
        penalty term's distribution over the scored clips (log-spaced when its values span decades) with the value
        that alone costs a clip its place, and a table of the terms' quantiles."""
        physics = self.physics
        self.summary.setdefault("physics", {})["s_phy"] = _quantiles(physics.s_phy)
        decisive = Counter(group for kind, group in map(_reason_group, np.array(physics.reason)[~physics.keep])
                           if kind == "below threshold")
        terms, rows = [], []
        for name, unit, weight, values in physics.terms:
            scored = values[~physics.failed & np.isfinite(values)]
            alone = (100.0 - physics.threshold) / weight if weight > 0 else None
            percentiles = np.percentile(scored, [50, 90, 99]).tolist() if scored.size else [None] * 3
            quantiles = dict(zip(("p50", "p90", "p99"), percentiles))
            term = {"term": name, "unit": unit, "weight": weight, "drops_alone_at": alone,
                    "zero_share": float((scored <= 0).mean()) if scored.size else None, **quantiles,
                    "max": float(scored.max()) if scored.size else None,
                    "mean": float(scored.mean()) if scored.size else None, "decisive": decisive.get(name, 0)}
            terms.append(term)
            rows.append([name, unit, weight, alone, f"{term['zero_share']:.0%}" if scored.size else "-",
                         term["p50"], term["p90"], term["p99"], term["max"], term["decisive"]])
        self.summary["physics"]["terms"] = terms
        table = _table(["term", "unit", "weight", "drops a clip alone at", "zero", "p50", "p90", "p99", "max",
                        "decisive drops"], rows, "llrrrrrrrr")
        return (_figure_html(self._sphy_figure(), "S_phy histogram")
                + _caption(f"S_phy of every clip (log count), stacked by outcome; the dashed line is the threshold "
                           f"{physics.threshold:g}. Scores below {self._sphy_floor():g} are shown at its left edge.")
                + _figure_html(self._terms_figure(), "penalty term distributions")
                + _caption("Each penalty term over the scored clips, kept and dropped stacked, in the term's unit; "
                           "terms spanning decades are drawn on log-spaced bins without their zeros. Dashed: the "
                           "value that alone takes a clip below the threshold; dotted: the hard constraint's limit "
                           "(a clip past it is invalid).")
                + table)

    def _sphy_floor(self) -> float:
        threshold = self.physics.threshold
        lowest = np.nanmin(self.physics.s_phy) if np.isfinite(self.physics.s_phy).any() else threshold
        return float(min(threshold - 1.0, max(math.floor(lowest), threshold - _SPHY_SPAN * (100.0 - threshold))))

    def _sphy_figure(self) -> Figure:
        physics = self.physics
        floor = self._sphy_floor()
        shown = np.isfinite(physics.s_phy)
        values = np.clip(physics.s_phy, floor, 100.0)
        groups = [("kept", physics.keep, "#2ca02c"), ("below threshold", physics.valid & ~physics.keep, "#ff7f0e"),
                  ("invalid or failed", ~physics.valid, "#d62728")]
        figure, ax = _figure(10, 3.4)
        bins = np.linspace(floor, 100.0, int(round(100.0 - floor)) + 1)
        ax.hist([values[mask & shown] for _, mask, _ in groups], bins=bins, stacked=True, log=True,
                color=[colour for *_, colour in groups],
                label=[f"{label} ({int((mask & shown).sum()):,})" for label, mask, _ in groups])
        ax.axvline(physics.threshold, color="black", linestyle="--", linewidth=1,
                   label=f"threshold {physics.threshold:g}")
        ax.set_xlabel(f"S_phy (points; below {floor:g} shown at {floor:g})")
        ax.set_ylabel("clips")
        ax.set_xlim(floor, 100.0)
        ax.legend(loc="upper left", frameon=False)
        return figure

    def _terms_figure(self) -> Figure:
        physics = self.physics
        columns = 3
        rows = max(1, math.ceil(len(physics.terms) / columns))
        figure = Figure(figsize=(10, 2.6 * rows), layout="constrained")
        axes = figure.subplots(rows, columns, squeeze=False).ravel()
        for ax, (name, unit, weight, values) in zip(axes, physics.terms):
            scored = ~physics.failed & np.isfinite(values)
            alone = (100.0 - physics.threshold) / weight if weight > 0 else None
            # The velocity term is also the hard constraint (physics.py reads it by name).
            hard = physics.velocity_margin if name == "velocity" else None
            _term_histogram(ax, f"{name} ({unit})" if unit else name, values[scored], physics.keep[scored], alone,
                            hard)
        for ax in axes[len(physics.terms):]:
            ax.set_visible(False)
        legend = {}
        for ax in axes:
            handles, labels = ax.get_legend_handles_labels()
            legend.update(zip(labels, handles))
        if legend:
            figure.legend(list(legend.values()), list(legend), loc="outside upper center", ncols=len(legend),
                          frameon=False, fontsize=9)
        return figure

    # ------------------------------------------------------------------------------------------ selections

    def selection_table(self) -> str:
        """Every selection: its sampler, how it was sized, its candidates and size, whether its inputs changed
        since; selections made by other producers (e.g. ``limmt analyze calibrate``) are listed by size."""
        if not self.corpus.selections():
            raise _Skip(f"No selections: run `limmt select {self.corpus.path}`.")
        body = ""
        if any(map(_by_sampler, self.corpus.selections())):
            rows = []
            for item in self.chosen:
                entry = item.entry
                notes = []
                if entry["stale_inputs"]:
                    notes.append(f"inputs changed since: {', '.join(entry['stale_inputs'])}")
                if entry["outside_candidates"]:
                    notes.append(f"{entry['outside_candidates']} chosen clips are no longer candidates")
                rows.append([_swatch(item.colour) + html.escape(item.name), entry["sampler"], entry["embedding"],
                             _pool(item.view.config), _sized(entry), entry["candidates"], entry["size"],
                             f"{entry['size'] / max(entry['candidates'], 1):.1%}",
                             "; ".join(notes) + (" (re-run `limmt select`)" if notes else "")])
            body += _table(["selection", "sampler", "embedding", "among", "size from", "candidates", "chosen",
                            "share", "notes"], rows, "lllllrrrl", raw_first=True)
        others = [info for info in self.corpus.selections() if not _by_sampler(info)]
        if others:
            self.summary["other_selections"] = [{"name": info.name, "size": info.size,
                                                 "producer": info.producer.get("name")} for info in others]
            body += "<p>Selections made by other producers (shown in the table only):</p>" + _table(
                ["selection", "producer", "clips"], [[i.name, i.producer.get("name", ""), i.size] for i in others],
                "llr")
        return body

    def embedding(self) -> str:
        """The candidates' embedding projected on its first two principal components (of the embedding as the
        sampler saw it, standardised when it was), one panel per selection with its chosen clips marked."""
        views = self.views
        try:
            chosen = self.chosen
        except _Skip:
            chosen = []
        body = ""
        for view in views:
            mine = [item for item in chosen if item.view is view]
            coords = _principal_plane(view.candidates.embeddings)
            share = np.diff(np.concatenate([[0.0], view.explained[:2]]))
            panels = max(1, len(mine))
            columns = min(panels, 3)
            rows = math.ceil(panels / columns)
            figure = Figure(figsize=(10, 3.4 * rows if columns > 1 else 5.0), layout="constrained")
            axes = figure.subplots(rows, columns, squeeze=False, sharex=True, sharey=True).ravel()
            background = _sample(len(coords))
            for number, ax in enumerate(axes):
                if number >= panels:
                    ax.set_visible(False)
                    continue
                ax.scatter(*coords[background].T, s=6, color=_GREY, linewidths=0, label="candidates", rasterized=True)
                if mine:
                    item = mine[number]
                    ax.scatter(*coords[item.positions].T, s=22, color=item.colour, edgecolors="black",
                               linewidths=0.4, label=f"{item.name} ({item.clips.size:,})")
                    ax.set_title(item.name, fontsize=10)
                ax.set_xlabel(f"PC 1 ({share[0]:.0%} of variance)")
                ax.set_ylabel(f"PC 2 ({share[1]:.0%})" if share.size > 1 else "PC 2")
                ax.legend(loc="best", frameon=False, fontsize=8)
            body += (f"<h3>{html.escape(view.label)}</h3>" + _figure_html(figure, f"{view.label} in 2-D")
                     + _caption(f"{view.candidates.clips.size:,} candidates (grey"
                                + (f", {len(background):,} of them drawn" if len(background) < len(coords) else "")
                                + ")" + (", the chosen clips in colour." if mine else
                                         "; no selection was made from them yet.")))
        if not chosen:
            body += _note(f"No selections made by a sampler: run `limmt select {self.corpus.path}`.")
        return body

    def distance(self) -> str:
        """Per candidate, its complexity against its Euclidean distance (in the embedding as the sampler saw it) to
        the nearest chosen clip, one panel per selection: a selection that covers the candidates leaves no clip
        far away, and WFPS prefers the complex ones among those it reaches."""
        chosen = self._chosen_or_note()
        columns = min(len(chosen), 3)
        rows = math.ceil(len(chosen) / columns)
        figure = Figure(figsize=(10, 3.3 * rows if columns > 1 else 4.5), layout="constrained")
        axes = figure.subplots(rows, columns, squeeze=False, sharey=True).ravel()
        for ax, item in zip(axes, chosen):
            candidates = item.view.candidates
            nearest = _nearest_distance(candidates.embeddings, candidates.embeddings[item.positions])
            nearest[item.positions] = 0.0  # exactly: the blocked form leaves rounding noise on the chosen clips
            others = np.setdiff1d(np.arange(candidates.clips.size), item.positions)
            item.entry["distance"] = _quantiles(nearest[others])
            item.entry["complexity"] = {"chosen": _quantiles(candidates.complexity[item.positions]),
                                        "candidates": _quantiles(candidates.complexity)}
            item.entry["s_phy"] = {"chosen": _quantiles(candidates.s_phy[item.positions]),
                                   "candidates": _quantiles(candidates.s_phy)}
            drawn = others[_sample(others.size)]
            ax.scatter(nearest[drawn], candidates.complexity[drawn], s=6, color=_GREY, linewidths=0,
                       label="not chosen", rasterized=True)
            ax.scatter(nearest[item.positions], candidates.complexity[item.positions], s=22, color=item.colour,
                       edgecolors="black", linewidths=0.4, label=f"chosen ({item.positions.size:,})")
            if _spans_decades(candidates.complexity):
                ax.set_yscale("log")
            ax.set_title(item.name, fontsize=10)
            ax.set_xlabel("distance to the nearest chosen clip")
            ax.legend(loc="best", frameon=False, fontsize=8)
        axes[0].set_ylabel("complexity (rad²/s²)")
        for ax in axes[len(chosen):]:
            ax.set_visible(False)
        rows_html = [[_swatch(item.colour) + html.escape(item.name), item.entry["distance"]["p50"],
                      item.entry["distance"]["p90"], item.entry["distance"]["max"],
                      item.entry["complexity"]["chosen"]["p50"], item.entry["complexity"]["candidates"]["p50"],
                      item.entry["s_phy"]["chosen"]["p50"], item.entry["s_phy"]["candidates"]["p50"]]
                     for item in chosen]
        return (_figure_html(figure, "complexity against distance to the selection")
                + _caption("Distances in each selection's embedding as its sampler saw it (standardised over the "
                           "candidates unless it said otherwise); chosen clips sit at 0. Complexity is "
                           "mean_t(‖q̇‖² + λ‖q̈‖²), scores/complexity.")
                + _table(["selection", "distance p50 (not chosen)", "p90", "max", "complexity p50 chosen",
                          "complexity p50 candidates", "S_phy p50 chosen", "S_phy p50 candidates"], rows_html,
                         "lrrrrrrr", raw_first=True))

    def ars(self) -> str:
        """The cumulative share of the candidates' embedding variance explained by the first k principal
        components, with the variance line (95 %) and d_eff, the components it takes, from which ARS sizes a
        selection as r* = c·(d_eff/D)²."""
        views = self.views
        figure, ax = _figure(10, 3.8)
        numbers = []
        for number, view in enumerate(views):
            colour = _COLOURS[number % len(_COLOURS)]
            k = np.arange(1, view.explained.size + 1)
            ax.plot(k, view.explained, marker="o", markersize=4, color=colour,
                    label=f"{view.label}: d_eff {view.ars.d_eff} of {view.ars.dimension}, r* = {view.ars.ratio:.3f}")
            ax.axvline(view.ars.d_eff, color=colour, linestyle=":", linewidth=1.2)
            numbers.append({"embedding": view.config.embedding, "physics_filter": view.config.physics_filter,
                            "standardize": view.config.standardize, "variance": view.config.ars_variance,
                            **_ars_numbers(view.ars), "explained": view.explained.tolist()})
        for variance in sorted({view.config.ars_variance for view in views}):
            ax.axhline(variance, color="black", linestyle="--", linewidth=1, label=f"{variance:.0%} of the variance")
        ax.set_xlabel("principal components")
        ax.set_ylabel("cumulative explained variance")
        ax.set_ylim(0, 1.02)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.legend(loc="lower right", frameon=False, fontsize=8)
        self.summary["embeddings"] = numbers
        rows = [[f"embeddings/{n['embedding']}", "kept" if n["physics_filter"] else "valid", n["n"], n["dimension"],
                 n["d_eff"], n["edr"], n["ratio"], n["count"]] for n in numbers]
        return (_figure_html(figure, "ARS explained variance curve")
                + _caption("Dotted: d_eff, the fewest components that explain the dashed share of the variance.")
                + _table(["embedding", "candidates", "n", "D", "d_eff", "EDR", "r*", "count"], rows, "llrrrrrr"))

    def composition(self) -> str:
        """Each grouping (source, and the behaviour and artifact labels when the store has them): the share of
        every value among all clips, among the candidates and in each selection, as bars and as a table."""
        chosen = self._chosen_or_note()
        # Labelled with a space, which no selection name has, so a selection called "kept" stays apart.
        pools = {f"{_pool(item.view.config)} clips": item.view.candidates.clips for item in chosen}
        body, shown = "", []
        for grouping, values in self.groupings.items():
            columns = {"all clips": np.arange(values.size), **pools, **{item.name: item.clips for item in chosen}}
            counts = {column: Counter(values[rows].tolist()) for column, rows in columns.items()}
            categories = sorted(counts["all clips"], key=lambda value: (-counts["all clips"][value], value))
            for item in chosen:
                pool = Counter(values[item.view.candidates.clips].tolist())
                item.entry[f"by_{grouping}"] = {value: {"chosen": counts[item.name].get(value, 0),
                                                        "candidates": pool.get(value, 0)} for value in categories}
            rows = [[value, *(_count_share(counts[column].get(value, 0), len(columns[column])) for column in columns)]
                    for value in categories]
            body += f"<h3>by {html.escape(grouping)}</h3>" + _table([grouping, *columns], rows,
                                                                     "l" + "r" * len(columns))
            if len(categories) > 1:
                shown.append((grouping, categories, columns, counts))
        if shown:
            body = (_figure_html(self._composition_figure(shown, chosen), "composition")
                    + _caption("Share of each value among all clips, the candidates and each selection.") + body)
        return body

    def _composition_figure(self, shown: list[tuple[str, list[str], dict[str, np.ndarray], dict[str, Counter]]],
                            chosen: list[_Chosen]) -> Figure:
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
                ax.barh(y + (number - (len(columns) - 1) / 2) * height, shares, height=height, color=colours[column],
                        label=column)
            ax.set_yticks(y, categories)
            ax.invert_yaxis()
            ax.set_title(f"by {grouping}", fontsize=10)
            ax.set_xlabel("share")
            ax.xaxis.set_major_formatter(lambda value, _: f"{value:.0%}")
        axes[-1].legend(loc="lower right", frameon=False, fontsize=8)
        return figure

    def gallery(self) -> str:
        """Contact sheets (4 frames from first to last) of each selection's most and least complex chosen clip."""
        chosen = self._chosen_or_note()
        complexity = self.physics.complexity
        picks = []
        for item in chosen:
            order = item.clips[np.argsort(complexity[item.clips], kind="stable")]
            for role, index in (("most complex", int(order[-1])), ("least complex", int(order[0]))):
                item.entry[role.replace(" ", "_")] = {"clip": str(self.names[index]),
                                                      "complexity": float(complexity[index]),
                                                      "s_phy": float(self.physics.s_phy[index])}
                picks.append((item, role, index))
        behaviour = self.corpus.read_column("labels/behaviour") if "labels/behaviour" in self.columns else None
        try:
            sheets = self._sheets(sorted({index for *_, index in picks}))
        except LimmtError as error:  # no OpenGL backend on this machine; the picks are in the summary
            raise _Skip(f"Contact sheets need offscreen rendering, which failed here: {error}") from None
        body = ""
        for item, role, index in picks:
            label = f" ({behaviour[index]})" if behaviour is not None else ""
            body += (f"<figure><figcaption>{_swatch(item.colour)}<b>{html.escape(item.name)}</b>, {role}: "
                     f"{html.escape(str(self.names[index]))}{html.escape(label)}, complexity "
                     f"{complexity[index]:.4g}, S_phy {self.physics.s_phy[index]:.1f}</figcaption>"
                     f'<img src="{sheets[index]}" alt="{html.escape(f"{item.name}: {role} clip")}"></figure>')
        return body

    def _sheets(self, indices: Sequence[int]) -> dict[int, str]:
        """A contact sheet of each clip as a PNG data URL; each clip rendered once, however many selections show
        it (WFPS anchors every selection at the most complex candidate)."""
        from limmt import render  # imports MuJoCo's OpenGL backend: a RenderError where there is none

        sheets = {}
        with tempfile.TemporaryDirectory(prefix="limmt-report-") as folder:
            for index, clip in zip(indices, self.corpus.iter_clips(indices)):
                path = Path(folder) / f"{index}.png"
                render.contact_sheet(clip, path, robot=self.corpus.robot_name, **SHEET)
                sheets[index] = _data_url(path.read_bytes())
        return sheets

    # ------------------------------------------------------------------------------------------ the run

    def tracking(self) -> str:
        """The ``track`` stage's results (``track/<selection>/metrics.json`` of the run): the paper's table of SR,
        MPJPE and MPKPE per training selection, and per clip the frames tracked and where it failed."""
        from limmt import metrics

        steps = {name: record for name, record in (self.lock or {}).get("stages", {}).items()
                 if record.get("stage") == "track" and record.get("status") == "done"}
        if not steps:
            raise _Skip("No tracking results: add a `track:` stage to the spec (e.g. `track: {type: pd-replay}`).")
        folder = Path(self.lock.get("run_dir", "."))
        results = {name.removeprefix("track."): json.loads((folder / record["outputs"]["file"]).read_text())
                   for name, record in steps.items()}
        rows = {name: [metrics.Aggregate(**seed["aggregate"]) for seed in result["seeds"]]
                for name, result in results.items()}
        table = metrics.metrics_table(rows)
        local = metrics.metrics_table(rows, mpkpe="local")
        probe = [result["tracker"] for result in results.values() if not result["learns"]]
        self.summary["tracking"] = {"table": table.to_dict(), "local": local.to_dict(),
                                    "runs": {name: {k: v for k, v in result.items() if k != "seeds"}
                                             for name, result in results.items()}}
        html_rows = [[name, *(stat.format(digits) for stat, digits in zip(stats, metrics.DIGITS, strict=True)),
                      local_stats[2].format(2), str(results[name]["test"]), results[name]["test_clips"]]
                     for (name, stats), (_, local_stats) in zip(table.rows, local.rows, strict=True)]
        body = _table(["trained on", *metrics.COLUMNS, "MPKPE local (mm) ↓", "tested on", "test clips"], html_rows,
                      "lrrrrlr")
        body += (f"<p class='caption'>Termination rule {table.rule}; MPJPE and MPKPE over the frames of the "
                 f"successful rollouts (PHC convention); mean ± std over seeds where there are several.</p>")
        if probe:
            body += _note(f"{', '.join(sorted(set(probe)))} does not learn: its figures are a feasibility probe "
                          f"(how far physics follows each clip), not a tracking policy's.")
        assisted = {name for name, result in results.items() for seed in result["seeds"] for clip in seed["clips"]
                    if clip.get("info", {}).get("root_assist")}
        if assisted:
            body += _note(f"Root assistance was on for {', '.join(sorted(assisted))}: a virtual force and torque held "
                          f"the pelvis towards the reference (their mean and max per clip are in report.json), so "
                          f"these rollouts did not balance on their own.")
        for name, result in results.items():
            first = result["seeds"][0]["clips"]
            body += f"<h3>{html.escape(name)}: per test clip (seed {result['seeds'][0]['seed']})</h3>"
            body += _table(["clip", "frames", "tracked", "failed at", "MPJPE (rad)", "MPKPE (mm)"],
                           [[c["clip"], c["frames"], f"{c['tracked'] / c['frames']:.0%}" if c["frames"] else "",
                             c["failure_frame"], c["mpjpe"], c["mpkpe_global"]] for c in first],
                           "lrrrrr")
        return body

    def run(self) -> str:
        """The run record of ``limmt apply``: its spec, store and versions, and each step with its stage, status,
        time and config hash (the inputs and outputs it lists stay in the summary)."""
        if self.lock is None:
            raise _Skip("No run record: `limmt apply` writes one (limmt.lock in its run directory); run "
                        "`limmt report` on that directory to list its stages here.")
        steps = [{"step": name, **record} for name, record in self.lock.get("stages", {}).items()]
        spec = self.lock.get("spec") or {}
        self.summary["run"] = {"spec": spec, "store": self.lock.get("store"),
                               "limmt_version": self.lock.get("limmt_version"), "stages": steps}
        facts = [["spec", " ".join(f"{value}" if key == "path" else f"({key} {value})" for key, value in spec.items())],
                 ["store", self.lock.get("store")], ["limmt", self.lock.get("limmt_version")]]
        facts += [[key, value] for key, value in self.lock.items()
                  if key in ("view_of", "sweep", "updated") and value is not None]
        # key (the step's cache key, a hash), inputs and outputs (hashes and column paths) are too long for a cell.
        listed = ("step", "stage", "status", "action", "seconds", "config_hash", "key")
        rows = []
        for step in steps:
            seconds = step.get("seconds")
            more = ", ".join(f"{key}={value}" for key, value in step.items()
                             if key not in listed and not isinstance(value, (dict, list)))
            rows.append([step["step"], step.get("stage"), step.get("status"), step.get("action"),
                         f"{seconds:.1f} s" if isinstance(seconds, (int, float)) else None, step.get("config_hash"),
                         more])
        return (_table(None, facts, "ll")
                + _table(["step", "stage", "status", "action", "time", "config hash", "more"], rows, "llllrll"))


# --------------------------------------------------------------------------------------------------- numbers


def _reason_group(reason: str) -> tuple[str, str]:
    """(kind, what decided it) of a dropped clip's reason: ``("below threshold", term)`` for ``S_phy 79.8 < 90:
    floating 0.833 (-20.2), ...`` (terms are listed by loss, largest first), ``("invalid", "too short")`` and the
    like for hard constraints (each names itself before its first number; several are joined by +), and
    ``("failed", ...)`` when scoring raised."""
    if reason.startswith(FAILED):
        return "failed", "scoring raised an error"
    below = re.match(r"S_phy \S+ < \S+: (\S+)", reason)
    if below:
        return "below threshold", below.group(1)
    names = [re.split(r"[\d:]", problem, maxsplit=1)[0].strip() for problem in reason.split("; ")]
    return "invalid", " + ".join(name for name in names if name) or "(no reason recorded)"


def _quantiles(values: np.ndarray) -> dict[str, float | None]:
    """min, p10, p50, p90, max of the finite values (None each when there are none)."""
    finite = np.asarray(values, dtype=np.float64)
    finite = finite[np.isfinite(finite)]
    keys = ("min", "p10", "p50", "p90", "max")
    if not finite.size:
        return dict.fromkeys(keys)
    return dict(zip(keys, np.percentile(finite, [0, 10, 50, 90, 100]).tolist()))


def _ars_numbers(ars: AdaptiveRatio) -> dict[str, Any]:
    return {"n": ars.n, "d_eff": ars.d_eff, "dimension": ars.dimension, "edr": ars.edr, "ratio": ars.ratio,
            "count": ars.count}


def _count_share(count: int, total: int) -> str:
    return f"{count:,} ({count / max(total, 1):.0%})"


def _sized(entry: dict[str, Any]) -> str:
    """How a selection's size was decided: ARS, a ratio or a count."""
    if entry["ars"]:
        return "auto: d_eff {d_eff}/{dimension}, r* = {ratio:.3f}".format(**entry["ars"])
    if isinstance(entry["ratio"], float):
        return f"ratio {entry['ratio']:g}"
    return f"count {entry['count']}"


def _by_sampler(info: SelectionInfo) -> bool:
    """Whether a sampler made the selection (``limmt select``): its producer config names the embedding it read."""
    return "embedding" in info.producer.get("config", {})


def _pool(config: SamplerConfig) -> str:
    return "kept" if config.physics_filter else "valid"


def _principal_plane(points: np.ndarray) -> np.ndarray:
    """(n, 2) coordinates of the points on their first two principal components (zeros where D < 2)."""
    centred = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    coords = np.zeros((len(points), 2))
    coords[:, : min(2, vt.shape[0])] = centred @ vt[:2].T
    return coords


def _nearest_distance(points: np.ndarray, chosen: np.ndarray) -> np.ndarray:
    """(n,) Euclidean distance from each point to the nearest of the (k, D) ``chosen``, from ‖x‖² − 2x·c + ‖c‖² in
    blocks of rows that bound the (rows, k) matrix."""
    if not len(chosen):
        return np.full(len(points), np.inf)
    rows = max(1, _DISTANCE_BLOCK // len(chosen))
    squared_chosen = (chosen**2).sum(axis=1)
    nearest = np.empty(len(points))
    for lo in range(0, len(points), rows):
        block = points[lo : lo + rows]
        squared = (block**2).sum(axis=1)[:, None] - 2.0 * block @ chosen.T + squared_chosen[None, :]
        nearest[lo : lo + rows] = np.sqrt(np.maximum(squared.min(axis=1), 0.0))
    return nearest


def _sample(n: int) -> np.ndarray:
    """Sorted positions of at most ``MAX_POINTS`` of ``n`` points, the same ones every time."""
    if n <= MAX_POINTS:
        return np.arange(n)
    return np.sort(np.random.default_rng(0).choice(n, MAX_POINTS, replace=False))


def _spans_decades(values: np.ndarray, decades: float = 2.0) -> bool:
    positive = values[np.isfinite(values) & (values > 0)]
    return positive.size > 1 and positive.size == np.isfinite(values).sum() and \
        bool(positive.max() / positive.min() > 10**decades)


def _by_number(item: tuple[str, Any]) -> float:
    return float(item[0])


# --------------------------------------------------------------------------------------------------- drawing


def _figure(width: float, height: float) -> tuple[Figure, Axes]:
    figure = Figure(figsize=(width, height), layout="constrained")
    return figure, figure.subplots()


def _term_histogram(ax: Axes, title: str, values: np.ndarray, kept: np.ndarray, alone: float | None,
                    hard: float | None) -> None:
    """One penalty term's distribution, kept and dropped clips stacked, on log-spaced bins of its positive values
    when they span decades (the share of zeros under the axis), with the value that alone drops a clip and the
    hard-constraint limit when the term has one."""
    ax.set_title(title, fontsize=10)
    positive = values > 0
    if not positive.any():
        ax.text(0.5, 0.5, f"0 for all {values.size:,} clips", ha="center", va="center", transform=ax.transAxes)
        ax.set_yticks([])
        return
    notes = []
    if _spans_decades(values[positive]):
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


def _data_url(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _figure_html(figure: Figure, alt: str) -> str:
    buffer = io.BytesIO()
    FigureCanvasAgg(figure).print_png(buffer, metadata={"Software": None})  # no version stamp: stable bytes
    return f'<img src="{_data_url(buffer.getvalue())}" alt="{html.escape(alt)}">'


# --------------------------------------------------------------------------------------------------- the page

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, Helvetica, Arial, sans-serif; color: #222;
       max-width: 1060px; margin: 0 auto; padding: 1.2em 1.5em 3em; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.1em; }
h2 { font-size: 1.25em; border-bottom: 1px solid #ddd; padding-bottom: 0.2em; margin-top: 2.2em; }
h3 { font-size: 1.02em; margin: 1.4em 0 0.3em; }
.meta { color: #666; font-size: 0.9em; margin-top: 0; }
nav ol { columns: 2; font-size: 0.95em; padding-left: 1.4em; }
table { border-collapse: collapse; margin: 0.7em 0; font-size: 0.9em; }
th, td { border: 1px solid #ddd; padding: 0.22em 0.6em; vertical-align: top; }
th { background: #f3f4f6; text-align: left; font-weight: 600; }
td.r { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
img { max-width: 100%; height: auto; display: block; margin: 0.5em 0; }
figure { margin: 0.8em 0 1.2em; }
figcaption, .caption { color: #555; font-size: 0.88em; margin: 0.2em 0 0.8em; }
.note { color: #7a5200; background: #fff7e0; border-left: 3px solid #e0a800; padding: 0.4em 0.8em; }
.swatch { display: inline-block; width: 0.8em; height: 0.8em; margin-right: 0.4em; border: 1px solid #333;
          vertical-align: -0.05em; }
code { background: #f3f4f6; padding: 0 0.25em; border-radius: 3px; font-size: 0.92em; }
"""


def _page(title: str, summary: dict[str, Any], sections: list[tuple[str, str, str]]) -> str:
    links = "".join(f'<li><a href="#{key}">{html.escape(heading)}</a></li>' for key, heading, _ in sections)
    parts = "".join(f'<section id="{key}"><h2>{html.escape(heading)}</h2>{body}</section>'
                    for key, heading, body in sections)
    meta = (f"{html.escape(summary['store'])} · limmt {html.escape(summary['limmt_version'])} · "
            f"{html.escape(summary['created'])}")
    return ("<!DOCTYPE html>\n"
            f'<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f'<meta name="viewport" content="width=device-width, initial-scale=1"><style>{_CSS}</style></head>'
            f'<body><h1>{html.escape(title)}</h1><p class="meta">{meta}</p><nav><ol>{links}</ol></nav>{parts}'
            "</body></html>\n")


def _table(headers: Sequence[str] | None, rows: Iterable[Sequence[Any]], align: str, *,
           raw_first: bool = False) -> str:
    """An HTML table (without a header row when ``headers`` is None, its first column then the row's name);
    ``align`` has an ``l`` or ``r`` per column; numbers are formatted, text escaped, and the first cell of each row
    left as HTML when ``raw_first``."""
    body = []
    for row in rows:
        cells = []
        for column, value in enumerate(row):
            text = value if raw_first and column == 0 else _cell(value)
            if headers is None and column == 0:
                cells.append(f"<th>{text}</th>")
            else:
                cells.append(f'<td class="r">{text}</td>' if align[column] == "r" else f"<td>{text}</td>")
        body.append(f"<tr>{''.join(cells)}</tr>")
    if headers is None:
        return f"<table><tbody>{''.join(body)}</tbody></table>"
    head = "".join(f"<th>{html.escape(header)}</th>" for header in headers)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return f"{value:,}"
    if isinstance(value, (float, np.floating)):
        return f"{value:,.4g}" if abs(value) < 1e6 else f"{value:.3e}"
    return _code(html.escape(str(value)))


def _code(escaped: str) -> str:
    """Backquoted commands in already escaped text as <code>."""
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", escaped)


def _note(text: str) -> str:
    return f'<p class="note">{_code(html.escape(text))}</p>'


def _caption(text: str) -> str:
    return f'<p class="caption">{_code(html.escape(text))}</p>'


def _swatch(colour: str) -> str:
    return f'<span class="swatch" style="background: {colour}"></span>'
