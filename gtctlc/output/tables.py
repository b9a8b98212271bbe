"""Tables of records as files: metrics.json, .csv and .md, and the comparison's Markdown.

The records are :mod:`gtctlc.analysis`'s (one dict per scenario × controller × joint);
this module only writes them: JSON with NaN as null, CSV at full precision (a text cell
a spreadsheet would run as a formula quoted, :func:`~gtctlc.output.cells.csv_cell`),
Markdown at 4 significant digits (no cell can open HTML or end its cell,
:func:`~gtctlc.output.cells.markdown_cell`).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path

from gtctlc.analysis.comparison import COLUMNS
from gtctlc.analysis.metrics import ID_KEYS, METRIC_KEYS, PAIRED_KEYS
from gtctlc.output.cells import csv_cell, markdown_cell

__all__ = ["comparison_markdown", "records_to_csv", "records_to_markdown", "write_metrics"]


def _keys(records: Sequence[dict]) -> list[str]:
    keys = list(ID_KEYS) + [k for k in (*METRIC_KEYS, *PAIRED_KEYS)
                            if any(k in r for r in records)]
    for r in records:
        keys += [k for k in r if k not in keys]
    return keys


def _fmt(value) -> str:
    if isinstance(value, list):  # flags
        return ", ".join(map(str, value))
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return f"{value:.4g}"
    return str(value)


def records_to_csv(records: Sequence[dict], first: Sequence[str] = ()) -> str:
    """The records as CSV text (full precision; a list, e.g. flags, joined by ";"; text
    that a spreadsheet would run as a formula quoted, :func:`~gtctlc.output.cells.csv_cell`),
    the columns ``first`` before the others."""
    buf = io.StringIO()
    keys = [*first, *(k for k in _keys(records) if k not in first)]
    writer = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    for r in records:
        writer.writerow({k: (repr(v) if isinstance(v, float) else
                             csv_cell(";".join(map(str, v)) if isinstance(v, list) else v))
                         for k, v in r.items()})
    return buf.getvalue()


def records_to_markdown(records: Sequence[dict], keys: Sequence[str] | None = None) -> str:
    """The records as a GitHub-flavoured Markdown table (4 significant digits; no cell
    can open an HTML tag or end its cell, :func:`~gtctlc.output.cells.markdown_cell`)."""
    keys = list(keys or _keys(records))
    lines = ["| " + " | ".join(map(markdown_cell, keys)) + " |", "|" + "---|" * len(keys)]
    for r in records:
        lines.append("| " + " | ".join(markdown_cell(_fmt(r.get(k, ""))) for k in keys) + " |")
    return "\n".join(lines) + "\n"


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_metrics(records: Sequence[dict], folder: str | Path, stem: str = "metrics") -> list[Path]:
    """Write ``<stem>.json`` (NaN as null), ``<stem>.csv`` and ``<stem>.md`` into folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    json_path = folder / f"{stem}.json"
    json_path.write_text(json.dumps([{k: _json_safe(v) for k, v in r.items()}
                                     for r in records], indent=1) + "\n")
    csv_path = folder / f"{stem}.csv"
    csv_path.write_text(records_to_csv(records), encoding="utf-8")
    md_path = folder / f"{stem}.md"
    md_path.write_text(records_to_markdown(records), encoding="utf-8")
    return [json_path, csv_path, md_path]


def comparison_markdown(rows: list[dict]) -> str:
    """The comparison with the paper as a Markdown table (a sentence when there is none)."""
    if not rows:
        return ("This config does not declare itself the paper's experiment "
                "(paper_experiment = true): nothing is compared with the paper.\n")
    return records_to_markdown(rows, list(COLUMNS))
