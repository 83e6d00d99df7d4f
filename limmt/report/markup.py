"""The HTML of the report pages: the page around the sections (its style sheet and table of contents), tables,
notes and captions. Everything here escapes what it is given; backquoted commands become ``<code>``."""

from __future__ import annotations

import html
import math
import re
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

CSS = """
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
.wide { overflow-x: auto; }
#clips-table th { cursor: pointer; white-space: nowrap; }
#clips-table td { white-space: nowrap; }
#clips-table td.wrap { white-space: normal; min-width: 22em; }
#clips-table th[aria-sort=ascending]::after { content: " ▲"; }
#clips-table th[aria-sort=descending]::after { content: " ▼"; }
.problem { color: #b00020; }
"""

Section = tuple[str, str, str]
"""(key, heading, HTML body) of one section of a page; the key is its anchor."""


def page(title: str, meta: dict[str, Any], sections: Sequence[Section]) -> str:
    """The whole page: heading, a line of ``meta`` (its ``store``, ``limmt_version`` and ``created``), a table of
    contents and the sections."""
    links = "".join(f'<li><a href="#{key}">{html.escape(heading)}</a></li>' for key, heading, _ in sections)
    parts = "".join(f'<section id="{key}"><h2>{html.escape(heading)}</h2>{body}</section>'
                    for key, heading, body in sections)
    line = (f"{html.escape(meta['store'])} · limmt {html.escape(meta['limmt_version'])} · "
            f"{html.escape(meta['created'])}")
    return ("<!DOCTYPE html>\n"
            f'<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f'<meta name="viewport" content="width=device-width, initial-scale=1"><style>{CSS}</style></head>'
            f'<body><h1>{html.escape(title)}</h1><p class="meta">{line}</p><nav><ol>{links}</ol></nav>{parts}'
            "</body></html>\n")


def table(headers: Sequence[str] | None, rows: Iterable[Sequence[Any]], align: str, *,
          raw_first: bool = False) -> str:
    """An HTML table (without a header row when ``headers`` is None, its first column then the row's name);
    ``align`` has an ``l`` or ``r`` per column; numbers are formatted, text escaped, and the first cell of each row
    left as HTML when ``raw_first``."""
    body = []
    for row in rows:
        cells = []
        for column, value in enumerate(row):
            text = value if raw_first and column == 0 else cell(value)
            if headers is None and column == 0:
                cells.append(f"<th>{text}</th>")
            else:
                cells.append(f'<td class="r">{text}</td>' if align[column] == "r" else f"<td>{text}</td>")
        body.append(f"<tr>{''.join(cells)}</tr>")
    if headers is None:
        return f"<table><tbody>{''.join(body)}</tbody></table>"
    head = "".join(f"<th>{html.escape(header)}</th>" for header in headers)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def cell(value: Any) -> str:
    """One table cell's text: ``-`` for a missing or non-finite number, numbers with separators, text escaped."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return f"{value:,}"
    if isinstance(value, (float, np.floating)):
        return f"{value:,.4g}" if abs(value) < 1e6 else f"{value:.3e}"
    return code(html.escape(str(value)))


def code(escaped: str) -> str:
    """Backquoted commands in already escaped text as <code>."""
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", escaped)


def note(text: str) -> str:
    """A highlighted remark: a missing input and the command that makes it, or a caveat."""
    return f'<p class="note">{code(html.escape(text))}</p>'


def caption(text: str) -> str:
    return f'<p class="caption">{code(html.escape(text))}</p>'


def swatch(colour: str) -> str:
    """A small square of a selection's colour, to put before its name."""
    return f'<span class="swatch" style="background: {colour}"></span>'


def escape(text: Any) -> str:
    return html.escape(str(text))
