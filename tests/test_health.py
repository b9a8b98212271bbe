"""Run health: each flag at its threshold on hand-built traces, none on the healthy paper
runs, the right ones on deliberately bad configs, and the CLI's exit status."""

from __future__ import annotations

import copy
import json
import math
import tomllib

import numpy as np
import pytest
import tomli_w

from gtctlc.analysis.health import records_with_health, run_health, worst_window_pct
from gtctlc.cli import main
from gtctlc.config import HealthConfig, load_config, parse_config, shipped_config
from gtctlc.errors import ConfigError
from gtctlc.sim.trace import Trace

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

DT = 1e-3
LIMIT = 100.0  # [N·m] effort limit of the hand-built traces
VLIMIT = 2.0   # [rad/s]


def trace(T=10.0, *, tau=None, saturated=None, v=None, dist=None, settle_at=0.5):
    """One joint stepping 0 → 1 rad and settling at ``settle_at`` s (a ramp)."""
    t = np.arange(0.0, T + DT / 2, DT)
    col = np.zeros((t.size, 1))
    q = np.clip(t / (settle_at / 0.98), 0.0, 1.0)[:, None]
    return Trace(t=t, q=q, v=col if v is None else v[:, None], q_d=np.ones_like(col),
                 v_d=col, tau_cmd=col, tau=col if tau is None else tau[:, None],
                 tau_dist=col if dist is None else dist[:, None],
                 saturated=(col != 0) if saturated is None else saturated[:, None],
                 controller="X", scenario="step", joint_names=["j"],
                 settings={"effort_limits": [LIMIT], "velocity_limits": [VLIMIT]})


def flags(tr, cfg=None):
    return run_health(tr, [0.5], cfg)[1]


def test_a_quiet_run_is_ok_and_a_stopped_one_diverged():
    assert run_health(trace(), [0.5]) == ("ok", [])
    stopped = trace()
    stopped.success = False
    assert run_health(stopped, [0.5]) == ("diverged", [])


@pytest.mark.parametrize("T", [1.0, 3.0, 10.0])
def test_saturated_at_five_percent_of_a_two_second_window(T):
    """5 % of 2000 samples is 100: 101 in one window flag, 100 do not, whatever the
    horizon (a 1 s run counts against a whole 2 s window)."""
    for n, flagged in ((100, False), (101, True)):
        sat = np.zeros(int(round(T / DT)) + 1, bool)
        sat[300:300 + n] = True
        assert ("saturated" in flags(trace(T, saturated=sat))) is flagged, (T, n)


def test_windows_split_and_join_as_documented():
    mask = np.zeros((4900, 1), bool)  # [0, 2000), [2000, 4000) and 900 < 1000 samples:
    mask[2000:2350] = True             # the last joins: [2000, 4900)
    assert worst_window_pct(mask, DT, 2.0)[0] == pytest.approx(100 * 350 / 2900)
    assert worst_window_pct(np.r_[mask, mask[:200]], DT, 2.0)[0] == pytest.approx(17.5)
    assert worst_window_pct(mask[:300], DT, 2.0)[0] == 0.0
    assert worst_window_pct(np.ones((300, 1), bool), DT, 2.0)[0] == pytest.approx(15.0)


def _alternating(n, amplitude, start):
    tau = np.zeros(n)
    tau[start:] = amplitude * (-1.0) ** np.arange(n - start)
    return tau


def test_chattering_counts_large_reversals_after_settling_only():
    n = 10001
    every = _alternating(n, 2.0, 500)  # |Δτ| = 4 N·m = 4 % of the limit, every sample
    assert "chattering" in flags(trace(tau=every))
    small = _alternating(n, 0.4, 500)  # |Δτ| = 0.8 % of the limit: below 1 %
    assert "chattering" not in flags(trace(tau=small))
    transient = _alternating(n, 20.0, 0)
    transient[500:] = 0.0  # violent before the settling time, quiet after
    assert "chattering" not in flags(trace(tau=transient))
    # a reversal every 8 samples: 1/8 = 0.125 > 0.10; every 12: 0.083 < 0.10
    for period, flagged in ((8, True), (12, False)):
        tau = np.zeros(n)
        tau[500::period] = 5.0  # a spike: Δτ +5 then −5, one reversal per spike
        assert ("chattering" in flags(trace(tau=tau))) is flagged, period


