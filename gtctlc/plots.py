"""Every matplotlib figure: a scenario at a glance, tracking, error, torque, sweep boxes.

The trace figures take a list of Traces (one per controller, same scenario) and draw one
row of axes per joint: :func:`plot_scenario` (position, error and torque side by side:
the run folder's one figure per scenario), or one kind alone (:func:`plot_tracking`,
:func:`plot_error`, :func:`plot_torque`); :func:`plot_sweep` draws a sweep's table and
:func:`plot_convergence` a tuning's best cost per generation. Each
returns its Figure; pass ``axes`` to draw into existing axes instead. A long trace is
drawn from the samples that keep every pixel column's first, lowest, highest and last
value at :data:`DPI` (:mod:`gtctlc.decimation`: the same pixels, at a fraction of the
cost); the trace panels' x range is therefore fixed once drawn (the data's, with
matplotlib's margins). The legend sits under the title, never over an axes. Nothing here displays a
window: figures are saved by :func:`save_figure` and shown inline by Jupyter. matplotlib
is imported lazily with the Agg backend when no backend was chosen. Colours are the
controller families' (:mod:`gtctlc.controllers.registry`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gtctlc.controllers.registry import FAMILIES
from gtctlc.decimation import decimate, pixel_columns
from gtctlc.figure_files import DPI, figure_bytes, new_figure, save_figure
from gtctlc.sim.trace import Trace

__all__ = ["COLORS", "DPI", "PANELS", "controller_color", "figure_bytes", "plot_convergence",
           "plot_error", "plot_scenario", "plot_sweep", "plot_torque", "plot_tracking",
           "save_figure"]

#: One colour per controller family (the registry's), stable across figures.
COLORS = {f.type: f.color for f in FAMILIES}
_FALLBACK = ["#e377c2", "#7f7f7f", "#bcbd22", "#17becf"]


def controller_color(name: str, i: int) -> str:
    """A controller's ``"#rrggbb"`` in every figure and animation: its family's colour
    when it is named like a family, else the i-th of a fallback list."""
    return COLORS.get(name, _FALLBACK[i % len(_FALLBACK)])


def _window(tr: Trace, t_max: float | None) -> slice:
    """Samples with t ≤ t_max (all when None)."""
    if t_max is None:
        return slice(None)
    return slice(0, int(np.searchsorted(tr.t, t_max, side="right")))


def _envelope(ax, t: np.ndarray, y: np.ndarray):
    """The samples of (t, y) that draw the same pixels on ``ax`` as the whole line (per
    pixel column its first, lowest, highest and last), from the axes' final x range and
    place in the figure."""
    fig = ax.figure
    box, width_in = ax.get_position(), fig.get_figwidth()
    dpi = max(float(fig.dpi), DPI)  # a finer grid of columns nests the coarser one
    columns = pixel_columns(t, ax.get_xlim(), box.x0 * width_in * dpi,
                            box.width * width_in * dpi)
    return decimate(t, y, columns)


def _fix_x_range(axes: Sequence, traces: Sequence[Trace], t_max: float | None) -> None:
    """Set the x range a column of panels would autoscale to (the windowed times with
    matplotlib's margins), so that the lines can be decimated to its pixels."""
    spans = [tr.t[_window(tr, t_max)] for tr in traces]
    spans = [t for t in spans if t.size]
    if not spans:
        return
    lo, hi = min(float(t[0]) for t in spans), max(float(t[-1]) for t in spans)
    if hi > lo:
        margin = axes[0].margins()[0] * (hi - lo)
        for ax in axes:
            ax.set_xlim(lo - margin, hi + margin)


#: What each panel shows: (axis label, column title); the unit is the joint's (rad or m,
#: N·m or N: :mod:`gtctlc.robot.units`).
PANELS = {
    "tracking": ("q {joint} [{position}]", "position q and reference q_d"),
    "error": ("e {joint} [{position}]", "tracking error e = q_d − q"),
    "torque": ("τ {joint} [{effort}]", "applied torque τ"),
}
#: The units of a joint whose kind is not given: revolute.
_REVOLUTE = {"position": "rad", "effort": "N·m"}


def _panel(ax, kind: str, traces: Sequence[Trace], j: int, t_max: float | None,
           units=None, measured: bool = False) -> None:
    """One joint's panel of one kind: a line per controller (and the reference; with
    ``measured``, a tracking panel's dotted line per controller of what it saw)."""
    if kind == "tracking":
        w = _window(traces[0], t_max)
        ax.plot(*_envelope(ax, traces[0].t[w], traces[0].q_d[w, j]), "k--", lw=1.0,
                label="reference q_d")
    for i, tr in enumerate(traces):
        w = _window(tr, t_max)
        y = {"tracking": tr.q, "error": tr.e, "torque": tr.tau}[kind][w, j]
        ax.plot(*_envelope(ax, tr.t[w], y), color=controller_color(tr.controller, i),
                lw=0.8 if kind == "torque" else 1.1, label=tr.controller)
        if measured and kind == "tracking" and tr.measured:
            ax.plot(*_envelope(ax, tr.t[w], tr.q_meas[w, j]), ":",
                    color=controller_color(tr.controller, i), lw=1.1,
                    label=f"{tr.controller} (measured)")
    if kind == "error":
        ax.axhline(0.0, color="k", lw=0.6)
    unit = _REVOLUTE if units is None else {"position": units[j].position,
                                            "effort": units[j].effort}
    ax.set_ylabel(PANELS[kind][0].format(joint=traces[0].joint_names[j], **unit),
                  fontsize="small")
    ax.grid(True, alpha=0.3)


def _grid(traces: Sequence[Trace], kinds: Sequence[str], axes, title: str,
          windows: Sequence[float | None], units=None, measured: bool = False):
    """Draw the panels (joints × kinds) into new or given axes; the Figure."""
    if not traces:
        raise ValueError("no traces to plot")
    n = traces[0].n
    if axes is None:
        fig = new_figure((4.4 * len(kinds) + 1.2, 2.1 * n + 1.1))
        grid = fig.subplots(n, len(kinds), squeeze=False, sharex="col")
        # laid out before drawing: the panels' pixels are then where the lines go
        _margins(fig, grid[0, 0], len(traces) + (kinds[0] == "tracking"))
    else:
        grid = np.asarray(axes, dtype=object).reshape(n, len(kinds))
        fig = grid[0, 0].figure
    t_end = max(float(tr.t[-1]) for tr in traces)
    for c, (kind, t_max) in enumerate(zip(kinds, windows, strict=True)):
        _fix_x_range(grid[:, c], traces, t_max)
        for j in range(n):
            _panel(grid[j, c], kind, traces, j, t_max, units, measured)
        grid[-1, c].set_xlabel("time [s]")
        if len(kinds) > 1:
            span = f" (first {t_max:g} s)" if t_max is not None and t_max < t_end else ""
            # y given: matplotlib then skips measuring every axes to place the title
            grid[0, c].set_title(PANELS[kind][1] + span, fontsize="medium", y=1.0, pad=5)
    if axes is None:
        _figure_legend(fig, grid[0, 0], title)
    else:
        grid[0, 0].legend(fontsize="small", ncol=4)
    return fig


def _legend_columns(fig, labels: int) -> tuple[int, int]:
    """The figure legend's columns and rows for this many labels."""
    ncol = min(labels, max(1, int(fig.get_figwidth() / 1.3)))
    return ncol, -(-labels // ncol)


def _margins(fig, ax, labels: int) -> None:
    """Fixed margins around the axes, room for the title and a legend of ``labels``
    entries above them: no tight_layout, whose text measuring would cost as much as
    drawing the figure again."""
    width, height = fig.get_figwidth(), fig.get_figheight()
    rows = _legend_columns(fig, max(labels, 1))[1]
    columns = ax.get_gridspec().ncols
    top = 0.42 + 0.2 * rows + (0.3 if columns > 1 else 0.05)  # [in]
    panel_width = (width - 0.85 - 0.2 - 0.85 * (columns - 1)) / columns
    panel_height = (height - top - 0.5 - 0.15 * (ax.get_gridspec().nrows - 1)) / \
        ax.get_gridspec().nrows
    fig.subplots_adjust(left=0.85 / width, right=1 - 0.2 / width, bottom=0.5 / height,
                        top=1 - top / height, wspace=0.85 / panel_width,
                        hspace=0.15 / panel_height)


def _figure_legend(fig, ax, title: str) -> None:
    """The title and one legend for the whole figure under it (never over an axes), in
    the room :func:`_margins` left."""
    height = fig.get_figheight()
    handles, labels = ax.get_legend_handles_labels()
    fig.suptitle(title, y=1 - 0.1 / height, va="top")
    fig.legend(handles, labels, loc="upper center",
               ncol=_legend_columns(fig, max(len(labels), 1))[0], fontsize="small",
               frameon=False, bbox_to_anchor=(0.5, 1 - 0.38 / height))


def plot_scenario(traces: Sequence[Trace], title: str | None = None,
                  t_max: float | None = None, axes=None, units=None, measured: bool = False):
    """One scenario at a glance: per joint (rows), the position against the reference,
    the tracking error (both for t ≤ t_max) and the applied torque (the whole run).

    Args:
        traces: One per controller, same scenario.
        title: Figure title (default: the scenario's name).
        t_max: Window of the position and error columns [s] (None: the whole run).
        axes: A (joints × 3) array of Axes to draw into (default: a new figure).
        units: Each joint's :class:`~gtctlc.robot.units.JointUnits` (default: revolute,
            rad and N·m), e.g. ``joint_units(robot.model)``.
        measured: Also draw, dotted, the positions each controller saw (a realistic
            loop's ``q_meas``: quantised, noisy, delayed), where they differ from q.
    """
    scenario = traces[0].scenario if traces else ""
    return _grid(traces, ("tracking", "error", "torque"), axes, title or scenario,
                 (t_max, t_max, None), units, measured)


def plot_tracking(traces: Sequence[Trace], axes=None, title: str | None = None,
                  t_max: float | None = None, units=None, measured: bool = False):
    """Joint positions q(t) of every controller against the reference q_d(t) [rad or m].

    Args:
        traces: One per controller, same scenario.
        axes: One matplotlib Axes per joint to draw into (default: a new figure).
        title: Figure title.
        t_max: Show only t ≤ t_max [s] (default: the whole run).
        units: Each joint's units (default: revolute), as for :func:`plot_scenario`.
        measured: Also the measured positions, dotted, as for :func:`plot_scenario`.
    """
    scenario = traces[0].scenario if traces else ""
    return _grid(traces, ("tracking",), axes, title or f"{scenario}: step tracking", (t_max,),
                 units, measured)


def plot_error(traces: Sequence[Trace], axes=None, title: str | None = None,
               t_max: float | None = None, units=None):
    """Tracking error e(t) = q_d − q of every controller [rad or m] (t ≤ t_max if given;
    ``units`` as for :func:`plot_scenario`)."""
    scenario = traces[0].scenario if traces else ""
    return _grid(traces, ("error",), axes, title or f"{scenario}: tracking error", (t_max,), units)


def plot_torque(traces: Sequence[Trace], axes=None, title: str | None = None,
                t_max: float | None = None, units=None):
    """Applied torque τ(t) of every controller [N·m or N, ``units`` as for
    :func:`plot_scenario`]; chattering shows as a thick band.

    Plotted for t ≤ t_max if given. Every line keeps each pixel column's extremes (and
    so the band), drawn from at most four samples per column.
    """
    scenario = traces[0].scenario if traces else ""
    return _grid(traces, ("torque",), axes, title or f"{scenario}: applied torque", (t_max,), units)


def plot_sweep(rows: Sequence[dict], controllers: Sequence[str], metrics: Sequence[str],
               axes=None):
    """A box plot per metric (rows) and joint (columns), one box per controller.

    Each box spans the ok runs; the points are the runs (deterministic jitter); the
    x labels count the failed runs.

    Args:
        rows: A sweep's table rows (``SweepResult.rows``, :mod:`gtctlc.study.sweep_result`).
        controllers: The controllers, in box order.
        metrics: The metric keys, one row of axes each (a sweep's default:
            :data:`gtctlc.analysis.metrics.SUMMARY_METRICS`).
        axes: A (metrics × joints) array of Axes to draw into (default: a new figure).

    Returns:
        The Figure.
    """
    from gtctlc.analysis.metrics import METRIC_UNITS

    joints = list(dict.fromkeys(r["joint"] for r in rows))
    failed = {c: len({r["plant"] for r in rows if r["controller"] == c and r["status"] != "ok"})
              for c in controllers}
    labels = [f"{c}\n({failed[c]} failed)" if failed[c] else c for c in controllers]
    new = axes is None
    if new:
        fig = new_figure((3.2 * len(joints) + 1, 2.4 * len(metrics) + 0.8))
        axes = fig.subplots(len(metrics), len(joints), squeeze=False)
        fig.suptitle(f"Monte Carlo sweep: {len({r['plant'] for r in rows})} plants")
        _sweep_margins(fig, len(metrics), len(joints), 1 + any(failed.values()))
    else:
        axes = np.asarray(axes, dtype=object).reshape(len(metrics), len(joints))
        fig = axes[0, 0].figure
    jitter = np.random.default_rng(0)
    ok: dict[tuple[str, str], list[dict]] = {}  # (controller, joint): its ok rows, in order
    for r in rows:
        if r["status"] == "ok":
            ok.setdefault((r["controller"], r["joint"]), []).append(r)
    for a, key in enumerate(metrics):
        for b, joint in enumerate(joints):
            ax = axes[a, b]
            _boxes(ax, [ok.get((c, joint), []) for c in controllers], controllers, key,
                   jitter)
            ax.set_xticks(np.arange(1, len(controllers) + 1), labels, fontsize=7)
            if a == 0:  # at matplotlib's place: no x ticks on top to move it past
                ax.set_title(joint, y=1.0)
            if b == 0:
                unit = METRIC_UNITS.get(key)
                ax.set_ylabel(f"{key} [{unit}]" if unit else key, fontsize=8)
            else:  # no label: nothing to place past the tick labels when drawn
                ax.yaxis.set_label_coords(-0.1, 0.5)
            ax.xaxis.set_label_coords(0.5, -0.1)
            ax.grid(True, axis="y", alpha=0.3)
    if not new:  # the caller's figure: laid out around what was drawn
        fig.tight_layout()
    return fig


def _sweep_margins(fig, rows: int, columns: int, label_lines: int) -> None:
    """Fixed margins of :func:`plot_sweep`'s own figure [in]: the title and the joints'
    names above, the y labels and tick labels left of each column, ``label_lines`` lines
    of x tick labels under each row; no tight_layout, whose text measuring costs about
    as much as drawing the figure."""
    width, height = fig.get_figwidth(), fig.get_figheight()
    left, right, top = 0.8, 0.15, 0.72
    under = 0.12 + 0.13 * label_lines  # x tick labels (7 pt) and a gap
    gap_x = 0.6  # the next column's y tick labels
    panel_width = (width - left - right - gap_x * (columns - 1)) / columns
    panel_height = (height - top - under - under * (rows - 1)) / rows
    fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=under / height,
                        top=1 - top / height, wspace=gap_x / panel_width,
                        hspace=under / panel_height)


def _boxes(ax, ok: Sequence[Sequence[dict]], controllers: Sequence[str], key: str,
           jitter: np.random.Generator) -> None:
    """One panel of :func:`plot_sweep`: a box (ok runs) and the points per controller
    (``ok``: each controller's ok rows of the panel's joint, in table order)."""
    from matplotlib.cbook import boxplot_stats

    data = []
    for mine in ok:
        v = np.array([r[key] for r in mine], dtype=float)
        data.append(v[np.isfinite(v)])
    pos = np.arange(1, len(controllers) + 1)
    nonempty = [i for i, d in enumerate(data) if d.size]
    if nonempty:
        _box_collections(ax, boxplot_stats([data[i] for i in nonempty]), pos[nonempty],
                         [controller_color(controllers[i], i) for i in nonempty])
    for i, d in enumerate(data):
        ax.plot(pos[i] + jitter.uniform(-0.15, 0.15, d.size), d, ".", ms=3,
                color=controller_color(controllers[i], i))


def _box_collections(ax, stats: Sequence[dict], positions: np.ndarray,
                     colors: Sequence[str]) -> None:
    """matplotlib's box plot (``boxplot(widths=0.6, showfliers=False, patch_artist=True)``,
    the boxes at alpha 0.35) drawn as three collections per panel, the boxes, the
    whiskers and caps, the medians, instead of six artists per box: the same
    statistics, rcParams, z-order and x range, at a fraction of the cost."""
    import matplotlib
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.colors import to_rgba

    rc = {k.removeprefix("boxplot."): v for k, v in matplotlib.rcParams.items()
          if k.startswith("boxplot.")}
    half, cap = 0.3, 0.15  # half the box's width and the cap's [x units]
    boxes, lines, medians = [], [], []
    for s, x in zip(stats, positions, strict=True):
        lo, hi = s["whislo"], s["whishi"]
        boxes.append([(x - half, s["q1"]), (x + half, s["q1"]), (x + half, s["q3"]),
                      (x - half, s["q3"])])
        lines += [[(x, s["q1"]), (x, lo)], [(x, s["q3"]), (x, hi)],
                  [(x - cap, lo), (x + cap, lo)], [(x - cap, hi), (x + cap, hi)]]
        medians.append([(x - half, s["med"]), (x + half, s["med"])])
    line_colors = [rc["whiskerprops.color"]] * 2 + [rc["capprops.color"]] * 2
    ax.add_collection(PolyCollection(
        boxes, facecolors=[to_rgba(c, 0.35) for c in colors], joinstyle="miter",
        edgecolors=to_rgba(rc["boxprops.color"], 0.35),
        linewidths=rc["boxprops.linewidth"], zorder=2))
    ax.add_collection(LineCollection(
        lines, colors=line_colors * len(stats), capstyle="projecting", zorder=2,
        linewidths=([rc["whiskerprops.linewidth"]] * 2
                    + [rc["capprops.linewidth"]] * 2) * len(stats)))
    med = ax.add_collection(LineCollection(
        medians, colors=rc["medianprops.color"], linewidths=rc["medianprops.linewidth"],
        capstyle="butt", zorder=2.1))
    # boxplot's x range: the positions ± 0.5, which the margins do not widen
    lim = ax.dataLim.intervalx
    lim[:] = (min(lim[0], positions.min() - 0.5), max(lim[1], positions.max() + 0.5))
    med.sticky_edges.x.extend([positions.min() - 0.5, positions.max() + 0.5])


def plot_convergence(history: Sequence[float], start: float | None = None, axes=None,
                     title: str = "Gain tuning: convergence"):
    """The best cost J after each differential-evolution generation (and J of the
    starting gains, dashed).

    Args:
        history: Best J after generations 1, 2, … [-].
        start: J of the starting gains, or None.
        axes: A matplotlib Axes to draw into (default: a new figure).
        title: Figure title.
    """
    new = axes is None
    if new:
        fig = new_figure((6.4, 3.6))
        axes = fig.subplots()
        fig.suptitle(title)
    fig = axes.figure
    gens = np.arange(1, len(history) + 1)
    axes.plot(gens, history, "o-", color=COLORS.get("GTCTLC", "#1f77b4"), ms=4,
              label="best J so far")
    if start is not None and np.isfinite(start):
        axes.axhline(start, color="k", ls="--", lw=1.0, label="J of the starting gains")
    axes.set_xlabel("generation")
    axes.set_ylabel("cost J")
    if len(gens):
        axes.set_xticks(gens if len(gens) <= 12 else np.linspace(1, len(gens), 6).round())
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize="small")
    if new:
        fig.tight_layout()
        fig.set_layout_engine(None)  # laid out: let savefig draw it once
    return fig
