"""Gain tuning: the cost as documented, lower after tuning, the same on every backend,
and a written config that `gtctlc run` accepts."""

from __future__ import annotations

import copy
import json
import math
import re
import tomllib

import numpy as np
import pytest

from gtctlc.cli import main
from gtctlc.config import load_config, parse_config, shipped_config
from gtctlc.errors import ConfigError
from gtctlc.study.cache import experiment_for
from gtctlc.study.executors import ProcessExecutor
from gtctlc.study.experiment import WORKER_MODULES, run_one
from gtctlc.study.plants import PlantSpec, SweepSpec
from gtctlc.study.tune import CostWeights, GainCost, TuneSpec, read_bounds, tune

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

PAPER = tomllib.loads(shipped_config("paper").read_text())
CFG = load_config("paper")
#: paper.toml's CTC and SMC gains, per joint, as the file gives them.
CTC_START = {k: PAPER["controllers"]["CTC"][k] for k in ("kp", "kv")}
SMC_K = PAPER["controllers"]["SMC"]["k"]
QUICK = dict(duration=0.3, popsize=4, maxiter=3)


@pytest.fixture(scope="module")
def ctc_result():
    return tune(CFG, TuneSpec("CTC", **QUICK))


def test_tuning_lowers_the_cost(ctc_result):
    r = ctc_result
    assert r.improved and r.after.J < r.before.J
    assert set(r.tuned) == {"kp", "kv"} and r.start == CTC_START
    assert r.tuned != r.start
    for key, joint, lo, hi in r.factor_bounds:  # one shared factor per gain
        assert joint is None and (lo, hi) == (0.25, 4.0)
        factors = [g / g0 for g, g0 in zip(r.tuned[key], CTC_START[key], strict=True)]
        assert lo <= factors[0] <= hi  # the tuned gains are rounded to 6 digits:
        assert factors == pytest.approx([factors[0]] * 3, rel=1e-5)
    assert r.history == sorted(r.history, reverse=True)  # the best never gets worse
    assert r.history[-1] <= r.before.J and r.nfev >= 4 * 2
    # the tuned cost is what the gains give, re-evaluated independently of DE
    assert r.after.J == pytest.approx(_cost_by_hand("CTC", r.tuned, 0.3), rel=1e-12)


