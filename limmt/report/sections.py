"""The sections of the report about the corpus, Stage I and the run: the overview, kept and dropped clips, the
scorer's distributions, the tracking results and the run record. Each takes the gathered inputs and the summary it
adds its numbers to, and returns its HTML (or raises :class:`~limmt.report.gather.Skip`).

Stage I is drawn from the scorer's contract alone: its counts, per-term rows and threshold from ``Scorer.summary``,
its per-clip columns through ``Scorer.roles``; a role the scorer does not declare leaves its part out, with a note.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from limmt.formats.splits import split_counts
from limmt.report import markup
from limmt.report.figures import score_figure, score_span, terms_figure, worst_window_figure
from limmt.report.gather import Gathered, Skip
from limmt.report.numbers import by_number, quantiles, reason_group

WINDOWS_SHOWN = 30
"""The dropped clips whose worst window the report draws and lists (the lowest-scoring); the summary has them all."""


def overview(data: Gathered, summary: dict[str, Any]) -> str:
    """The corpus at a glance: store, clips, frames, hours, frame rates, clips per split (train, test), clips and
    hours per source (and, in the summary, the clips per label value)."""
    corpus = data.corpus
    info = corpus.summary()
    robot = corpus.robot_name  # a human store raises here, naming `limmt retarget`
    source = corpus.clip_column("source")
    seconds = corpus.clip_column("length") / corpus.clip_column("fps")
    sources = {name: {"clips": int((source == name).sum()), "hours": float(seconds[source == name].sum() / 3600)}
               for name in sorted(set(source.tolist()))}
    splits = split_counts(corpus)
    summary["overview"] = {"clips": info["clips"], "frames": info["frames"], "hours": info["duration_s"] / 3600,
                           "fps": info["fps"], "sources": sources, "robot": robot, "splits": splits,
                           "labels": {grouping: dict(Counter(values.tolist()).most_common())
                                      for grouping, values in data.groupings.items() if grouping != "source"}}
    rates = ", ".join(f"{rate} fps: {count:,}" for rate, count in sorted(info["fps"].items(), key=by_number))
    facts = markup.table(None, [["store", str(corpus.path)], ["robot", robot], ["clips", info["clips"]],
                                ["frames", info["frames"]], ["hours", info["duration_s"] / 3600],
                                ["frame rates", rates or "-"],
                                ["splits", ", ".join(f"{name}: {count:,}" for name, count in splits.items()) or "-"]],
                         "ll")
    by_source = markup.table(["source", "clips", "hours"],
                             [[name, row["clips"], row["hours"]] for name, row in sources.items()], "lrr")
    return facts + by_source


def drops(data: Gathered, summary: dict[str, Any]) -> str:
    """The scorer summary's counts (kept, dropped, and for physics invalid, below threshold and failed), the drop
    reasons grouped by what decided them, each with its lowest-scoring clip as an example, and where in each dropped
    clip its worst window lies (see :func:`_worst_windows`)."""
    stage = data.stage_one
    counts = stage.counts
    section = summary.setdefault("physics", {})
    section.update({"scorer": stage.scorer, "threshold": stage.threshold, "counts": counts})
    shares = [[label.replace("_", " "), value, f"{value / max(counts['clips'], 1):.1%}"]
              for label, value in counts.items()]
    body = markup.table(["", "clips", "share"], shares, "lrr")
    if stage.reason is None:
        return body + markup.note(f"The {stage.scorer} scorer declares no reason column, so the drops are not "
                                  f"broken down by what decided them.") + _worst_windows(data, section)
    reasons = _reasons(data)
    section["reasons"] = reasons
    if not reasons:
        return body + "<p>Every clip was kept.</p>" + _worst_windows(data, section)
    key, label = stage.score_key, stage.score_label
    rows = [[r["kind"], r["group"], r["clips"], r["example"]["clip"],
             *([r["example"][key]] if key else []), r["example"]["reason"]] for r in reasons]
    below = "what its reason names first"
    if any(term.weight is not None for term in stage.terms):
        below = "the term with the largest loss"
    why = (f"{markup.escape(label)} &lt; {stage.threshold:g}: {below}" if stage.threshold is not None and key
           else f"below the threshold: {below}")
    if stage.valid is not None:
        why += "; invalid: the hard constraints a clip failed"
    headers = ["kind", "decided by", "clips", f"example (lowest {label})" if key else "example",
               *([label] if key else []), "its reason"]
    return (body + f"<p>Why clips were dropped ({why}):</p>"
            + markup.table(headers, rows, "llrl" + ("r" if key else "") + "l") + _worst_windows(data, section))


def _worst_windows(data: Gathered, section: dict[str, Any]) -> str:
    """Where in each dropped clip its worst window lies, for a scorer with a score, the ``worst_window_score`` and
    ``worst_window_start`` roles and a ``window_s`` in its summary (nothing otherwise): ``section["dropped_windows"]``
    lists every dropped clip with a finite score, lowest score first; the figure and the table show the first
    ``WINDOWS_SHOWN`` of them."""
    stage = data.stage_one
    score, start, window_score = stage.score, stage.worst_window_start, stage.worst_window_score
    if score is None or start is None or window_score is None or stage.window_s is None:
        return ""
    dropped = np.flatnonzero(~stage.keep & np.isfinite(score))  # a clip whose scoring failed has no window
    order = dropped[np.argsort(score[dropped], kind="stable")]
    duration = (data.corpus.clip_column("length") / data.corpus.clip_column("fps"))[order]  # (n,) s
    begins = start[order]
    # A clip shorter than a window is one window, the clip; the minimum also keeps a window's end inside its clip.
    ends = np.minimum(begins + stage.window_s, duration)
    names = [str(name) for name in data.names[order]]
    section["dropped_windows"] = [
        {"clip": name, "duration_s": float(length), "score": float(value), "window_start_s": float(first),
         "window_end_s": float(last), "window_score": float(worst)}
        for name, length, value, first, last, worst in zip(names, duration, score[order], begins, ends,
                                                           window_score[order], strict=True)]
    if not order.size:
        return ""
    shown = slice(0, WINDOWS_SHOWN)
    label = stage.score_label
    figure = data.figures.html(worst_window_figure, names[shown], duration[shown], begins[shown], ends[shown],
                               window_score[order][shown], label, stage.window_s,
                               alt="where in each dropped clip its worst window lies")
    failed = int((~stage.keep & ~np.isfinite(score)).sum())
    left_out = f"; {failed:,} whose scoring failed have no window" if failed else ""
    caption = (f"Where in each dropped clip its worst {stage.window_s:g} s window lies (red, labelled with that "
               f"window's {label}) along the clip (grey): {min(order.size, WINDOWS_SHOWN):,} of the "
               f"{int((~stage.keep).sum()):,} dropped clips, lowest {label} first{left_out}.")
    rows = [[row["clip"], row["duration_s"], row["score"], f"{row['window_start_s']:.1f}–{row['window_end_s']:.1f}",
             row["window_score"]] for row in section["dropped_windows"][shown]]
    table = markup.table(["clip", "duration s", label, "worst window (s)", f"worst-window {label}"], rows, "lrrrr")
    return figure + markup.caption(caption) + table


def _reasons(data: Gathered) -> list[dict[str, Any]]:
    """The dropped clips grouped by (kind, what decided it), largest group first, each with its worst clip."""
    stage = data.stage_one
    assert stage.reason is not None
    outcomes = stage.outcomes()
    groups: dict[tuple[str, str], list[int]] = {}
    for index in np.flatnonzero(~stage.keep).tolist():
        kind = str(outcomes[index])
        groups.setdefault((kind, reason_group(kind, stage.reason[index])), []).append(index)
    reasons = []
    for (kind, group), members in sorted(groups.items(), key=lambda item: (-len(item[1]), item[0])):
        example: dict[str, Any]
        if stage.score is not None:
            score = stage.score
            worst = min(members, key=lambda i: (np.nan_to_num(score[i], nan=-np.inf), i))
            example = {"clip": str(data.names[worst]), stage.score_key: float(score[worst])}
        else:
            worst = members[0]
            example = {"clip": str(data.names[worst])}
        reasons.append({"kind": kind, "group": group, "clips": len(members),
                        "example": {**example, "reason": stage.reason[worst]}})
    return reasons


def stage_one(data: Gathered, summary: dict[str, Any]) -> str:
    """The score histogram with the threshold line (kept, below threshold and invalid clips stacked), each term's
    distribution over the scored clips (log-spaced when its values span decades) with the value that alone costs a
    clip its place, and a table of the summary's per-term rows."""
    stage = data.stage_one
    drawn = [term for term in stage.terms if term.values is not None]
    if stage.score is None and not stage.terms:
        raise Skip(f"The {stage.scorer} scorer declares no score column and reports no per-term figures: there is "
                   f"nothing to plot.")
    section = summary.setdefault("physics", {})
    body = ""
    if stage.score is not None:
        assert stage.score_key is not None
        section[stage.score_key] = quantiles(stage.score)
        floor, _ = score_span(stage)
        threshold = (f"; the dashed line is the threshold {stage.threshold:g}" if stage.threshold is not None
                     else "")
        body += (data.figures.html(score_figure, stage, alt=f"{stage.score_label} histogram")
                 + markup.caption(f"{stage.score_label} of every clip (log count), stacked by outcome{threshold}. "
                                  f"Scores below {floor:g} are shown at its left edge."))
    else:
        body += markup.note(f"The {stage.scorer} scorer declares no score column: no score histogram.")
    if not stage.terms:
        return body + markup.note(f"The {stage.scorer} scorer's summary reports no per-term figures.")
    terms, rows = [], []
    for term in stage.terms:
        scored = term.values[np.isfinite(term.values)] if term.values is not None else np.empty(0)
        alone = term.drops_alone_at(stage.threshold)
        zero = float((scored <= 0).mean()) if scored.size else None
        row = {**term.row, "drops_alone_at": alone, "zero_share": zero}
        terms.append(row)
        rows.append([term.name, term.unit, term.weight, alone, f"{zero:.0%}" if zero is not None else "-",
                     row.get("p50"), row.get("p90"), row.get("p99"), row.get("max"), row.get("decisive")])
    section["terms"] = terms
    table = markup.table(["term", "unit", "weight", "drops a clip alone at", "zero", "p50", "p90", "p99", "max",
                          "decisive drops"], rows, "llrrrrrrrr")
    if drawn:
        body += (data.figures.html(terms_figure, stage, alt="penalty term distributions")
                 + markup.caption("Each penalty term over the scored clips, kept and dropped stacked, in the term's "
                                  "unit; terms spanning decades are drawn on log-spaced bins without their zeros. "
                                  "Dashed: the value that alone takes a clip below the threshold; dotted: the hard "
                                  "constraint's limit (a clip past it is invalid)."))
    return body + table + markup.caption(f"Percentiles over the scored clips and decisive drops (the dropped clips "
                                         f"whose largest loss the term is) as the {stage.scorer} scorer's summary "
                                         f"counts them (`limmt score` shows the same).")


