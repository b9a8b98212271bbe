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

from gtctlc.cli import main
from gtctlc.config import HealthConfig, load_config, parse_config, shipped_config
from gtctlc.errors import ConfigError
from gtctlc.output.health import records_with_health, run_health, worst_window_pct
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
    """Every scenario × controller of paper.toml, at its 10 s and at 3 s."""
    if horizon is None:
        records = paper_suite.records
    else:
        from gtctlc.study.suite import run_suite

        records = run_suite(load_config("paper").with_duration(horizon), workers=1).records
    assert len(records) == 54
    bad = {(r["scenario"], r["controller"]): r["flags"] for r in records if r["status"] != "ok"}
    assert bad == {}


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
        "over_velocity_pct": 50.0}
    tr = trace(saturated=np.r_[np.ones(30, bool), np.zeros(9971, bool)])
    assert records_with_health([tr], cfg.health)[0]["flags"] == ["saturated"]  # 1.5 % > 1 %
    assert records_with_health([tr])[0]["flags"] == []
