"""seeds = N aggregates (gtctlc.output.seed_stats): the Student-t interval against
scipy.stats and a hand computation, the aggregate rows, the summaries' records."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from gtctlc.output.seed_stats import (
    AGGREGATES,
    interval_rows,
    interval_text,
    seeded_records,
    summary_records,
    t_interval,
)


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
            "steady_state_error_rad": -os_ / 100, "rms_error_rad": 0.3, "status": status,
            "flags": list(flags)}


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


def test_interval_rows_on_the_summarys_worst_joint():
    base = [_rec("disturbance", "A", "j1", 5.0), _rec("disturbance", "A", "j2", 1.0)]
    by_seed = {1: [_rec("disturbance", "A", "j1", 7.0), _rec("disturbance", "A", "j2", 20.0)]}
    [row] = interval_rows(seeded_records(base, by_seed), "disturbance")
    # mean overshoot: j1 6, j2 10.5 → j2; e_ss the largest in magnitude: j2's −0.105
    ref = stats.t.interval(0.95, 1, loc=10.5, scale=stats.sem([1.0, 20.0]))
    assert row["seeds"] == 2 and row["overshoot_pct"] == pytest.approx((10.5, *ref))
    assert row["steady_state_error_rad"][0] == pytest.approx(-0.105)
    text = interval_text(seeded_records(base, by_seed), "disturbance", width=100)
    assert text.startswith("Over 2 seeds, each metric's mean [95 % interval, Student t]")
    assert all(len(line) <= 100 for line in text.splitlines())
    assert interval_rows(base, "disturbance") == [] and interval_text(base, "step") == ""