def tracking(data: Gathered, summary: dict[str, Any]) -> str:
    """The ``track`` stage's results (``track/<selection>/metrics.json`` of the run): the paper's table of SR,
    MPJPE and MPKPE per training selection, and per clip the frames tracked and where it failed."""
    from limmt.stages.track import metrics

    results = data.tracking_results()
    if not results:
        raise Skip("No tracking results: add a `track:` stage to the spec (e.g. `track: {type: pd-replay}`).")
    rows = {name: [metrics.Aggregate(**seed["aggregate"]) for seed in result["seeds"]]
            for name, result in results.items()}
    table = metrics.metrics_table(rows)
    local = metrics.metrics_table(rows, mpkpe="local")
    probe = [result["tracker"] for result in results.values() if not result["learns"]]
    summary["tracking"] = {"table": table.to_dict(), "local": local.to_dict(),
                           "runs": {name: {k: v for k, v in result.items() if k != "seeds"}
                                    for name, result in results.items()}}
    html_rows = [[name, *(stat.format(digits) for stat, digits in zip(stats, metrics.DIGITS, strict=True)),
                  local_stats[2].format(2), str(results[name]["test"]), results[name]["test_clips"]]
                 for (name, stats), (_, local_stats) in zip(table.rows, local.rows, strict=True)]
    body = markup.table(["trained on", *metrics.COLUMNS, "MPKPE local (mm) ↓", "tested on", "test clips"],
                        html_rows, "lrrrrlr")
    body += (f"<p class='caption'>Termination rule {table.rule}; MPJPE and MPKPE over the frames of the "
             f"successful rollouts (PHC convention); mean ± std over seeds where there are several.</p>")
    if probe:
        body += markup.note(f"{', '.join(sorted(set(probe)))} does not learn: its figures are a feasibility probe "
                            f"(how far physics follows each clip), not a tracking policy's.")
    assisted = {name for name, result in results.items() for seed in result["seeds"] for clip in seed["clips"]
                if clip.get("info", {}).get("root_assist")}
    if assisted:
        body += markup.note(f"Root assistance was on for {', '.join(sorted(assisted))}: a virtual force and torque "
                            f"held the pelvis towards the reference (their mean and max per clip are in "
                            f"report.json), so these rollouts did not balance on their own.")
    for name, result in results.items():
        first = result["seeds"][0]["clips"]
        body += f"<h3>{markup.escape(name)}: per test clip (seed {result['seeds'][0]['seed']})</h3>"
        body += markup.table(["clip", "frames", "tracked", "failed at", "MPJPE (rad)", "MPKPE (mm)"],
                             [[c["clip"], c["frames"], f"{c['tracked'] / c['frames']:.0%}" if c["frames"] else "",
                               c["failure_frame"], c["mpjpe"], c["mpkpe_global"]] for c in first],
                             "lrrrrr")
    return body


