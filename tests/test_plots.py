"""The figures: drawn into given axes or new ones, family colours, envelopes, sweep boxes."""

from __future__ import annotations

import numpy as np
import pytest


def _long_traces():
    """Two controllers over 10 s at 1 kHz, a chattering torque on a slow motion."""
    from gtctlc.sim.trace import Trace

    t = np.linspace(0.0, 10.0, 10001)
    out = []
    for name, gain in (("CTC", 1.0), ("SMC", 0.7)):
        q = np.column_stack([gain * (1 - np.exp(-3 * t)), 0.2 * np.sin(t)])
        tau = 20 * q + gain * 5.0 * (-1.0) ** np.arange(t.size)[:, None]
        out.append(Trace(t=t, q=q, v=np.gradient(q, t, axis=0), q_d=np.ones_like(q),
                         v_d=np.zeros_like(q), tau_cmd=tau, tau=tau,
                         tau_dist=np.zeros_like(q), saturated=np.zeros_like(q, bool),
                         controller=name, scenario="step", joint_names=["j1", "j2"]))
    return out


def test_a_figures_lines_keep_every_pixel_columns_extremes_of_their_trace():
    """In the run folder's figure of long traces, every line is drawn from fewer samples
    that have, in each pixel column of the saved PNG (matplotlib's own transform at the
    saving dpi), the minimum and maximum of the whole trace there."""
    import matplotlib.pyplot as plt

    from gtctlc import plots

    traces = _long_traces()
    fig = plots.plot_scenario(traces, t_max=2.0)
    assert fig.dpi == plots.DPI
    kinds = {0: lambda tr: tr.q, 1: lambda tr: tr.e, 2: lambda tr: tr.tau}
    for j in range(2):
        for c, values in kinds.items():
            ax = fig.axes[j * 3 + c]
            t_max = 2.0 if c < 2 else 10.0
            lines = [ln for ln in ax.lines if ln.get_label() in ("CTC", "SMC")]
            assert len(lines) == 2
            for ln, tr in zip(lines, traces, strict=True):
                x, y = (np.asarray(a) for a in ln.get_data())
                w = tr.t <= t_max
                t_full, y_full = tr.t[w], values(tr)[w, j]
                full_col, line_col = (np.floor(ax.transData.transform(np.column_stack(
                    [u, np.zeros_like(u)]))[:, 0]).astype(int) for u in (t_full, x))
                per_column = t_full.size / np.unique(full_col).size
                assert x.size < t_full.size or per_column <= 6  # decimated where it pays
                assert c < 2 or x.size < t_full.size / 3  # the torque's 10 s: ~13 per column
                for col in np.unique(full_col):
                    here = y_full[full_col == col]
                    drawn = y[line_col == col]
                    assert (drawn.min(), drawn.max()) == (here.min(), here.max()), (j, c, col)
    plt.close(fig)


def test_a_trace_of_one_sample_or_none_in_the_window_still_draws():
    """No time span to fix the x range on: the line is drawn as it is."""
    import matplotlib.pyplot as plt

    from gtctlc import plots

    one = _long_traces()
    for tr in one:
        for f in ("t", "q", "v", "q_d", "v_d", "tau_cmd", "tau", "tau_dist", "saturated"):
            setattr(tr, f, getattr(tr, f)[:1])
    fig = plots.plot_scenario(one, t_max=2.0)
    assert [len(ln.get_xdata()) for ln in fig.axes[0].lines] == [1, 1, 1]
    plt.close(fig)
    late = _long_traces()
    fig = plots.plot_tracking(late, t_max=-1.0)  # a window before the first sample
    assert all(len(ln.get_xdata()) == 0 for ln in fig.axes[0].lines)
    plt.close(fig)


def _traces():
    from gtctlc.sim.trace import Trace

    t = np.linspace(0.0, 1.0, 101)
    out = []
    for name, gain in (("CTC", 1.0), ("GTFSMC", 0.8), ("mine", 0.5)):
        q = np.column_stack([gain * (1 - np.exp(-5 * t)), 0.5 * t])
        out.append(Trace(t=t, q=q, v=np.gradient(q, t, axis=0), q_d=np.ones_like(q),
                         v_d=np.zeros_like(q), tau_cmd=q * 10, tau=q * 10,
                         tau_dist=np.zeros_like(q), saturated=np.zeros_like(q, bool),
                         controller=name, scenario="step", joint_names=["j1", "j2"]))
    return out