def _step_terms_by_hand(t, q, q_d, tau) -> tuple[float, float, float]:
    """(ITAE, overshoot [%], chattering) of one joint in NumPy, from DESIGN's definitions:
    ∫ t|e| dt (trapezoids); the peak past y_f (the mean of the last 5 %) in the step's
    direction over y_f − y₀ (0 without a step); the RMS of Δτ from the first sample at or
    after the 2 % settling time (the second half if it never settles)."""
    e = np.abs(q_d - q)
    itae = float(np.sum(0.5 * (t[1:] * e[1:] + t[:-1] * e[:-1]) * np.diff(t)))
    y0, y_f = q[0], np.mean(q[-math.ceil(0.05 * q.size):])
    if q_d[-1] == y0 or y_f == y0:
        return itae, 0.0, float(np.sqrt(np.mean(np.diff(tau[t.size // 2:]) ** 2)))
    x = (q - y0) / (y_f - y0)
    overshoot = 100 * max(0.0, x.max() - 1)
    outside = np.flatnonzero(np.abs(x - 1) > 0.02)
    if outside.size == 0:
        k0 = 0
    elif outside[-1] == t.size - 1:
        k0 = t.size // 2
    else:  # the band's exit lies between samples outside[-1] and outside[-1] + 1
        k0 = int(outside[-1]) + 1
    return itae, overshoot, float(np.sqrt(np.mean(np.diff(tau[k0:]) ** 2)))


def _cost_by_hand(name: str, gains: dict, duration: float, w: CostWeights | None = None) -> float:
    """J on the nominal plant: the config's run_one, then ITAE, overshoot and chattering
    in NumPy (not the metrics under test)."""
    w = w or CostWeights()
    data = copy.deepcopy(PAPER)
    data["controllers"][name].update(gains)
    data["simulation"]["duration"] = duration
    exp = experiment_for(parse_config(data, source=shipped_config("paper")))
    tr, failure = run_one(exp, "step", name, exp.robot)
    assert failure is None
    j = 0.0
    for i in range(tr.n):
        itae, os_, chat = _step_terms_by_hand(tr.t, tr.q[:, i], tr.q_d[:, i], tr.tau[:, i])
        j += w.itae * itae + w.overshoot * os_ / 100 + w.chattering * chat
    return j


def test_the_cost_is_the_documented_formula():
    r = tune(CFG, TuneSpec("SMC", duration=0.3, popsize=2, maxiter=1,
                           weights=CostWeights(itae=3.0, overshoot=2.0, chattering=0.5)))
    w = CostWeights(itae=3.0, overshoot=2.0, chattering=0.5)
    assert r.before.J == pytest.approx(_cost_by_hand("SMC", {}, 0.3, w), rel=1e-12)
    assert r.before.plants == 1 and r.before.diverged == 0
    assert r.before.J == pytest.approx(3.0 * r.before.itae + 2.0 * r.before.overshoot_pct / 100
                                       + 0.5 * r.before.chattering, rel=1e-12)


def test_a_diverged_plant_costs_the_penalty():
    exp = experiment_for(CFG.with_duration(0.3))
    cost = GainCost(config=exp.config, controller="CTC", ctype="CTC",
                    fixed={"kv": CTC_START["kv"]},
                    start={"kp": tuple(CTC_START["kp"])}, variables=(("kp", None),),
                    plants=(PlantSpec(), PlantSpec(extra_viscous_friction=-200.0)),
                    noise_power=None, weights=CostWeights(diverged=500.0))
    b = cost.breakdown(cost.gains([0.0]))
    nominal = _cost_by_hand("CTC", {}, 0.3)
    assert b.diverged == 1 and b.plants == 2
    assert b.J == pytest.approx((nominal + 500.0) / 2, rel=1e-12)
    assert cost([0.0]) == b.J


def test_a_batch_of_gain_sets_costs_what_each_costs_alone():
    """GainCost.batch: every gain set × plant as one batch of the engine (disturbed Monte
    Carlo plants, a diverging one) gives each set the J it has evaluated alone."""
    exp = experiment_for(CFG.with_duration(0.3))
    plants = (PlantSpec(), PlantSpec(mass_scale=1.2, disturbance_seed=3),
              PlantSpec(payload_mass=1.0, disturbance_seed=4),
              PlantSpec(extra_viscous_friction=-200.0))
    cost = GainCost(config=exp.config, controller="GTFSMC", ctype="GTFSMC", fixed={},
                    start={"lam": (10.0,) * 3, "k": (30.0,) * 3}, variables=(
                        ("lam", None), ("k", 0)), plants=plants,
                    noise_power=(50.0, 50.0, 20.0), weights=CostWeights())
    xs = [[0.0, 0.0], [0.5, -0.3], [-0.7, 0.9], [0.2, 0.2]]
    together = cost.batch(xs)
    assert together == [cost(x) for x in xs]
    assert len(set(together)) == 4
    assert cost.breakdown(cost.gains(xs[1])).diverged == 1


def test_the_same_tuning_on_processes_and_with_a_monte_carlo_set(ctc_result):
    with ProcessExecutor(2, preload=WORKER_MODULES) as ex:
        again = tune(CFG, TuneSpec("CTC", **QUICK), executor=ex)
        assert again.backend == "process×2"
        mc = tune(CFG, TuneSpec("CTC", duration=0.3, popsize=3, maxiter=1, mc=2,
                                mc_spec=SweepSpec(mass_spread=0.3)), executor=ex)
    assert again.tuned == ctc_result.tuned and again.after == ctc_result.after
    assert again.history == ctc_result.history
    assert mc.before.plants == 3 and mc.before.J != ctc_result.before.J


def test_snippet_and_written_config_round_trip_through_run(tmp_path, capsys):
    out, merged, run = tmp_path / "tune", tmp_path / "tuned.toml", tmp_path / "run"
    assert main(["tune", "paper", "--controller", "CTC", "--duration", "0.3", "--popsize",
                 "4", "--maxiter", "3", "--workers", "1", "--out", str(out),
                 "--write-config", str(merged), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "| cost J |" in printed and "[controllers.CTC]" in printed
    for name in ("tuned.toml", "config_tuned.toml", "tune.md", "tune.csv", "tune.json"):
        assert (out / name).is_file(), name
    meta = json.loads((out / "tune.json").read_text())
    assert meta["improved"] and meta["after"]["J"] < meta["before"]["J"]
    snippet = tomllib.loads((out / "tuned.toml").read_text())["controllers"]["CTC"]
    assert snippet["type"] == "CTC" and set(snippet) == {"type", "kp", "kv"}
    # the snippet merged by hand into paper.toml is a valid config with those gains
    data = copy.deepcopy(PAPER)
    data["controllers"]["CTC"] = snippet
    assert parse_config(data).controller("CTC").gains == {"kp": snippet["kp"],
                                                          "kv": snippet["kv"]}
    # the full config runs, with its own horizon and the tuned gains
    cfg = load_config(merged)
    assert cfg.simulation.duration == CFG.simulation.duration
    assert cfg.controller("CTC").gains == {"kp": snippet["kp"], "kv": snippet["kv"]}
    assert cfg.controller("SMC") == CFG.controller("SMC")
    assert main(["run", str(merged), "--duration", "0.3", "--no-animations", "--no-figures",
                 "--quiet", "--out", str(run)]) == 0
    records = json.loads((run / "metrics.json").read_text())
    assert {r["controller"] for r in records} >= {"CTC", "SMC", "GTCTLC"}
    ran = tomllib.loads((run / "config.toml").read_text())["controllers"]["CTC"]
    assert (ran["kp"], ran["kv"]) == (snippet["kp"], snippet["kv"])
    # the folder and the config are not overwritten without --force
    capsys.readouterr()
    assert main(["tune", "paper", "--controller", "CTC", "--out", str(tmp_path / "new"),
                 "--write-config", str(merged), "--quiet"]) == 2
    assert "already exists; pass --force" in capsys.readouterr().err
    # --force replaces a config file that gtctlc tune wrote, and nothing else
    from gtctlc.study.tune_result import tuned_config_problem

    assert tuned_config_problem(merged) is None
    mine = tmp_path / "mine.toml"
    mine.write_text(shipped_config("paper").read_text())
    assert tuned_config_problem(mine) == "it is not a config file that gtctlc tune wrote"
    assert tuned_config_problem(tmp_path) == "it is not a regular file"
    assert main(["tune", "paper", "--controller", "CTC", "--out", str(tmp_path / "new"),
                 "--write-config", str(mine), "--quiet", "--force"]) == 2
    assert re.search(r"--force will not replace config file '.*mine.toml': it is not a "
                     r"config file that gtctlc tune wrote", capsys.readouterr().err)
    assert mine.read_text() == shipped_config("paper").read_text()
    assert not (tmp_path / "new").exists()
    # issue 24 saw: --force replaced a config that gtctlc tune wrote and the user then
    # edited by hand (its first line unchanged); the digest on that line proves the rest
    edited = merged.read_text().replace("duration = ", "duration = 2.0 # mine\nx = ", 1)
    merged.write_text(edited)
    assert tuned_config_problem(merged) == "it was edited since gtctlc tune wrote it"
    assert main(["tune", "paper", "--controller", "CTC", "--out", str(tmp_path / "new"),
                 "--write-config", str(merged), "--quiet", "--force"]) == 2
    assert "it was edited since gtctlc tune wrote it" in capsys.readouterr().err
    assert merged.read_text() == edited


def test_bounds_file_and_per_joint_factors(tmp_path):
    path = tmp_path / "bounds.toml"
    path.write_text("[SMC]\nk = [100.0, 800.0]  # N·m\n[CTC]\nkp = [50.0, 200.0]\n")
    names = [c.name for c in CFG.controllers]
    assert read_bounds(path, "SMC", "SMC", names) == {"k": (100.0, 800.0)}
    # a shared factor on paper.toml's k: every joint stays inside [100, 800] N·m
    r = tune(CFG, TuneSpec("SMC", gains=("k",), bounds={"k": (100.0, 800.0)}, duration=0.2,
                           popsize=2, maxiter=1))
    ((key, joint, lo, hi),) = r.factor_bounds
    assert key == "k" and joint is None
    assert lo == pytest.approx(100.0 / min(SMC_K)) and hi == pytest.approx(800.0 / max(SMC_K))
    assert all(100.0 - 1e-9 <= g <= 800.0 + 1e-9 for g in r.tuned["k"])
    per = tune(CFG, TuneSpec("SMC", gains=("k",), bounds={"k": (100.0, 800.0)}, per_joint=True,
                             duration=0.2, popsize=2, maxiter=1))
    assert [j for _, j, _, _ in per.factor_bounds] == [0, 1, 2]
    assert per.factor_bounds[2][2:] == pytest.approx((100.0 / SMC_K[2], 800.0 / SMC_K[2]))


def test_a_gain_at_zero_is_left_out():
    data = copy.deepcopy(PAPER)
    data["controllers"]["SMC"]["phi"] = 0.0  # sgn
    cfg = parse_config(data, source=shipped_config("paper"))
    r = tune(cfg, TuneSpec("SMC", duration=0.2, popsize=2, maxiter=1))
    assert set(r.tuned) == {"lam", "k"} and r.entry()["phi"] == 0.0
    with pytest.raises(ConfigError, match=r"SMC.phi starts at \[0.0, 0.0, 0.0\]"):
        tune(cfg, TuneSpec("SMC", gains=("phi",), duration=0.2))


@pytest.mark.parametrize("text, match", [
    ("[SMCC]\nk = [1.0, 2.0]\n", r"unknown controller 'SMCC' \(did you mean 'SMC'\?\)"),
    ("[SMC]\nkk = [1.0, 2.0]\n", r"SMC.kk is not a tunable gain of a SMC controller"),
    ("[SMC]\nk = [2.0, 1.0]\n", r"k = \[2.0, 1.0\]: expected \[low, high\] with 0 < low < high"),
    ("[SMC]\nk = 3.0\n", r"expected \[low, high\]"),
    ("[SMC\n", r"is not valid TOML"),
])
def test_bad_bounds_files(text, match, tmp_path):
    path = tmp_path / "b.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match):
        read_bounds(path, "SMC", "SMC", [c.name for c in CFG.controllers])


@pytest.mark.parametrize("make, match", [
    (lambda: tune(CFG, TuneSpec("GTCTCL")), r"unknown controller 'GTCTCL'.*did you mean"),
    (lambda: tune(CFG, TuneSpec("CTC", gains=("kpp",))),
     r"'kpp' is not a tunable gain of a CTC controller \(did you mean 'kp'\?\)"),
    (lambda: tune(CFG, TuneSpec("CTC", gains=())), r"list of gains to tune is empty"),
    (lambda: tune(CFG, TuneSpec("CTC", bounds={"kpp": (5.0, 9.0)})),
     r"tune bounds: 'kpp' is not a tunable gain of a CTC controller"),
    (lambda: TuneSpec("CTC", scale_range=(2.0, 1.0)), r"scale_range = \(2.0, 1.0\)"),
    (lambda: TuneSpec("CTC", mc=-1), r"tune mc = -1: expected an integer ≥ 0"),
    (lambda: TuneSpec("CTC", popsize=1), r"tune popsize = 1"),
    (lambda: TuneSpec("CTC", duration=0.0), r"tune duration = 0.0"),
    (lambda: CostWeights(itae=-1.0), r"cost weight itae = -1.0"),
])
def test_bad_tune_input(make, match):
    with pytest.raises(ConfigError, match=match):
        make()


def test_bounds_that_cannot_hold_every_joint_are_an_error():
    lo, hi = 4.5 * min(SMC_K), 3.0 * max(SMC_K)  # no one factor puts every joint inside
    assert lo < hi
    with pytest.raises(ConfigError, match=r"no common factor keeps the starting gains "
                                          + re.escape(str(SMC_K)) + ".*try --per-joint"):
        tune(CFG, TuneSpec("SMC", gains=("k",), bounds={"k": (lo, hi)}, duration=0.2))


def test_cli_tune_unknown_controller_is_one_line(capsys, tmp_path):
    assert main(["tune", "paper", "--controller", "GTCTCL", "--out", str(tmp_path / "t"),
                 "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("gtctlc: error: unknown controller 'GTCTCL'") and "\n" not in err
    assert "did you mean 'GTCTLC'" in err
