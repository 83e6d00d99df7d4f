"""The report's per-clip table: each clip's name, source, split, length and labels, what Stage I made of it (outcome,
score, keep, reason and every term in its unit), its complexity and the selections it is in. The rows go into the
page as JSON; a small inline script draws them a page at a time, sorts them by the column whose header is clicked
and filters them as the filter box says (no server, nothing fetched: it works from ``file://``).

The filter is conditions joined by ``and``: ``COLUMN OP VALUE`` with OP one of ``< <= > >= == !=`` (numbers compare
as numbers, ``keep == false``, text ignores case) or ``~`` (contains), ``selections == NAME`` for membership, and any
other text matches rows that contain it anywhere, e.g. ``keep == false and s_phy < 95`` or ``jump``.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from limmt.report import markup
from limmt.report.gather import LABELS, Gathered, Skip
from limmt.report.numbers import sample

TABLE_ROWS = 10_000
"""The page holds at most this many clips (a stable sample of a larger store), so it stays a few MB."""
PAGE_ROWS = 100
"""Rows drawn at once; the buttons page through the rest."""
COMPLEXITY = "scores/complexity"
"""Stage III's stored complexity column, shown where the store has it (the table computes none)."""

SCRIPT = """
(() => {
  const data = JSON.parse(document.getElementById("clips-data").textContent);
  const columns = data.columns, rows = data.rows, pageRows = data.page_rows;
  const table = document.getElementById("clips-table"), body = table.tBodies[0];
  const input = document.getElementById("clips-filter"), status = document.getElementById("clips-status");
  const problem = document.getElementById("clips-problem");
  const previous = document.getElementById("clips-previous"), next = document.getElementById("clips-next");
  const compare = {"<": c => c < 0, "<=": c => c <= 0, ">": c => c > 0, ">=": c => c >= 0, "==": c => c === 0,
                   "!=": c => c !== 0};
  let shown = rows, sortColumn = -1, descending = false, page = 0;

  const text = (value, column) => value === null ? "-" : column.kind === "number" ? String(+value.toPrecision(4))
    : column.kind === "list" ? value.join(", ") : String(value);
  const find = name => columns.findIndex(c => [c.key, c.label].some(n => n.toLowerCase() === name.toLowerCase()));

  function condition(part) {
    const match = /^([A-Za-z_][\\w.:/-]*)\\s*(<=|>=|==|!=|<|>|~)\\s*(.*)$/.exec(part);
    const index = match ? find(match[1]) : -1;
    if (index < 0) {
      const needle = part.toLowerCase();
      return row => row.some((value, i) => text(value, columns[i]).toLowerCase().includes(needle));
    }
    const column = columns[index], op = match[2], wanted = match[3].replace(/^(["'])(.*)\\1$/, "$2");
    const lowered = wanted.toLowerCase();
    if (op === "~") return row => text(row[index], column).toLowerCase().includes(lowered);
    if (column.kind === "list") {
      if (op !== "==" && op !== "!=") throw new Error(`${column.key}: use == NAME, != NAME or ~ TEXT`);
      return row => row[index].includes(wanted) === (op === "==");
    }
    if (column.kind === "bool") {
      if ((op !== "==" && op !== "!=") || !["true", "false"].includes(lowered))
        throw new Error(`${column.key} is true or false: use == true, == false or != ...`);
      return row => row[index] !== null && compare[op](Number(row[index]) - Number(lowered === "true"));
    }
    if (column.kind === "number") {
      const bound = Number(wanted);
      if (wanted === "" || Number.isNaN(bound)) throw new Error(`${column.key} ${op} needs a number, not "${wanted}"`);
      return row => row[index] !== null && compare[op](row[index] - bound);
    }
    return row => row[index] !== null && compare[op](String(row[index]).toLowerCase().localeCompare(lowered));
  }

  function order(list) {
    if (sortColumn < 0) return list;
    const column = columns[sortColumn], sign = descending ? -1 : 1;
    return list.slice().sort((x, y) => {
      const a = x[sortColumn], b = y[sortColumn];
      if (a === null || b === null) return (a === null) - (b === null);  // missing values last, either way
      if (column.kind === "number" || column.kind === "bool") return sign * (a - b);
      return sign * text(a, column).localeCompare(text(b, column));
    });
  }

  function draw() {
    const start = page * pageRows, end = Math.min(start + pageRows, shown.length);
    body.replaceChildren(...shown.slice(start, end).map(row => {
      const tr = document.createElement("tr");
      row.forEach((value, i) => {
        const td = tr.insertCell();
        td.textContent = text(value, columns[i]);
        td.className = columns[i].kind === "number" ? "r" : columns[i].wrap ? "wrap" : "";
      });
      return tr;
    }));
    status.textContent = (shown.length ? `${start + 1}–${end} of ${shown.length} matching` : "no clip matches")
      + ` (${rows.length} in the table)`;
    previous.disabled = page === 0;
    next.disabled = end >= shown.length;
  }

  function update() {
    problem.textContent = "";
    try {
      const tests = input.value.split(/\\s+and\\s+/i).map(part => part.trim()).filter(part => part).map(condition);
      shown = order(rows.filter(row => tests.every(test => test(row))));
    } catch (error) {
      problem.textContent = error.message;
      shown = [];
    }
    page = 0;
    draw();
  }

  Array.from(table.tHead.rows[0].cells).forEach((th, i) => th.addEventListener("click", () => {
    descending = sortColumn === i && !descending;
    sortColumn = i;
    for (const other of table.tHead.rows[0].cells) other.removeAttribute("aria-sort");
    th.setAttribute("aria-sort", descending ? "descending" : "ascending");
    shown = order(shown);
    page = 0;
    draw();
  }));
  input.addEventListener("input", update);
  previous.addEventListener("click", () => { page -= 1; draw(); });
  next.addEventListener("click", () => { page += 1; draw(); });
  update();
})();
"""


