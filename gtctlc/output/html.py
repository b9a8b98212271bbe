"""The pieces of every HTML page gtctlc writes: the page, tables, numbers, figures.

One style for report.html, the sweep's and the tuner's reports and the Jupyter views
(``_repr_html_``): a page no wider than the window (wide tables scroll inside their own
box, figures shrink to fit), numbers to 4 significant digits, and 0 for a value under
the resolution a metric can be told apart at.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["CSS", "Column", "figure", "number", "page", "table"]

CSS = """
body{font:15px/1.45 system-ui,-apple-system,"Segoe UI",sans-serif;color:#111;margin:0 auto;
 padding:1.2em 2em 3em;max-width:1180px;box-sizing:border-box}
h1{font-size:1.55em;margin:.4em 0}h2{font-size:1.25em;margin-top:1.8em;
 border-bottom:1px solid #ddd;padding-bottom:.15em}h3{font-size:1.05em;margin-top:1.3em}
p,li,dd{max-width:60em}.muted{color:#555}
.scroll{overflow-x:auto;max-width:100%;border:1px solid #e3e3e3;margin:.5em 0}
table{border-collapse:collapse;font-size:13px;margin:.5em 0}
.scroll table{margin:0}
th,td{border:1px solid #ccc;padding:3px 8px;text-align:right;white-space:nowrap}
th{background:#f4f4f4;font-weight:600}th.text,td.text{text-align:left}
tr.flagged td{background:#fff6dd}tr.diverged td{background:#fde4e4}
figure{margin:1em 0}figure img{max-width:100%;height:auto;border:1px solid #eee}
figcaption{color:#444;font-size:13px}
dl.defs{display:grid;grid-template-columns:max-content 1fr;gap:.2em 1em}
dl.defs dt{font-weight:600}dl.defs dd{margin:0}
a.thumb img{width:360px;max-width:100%;height:auto;border:1px solid #ccc}
"""


def page(title: str, parts: Sequence[str]) -> str:
    """A whole HTML document: the title as heading, then the parts (HTML) in order."""
    esc = html.escape
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{esc(title)}</title><style>{CSS}</style></head><body>\n"
            f"<h1>{esc(title)}</h1>\n" + "\n".join(parts) + "\n</body></html>\n")


def number(value: object, *, digits: int = 4, resolution: float = 0.0) -> str:
    """A value for a table: 4 significant digits, ``0`` below ``resolution`` (so that
    1.7e-11 % reads as 0), ``—`` for NaN, yes/no for booleans, text as it is."""
    if value is None:
        return ""
    if value is True or value is False:
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "—"
        if math.isinf(value):
            return "∞" if value > 0 else "−∞"
        if abs(value) < resolution or value == 0:
            return "0"
        return f"{value:.{digits}g}"
    return str(value)


@dataclass(frozen=True)
class Column:
    """One table column: the record key, its heading, its unit and the resolution of
    its values (values under it print as 0)."""

    key: str
    header: str = ""
    unit: str = ""
    resolution: float = 0.0

    def heading(self) -> str:
        label = self.header or self.key
        return f"{label} [{self.unit}]" if self.unit else label


def table(rows: Sequence[dict], columns: Sequence[Column | str], *, scroll: bool = False,
          row_class: str | None = None, numeric: Sequence[str] = ()) -> str:
    """An HTML table of records; text columns left-aligned, numbers right-aligned.

    Args:
        rows: The records.
        columns: Which keys, in order (a plain key is a Column with no unit).
        scroll: Wrap it in a box that scrolls sideways instead of widening the page.
        row_class: A record key whose value becomes the row's CSS class (e.g. a
            status: ``flagged`` and ``diverged`` rows are tinted).
        numeric: Keys right-aligned as numbers although their cells are text (numbers
            formatted beforehand, e.g. a summary's "6.468 (joint3)").
    """
    esc = html.escape
    cols = [c if isinstance(c, Column) else Column(c) for c in columns]
    text_cols = {c.key for c in cols if c.key not in numeric and all(
        isinstance(r.get(c.key), str) or r.get(c.key) is None for r in rows)}
    head = "".join(f"<th class='{'text' if c.key in text_cols else 'num'}'>"
                   f"{esc(c.heading())}</th>" for c in cols)
    body = []
    for r in rows:
        cls = f" class='{esc(str(r.get(row_class, '')))}'" if row_class else ""
        cells = "".join(
            f"<td class='{'text' if c.key in text_cols else 'num'}'>"
            f"{esc(number(r.get(c.key), resolution=c.resolution))}</td>" for c in cols)
        body.append(f"<tr{cls}>{cells}</tr>")
    out = f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"
    return f"<div class='scroll'>{out}</div>" if scroll else out


def figure(src: str, caption: str, *, link: str | None = None) -> str:
    """A figure (an image, linking to ``link`` if given) with its caption."""
    esc = html.escape
    img = f"<img src='{esc(src)}' alt='{esc(caption)}'>"
    if link:
        img = f"<a href='{esc(link)}'>{img}</a>"
    return f"<figure>{img}<figcaption>{esc(caption)}</figcaption></figure>"