@pytest.mark.parametrize("name", ["plot_tracking", "plot_error", "plot_torque"])
def test_trace_figures_draw_into_given_axes(name):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gtctlc import plots

    fig, axes = plt.subplots(2, 1)
    assert getattr(plots, name)(_traces(), axes=axes, t_max=0.5) is fig
    lines = {ln.get_label(): ln.get_color() for ln in axes[0].lines}
    assert lines["CTC"] == plots.COLORS["CTC"] and lines["GTFSMC"] == plots.COLORS["GTFSMC"]
    assert lines["mine"] not in plots.COLORS.values()  # not a family name: a fallback colour
    new = getattr(plots, name)(_traces())
    assert new is not fig and len(new.axes) == 2
    plt.close("all")


def test_family_colours_are_the_registry_s():
    from gtctlc.controllers.registry import FAMILIES
    from gtctlc.plots import COLORS

    assert COLORS == {f.type: f.color for f in FAMILIES}
    assert len(set(COLORS.values())) == len(COLORS)


def test_plot_sweep_draws_into_given_axes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gtctlc.plots import plot_sweep

    rows = [{"plant": p, "controller": c, "joint": j, "status": "ok" if p else "diverged",
             "itae": float(p + k), "chattering": 0.1 * p}
            for p in range(4) for k, c in enumerate(("CTC", "SMC")) for j in ("a", "b")]
    fig, axes = plt.subplots(2, 2)
    assert plot_sweep(rows, ["CTC", "SMC"], ["itae", "chattering"], axes=axes) is fig
    assert axes[0, 0].get_title() == "a" and axes[1, 0].get_ylabel() == "chattering [N·m]"
    labels = [t.get_text() for t in axes[0, 0].get_xticklabels()]
    assert labels == ["CTC\n(1 failed)", "SMC\n(1 failed)"]
    fresh = plot_sweep(rows, ["CTC", "SMC"], ["itae"])
    assert fresh._suptitle.get_text() == "Monte Carlo sweep: 4 plants"
    plt.close("all")


def _boxplot_reference(ax, stats, positions, colors):
    """The panels' boxes as matplotlib's own boxplot draws them (``Axes.bxp``, six
    artists per box), from the same statistics: what :func:`plot_sweep` drew before it
    drew collections (``boxplot(data, ...)`` is ``bxp(boxplot_stats(data), ...)``)."""
    box = ax.bxp(stats, positions=positions, widths=0.6, showfliers=False,
                 patch_artist=True)
    for patch, color in zip(box["boxes"], colors, strict=True):
        patch.set_facecolor(color)
        patch.set_alpha(0.35)


@pytest.mark.parametrize("failing", [(), ("SMC",), ("CTC", "mine"), ("mine",)])
def test_the_sweep_boxes_are_the_pixels_of_matplotlibs_own_boxplot(monkeypatch, failing):
    """plot_sweep's boxes (collections) against ax.boxplot on the same data, PNG bytes
    equal: quartiles, whiskers at 1.5 IQR with an outlier beyond them, a one-run box, the
    x range when the first, a middle or the last controller has no ok run."""
    import gtctlc.plots as plots
    from gtctlc.figure_files import figure_bytes

    rng = np.random.default_rng(3)
    rows = [{"plant": p, "controller": c, "joint": j,
             "status": "diverged" if c in failing or (c == "SMC" and p > 0) else "ok",
             "itae": float(rng.normal(k + 1, 0.3)) * (9.0 if p == 7 else 1.0),
             "chattering": 10.0 ** rng.uniform(-6, -5)}
            for p in range(8) for k, c in enumerate(("CTC", "SMC", "mine"))
            for j in ("a", "b")]
    names, metrics = ["CTC", "SMC", "mine"], ["itae", "chattering"]
    drawn = figure_bytes(plots.plot_sweep(rows, names, metrics), ("png",))["png"]
    monkeypatch.setattr(plots, "_box_collections", _boxplot_reference)
    reference = figure_bytes(plots.plot_sweep(rows, names, metrics), ("png",))["png"]
    assert drawn == reference


