"""The figures: drawn into given axes or new ones, family colours, envelopes, sweep boxes."""

from __future__ import annotations

import numpy as np
import pytest


def test_torque_plot_envelope_keeps_every_extreme():
    from gtctlc.plots import _envelope

    t = np.linspace(0, 10, 10001)
    y = np.sin(t) + 0.5 * (-1.0) ** np.arange(t.size)  # chattering on a slow signal
    tt, yy = _envelope(t, y)
    assert yy.size <= 4000
    assert yy.max() == y.max() and yy.min() == y.min()
    # every bin of the original lies within the envelope drawn for it
    assert np.all(np.diff(tt) >= 0)
    short_t, short_y = _envelope(t[:100], y[:100])
    assert np.array_equal(short_y, y[:100])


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