def clip_table(data: Gathered, summary: dict[str, Any]) -> str:
    """The table of every clip (see the module), or of a stable sample of ``TABLE_ROWS`` of them in a larger store;
    ``summary["clips"]`` says how many it holds and its columns."""
    clips = data.corpus.n_clips
    if not clips:
        raise Skip("The store holds no clips: add some with `limmt corpus import`.")
    columns, values = _columns(data, sample(clips, TABLE_ROWS))
    rows = [[_plain(value) for value in row] for row in zip(*values, strict=True)]
    summary["clips"] = {"clips": clips, "rows": len(rows), "columns": [column["key"] for column in columns]}
    payload = json.dumps({"columns": columns, "rows": rows, "page_rows": PAGE_ROWS}, allow_nan=False,
                         separators=(",", ":"))
    payload = payload.replace("<", "\\u003c")  # still JSON, and no string in it can end the script element early
    head = "".join(f'<th title="filter as {markup.escape(column["key"])}">{markup.escape(column["label"])}</th>'
                   for column in columns)
    keys = ", ".join(f"`{column['key']}`" for column in columns)
    sampled = (markup.note(f"The store holds {clips:,} clips: the table holds a stable sample of {len(rows):,} of "
                           f"them; `limmt corpus ls {data.corpus.path}` lists every one.")
               if len(rows) < clips else "")
    return (sampled
            + '<p><label>Filter <input id="clips-filter" type="search" size="50" '
              'placeholder="keep == false and s_phy &lt; 95"></label> '
              '<button id="clips-previous" type="button">previous</button> '
              '<button id="clips-next" type="button">next</button> <span id="clips-status"></span> '
              '<span id="clips-problem" class="problem"></span></p>'
            + markup.caption(f"Click a header to sort by it (again for descending). The filter is conditions joined "
                             f"by `and`: `COLUMN OP VALUE` with OP one of < <= > >= == != (numbers as numbers, "
                             f"`keep == false`, text ignoring case) or ~ (contains), `selections == NAME` for the "
                             f"clips in a selection, and any other text matches the rows that contain it. "
                             f"Columns: {keys}.")
            + f'<div class="wide"><table id="clips-table"><thead><tr>{head}</tr></thead><tbody></tbody></table></div>'
            + '<noscript><p class="note">The table needs JavaScript; its rows are in this page\'s source.</p>'
              '</noscript>'
            + f'<script type="application/json" id="clips-data">{payload}</script>'
            + f"<script>{SCRIPT}</script>")


def _columns(data: Gathered, shown: np.ndarray) -> tuple[list[dict[str, Any]], list[list[Any]]]:
    """The table's columns (key, label, kind: ``text``, ``number``, ``bool`` or ``list``; ``wrap`` for long text,
    which the page wraps while other cells stay on one line) and each one's values for the ``shown`` clips."""
    corpus = data.corpus
    columns: list[dict[str, Any]] = []
    values: list[list[Any]] = []

    def add(key: str, label: str, kind: str, column: np.ndarray | list[Any], wrap: bool = False) -> None:
        """A column, from its value for every clip of the store."""
        columns.append({"key": key, "label": label, "kind": kind, **({"wrap": True} if wrap else {})})
        # Indexing a list as a list: as an array, a million reasons would be padded to the longest.
        values.append([column[i] for i in shown.tolist()] if isinstance(column, list) else column[shown].tolist())

    add("name", "name", "text", data.names)
    add("source", "source", "text", corpus.clip_column("source"))
    add("split", "split", "text", corpus.clip_column("split"))
    add("length_s", "length (s)", "number", corpus.clip_column("length") / corpus.clip_column("fps"))
    for label in LABELS:
        found = data.label(label)
        if found is not None:
            add(label, label, "text", found)
    try:
        stage = data.stage_one
    except Skip:
        stage = None  # not scored yet: the clips without Stage I's columns
    if stage is not None:
        add("outcome", "outcome", "text", stage.outcomes())
        if stage.score is not None:
            assert stage.score_key is not None
            add(stage.score_key, stage.score_label, "number", stage.score)
        add("keep", "keep", "bool", stage.keep)
        if stage.reason is not None:
            add("reason", "reason", "text", stage.reason, wrap=True)
        for term in stage.terms:
            if term.values is not None:
                add(term.name, f"{term.name} ({term.unit})" if term.unit else term.name, "number", term.values)
    if COMPLEXITY in data.columns:
        add("complexity", "complexity (rad²/s²)", "number", corpus.read_column(COMPLEXITY))
    inside = {info.name: np.isin(shown, corpus.read_selection(info.name)) for info in corpus.selections()}
    columns.append({"key": "selections", "label": "selections", "kind": "list"})
    values.append([[name for name, member in inside.items() if member[row]] for row in range(shown.size)])
    return columns, values


def _plain(value: Any) -> Any:
    """A cell for JSON: numbers to 6 significant digits (the page shows 4), NaN and inf as null."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(f"{value:.6g}") if math.isfinite(value) else None
    return value if isinstance(value, list) else str(value)
