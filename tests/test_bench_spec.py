"""The bench's success spec: each check against a hand computation on real runs.

By hand: the post-transient RMS √(mean e²) over t ≥ t_tr, e_ss the mean of e over the last
ceil(5 % · (N+1)) samples, stepinfo's overshoot max(0, max((q − y₀)/(y_f − y₀)) − 1)·100
with y_f the mean of q over those samples, and the share of saturated samples.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gtctlc.bench.spec import judge_run, post_transient_rms
from gtctlc.bench.tasks import task_config
from gtctlc.config import load_config
from gtctlc.config.bench import BenchConfig
from gtctlc.study.experiment import build_experiment, resolved_config, run_one

pytestmark = [pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning"),
              pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning")]

T_TR = 1.0


@pytest.fixture(scope="module")
def runs():
    """CTC and SMC-sgn on paper.toml's step and sines tasks, 2 s."""
    cfg = load_config("paper").with_duration(2.0)
    resolved = resolved_config(build_experiment(cfg))
    out = {}
    for task in ("step", "sines"):
        exp = build_experiment(task_config(resolved, task))
        for name in ("CTC", "SMC-sgn"):
            out[task, name] = run_one(exp, "bench", name, exp.robot)
    return out


def _by_hand(tr, task, travel):
    e = tr.q_d - tr.q
    k = tr.t >= T_TR
    rms = np.sqrt(np.mean(e[k] ** 2, axis=0)) / np.abs(travel) * 100
    tail = tr.t.size - math.ceil(0.05 * tr.t.size)
    ess = np.abs(np.mean(e[tail:], axis=0)) / np.abs(travel) * 100
    y0, yf = tr.q[0], np.mean(tr.q[tail:], axis=0)
    over = np.maximum(0.0, np.max((tr.q - y0) / (yf - y0), axis=0) - 1) * 100
    sat = np.mean(tr.saturated, axis=0) * 100
    if task != "step":
        ess = over = np.full(3, np.nan)
    return {"rms_pct": rms, "ess_pct": ess, "overshoot_pct": over, "saturation_pct": sat}


@pytest.mark.parametrize("task", ["step", "sines"])
@pytest.mark.parametrize("name", ["CTC", "SMC-sgn"])
def test_each_check_is_the_worst_joint_by_hand(runs, task, name):
    tr, failure = runs[task, name]
    assert failure is None
    travel = np.ones(3)
    verdict = judge_run(tr, None, task, travel, T_TR, BenchConfig(fail_flags=[]))
    for key, values in _by_hand(tr, task, travel).items():
        if np.all(np.isnan(values)):
            assert math.isnan(verdict[key]), key
        else:
            assert verdict[key] == pytest.approx(np.max(values), rel=1e-9, abs=1e-12), key


def test_the_bounds_decide(runs):
    tr, _ = runs["step", "CTC"]
    values = _by_hand(tr, "step", np.ones(3))
    worst = {k: float(np.max(v)) for k, v in values.items()}
    loose = BenchConfig(**{k: v * 1.01 + 1e-9 for k, v in worst.items()})
    assert judge_run(tr, None, "step", np.ones(3), T_TR, loose)["success"]
    for key, v in worst.items():
        if v == 0:
            continue  # CTC does not saturate: no bound below 0 %
        tight = dataclasses.replace(loose, **{key: v * 0.99})
        verdict = judge_run(tr, None, "step", np.ones(3), T_TR, tight)
        j = int(np.argmax(values[key]))
        assert not verdict["success"]
        assert verdict["reason"].count(";") == 0 and f"(joint 'joint{j + 1}')" in verdict[
            "reason"], verdict["reason"]


def test_the_travel_scales_the_shares(runs):
    tr, _ = runs["step", "CTC"]
    one = judge_run(tr, None, "step", np.ones(3), T_TR, BenchConfig())
    half = judge_run(tr, None, "step", np.full(3, 0.5), T_TR, BenchConfig())
    assert half["rms_pct"] == pytest.approx(2 * one["rms_pct"], rel=1e-12)
    assert half["overshoot_pct"] == one["overshoot_pct"]  # stepinfo's: not the travel's


def test_chattering_fails_a_run_that_meets_the_error_bounds(runs):
    tr, _ = runs["step", "SMC-sgn"]
    loose = BenchConfig(rms_pct=100, ess_pct=100, overshoot_pct=100, saturation_pct=100)
    verdict = judge_run(tr, None, "step", np.ones(3), T_TR, loose)
    assert "chattering" in verdict["flags"].split()
    assert not verdict["success"] and verdict["reason"] == "health flag chattering"
    free = dataclasses.replace(loose, fail_flags=[])
    assert judge_run(tr, None, "step", np.ones(3), T_TR, free)["success"]


def test_a_divergence_fails(runs):
    from gtctlc.study.experiment import RunFailure

    tr, _ = runs["step", "CTC"]
    verdict = judge_run(tr, RunFailure("bench", "CTC", 0.123, "joint2", "q is not finite"),
                        "step", np.ones(3), T_TR, BenchConfig())
    assert not verdict["success"]
    assert verdict["reason"] == "diverged at t = 0.123 s on joint 'joint2'"
    assert math.isnan(verdict["rms_pct"]) and verdict["flags"] == "diverged"


def test_post_transient_rms_window():
    t = np.linspace(0, 1, 11)
    e = np.arange(11.0)[:, None] * np.array([[1.0, -2.0]])
    np.testing.assert_allclose(post_transient_rms(t, e, 0.5),
                               np.sqrt(np.mean(np.arange(5.0, 11) ** 2)) * np.array([1, 2]))


def test_a_joint_that_never_moved_has_no_overshoot_and_fails(runs):
    tr, _ = runs["step", "CTC"]
    q = tr.q.copy()
    q[:, 1] = q[0, 1]  # joint2 stays at home: y_f = y0, stepinfo's overshoot undefined
    still = dataclasses.replace(tr, q=q)
    loose = BenchConfig(rms_pct=1e9, ess_pct=1e9, fail_flags=[])
    verdict = judge_run(still, None, "step", np.ones(3), T_TR, loose)
    assert not verdict["success"] and math.isnan(verdict["overshoot_pct"])
    assert verdict["reason"] == "overshoot undefined on joint 'joint2' (no net motion)"
