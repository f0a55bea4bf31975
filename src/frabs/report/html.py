"""The reproduction report: one self-contained HTML page (figures embedded).

The page lists each claim of the paper with the paper's number, ours and
whether it holds, then every table and figure. It has no external resource
(figures are inline PNG data URIs), so it opens anywhere; a small script
checks on load that every figure decoded and marks ``<body data-ready>``,
and reports a broken figure on the console.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Claim:
    """One qualitative claim of the paper and what we found."""

    key: str
    text: str  # the claim, in the paper's words where possible
    paper: str  # what the paper reports
    ours: str  # what we measured
    holds: bool


@dataclass(frozen=True)
class Table:
    """A table of the report."""

    key: str
    title: str
    headers: Sequence[str]
    rows: Sequence[Sequence[object]]
    note: str = ""


@dataclass(frozen=True)
class Figure:
    """A figure of the report (a PNG file)."""

    key: str
    title: str
    path: Path
    caption: str = ""


_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2rem auto; max-width: 1100px;
       color: #1b1b1b; line-height: 1.45; }
h1 { margin-bottom: 0.2rem; } h2 { margin-top: 2.2rem; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.92rem; }
th, td { border: 1px solid #ccc; padding: 0.3rem 0.6rem; text-align: right; }
th { background: #f3f3f3; } td:first-child, th:first-child { text-align: left; }
.holds { color: #116611; font-weight: 600; } .fails { color: #aa1111; font-weight: 600; }
figure { margin: 1rem 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption, .note { color: #555; font-size: 0.9rem; }
.meta { color: #666; font-size: 0.9rem; }
"""

_SCRIPT = """
window.addEventListener("load", function () {
  var images = document.querySelectorAll("figure img");
  var broken = 0;
  images.forEach(function (img) {
    if (!img.complete || img.naturalWidth === 0) {
      broken += 1;
      console.error("figure did not load: " + img.alt);
    }
  });
  document.body.dataset.figures = String(images.length - broken);
  document.body.dataset.ready = broken === 0 ? "1" : "0";
});
"""


def _cell(value: object) -> str:
    if isinstance(value, float):
        return html.escape(f"{value:.4g}")
    if value is None:
        return "&ndash;"
    return html.escape(str(value))


def table_html(table: Table) -> str:
    """One table as HTML."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in table.headers)
    body = "".join(
        "<tr>" + "".join(f"<td>{_cell(v)}</td>" for v in row) + "</tr>" for row in table.rows
    )
    note = f'<p class="note">{html.escape(table.note)}</p>' if table.note else ""
    return (
        f'<h3 id="table-{html.escape(table.key)}">{html.escape(table.title)}</h3>'
        f'<table data-table="{html.escape(table.key)}"><thead><tr>{head}</tr></thead>'
        f"<tbody>{body}</tbody></table>{note}"
    )


def figure_html(figure: Figure) -> str:
    """One figure, embedded as a PNG data URI."""
    data = base64.b64encode(Path(figure.path).read_bytes()).decode("ascii")
    caption = html.escape(figure.caption or figure.title)
    return (
        f'<figure data-figure="{html.escape(figure.key)}">'
        f'<img alt="{html.escape(figure.title)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{caption}</figcaption></figure>"
    )


def render(
    title: str,
    meta: Mapping[str, object],
    claims: Sequence[Claim],
    sections: Sequence[tuple[str, Sequence[Table], Sequence[Figure], str]],
) -> str:
    """The whole page: header, the claims table, then each section's text, tables, figures."""
    rows = "".join(
        f'<tr data-claim="{html.escape(c.key)}"><td>{html.escape(c.text)}</td>'
        f"<td>{html.escape(c.paper)}</td><td>{html.escape(c.ours)}</td>"
        f'<td class="{"holds" if c.holds else "fails"}">'
        f"{'holds' if c.holds else 'does not hold'}</td></tr>"
        for c in claims
    )
    held = sum(c.holds for c in claims)
    meta_html = " &middot; ".join(
        f"{html.escape(str(k))}: {html.escape(str(v))}" for k, v in meta.items()
    )
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head>",
        '<body data-ready="0">',
        f"<h1>{html.escape(title)}</h1>",
        f'<p class="meta">{meta_html}</p>',
        f"<h2>The paper's claims</h2><p>{held} of {len(claims)} hold in this run.</p>",
        '<table data-table="claims"><thead><tr><th>claim</th><th>paper</th><th>frabs</th>'
        f"<th>verdict</th></tr></thead><tbody>{rows}</tbody></table>",
    ]
    for heading, tables, figures, text in sections:
        parts.append(f"<h2>{html.escape(heading)}</h2>")
        if text:
            parts.append(f"<p>{html.escape(text)}</p>")
        parts.extend(table_html(t) for t in tables)
        parts.extend(figure_html(f) for f in figures)
    parts.append(f"<script>{_SCRIPT}</script></body></html>")
    return "\n".join(parts)
