"""Every matplotlib figure: tracking, tracking error, torque (chattering), sweep boxes.

The trace figures take a list of Traces (one per controller, same scenario) and draw one
axes per joint; :func:`plot_sweep` draws a sweep's table. Each returns its Figure; pass
``axes`` to draw into existing axes instead. Nothing here displays a window: figures are
saved by :func:`save_figure` (PNG and SVG) and shown inline by Jupyter. matplotlib is
imported lazily with the Agg backend when no backend was chosen. Colours are the
controller families' (:mod:`gtctlc.controllers.registry`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from gtctlc.controllers.registry import FAMILIES
from gtctlc.sim.trace import Trace

__all__ = ["COLORS", "plot_error", "plot_sweep", "plot_torque", "plot_tracking", "save_figure"]

#: One colour per controller family (the registry's), stable across figures.
COLORS = {f.type: f.color for f in FAMILIES}
_FALLBACK = ["#e377c2", "#7f7f7f", "#bcbd22", "#17becf"]


def _pyplot():
    """pyplot, on the Agg backend unless the user chose one (MPLBACKEND, e.g. Jupyter's
    inline backend, or pyplot already imported). Deciding this without asking matplotlib
    for its backend avoids its auto-detection, which imports GUI and IPython modules."""
    import os
    import sys

    import matplotlib

    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _color(name: str, i: int) -> str:
    return COLORS.get(name, _FALLBACK[i % len(_FALLBACK)])


def _window(tr: Trace, t_max: float | None) -> slice:
    """Samples with t ≤ t_max (all when None)."""
    if t_max is None:
        return slice(None)
    return slice(0, int(np.searchsorted(tr.t, t_max, side="right")))


def _envelope(t: np.ndarray, y: np.ndarray, max_points: int = 4000):
    """At most ~max_points samples that keep every bin's min and max (so a chattering
    band looks the same), or the signal itself when it is short enough."""
    if t.size <= max_points:
        return t, y
    bins = max_points // 2
    edges = np.linspace(0, t.size, bins + 1).astype(np.intp)
    lo = np.minimum.reduceat(y, edges[:-1])
    hi = np.maximum.reduceat(y, edges[:-1])
    tt = np.repeat(t[edges[:-1]], 2)
    yy = np.empty(2 * bins)
    yy[0::2], yy[1::2] = lo, hi
    return tt, yy


def _axes(traces: Sequence[Trace], axes, title: str):
    if not traces:
        raise ValueError("no traces to plot")
    n = traces[0].n
    if axes is None:
        plt = _pyplot()
        fig, axes = plt.subplots(n, 1, figsize=(8, 2.4 * n + 0.6), sharex=True, squeeze=False)
        axes = axes[:, 0]
        fig.suptitle(title)
    else:
        axes = np.atleast_1d(axes)
        fig = axes[0].figure
    return fig, axes


def _finish(fig, axes, legend_loc: str, ncol: int):
    """Grid, legend on the first axes, time label on the last, tight layout."""
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc=legend_loc, fontsize="small", ncol=ncol)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def plot_tracking(traces: Sequence[Trace], axes=None, title: str | None = None,
                  t_max: float | None = None):
    """Joint positions q(t) of every controller against the reference q_d(t) [rad].

    Args:
        traces: One per controller, same scenario.
        axes: One matplotlib Axes per joint to draw into (default: a new figure).
        title: Figure title.
        t_max: Show only t ≤ t_max [s] (default: the whole run).
    """
    scenario = traces[0].scenario if traces else ""
    fig, axes = _axes(traces, axes, title or f"{scenario}: step tracking")
    for j, ax in enumerate(axes):
        w = _window(traces[0], t_max)
        ax.plot(traces[0].t[w], traces[0].q_d[w, j], "k--", lw=1.0, label="reference")
        for i, tr in enumerate(traces):
            w = _window(tr, t_max)
            ax.plot(tr.t[w], tr.q[w, j], color=_color(tr.controller, i), lw=1.2,
                    label=tr.controller)
        ax.set_ylabel(f"{traces[0].joint_names[j]} [rad]")
    return _finish(fig, axes, "lower right", 4)


def plot_error(traces: Sequence[Trace], axes=None, title: str | None = None,
               t_max: float | None = None):
    """Tracking error e(t) = q_d − q of every controller [rad] (t ≤ t_max if given)."""
    scenario = traces[0].scenario if traces else ""
    fig, axes = _axes(traces, axes, title or f"{scenario}: tracking error")
    for j, ax in enumerate(axes):
        for i, tr in enumerate(traces):
            w = _window(tr, t_max)
            ax.plot(tr.t[w], tr.e[w, j], color=_color(tr.controller, i), lw=1.0,
                    label=tr.controller)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_ylabel(f"e {traces[0].joint_names[j]} [rad]")
    return _finish(fig, axes, "upper right", 3)


def plot_torque(traces: Sequence[Trace], axes=None, title: str | None = None,
                t_max: float | None = None):
    """Applied torque τ(t) of every controller [N·m]; chattering shows as a thick band.

    Plotted for t ≤ t_max if given. Long runs are drawn as a min/max envelope of at most
    4000 points per line, which keeps every sample's extremes (and so the band).
    """
    scenario = traces[0].scenario if traces else ""
    fig, axes = _axes(traces, axes, title or f"{scenario}: applied torque")
    for j, ax in enumerate(axes):
        for i, tr in enumerate(traces):
            w = _window(tr, t_max)
            ax.plot(*_envelope(tr.t[w], tr.tau[w, j]), color=_color(tr.controller, i),
                    lw=0.8, label=tr.controller, rasterized=True)
        ax.set_ylabel(f"τ {traces[0].joint_names[j]} [N·m]")
    return _finish(fig, axes, "upper right", 3)


def plot_sweep(rows: Sequence[dict], controllers: Sequence[str], metrics: Sequence[str],
               axes=None):
    """A box plot per metric (rows) and joint (columns), one box per controller.

    Each box spans the ok runs; the points are the runs (deterministic jitter); the
    x labels count the failed runs.

    Args:
        rows: A sweep's table rows (``SweepResult.rows``, :mod:`gtctlc.study.sweep_result`).
        controllers: The controllers, in box order.
        metrics: The metric keys, one row of axes each (a sweep's default:
            :data:`gtctlc.study.sweep_result.SUMMARY_METRICS`).
        axes: A (metrics × joints) array of Axes to draw into (default: a new figure).

    Returns:
        The Figure.
    """
    from gtctlc.output.metrics import METRIC_UNITS

    joints = list(dict.fromkeys(r["joint"] for r in rows))
    if axes is None:
        fig, axes = _pyplot().subplots(
            len(metrics), len(joints), squeeze=False,
            figsize=(3.2 * len(joints) + 1, 2.4 * len(metrics) + 0.8))
        fig.suptitle(f"Monte Carlo sweep: {len({r['plant'] for r in rows})} plants")
    else:
        axes = np.asarray(axes, dtype=object).reshape(len(metrics), len(joints))
        fig = axes[0, 0].figure
    jitter = np.random.default_rng(0)
    failed = {c: len({r["plant"] for r in rows if r["controller"] == c and r["status"] != "ok"})
              for c in controllers}
    labels = [f"{c}\n({failed[c]} failed)" if failed[c] else c for c in controllers]
    for a, key in enumerate(metrics):
        for b, joint in enumerate(joints):
            ax = axes[a, b]
            _boxes(ax, rows, controllers, key, joint, jitter)
            ax.set_xticks(np.arange(1, len(controllers) + 1), labels, fontsize=7)
            if a == 0:
                ax.set_title(joint)
            if b == 0:
                unit = METRIC_UNITS.get(key)
                ax.set_ylabel(f"{key} [{unit}]" if unit else key, fontsize=8)
            ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


def _boxes(ax, rows: Sequence[dict], controllers: Sequence[str], key: str, joint: str,
           jitter: np.random.Generator) -> None:
    """One panel of :func:`plot_sweep`: a box (ok runs) and the points per controller."""
    data = []
    for c in controllers:
        v = np.array([r[key] for r in rows if r["controller"] == c
                      and r["joint"] == joint and r["status"] == "ok"], dtype=float)
        data.append(v[np.isfinite(v)])
    pos = np.arange(1, len(controllers) + 1)
    nonempty = [i for i, d in enumerate(data) if d.size]
    if nonempty:
        box = ax.boxplot([data[i] for i in nonempty], positions=pos[nonempty],
                         widths=0.6, showfliers=False, patch_artist=True)
        for patch, i in zip(box["boxes"], nonempty, strict=True):
            patch.set_facecolor(_color(controllers[i], i))
            patch.set_alpha(0.35)
    for i, d in enumerate(data):
        ax.plot(pos[i] + jitter.uniform(-0.15, 0.15, d.size), d, ".", ms=3,
                color=_color(controllers[i], i))


def save_figure(fig, folder: str | Path, stem: str, formats=("png", "svg")) -> list[Path]:
    """Save a figure as ``<stem>.<fmt>`` for each format and close it.

    SVG text stays text (``svg.fonttype = "none"``): smaller files, searchable labels.
    """
    import matplotlib

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        for fmt in formats:
            p = folder / f"{stem}.{fmt}"
            fig.savefig(p, dpi=100)
            paths.append(p)
    _pyplot().close(fig)
    return paths