def exports(data: Gathered, summary: dict[str, Any]) -> str:
    """The export folders of the run record's ``export`` steps, relative to the run directory: each one's format,
    the selection it holds (or Stage I's kept clips), its clips and frame rate, from the folder's ``export.json``."""
    lock = data.lock
    if lock is None:
        raise Skip("No run record: the export folders are listed for a run directory of `limmt apply`.")
    steps = {name: record for name, record in lock.get("stages", {}).items() if record.get("stage") == "export"}
    if not steps:
        raise Skip("No exports: add an `export:` stage to the spec (e.g. `export: [{type: gmr_pkl, selection: "
                   "auto}]`), or write one with `limmt corpus export`.")
    folder = Path(lock.get("run_dir", "."))
    listed = []
    for name, record in steps.items():
        file = record.get("outputs", {}).get("file")
        entry: dict[str, Any] = {"step": name, "status": record.get("status"),
                                 "folder": str(Path(file).parent) if file else None}
        if file and (folder / file).is_file():
            written = json.loads((folder / file).read_text())
            entry.update({"format": written.get("format"), "selection": written.get("selection"),
                          "clips": len(written.get("clips", [])), "fps": written.get("fps")})
        elif record.get("status") == "done":
            entry["status"] = "missing"  # deleted since: its export.json is gone
        listed.append(entry)
    summary["exports"] = listed
    rows = [[entry["folder"] and f"{entry['folder']}/", entry.get("format"),
             entry.get("selection") or ("kept clips" if "format" in entry else None), entry.get("clips"),
             entry.get("fps") or ("as stored" if "format" in entry else None), entry["step"], entry["status"]]
            for entry in listed]
    return (markup.table(["folder", "format", "clips of", "clips", "fps", "step", "status"], rows, "lllrrll")
            + markup.caption(f"Folders relative to the run directory {folder}; each holds one file per clip and "
                             f"export.json, which lists them."))


def run(data: Gathered, summary: dict[str, Any]) -> str:
    """The run record of ``limmt apply``: its spec, store and versions, and each step with its stage, status, time
    and config hash (the inputs and outputs it lists stay in the summary)."""
    lock = data.lock
    if lock is None:
        raise Skip("No run record: `limmt apply` writes one (limmt.lock in its run directory); run "
                   "`limmt report` on that directory to list its stages here.")
    steps = [{"step": name, **record} for name, record in lock.get("stages", {}).items()]
    spec = lock.get("spec") or {}
    summary["run"] = {"spec": spec, "store": lock.get("store"), "limmt_version": lock.get("limmt_version"),
                      "stages": steps}
    facts = [["spec", " ".join(f"{value}" if key == "path" else f"({key} {value})" for key, value in spec.items())],
             ["store", lock.get("store")], ["limmt", lock.get("limmt_version")]]
    facts += [[key, value] for key, value in lock.items() if key in ("view_of", "sweep", "updated")
              and value is not None]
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
    return (markup.table(None, facts, "ll")
            + markup.table(["step", "stage", "status", "action", "time", "config hash", "more"], rows, "llllrll"))