def test_chattering_ignores_the_response_to_each_disturbance_step():
    n = 10001
    dist = np.repeat(np.random.default_rng(3).normal(0, 5, n // 10 + 1), 10)[:n]
    tau = np.zeros(n)
    steps = np.flatnonzero(np.diff(dist) != 0) + 1  # dist[m] ≠ dist[m − 1]
    tau[steps] = 5.0  # a spike, i.e. a reversal of Δτ, at every step (10 % of the samples)
    assert "chattering" not in flags(trace(tau=tau, dist=dist))
    assert "chattering" in flags(trace(tau=np.roll(tau, 3), dist=dist))  # not at the steps


def test_unsettled_and_over_velocity():
    never = trace()
    never.q[:, 0] = 0.5 + 0.3 * np.sin(5 * never.t)
    assert run_health(never, [math.nan])[1] == ["unsettled"]
    assert run_health(trace(), [9.6])[1] == ["unsettled"]  # only in the last 5 %
    creep = trace()
    creep.q[:, 0] = 0.1 * creep.t  # still moving: 5 % of its travel in the last 5 %
    assert run_health(creep, [9.4])[1] == ["unsettled"]
    creep.q[:, 0] = 1 - np.exp(-0.5 * creep.t)  # 0.34 %: settled enough
    assert run_health(creep, [9.4])[1] == []
    disturbed = trace(dist=np.full(10001, 0.1))
    assert run_health(disturbed, [math.nan])[1] == []  # disturbed runs need not settle
    v = np.zeros(10001)
    v[100] = 5.01 * VLIMIT
    assert flags(trace(v=v)) == ["over_velocity"]
    v[100] = 4.99 * VLIMIT
    v[2000:3001] = 1.5 * VLIMIT  # over the limit on 1001 of 2000 samples: > 50 %
    assert flags(trace(v=v)) == ["over_velocity"]
    v[3000] = 0.0
    assert flags(trace(v=v)) == []
    assert flags(trace(v=v * 10), HealthConfig(over_velocity=False)) == []


def test_bad_health_thresholds_are_config_errors():
    for kwargs, match in ((dict(window=0.0), "health.window = 0.0: expected > 0"),
                          (dict(saturated_pct=120.0), r"health.saturated_pct = 120.0"),
                          (dict(chattering_share=2.0), r"chattering_share = 2.0")):
        with pytest.raises(ConfigError, match=match):
            HealthConfig(**kwargs)


@pytest.mark.parametrize("horizon", [None, 3.0])
def test_no_flag_on_any_healthy_paper_run(paper_suite, horizon):
    """Every scenario × controller of paper.toml, at its 10 s and at 3 s: the paper's six
    are healthy; its seventh, the sign-switching SMC (the chattering reference), is
    flagged chattering (and saturated: K·sgn S adds ±K to the transient's demand) in
    every scenario, as it must be."""
    if horizon is None:
        records = paper_suite.records
    else:
        from gtctlc.study.suite import run_suite

        records = run_suite(load_config("paper").with_duration(horizon), workers=1).records
    assert len(records) == 3 * 7 * 3
    bad = {(r["scenario"], r["controller"]): r["flags"] for r in records if r["status"] != "ok"}
    assert bad == {(s, "SMC-sgn"): ["saturated", "chattering"]
                   for s in ("step", "disturbance", "model_error")}


PAPER = tomllib.loads(shipped_config("paper").read_text())


def _config(tmp_path, edit, duration=2.0):
    data = copy.deepcopy(PAPER)
    edit(data)
    data["simulation"]["duration"] = duration
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(data))
    return path


@pytest.mark.parametrize("controller, gains, expected, duration", [
    ("CTC", {"kp": 2000.0, "kv": 2 * 0.657655 * 2000**0.5}, "saturated", 2.0),  # 76× τ_max
    ("SMC", {"phi": 0.0}, "chattering", 2.0),  # sgn: a relay at the sampling rate
    ("FSMC", {"lam": 0.2}, "unsettled", 10.0),  # a surface so shallow it takes minutes
])
def test_deliberately_bad_gains_are_flagged(tmp_path, controller, gains, expected, duration):
    path = _config(tmp_path, lambda d: d["controllers"][controller].update(gains), duration)
    from gtctlc.study.suite import run_suite

    records = run_suite(load_config(path), scenarios=["step"], controllers=[controller],
                        workers=1).records
    assert {r["status"] for r in records} == {"flagged"}
    assert expected in records[0]["flags"], records[0]["flags"]


def test_strict_exit_status_and_metrics_json(tmp_path, capsys):
    path = _config(tmp_path, lambda d: d["controllers"]["SMC"].update(phi=0.0), duration=1.0)
    args = ["run", str(path), "--controllers", "SMC", "--scenarios", "step", "--quiet",
            "--no-figures", "--no-animations"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("Run health:"))
    assert line.startswith("Run health: 0 ok, 1 flagged (step/SMC: ") and "chattering" in line
    rec = json.loads((tmp_path / "a" / "metrics.json").read_text())[0]
    assert rec["status"] == "flagged" and "chattering" in rec["flags"]
    assert main([*args, "--out", str(tmp_path / "b"), "--strict"]) == 3
    assert "Run health: 0 ok, 1 flagged" in (tmp_path / "b" / "report.html").read_text()


def test_every_run_diverged_exits_3(tmp_path, capsys):
    def blow_up(d):  # K_v·dt = 2.2 and no saturation: the sampled loop is unstable
        d["controllers"]["CTC"]["kv"] = 2200.0
        d["simulation"]["saturate"] = False
    path = _config(tmp_path, blow_up, duration=0.5)
    assert main(["run", str(path), "--controllers", "CTC", "--scenarios", "step", "--quiet",
                 "--no-figures", "--no-animations", "--out", str(tmp_path / "r")]) == 3
    assert "0 ok, 0 flagged, 1 diverged" in capsys.readouterr().out


@pytest.mark.parametrize("controller, key, value", [
    ("CTC", "kp", 1e300), ("CTLC", "kp", 1e300), ("SMC", "k", 1e300),
    ("CTC", "kv", 1e300), ("FSMC", "output_scale", 1e300)])
def test_absurd_gains_are_config_errors(tmp_path, capsys, controller, key, value):
    path = _config(tmp_path, lambda d: d["controllers"][controller].update({key: value}))
    assert main(["config", "validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"gtctlc: error: {controller}: gains ") and "\n" not in err
    assert "effort limit" in err and "absurd gains?" in err


def test_health_thresholds_are_config_keys():
    cfg = parse_config({**PAPER, "health": {"saturated_pct": 1.0}})
    assert cfg.health == HealthConfig(saturated_pct=1.0)
    assert load_config("paper").to_dict()["health"] == {
        "window": 2.0, "saturated_pct": 5.0, "chattering_share": 0.1,
        "chattering_step_pct": 1.0, "over_velocity": True, "over_velocity_factor": 5.0,
        "over_velocity_pct": 50.0, "overshoot_share": 0.5, "overshoot_min_pct": 5.0,
        "overshoot_default_pct": 10.0, "offset_margin_pct": 2.0}
    tr = trace(saturated=np.r_[np.ones(30, bool), np.zeros(9971, bool)])
    assert records_with_health([tr], cfg.health)[0]["flags"] == ["saturated"]  # 1.5 % > 1 %
    assert records_with_health([tr])[0]["flags"] == []


# ---------------------------------------------------------------- each rule at its edges
def make(t, q, q_d=None, *, tau=None, dist=None, v=None, sat=None, vlimits=(VLIMIT,)):
    """A trace of n = q.shape[1] joints from columns (2-D arrays, zeros by default); one
    effort limit LIMIT, and velocity limits vlimits (one for every joint if one given)."""
    q = np.asarray(q, float).reshape(len(t), -1)
    zero = np.zeros_like(q)

    def col(a):
        return zero.copy() if a is None else np.asarray(a, float).reshape(q.shape)
    n = q.shape[1]
    return Trace(t=np.asarray(t, float), q=q, v=col(v), q_d=col(q_d), v_d=zero.copy(),
                 tau_cmd=col(tau), tau=col(tau), tau_dist=col(dist),
                 saturated=(zero != 0) if sat is None else np.asarray(sat).reshape(q.shape),
                 controller="X", scenario="step", joint_names=[f"j{i}" for i in range(n)],
                 settings={"effort_limits": [LIMIT] * n, "velocity_limits":
                           None if vlimits is None else list(vlimits) * (n // len(vlimits))})


def ref_worst_window_pct(mask, dt, window):
    """The definition, one column and one sample at a time: windows of w = window/dt
    samples from the first; a last one shorter than w/2 joins the one before; a share is
    over at least w samples."""
    n = len(mask)
    w = max(1, round(window / dt))
    spans = [[a, min(a + w, n)] for a in range(0, n, w)]
    if len(spans) > 1 and spans[-1][1] - spans[-1][0] < w / 2:
        last = spans.pop()
        spans[-1][1] = last[1]
    best = 0.0
    for a, b in spans:
        count = 0
        for k in range(a, b):
            count += bool(mask[k])
        best = max(best, 100.0 * count / max(b - a, w))
    return best


def test_worst_window_against_a_per_sample_reference():
    rng = np.random.default_rng(7)
    for n, dt, window in ((2500, 1e-3, 2.0), (3000, 1e-3, 2.0), (3001, 1e-3, 2.0),
                          (4999, 1e-3, 2.0), (1, 1e-3, 2.0), (7, 1.0, 1.0), (10, 1.0, 3.0),
                          (11, 1.0, 4.0), (4000, 1e-3, 0.5)):
        mask = rng.random((n, 3)) < rng.uniform(0.0, 1.0, 3)
        got = worst_window_pct(mask, dt, window)
        assert got.shape == (3,)
        for j in range(3):
            assert got[j] == pytest.approx(ref_worst_window_pct(mask[:, j], dt, window),
                                           rel=1e-12), (n, dt, window, j)


def test_worst_window_edges():
    assert np.array_equal(worst_window_pct(np.zeros((0, 3), bool), DT, 2.0), np.zeros(3))
    assert worst_window_pct(np.ones((1, 1), bool), 1.0, 1.0)[0] == 100.0  # one sample
    # windows of one sample each: one True sample is a whole window
    assert worst_window_pct(np.array([[True], [False], [False], [False]]), 1.0, 1.0)[0] == 100
    mask = np.zeros((2500, 1), bool)  # [0, 2000) and 500 < 1000: one window of 2500
    mask[:100] = True
    assert worst_window_pct(mask, DT, 2.0)[0] == pytest.approx(4.0)
    mask = np.zeros((3000, 1), bool)  # [0, 2000) and exactly 1000 = w/2: two windows
    mask[2000:2300] = True
    assert worst_window_pct(mask, DT, 2.0)[0] == pytest.approx(15.0)


def ref_reversal_share(tr, j, settling, step_pct):
    """The chattering share by its definition, sample by sample: over the post-transient
    window (from the first sample at or after the settling time, else the second half),
    the share of samples m with Δτ_m·Δτ_{m−1} < 0, |Δτ_m| > step_pct % of τ_max and no
    step of the held disturbance at m (Δτ_m = τ_{m+1} − τ_m)."""
    t, tau, dist = tr.t, tr.tau[:, j], tr.tau_dist[:, j]
    if math.isfinite(settling):
        k0 = next((k for k in range(t.size) if t[k] - t[0] >= settling), t.size)
    else:
        k0 = t.size // 2
    limit = tr.settings["effort_limits"][j]
    count = total = 0
    for m in range(k0 + 1, t.size - 1):
        now, before = tau[m + 1] - tau[m], tau[m] - tau[m - 1]
        total += 1
        count += bool(now * before < 0 and abs(now) > step_pct / 100 * limit
                      and dist[m] == dist[m - 1])
    return count / total if total else 0.0


def chattering(tr, settling, cfg=None):
    return "chattering" in run_health(tr, settling, cfg)[1]


def test_chattering_share_against_a_per_sample_reference():
    """Random torques (some samples held, some increments small) with and without a held
    disturbance: the flag is raised exactly when the reference share exceeds the
    threshold (set just below and at the share)."""
    rng = np.random.default_rng(11)
    n = 3001
    t = DT * np.arange(n)
    for case in range(12):
        tau = rng.normal(0.0, rng.choice([0.5, 2.0, 5.0]), n)
        for k in np.flatnonzero(rng.random(n) < rng.uniform(0.0, 0.5)):
            tau[k] = tau[k - 1]  # held: Δτ = 0 there, no reversal on either side
        dist = np.repeat(rng.normal(0.0, 3.0, n // 7 + 1), 7)[:n] if case % 2 else None
        tr = make(t, np.zeros(n), tau=tau, dist=dist)
        settling = [rng.choice([0.0, 0.4, 1.2345, math.nan])]
        share = ref_reversal_share(tr, 0, settling[0], 1.0)
        assert 0.0 < share < 1.0, case
        assert chattering(tr, settling, HealthConfig(chattering_share=share * (1 - 1e-9)))
        assert not chattering(tr, settling, HealthConfig(chattering_share=share))


def test_chattering_at_its_thresholds():
    n = 10002
    t = DT * np.arange(n)  # the window from t = 0.5 s: samples 500 … 10001, m = 501 … 10000
    spikes = np.zeros(n)
    spikes[505:10000:10] = 5.0  # 950 spikes, one reversal each: 950 of 9500 = 0.10
    tr = make(t, np.zeros(n), tau=spikes)
    assert ref_reversal_share(tr, 0, 0.5, 1.0) == 0.1
    assert not chattering(tr, [0.5])  # a share of exactly 0.10 is not more than 0.10
    spikes[501] = 5.0
    assert ref_reversal_share(tr := make(t, np.zeros(n), tau=spikes), 0, 0.5, 1.0) > 0.1
    assert chattering(tr, [0.5])
    # |Δτ| of exactly 1 % of τ_max (1 N·m) is not larger than 1 %; 0.995 N·m neither
    for amplitude, flagged in ((0.4975, False), (0.5, False), (0.5005, True)):
        assert chattering(make(t, np.zeros(n), tau=_alternating(n, amplitude, 0)),
                          [0.5]) is flagged, amplitude


def test_chattering_window_and_short_windows():
    n = 10001
    t = DT * np.arange(n)
    early = _alternating(n, 5.0, 0)
    early[5000:] = 0.0  # a period-2 oscillation up to 5 s, quiet after
    assert not chattering(make(t, np.zeros(n), tau=early), [5.0])
    assert chattering(make(t, np.zeros(n), tau=early), [1.0])
    late = _alternating(n, 5.0, 0)
    late[:5000] = 0.0
    assert chattering(make(t, np.zeros(n), tau=late), [5.0])
    assert chattering(make(t, np.zeros(n), tau=late), [math.nan])  # the second half
    # a window of three samples: one increment pair, reversed: share 1
    assert chattering(make(DT * np.arange(3), np.zeros(3), tau=[0.0, 5.0, 0.0]), [0.0])
    # two samples or fewer in the window: no pair of increments, no share
    assert not chattering(make(DT * np.arange(2), np.zeros(2), tau=[0.0, 5.0]), [0.0])
    assert not chattering(make(t, np.zeros(n), tau=_alternating(n, 5.0, 0)), [t[-2]])


def test_a_torque_held_over_several_samples_does_not_reverse():
    """A square wave of ±5 N·m held 4 samples: Δτ is zero between its steps, so no two
    consecutive increments have opposite signs (a slow zero-order hold is not chatter)."""
    n = 4001
    tau = np.repeat(5.0 * (-1.0) ** np.arange(n // 4 + 1), 4)[:n]
    tr = make(DT * np.arange(n), np.zeros(n), tau=tau)
    assert ref_reversal_share(tr, 0, 0.0, 1.0) == 0.0
    assert not chattering(tr, [0.0])


def unsettled(tr, settling):
    return "unsettled" in run_health(tr, settling)[1]


def test_unsettled_only_towards_a_constant_final_reference():
    n = 10001
    t = DT * np.arange(n)
    wobble = 0.5 + 0.3 * np.sin(5 * t)  # never settles
    assert unsettled(make(t, wobble, np.ones(n)), [math.nan])
    q_d = np.ones(n)
    q_d[9800:] = 1.2  # the reference still moves in the last 5 %: nothing to judge
    assert not unsettled(make(t, wobble, q_d), [math.nan])
    q_d = np.ones(n)
    q_d[:10] = wobble[0]  # a step 10 ms after the start is a step
    assert unsettled(make(t, wobble, q_d), [math.nan])
    # ten samples: the last 5 % is the last sample, where the reference steps to 1
    q_d = np.zeros(10)
    q_d[-1] = 1.0
    assert unsettled(make(DT * np.arange(10), np.zeros(10), q_d), [math.nan])


def test_unsettled_skips_joints_without_a_step():
    n = 10001
    t = DT * np.arange(n)
    ramp = np.clip(t / 0.51, 0.0, 1.0)
    wobble = 0.01 * np.sin(50 * t)  # moves from the second sample on, around q_d = 0
    assert not unsettled(make(t, np.c_[wobble, ramp], np.c_[0 * t, 1 + 0 * t]),
                         [math.nan, 0.5])
    never = 0.5 + 0.3 * np.sin(5 * t)
    assert unsettled(make(t, np.c_[0 * t, never], np.c_[0 * t, 1 + 0 * t]),
                     [math.nan, math.nan])


def test_unsettled_in_the_last_five_percent_of_a_run_that_starts_late():
    """On t = 100 … 110 s, settling times (from t₀) after 0.95·T flag, at or before it
    do not."""
    t = 100.0 + DT * np.arange(10001)
    tr = make(t, np.clip((t - t[0]) / 0.51, 0.0, 1.0), np.ones(t.size))
    T = t[-1] - t[0]
    assert unsettled(tr, [9.6])
    assert not unsettled(tr, [0.95 * T])
    assert unsettled(tr, [np.nextafter(0.95 * T, 20.0)])
    assert not unsettled(tr, [0.95 * T - 0.5 * 0.95 * DT])


def _step_with_tail(y0, y_f, tail, first=None):
    """10001 samples: y0, (optionally first), a ramp to y_f by 0.5 s, the 501-sample tail."""
    n = 10001
    t = DT * np.arange(n)
    y = y0 + (y_f - y0) * np.clip(t / 0.5, 0.0, 1.0)
    if first is not None:
        y[1] = first
    y[-501:] = tail
    return make(t, y, np.full(n, y_f))


def test_unsettled_drift_against_two_percent_of_the_step():
    """The drift over the last 5 % (its peak to peak) against 2 % of |y_f − y₀|."""
    creep = np.linspace(-0.5, 0.5, 501)  # peak to peak 1
    assert unsettled(_step_with_tail(1.0, 2.0, 2.0 + 0.03 * creep), [0.5])  # 3 % of 1
    assert not unsettled(_step_with_tail(1.0, 2.0, 2.0 + 0.015 * creep), [0.5])
    # the step is from y₀ = y(0), even when y is already halfway at the second sample
    assert not unsettled(_step_with_tail(0.0, 1.0, 1.0 + 0.015 * creep, first=0.5), [0.5])
    # exactly 2 %: 49.5, 50, 50.5 … (mean 50, peak to peak 1 = 0.02·50, exact) is not more
    tail = np.tile([49.5, 50.0, 50.5], 167)
    assert np.mean(tail) == 50.0 and np.ptp(tail) == 0.02 * 50.0
    assert not unsettled(_step_with_tail(0.0, 50.0, tail), [0.5])
    tail[-1] = 50.5000001
    assert unsettled(_step_with_tail(0.0, 50.0, tail), [0.5])


def over_velocity(tr, cfg=None):
    return "over_velocity" in run_health(tr, [math.nan] * tr.n, cfg)[1]


def test_over_velocity_limits_and_edges():
    n = 10001
    t = DT * np.arange(n)
    fast = np.full(n, 100.0)
    for limits in (None, [0.0], [math.inf], [None]):  # no limit given
        assert not over_velocity(make(t, np.zeros(n), v=fast, vlimits=limits)), limits
    tr = make(t, np.zeros(n), v=fast)
    del tr.settings["velocity_limits"]
    assert not over_velocity(tr)
    assert over_velocity(make(t, np.zeros((n, 2)), v=np.c_[fast, fast], vlimits=[None, 2.0]))
    spike = np.zeros(n)
    spike[100] = 3.0
    assert over_velocity(make(t, np.zeros(n), v=spike, vlimits=[0.5]))  # 6 × a small limit
    spike[100] = 5 * VLIMIT  # exactly 5 × is not more
    assert not over_velocity(make(t, np.zeros(n), v=spike))
    assert not over_velocity(make(t, np.zeros(n), v=np.full(n, VLIMIT)))  # at, not over
    # each joint's peak against its own limit: 4 × 1 rad/s and 0.1 × 100 rad/s
    spike[100] = 4.0
    assert not over_velocity(make(t, np.zeros((n, 2)), v=np.c_[spike, np.full(n, 10.0)],
                                  vlimits=[1.0, 100.0]))


def test_runs_of_one_and_two_samples():
    one = make(np.array([0.0]), np.zeros(1), sat=np.ones(1, bool))
    assert run_health(one, [math.nan]) == ("ok", [])
    two = make(np.array([0.0, 1.0]), np.zeros(2), sat=np.ones(2, bool))
    assert run_health(two, [math.nan], HealthConfig(window=2.0)) == ("flagged", ["saturated"])


def test_records_of_several_runs_and_the_health_line():
    from gtctlc.analysis.health import health_line

    bad = trace(saturated=np.ones(10001, bool))
    bad.controller = "Y"
    records = records_with_health([trace(), bad])
    assert [(r["controller"], r["status"], r["flags"]) for r in records] == [
        ("X", "ok", []), ("Y", "flagged", ["saturated"])]
    runs = [("step", "A", "flagged", ["saturated", "chattering"]), ("step", "B", "ok", []),
            ("noise", "A", "flagged", ["unsettled"]), ("noise", "B", "diverged", [])]
    records = [{"scenario": s, "controller": c, "joint": j, "status": st, "flags": fl}
               for s, c, st, fl in runs for j in ("j1", "j2")]
    assert health_line(records) == ("Run health: 1 ok, 2 flagged (step/A: saturated, "
                                    "chattering; noise/A: unsettled), 1 diverged.")


# ---------------------------------------------------------------- expected flags
def test_expected_flags_are_marked_and_not_counted_by_strict():
    from gtctlc.analysis.health import EXPECTED_LEGEND, RunHealth, flags_text, health_line

    assert flags_text(["saturated", "chattering"], ["chattering", "saturated"]) == \
        "saturated*, chattering*"
    assert flags_text(["saturated", "offset"], ["saturated"]) == "saturated*, offset"
    assert flags_text(["offset"]) == "offset"
    both = RunHealth("flagged", ["saturated", "chattering"], ("chattering", "saturated"))
    assert both.only_expected and not both.unhealthy
    one_more = RunHealth("flagged", ["saturated", "offset"], ("chattering", "saturated"))
    assert not one_more.only_expected and one_more.unhealthy
    assert RunHealth("diverged", [], ("chattering",)).unhealthy  # diverging is never expected
    assert RunHealth("flagged", ["offset"]).unhealthy and not RunHealth("ok", []).unhealthy
    runs = [("step", "R", "flagged", ["saturated", "chattering"], ["chattering", "saturated"]),
            ("step", "A", "flagged", ["offset"], None), ("step", "B", "ok", [], None)]
    records = [{"scenario": s, "controller": c, "joint": "j1", "status": st, "flags": fl,
                **({"expected_flags": ex} if ex else {})} for s, c, st, fl, ex in runs]
    assert health_line(records) == (
        "Run health: 1 ok, 2 flagged (step/R: saturated*, chattering*; step/A: offset), "
        f"0 diverged. {EXPECTED_LEGEND}.")
    assert "*" not in health_line(records[1:])  # no mark, no legend


@pytest.mark.parametrize("value, match", [
    (["chatering"], r"controllers.SMC.expected_flags: 'chatering' is not a health flag "
                    r"\(did you mean 'chattering'\?\); expected one of: chattering, offset"),
    ("chattering", r"controllers.SMC.expected_flags = 'chattering': expected a list of "
                   r"health flag names, e.g. \['chattering'\]"),
    ([1], r"controllers.SMC.expected_flags\[0\] = 1: expected a string"),
    (["saturated", "saturated"], r"expected_flags = \['saturated', 'saturated'\]: a flag is "
                                 r"listed twice"),
    (["diverged"], r"'diverged' is not a health flag"),
])
def test_bad_expected_flags_are_config_errors(value, match):
    data = copy.deepcopy(PAPER)
    data["controllers"]["SMC"]["expected_flags"] = value
    with pytest.raises(ConfigError, match=match):
        parse_config(data)


def test_expected_flags_are_read_kept_and_written():
    cfg = load_config("paper")
    assert cfg.controller("SMC-sgn").expected_flags == ("chattering", "saturated")
    assert all(cfg.controller(n).expected_flags == () for n in
               ("CTC", "SMC", "FSMC", "CTLC", "GTFSMC", "GTCTLC"))
    again = parse_config(tomllib.loads(cfg.to_toml()))  # config.toml as it ran
    assert again.controller("SMC-sgn").expected_flags == ("chattering", "saturated")
    assert "expected_flags" not in cfg.to_dict()["controllers"]["SMC"]


def test_paper_strict_passes_with_smc_sgn_flagged_as_expected(tmp_path, capsys):
    """The paper's seven at 3 s (none of the six flagged there): SMC-sgn saturates and
    chatters, as the reference must, and is shown flagged with both marked expected; its
    records say flagged; --strict exits 0."""
    out = tmp_path / "paper"
    assert main(["run", "paper", "--duration", "3", "--strict", "--no-figures",
                 "--no-animations", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    health = " ".join(text[text.index("Run health:"):].split("\n\n")[0].split())
    assert health.startswith("Run health: 18 ok, 3 flagged (step/SMC-sgn: saturated*, "
                             "chattering*; disturbance/SMC-sgn: saturated*, chattering*; "
                             "model_error/SMC-sgn: saturated*, chattering*), 0 diverged. "
                             "* expected: the controller's expected_flags")
    rows = [line.split() for line in text.splitlines() if line.startswith(("CTC ", "SMC-sgn "))]
    statuses = {r[-1] for r in rows if r[0] == "SMC-sgn" and r[-1].startswith(("ok", "fl"))}
    assert statuses == {"flagged*"}
    records = json.loads((out / "metrics.json").read_text())
    sgn = [r for r in records if r["controller"] == "SMC-sgn"]
    assert len(sgn) == 9 and {r["status"] for r in sgn} == {"flagged"}
    assert all(r["flags"] == ["saturated", "chattering"] for r in sgn)
    assert all(r["expected_flags"] == ["chattering", "saturated"] for r in sgn)
    assert all("expected_flags" not in r and r["status"] == "ok" for r in records
               if r["controller"] != "SMC-sgn")
    report = (out / "report.html").read_text()
    assert report.count("flagged: saturated*, chattering*") == 3  # one summary row each
    assert "* expected: the controller&#x27;s expected_flags" in report


def test_an_unexpected_flag_still_fails_strict(tmp_path, capsys):
    """SMC-sgn expecting chattering alone: its saturation is a flag --strict counts."""
    path = _config(tmp_path, lambda d: d["controllers"]["SMC-sgn"].update(
        expected_flags=["chattering"]), duration=3.0)
    args = ["run", str(path), "--controllers", "CTC,SMC-sgn", "--scenarios", "step",
            "--no-figures", "--no-animations"]
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert main([*args, "--out", str(tmp_path / "b"), "--strict"]) == 3
    text = " ".join(capsys.readouterr().out.split())
    assert "(step/SMC-sgn: saturated, chattering*)" in text