def _many_joints(n: int = 7, duration: float = 3.0):
    from gtctlc.sim.trace import Trace

    t = np.linspace(0.0, duration, round(duration * 1000) + 1)
    out = []
    for name, tau in (("CTC", 0.1), ("SMC", 0.2), ("GTCTLC", 0.3)):
        q = (1 - np.exp(-t / tau))[:, None] * np.linspace(0.2, 1.0, n) * (
            1 + 0.1 * np.sin(40 * t))[:, None]
        out.append(Trace(t=t, q=q, v=np.gradient(q, t, axis=0), q_d=np.ones_like(q),
                         v_d=np.zeros_like(q), tau_cmd=q * 10, tau=q * 10,
                         tau_dist=np.zeros_like(q), saturated=np.zeros_like(q, bool),
                         controller=name, scenario="step",
                         joint_names=[f"panda_joint{j + 1}" for j in range(n)]))
    return out


def test_scenario_figure_legend_covers_neither_title_nor_axes():
    """The run folder's figure for a 7-joint arm: a row per joint, three columns, and
    the legend (once, for the figure) clear of the title and of every axes' labels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gtctlc.plots import DPI, plot_scenario

    traces = _many_joints(7)
    fig = plot_scenario(traces, title="panda, step: a long title", t_max=2.0)
    assert len(fig.axes) == 21 and len(fig.legends) == 1
    assert [ax.get_title() for ax in fig.axes[:3]] == [
        "position q and reference q_d (first 2 s)", "tracking error e = q_d − q (first 2 s)",
        "applied torque τ"]
    short = plot_scenario(_many_joints(7, duration=1.5), t_max=2.0)  # all of it shown
    assert short.axes[0].get_title() == "position q and reference q_d"
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legend = fig.legends[0].get_window_extent(renderer)
    assert not legend.overlaps(fig._suptitle.get_window_extent(renderer))
    assert legend.y0 < fig._suptitle.get_window_extent(renderer).y0  # under the title
    for ax in fig.axes:
        assert not legend.overlaps(ax.get_tightbbox(renderer)), ax.get_title()
        assert not ax.get_legend()
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["reference q_d", "CTC", "SMC", "GTCTLC"]
    for ax in fig.axes:  # ≤ 6 points per pixel column of the panel, and the extremes kept
        for line in ax.lines:
            width = ax.get_position().width * fig.get_figwidth() * DPI
            assert len(line.get_xdata()) <= 6 * (width + 1)
    window = traces[1].t <= 2.0
    drawn = next(ln for ln in fig.axes[3].lines if ln.get_label() == "SMC")
    assert drawn.get_ydata().max() == traces[1].q[window, 1].max()
    assert drawn.get_ydata().min() == traces[1].q[window, 1].min()
    torque = next(ln for ln in fig.axes[2].lines if ln.get_label() == "SMC")
    assert torque.get_xdata().max() > 2.9  # the torque column shows the whole run
    assert fig.get_layout_engine() is None  # laid out once: savefig draws it once
    plt.close("all")


def test_measured_positions_are_drawn_dotted_when_asked():
    """``measured=True``: a dotted line of q_meas beside q for a trace whose controller
    saw another state, in the trace's colour; none for a trace that saw the true one."""
    import dataclasses

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gtctlc import plots

    real, ideal = _long_traces()
    real = dataclasses.replace(real, q_meas=np.round(real.q * 50) / 50)
    fig, axes = plt.subplots(2, 1)
    plots.plot_tracking([real, ideal], axes=axes, measured=True)
    lines = {ln.get_label(): ln for ln in axes[0].lines}
    assert set(lines) == {"reference q_d", "CTC", "CTC (measured)", "SMC"}
    assert lines["CTC (measured)"].get_linestyle() == ":"
    assert lines["CTC (measured)"].get_color() == lines["CTC"].get_color()
    y = lines["CTC (measured)"].get_ydata()
    np.testing.assert_allclose(y * 50, np.round(y * 50), atol=1e-9)  # the measured grid
    plt.close(fig)
    fig, axes = plt.subplots(2, 1)
    plots.plot_tracking([real, ideal], axes=axes)
    assert "CTC (measured)" not in {ln.get_label() for ln in axes[0].lines}
    plt.close("all")
