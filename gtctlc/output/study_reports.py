"""report.html of a sweep and of a tuning, and their tables in Jupyter.

A sweep's page: what was drawn (distribution, seed, plants), how many runs failed per
controller, the box plot, and the summary table (per controller and metric, all joints
pooled); a tuning's: what was tuned against which cost, the before/after table and the
convergence curve. :func:`sweep_summary_html` and :func:`tune_table_html` are also what
:class:`~gtctlc.study.sweep_result.SweepResult` and
:class:`~gtctlc.study.tune_result.TuneResult` show in Jupyter (``_repr_html_``).
"""

from __future__ import annotations

import html
from typing import TYPE_CHECKING

from gtctlc.output.html import Column, figure, page, table

if TYPE_CHECKING:
    from gtctlc.study.sweep_result import SweepResult
    from gtctlc.study.tune_result import TuneResult

__all__ = ["sweep_report_html", "sweep_result_html", "sweep_summary_html", "tune_report_html",
           "tune_result_html", "tune_table_html"]

_STATS = ("mean", "std", "p5", "p50", "p95")


def _links(names: list[str]) -> str:
    esc = html.escape
    return "<p>" + " · ".join(f"<a href='{esc(n)}'>{esc(n)}</a>" for n in names) + "</p>"


def sweep_summary_html(result: SweepResult) -> str:
    """The summary table (all joints pooled) of the box plot's metrics, with units."""
    from gtctlc.analysis.metrics import METRIC_UNITS, SUMMARY_METRICS

    rows = [dict(r, metric=f"{r['metric']} [{METRIC_UNITS.get(r['metric'], '-')}]")
            for r in result.summary() if r["joint"] == "all" and r["metric"] in SUMMARY_METRICS]
    cols: list[Column | str] = ["controller", "metric", Column("n_runs", "runs"),
                                Column("failure_rate", "failure rate"),
                                *[Column(k) for k in _STATS]]
    return table(rows, cols)


def sweep_result_html(result: SweepResult) -> str:
    """A SweepResult in Jupyter: one line about the sweep, then its summary table."""
    esc = html.escape
    head = (f"<p><b>SweepResult</b>: {esc(result.config.name)}, {len(result.plants)} "
            f"plants × {len(result.controllers)} controllers, {result.finished_runs}/"
            f"{result.total_runs} runs{' (interrupted)' if result.interrupted else ''}</p>")
    return head + sweep_summary_html(result)


def _sweep_intro(result: SweepResult) -> str:
    esc = html.escape
    spec = result.spec
    if spec is None:
        drawn = f"{len(result.plants)} plants given explicitly"
    else:
        inertia = ("with the mass" if spec.inertia_spread is None
                   else f"U[1 ± {spec.inertia_spread:g}]")
        drawn = (f"{spec.n} plants drawn with seed {spec.seed}: link mass scale U[1 ± "
                 f"{spec.mass_spread:g}], inertia scale {inertia}, payload U[0, "
                 f"{spec.payload_max:g}] kg, extra viscous friction U[0, "
                 f"{spec.friction_max:g}] N·m·s/rad, torque noise "
                 f"{'on' if result.noise_power is not None else 'off'}")
    state = ("complete" if result.finished_runs == result.total_runs
             else "INTERRUPTED: the finished runs only")
    return (f"<p>Config <b>{esc(result.config.name)}</b>, {esc(drawn)}. Controllers: "
            f"{esc(', '.join(result.controllers))}; CTC and SMC keep the nominal model. "
            f"{result.finished_runs}/{result.total_runs} runs {state}, on "
            f"{esc(result.backend)} in {result.seconds:.1f} s.</p>")


def sweep_report_html(result: SweepResult, box_plot: str | None) -> str:
    """The sweep folder's report.html.

    Args:
        result: The sweep.
        box_plot: The box plot's file name in the folder (its SVG next to it), or None.
    """
    counts = [{"controller": c, **n} for c, n in result.status_counts().items()]
    parts = [_sweep_intro(result), "<h2>Runs per status</h2>",
             table(counts, ["controller", "ok", "diverged", "error"])]
    if box_plot:
        svg = box_plot.rsplit(".", 1)[0] + ".svg"
        parts += ["<h2>Spread over the plants</h2>",
                  figure(box_plot, "One box per controller (the ok runs; the points are the "
                                   "runs) for each metric (rows) and joint (columns)",
                         link=svg)]
    parts += ["<h2>Summary (all joints pooled)</h2>",
              "<p class='muted'>Over the finite values of the ok runs; failure rate = "
              "(diverged + error) / runs. Per joint and for every metric: summary.csv.</p>",
              sweep_summary_html(result),
              _links(["sweep.csv", "summary.csv", "plants.csv", "sweep.json", "config.toml"])]
    return page(f"gtctlc sweep: {result.config.name}", parts)


def tune_table_html(result: TuneResult) -> str:
    """The before/after table: each tuned gain, then the cost and its parts."""
    return table(result.table(), ["item", "unit", "before", "after"])


def tune_result_html(result: TuneResult) -> str:
    """A TuneResult in Jupyter: one line about the tuning, then the before/after table."""
    esc = html.escape
    head = (f"<p><b>TuneResult</b>: {esc(result.spec.controller)} on "
            f"{esc(result.config.name)}, J {result.before.J:.4g} → {result.after.J:.4g} "
            f"({'improved' if result.improved else 'not improved'}; {result.nit} "
            f"generations, {result.nfev} evaluations)</p>")
    return head + tune_table_html(result)


def tune_report_html(result: TuneResult, convergence: str | None) -> str:
    """The tuning folder's report.html.

    Args:
        result: The tuning.
        convergence: The convergence figure's file name in the folder, or None.
    """
    esc = html.escape
    spec, w = result.spec, result.spec.weights
    plants = "the nominal plant" + (f" and {spec.mc} Monte Carlo plants" if spec.mc else "")
    verdict = ("The tuned gains lower the cost." if result.improved else
               "No better gains were found: the starting gains are kept.")
    intro = (f"<p>Controller <b>{esc(spec.controller)}</b> ({esc(result.ctype)}) of config "
             f"<b>{esc(result.config.name)}</b>, tuned by differential evolution (seed "
             f"{spec.seed}, population {spec.popsize} × dimensions, {result.nit} "
             f"generations, {result.nfev} cost evaluations, {result.seconds:.1f} s on "
             f"{esc(result.backend)}) against J = Σ_joints [{w.itae:g}·ITAE + "
             f"{w.overshoot:g}·overshoot/100 + {w.chattering:g}·chattering] averaged over "
             f"{plants}, horizon {result.horizon_s:g} s; a diverged run costs "
             f"{w.diverged:g}. {verdict}</p>")
    parts = [intro, "<h2>Before and after</h2>", tune_table_html(result)]
    if convergence:
        parts += ["<h2>Convergence</h2>",
                  figure(convergence, "Best cost J after each generation; dashed: J of the "
                                      "starting gains")]
    parts.append(_links(["tuned.toml", "config_tuned.toml", "tune.csv", "tune.json"]))
    return page(f"gtctlc tune: {spec.controller} on {result.config.name}", parts)
