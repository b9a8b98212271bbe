"""report.html of a bench: the leaderboard, the protocol, success against level.

The page shows the leaderboard (controllers × criteria, scores [%], best overall first),
the success spec and the task set it was judged on, each criterion's levels, the
criteria not run (those waiting for the realistic loop; those an interrupt cut), and a
figure per criterion: the share of the tasks each controller passed at each level
(``figures/bench_<criterion>.png``). Every name is escaped.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from gtctlc.bench.result import BenchResult

__all__ = ["success_by_level", "write_report"]


def success_by_level(result: BenchResult, criterion: str) -> dict[str, list[tuple[float, float]]]:
    """Per controller, (level, share of the tasks passed [%]) in level order."""
    out: dict[str, list[tuple[float, float]]] = {}
    for name in result.controllers:
        rows = [r for r in result.rows if r["criterion"] == criterion and r["controller"] == name]
        levels = sorted({(r["level_index"], r["level"]) for r in rows})
        out[name] = [(x, 100.0 * sum(bool(r["success"]) for r in rows if r["level_index"] == i)
                      / sum(1 for r in rows if r["level_index"] == i)) for i, x in levels]
    return out


def _figure(result: BenchResult, criterion: str, folder: Path) -> Path:
    from matplotlib.figure import Figure

    from gtctlc.bench.criteria import criterion as row
    from gtctlc.plots import controller_color

    c = row(criterion)
    fig = Figure(figsize=(6.4, 3.6), layout="constrained")
    ax = fig.subplots()
    for i, (name, points) in enumerate(success_by_level(result, criterion).items()):
        if points:
            xs, ys = zip(*points, strict=True)
            ax.plot(xs, ys, marker="o", ms=3, lw=1.2, label=name,
                    color=controller_color(name, i))
    ax.set_xlabel(f"{c.title} [{c.unit}]")
    ax.set_ylabel("tasks passed [%]")
    ax.set_ylim(-5, 105)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncols=2)
    path = folder / "figures" / f"bench_{criterion}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    return path


def _protocol(result: BenchResult) -> list[str]:
    from gtctlc.bench.criteria import PENDING, criterion
    from gtctlc.bench.runs import post_transient_start
    from gtctlc.bench.tasks import run_duration, task_amplitude

    b, esc = result.config.bench, html.escape
    t_tr = post_transient_start(result.config)
    dur, travel = run_duration(result.config), task_amplitude(result.config)
    parts = ["<h2>Protocol</h2>",
             f"<p>Tasks: {esc(', '.join(b.tasks))} (travel {esc(str(travel))} rad or m per "
             f"joint; {dur:g} s per run). A run succeeds if it does not diverge and, on every "
             f"joint: post-transient RMS error (t ≥ {t_tr:g} s) ≤ {b.rms_pct:g} % of the "
             f"travel; |e_ss| ≤ {b.ess_pct:g} % and overshoot ≤ {b.overshoot_pct:g} % "
             f"(step and quintic); saturation ≤ {b.saturation_pct:g} % of the samples; "
             f"no health flag of {esc(', '.join(b.fail_flags) or 'none')}. "
             "Score = % of a criterion's runs (levels × tasks) that succeeded; overall = "
             "the mean over the criteria.</p>", "<ul>"]
    for name in result.criteria:
        c = criterion(name)
        levels = ", ".join(f"{x:.3g}" for x in c.levels(b, b.levels))
        parts.append(f"<li><b>{esc(name)}</b>: {esc(c.title)}, levels [{esc(c.unit)}]: "
                     f"{esc(levels)}</li>")
    parts.append("</ul>")
    missing = [f"{esc(k)} ({esc(v)}): not yet available" for k, v in PENDING.items()]
    missing += [f"{esc(k)}: not run (interrupted)" for k in result.not_run]
    parts.append("<p>Criteria of the protocol not in this score: " + "; ".join(missing)
                 + ".</p>" if missing else "<p>Every criterion of the protocol is in this "
                 "score.</p>")
    return parts


def write_report(result: BenchResult, folder: Path, *, figures: bool = True) -> list[Path]:
    """Write report.html (and its figures) into folder; returns the paths written."""
    from gtctlc.output.html import Column, figure, page, table

    esc = html.escape
    cols = [Column("controller"), *(Column(c, unit="%") for c in result.criteria),
            Column("overall", unit="%")]
    state = (" <b>INTERRUPTED</b>: only the criteria that finished are scored."
             if result.interrupted else "")
    parts = [f"<p class='muted'>{esc(result.config.name)}: {len(result.rows)} runs on "
             f"{esc(result.backend)} in {result.seconds:.1f} s.{state}</p>",
             "<h2>Leaderboard</h2>", table(result.leaderboard(), cols, scroll=True)]
    parts += _protocol(result)
    paths = []
    if figures and result.rows:
        parts.append("<h2>Success against level</h2>")
        for name in result.criteria:
            p = _figure(result, name, folder)
            paths.append(p)
            parts.append(figure(f"figures/{p.name}", f"{name}: share of the tasks passed "
                                "per level, per controller"))
    out = folder / "report.html"
    out.write_text(page(f"Robustness bench: {result.config.name}", parts), encoding="utf-8")
    return [*paths, out]
