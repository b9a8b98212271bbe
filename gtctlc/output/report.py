"""report.html: one page that links every artefact of a run folder.

It shows the run health (how many runs are ok, flagged and why, diverged), the paper
comparison, the runs that diverged, the metrics table (with links to its CSV/JSON/Markdown;
each row carries its run's status and flags), every figure (PNG, linking the SVG) and
every animation.
"""

from __future__ import annotations

import html
import math
from pathlib import Path
from typing import TYPE_CHECKING

from gtctlc.output.health import health_line

if TYPE_CHECKING:
    from gtctlc.study.suite import SuiteResult

__all__ = ["report_html"]

_STYLE = ("<style>body{font-family:sans-serif;margin:2em;max-width:1200px}"
          "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;"
          "padding:2px 6px}img{max-width:100%}</style></head><body>")


def report_html(result: SuiteResult, folder: Path, comparison: list[dict]) -> str:
    """The page of a run folder being written (its figures/ and animations/ listed).

    Args:
        result: The suite that ran.
        folder: The (staging) run folder, whose figures and animations it links.
        comparison: The rows of :func:`gtctlc.output.comparison.compare_with_paper`.
    """
    cfg = result.experiment.config
    esc = html.escape
    records = result.records
    keys = list(records[0].keys()) if records else []
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>gtctlc run: {esc(cfg.name)}</title>",
        _STYLE,
        f"<h1>gtctlc run: {esc(cfg.name)}</h1><p>{esc(cfg.description)}</p>",
        f"<p>Robot <b>{esc(result.experiment.robot.name)}</b>, seed {cfg.seed}, "
        f"{cfg.simulation.duration} s at control_dt = {cfg.simulation.control_dt} s.</p>",
        f"<p>{esc(health_line(records))} (status and flags of every run: the metrics "
        "table's last columns)</p>",
        "<h2>The paper's claims beside ours</h2>",
        _table(comparison, ["claim", "paper", "ours", "supported", "rule"]),
    ]
    if result.failures:
        parts.append("<h2>Runs that diverged</h2><ul>" + "".join(
            f"<li>{esc(f.message)}</li>" for f in result.failures) + "</ul>")
    parts += ["<h2>Metrics</h2>",
              "<p><a href='metrics.csv'>metrics.csv</a> · <a href='metrics.json'>metrics.json"
              "</a> · <a href='metrics.md'>metrics.md</a></p>", _table(records, keys)]
    parts += _media(folder)
    parts.append("<p><a href='config.toml'>config.toml</a> · <a href='versions.json'>"
                 "versions.json</a> · <a href='manifest.json'>manifest.json</a></p>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _table(rows: list[dict], keys: list[str]) -> str:
    esc = html.escape
    head = "".join(f"<th>{esc(k)}</th>" for k in keys)
    body = []
    for r in rows:
        cells = []
        for k in keys:
            v = r.get(k, "")
            if isinstance(v, float):
                v = "nan" if math.isnan(v) else f"{v:.4g}"
            elif isinstance(v, list):  # flags
                v = ", ".join(map(str, v))
            elif v is True or v is False or v is None:
                v = {True: "yes", False: "no", None: "n/a"}[v]
            cells.append(f"<td>{esc(str(v))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def _media(folder: Path) -> list[str]:
    """The figures (PNG linking SVG) and animations sections, when there are any."""
    esc = html.escape
    figs = sorted((folder / "figures").glob("*.png")) if (folder / "figures").is_dir() else []
    anims = (sorted((folder / "animations").glob("*.html"))
             if (folder / "animations").is_dir() else [])
    parts = []
    if figs:
        parts.append("<h2>Figures</h2>")
        for p in figs:
            svg = p.with_suffix(".svg").name
            parts.append(f"<h3>{esc(p.stem)}</h3><a href='figures/{esc(svg)}'>"
                         f"<img src='figures/{esc(p.name)}' alt='{esc(p.stem)}'></a>")
    if anims:
        parts.append("<h2>Animations (Meshcat, offline)</h2><ul>" + "".join(
            f"<li><a href='animations/{esc(p.name)}'>{esc(p.stem)}</a></li>" for p in anims)
            + "</ul>")
    return parts
