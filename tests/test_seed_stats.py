"""seeds = N aggregates (gtctlc.analysis.seed_stats): the Student-t interval against
scipy.stats and a hand computation, the aggregate rows, the summaries' records."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from gtctlc.analysis.seed_stats import (
    AGGREGATES,
    configured_records,
    seed_count,
    seeded_records,
    seeds_note,
    summary_records,
    t_interval,
)
from gtctlc.output.html import Column
from gtctlc.output.summary import scenario_summary, summary_cell, summary_text


def test_t_interval_by_hand_and_against_scipy():
    """1 … 5: mean 3, s = √2.5 = 1.5811, t₀.₉₇₅,₄ = 2.776445: 3 ± 1.96324."""
    mean, lo, hi = t_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    assert mean == 3.0
    assert hi - mean == pytest.approx(2.776445 * math.sqrt(2.5) / math.sqrt(5), rel=1e-6)
    assert (lo, hi) == pytest.approx((1.036757, 4.963243), abs=1e-6)
    rng = np.random.default_rng(3)
    for n in (2, 3, 7, 30):
        x = rng.normal(5.0, 2.0, n)
        ref = stats.t.interval(0.95, n - 1, loc=x.mean(), scale=stats.sem(x))
        np.testing.assert_allclose(t_interval(list(x))[1:], ref, rtol=1e-12)


def test_t_interval_skips_what_is_not_finite():
    assert t_interval([2.0, math.nan, 4.0, math.inf]) == pytest.approx(
        (3.0, *stats.t.interval(0.95, 1, loc=3.0, scale=1.0)))
    mean, lo, hi = t_interval([2.0, math.nan])
    assert mean == 2.0 and math.isnan(lo) and math.isnan(hi)
    assert all(math.isnan(v) for v in t_interval([math.nan]))


def _rec(scenario, controller, joint, os_, status="ok", flags=()):
    return {"scenario": scenario, "controller": controller, "joint": joint,
            "overshoot_pct": os_, "rise_time_s": 0.4, "settling_time_s": 1.0,
            "steady_state_error_rad": -os_ / 100, "rms_error_rad": 0.3,
            "dist_rms_rad": os_ / 1000, "delta_steady_state_error_rad": -os_ / 100,
            "status": status, "flags": list(flags)}


def test_seeded_records_group_each_joint_with_its_aggregates():
    base = [_rec("step", "A", "j1", 6.0), _rec("disturbance", "A", "j1", 5.0),
            _rec("disturbance", "A", "j2", 1.0)]
    by_seed = {1: [_rec("disturbance", "A", "j1", 7.0, "flagged", ["offset"]),
                   _rec("disturbance", "A", "j2", 2.0)],
               2: [_rec("disturbance", "A", "j1", 9.0), _rec("disturbance", "A", "j2", 3.0)]}
    out = seeded_records(base, by_seed)
    assert [(r["scenario"], r["joint"], r["seed"]) for r in out] == [
        ("step", "j1", 0),
        *[("disturbance", "j1", s) for s in (0, 1, 2, *AGGREGATES)],
        *[("disturbance", "j2", s) for s in (0, 1, 2, *AGGREGATES)]]
    mean, lo, hi = out[4:7]
    ref = stats.t.interval(0.95, 2, loc=7.0, scale=stats.sem([5.0, 7.0, 9.0]))
    assert mean["overshoot_pct"] == 7.0
    assert (lo["overshoot_pct"], hi["overshoot_pct"]) == pytest.approx(ref)
    assert {r["status"] for r in out[4:7]} == {"flagged"} and mean["flags"] == ["offset"]
    assert out[-3]["status"] == "ok"
    # the summaries read the mean rows of the seeded scenario, the step's run as is
    assert [(r["scenario"], r["seed"]) for r in summary_records(out)] == [
        ("step", 0), ("disturbance", "mean"), ("disturbance", "mean")]
    assert summary_records(base) == base  # one seed: the records themselves


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def test_summary_cells_are_the_mean_and_its_interval_on_the_worst_mean():
    """Per key, the joint whose mean is worst (the largest; a Δ e_ss the largest in
    magnitude with its sign), its mean and its Student-t interval from scipy."""
    base = [_rec("disturbance", "A", "j1", 5.0), _rec("disturbance", "A", "j2", 1.0),
            _rec("model_error", "A", "j1", 5.0), _rec("model_error", "A", "j2", 1.0)]
    by_seed = {1: [_rec("disturbance", "A", "j1", 7.0), _rec("disturbance", "A", "j2", 20.0),
                   _rec("model_error", "A", "j1", 7.0), _rec("model_error", "A", "j2", 20.0)]}
    records = seeded_records(base, by_seed)
    assert seed_count(records, "disturbance") == 2 and seed_count(base, "disturbance") == 1
    # dist RMS means: j1 0.006, j2 0.0105 → j2, over [0.001, 0.020]
    [row] = scenario_summary(records, "disturbance")
    lo, hi = stats.t.interval(0.95, 1, loc=0.0105, scale=stats.sem([0.001, 0.020]))
    assert (row["dist_rms_rad"], row["dist_rms_rad_joint"]) == (pytest.approx(0.0105), "j2")
    assert row["dist_rms_rad_ci95"] == pytest.approx((lo, hi))
    cell = summary_cell(row, Column("dist_rms_rad", resolution=1e-9))
    assert cell == f"{_fmt(0.0105)} [{_fmt(lo)}, {_fmt(hi)}] (j2)"
    # Δ e_ss means: j1 −0.06, j2 −0.105 → j2, with its sign
    [row] = scenario_summary(records, "model_error")
    lo, hi = stats.t.interval(0.95, 1, loc=-0.105, scale=stats.sem([-0.01, -0.20]))
    assert row["delta_steady_state_error_rad_joint"] == "j2"
    assert row["delta_steady_state_error_rad"] == pytest.approx(-0.105)
    assert row["delta_steady_state_error_rad_ci95"] == pytest.approx((lo, hi))
    # one seed: the cell as ever, no interval
    [row] = scenario_summary(base, "disturbance")
    assert "dist_rms_rad_ci95" not in row
    assert summary_cell(row, Column("dist_rms_rad", resolution=1e-9)) == "0.005 (j1)"
    # the console's lines stay within their width, the intervals in their cells
    text = summary_text(records, "disturbance", width=100)
    assert all(len(line) <= 100 for line in text.splitlines())
    assert f"[{_fmt(stats.t.interval(0.95, 1, loc=0.0105, scale=stats.sem([0.001, 0.020]))[0])}" \
        in text


def test_seeds_note_and_configured_records():
    base = [_rec("disturbance", "A", "j1", 5.0)]
    records = seeded_records(base, {1: [_rec("disturbance", "A", "j1", 7.0)],
                                    2: [_rec("disturbance", "A", "j1", 8.0)]})
    assert seeds_note(records, "disturbance").startswith("Over 3 seeds (noise realisations")
    assert "mean [95 % interval of the mean, Student t]" in seeds_note(records, "disturbance")
    assert seeds_note(base, "disturbance") == "" and seeds_note(records, "step") == ""
    assert configured_records(records) == [{**base[0], "seed": 0}]
    assert configured_records(base) == base
