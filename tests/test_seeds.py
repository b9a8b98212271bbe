"""seeds = N (gtctlc.study.seeds): seed 0 is today's suite bit for bit, seed k ≥ 1 its own
noise and model-error plant, drawn as documented; the CLI's --seeds and the tables."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest

from gtctlc.cli import main
from gtctlc.config import load_config, parse_config
from gtctlc.errors import ConfigError
from gtctlc.study.seeds import noise_seed, plant_scales
from gtctlc.study.suite import run_suite

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

SCENARIOS = ["step", "disturbance", "model_error"]


@pytest.fixture(scope="module")
def one_and_three():
    cfg = load_config("paper").with_duration(1.0).with_controllers(["CTC", "FSMC"])
    one = run_suite(cfg, scenarios=SCENARIOS, workers=1)
    three = run_suite(dataclasses.replace(cfg, seeds=3), scenarios=SCENARIOS, workers=1)
    return one, three


def test_one_seed_is_the_default_and_seed_0_is_todays_suite(one_and_three):
    one, three = one_and_three
    assert load_config("paper").seeds == 1 and one.seeded == []
    assert all("seed" not in r for r in one.records)
    for a, b in zip(one.traces, three.traces, strict=True):
        assert (a.scenario, a.controller) == (b.scenario, b.controller)
        for key in ("q", "v", "tau_cmd", "tau_dist"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    seed0 = [{k: v for k, v in r.items() if k != "seed"} for r in three.records
             if r.get("seed") == 0]
    assert seed0 == one.records  # the same numbers, bit for bit


def test_seed_k_has_its_own_noise_and_plant(one_and_three):
    one, three = one_and_three
    assert [(k, t.scenario, t.controller) for k, t in three.seeded] == [
        (k, s, c) for k in (1, 2) for s in ("disturbance", "model_error") for c in ("CTC", "FSMC")]
    noise = {k: t.tau_dist for k, t in three.seeded if t.scenario == "disturbance"}
    assert not np.array_equal(noise[1], noise[2])
    assert not np.array_equal(noise[1], one.disturbance)
    exp = three.experiment
    d = exp.config.scenarios.disturbance
    power = d.power_fraction * one.signal_power * d.sample_time
    np.testing.assert_array_equal(noise[1], exp.noise(power, noise_seed(exp.config.seed, 1)))
    for k, t in three.seeded:  # every controller of a seed meets the same noise
        if t.scenario == "disturbance":
            np.testing.assert_array_equal(t.tau_dist, noise[k])
    ctc = {k: t.q for k, t in three.seeded if (t.scenario, t.controller) ==
           ("model_error", "CTC")}
    assert not np.array_equal(ctc[1], ctc[2])


def test_the_noise_of_a_seed_does_not_depend_on_the_horizon():
    cfg = load_config("paper")
    exp_short = run_suite(cfg.with_duration(0.5), scenarios=["disturbance"],
                          controllers=["CTC"], workers=1).experiment
    long = exp_short.noise([1.0, 2.0, 3.0], noise_seed(cfg.seed, 2))
    shorter = dataclasses.replace(exp_short, settings=dataclasses.replace(
        exp_short.settings, duration=0.2)).noise([1.0, 2.0, 3.0], noise_seed(cfg.seed, 2))
    np.testing.assert_array_equal(shorter, long[:shorter.shape[0]])


def test_plant_scales_keep_the_kind_of_error_and_vary_its_size():
    """paper.toml: mass ×(1, 1.2, 1.2), payload 2 kg; seed k ≥ 1: 1 + 0.2·u, 2·u'' with
    u in [0.5, 1.5]; joint 1's 1 stays 1; seed 0 is the configured error."""
    cfg = load_config("paper")
    assert plant_scales(cfg, 3, 0).mass_scale == [1.0, 1.2, 1.2]
    assert plant_scales(cfg, 3, 0).payload_mass == 2.0
    draws = [plant_scales(cfg, 3, k) for k in range(1, 200)]
    mass = np.array([d.mass_scale for d in draws])
    assert np.all(mass[:, 0] == 1.0)
    ratio = (mass[:, 1:] - 1) / 0.2
    assert ratio.min() >= 0.5 and ratio.max() <= 1.5 and ratio.std() > 0.25
    assert abs(ratio.mean() - 1) < 0.05  # uniform on [0.5, 1.5]: mean 1, std 0.289
    payload = np.array([d.payload_mass for d in draws]) / 2.0
    assert payload.min() >= 0.5 and payload.max() <= 1.5
    assert all(d.inertia_scale is None for d in draws)  # inertia follows the mass
    assert plant_scales(cfg, 3, 7) == plant_scales(dataclasses.replace(cfg, seeds=9), 3, 7)
    spread0 = dataclasses.replace(cfg, scenarios=dataclasses.replace(
        cfg.scenarios, model_error=dataclasses.replace(cfg.scenarios.model_error,
                                                       seed_spread=0.0)))
    assert plant_scales(spread0, 3, 5) == plant_scales(cfg, 3, 0)


def test_seed_k_plant_is_built_with_its_scales():
    from gtctlc.study.experiment import build_experiment

    exp = build_experiment(load_config("paper"))
    nominal, plant = exp.robot.model, exp.plant("model_error", 4).model
    scales = plant_scales(exp.config, 3, 4)
    link3 = nominal.inertias[3].mass  # joint 3's body also carries the 2·u'' kg payload
    assert plant.inertias[2].mass == pytest.approx(nominal.inertias[2].mass
                                                   * scales.mass_scale[1], rel=1e-12)
    assert plant.inertias[3].mass == pytest.approx(link3 * scales.mass_scale[2]
                                                   + scales.payload_mass, rel=1e-12)


def test_the_aggregates_of_a_suite(one_and_three):
    _, three = one_and_three
    records = three.records
    rows = [r for r in records if (r["scenario"], r["controller"], r["joint"]) ==
            ("disturbance", "CTC", "joint2")]
    assert [r["seed"] for r in rows] == [0, 1, 2, "mean", "ci95_low", "ci95_high"]
    from scipy import stats

    x = [r["rms_error_rad"] for r in rows[:3]]
    assert rows[3]["rms_error_rad"] == pytest.approx(np.mean(x), rel=1e-14)
    lo, hi = stats.t.interval(0.95, 2, loc=np.mean(x), scale=stats.sem(x))
    assert (rows[4]["rms_error_rad"], rows[5]["rms_error_rad"]) == pytest.approx((lo, hi))
    assert [r["seed"] for r in records if r["scenario"] == "step"] == [0] * 6
    assert three.table.index.names == ["scenario", "controller", "joint", "seed"]


def test_every_seed_is_paired_with_the_one_step(one_and_three):
    """Seed k's disturbance run against the controller's undisturbed step (the same,
    nominal plant): dist RMS, peak and the RMS error after the step's settling time by
    hand from the traces; seed k's model error (plant k) against the nominal step; the
    paired keys and the transient chattering aggregated like every metric."""
    from scipy import stats

    _, three = one_and_three
    records = three.records
    step = three.trace("step", "CTC")
    settling = [r["settling_time_s"] for r in records
                if (r["scenario"], r["controller"]) == ("step", "CTC")]
    nominal = {r["joint"]: r for r in records if (r["scenario"], r["controller"]) ==
               ("step", "CTC")}
    row = {(r["scenario"], r["joint"], r["seed"]): r for r in records
           if r["controller"] == "CTC"}
    for k, tr in three.seeded:
        if tr.controller != "CTC":
            continue
        for j, joint in enumerate(tr.joint_names):
            r = row[(tr.scenario, joint, k)]
            if tr.scenario == "disturbance":
                d = tr.q[:, j] - step.q[:, j]
                assert r["dist_rms_rad"] == pytest.approx(np.sqrt(np.mean(d**2)), rel=1e-12)
                assert r["dist_peak_rad"] == pytest.approx(np.max(np.abs(d)), rel=1e-12)
                after = tr.t - tr.t[0] >= settling[j]
                assert r["post_transient_rms_rad"] == pytest.approx(
                    np.sqrt(np.mean(tr.e[after, j] ** 2)), rel=1e-12)
            else:
                for key in ("overshoot_pct", "steady_state_error_rad", "rms_error_rad"):
                    assert r[f"delta_{key}"] == pytest.approx(
                        r[key] - nominal[joint][key], rel=1e-12, abs=1e-15)
    for scenario, key in (("disturbance", "dist_rms_rad"), ("disturbance", "dist_peak_rad"),
                          ("disturbance", "transient_torque_tv_per_s"),
                          ("model_error", "delta_rms_error_rad"),
                          ("model_error", "transient_torque_d2_rms")):
        x = [row[(scenario, "joint2", k)][key] for k in (0, 1, 2)]
        assert len(set(x)) == 3  # three seeds, three values
        assert row[(scenario, "joint2", "mean")][key] == pytest.approx(np.mean(x), rel=1e-12)
        lo, hi = stats.t.interval(0.95, 2, loc=np.mean(x), scale=stats.sem(x))
        assert (row[(scenario, "joint2", "ci95_low")][key],
                row[(scenario, "joint2", "ci95_high")][key]) == pytest.approx((lo, hi))


def test_seeds_through_the_cli(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "paper", "--duration", "0.5", "--seeds", "3", "--controllers",
                 "CTC", "--quiet", "--no-figures", "--no-animations", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert " ".join(text.split()).count(
        "Over 3 seeds (noise realisations and model-error plants, seed 0 the configured "
        "ones; each paired with the one undisturbed step): each cell is the mean [95 % "
        "interval of the mean, Student t]") == 2
    # the summary cells: mean [low, high] (joint) on the seeded scenarios, the step's as is
    lines = text.splitlines()
    dist = lines[lines.index(next(x for x in lines if x.startswith("Disturbance"))) + 3]
    assert re.match(r"CTC +(\S+ \[\S+, \S+\] \(j[123]\)( +|$)){2}", dist), dist
    step = lines[lines.index(next(x for x in lines if x.startswith("Step"))) + 3]
    assert "[" not in step and re.match(r"CTC +\S+ \(j[123]\) ", step), step
    # 7 runs: the step, 3 × disturbance, 3 × model error (0.5 s is too short to settle)
    assert ("Run health: 3 ok, 4 flagged (step/CTC: unsettled; model_error/CTC: unsettled; "
            "model_error/CTC seed") in text
    assert all(len(line) <= 100 for line in text.splitlines()
               if not line.startswith("Results in "))  # the pytest folder's path is long
    records = json.loads((out / "metrics.json").read_text())
    assert len(records) == 3 * (1 + 2 * 6)  # step; 3 seeds + 3 aggregates, twice
    assert "\nseeds = 3\n" in (out / "config.toml").read_text()
    assert (out / "traces" / "model_error-CTC-seed2.npz").is_file()
    report = (out / "report.html").read_text()
    assert "3 seeds: noise realisations and model-error plants" in report
    assert "mean [95 % interval of the mean, Student t]" in report
    with pytest.raises(SystemExit) as bad:  # argparse: one line, status 2
        main(["run", "paper", "--seeds", "0", "--out", str(tmp_path / "x")])
    assert bad.value.code == 2 and "argument --seeds: '0' must be ≥ 1" in \
        capsys.readouterr().err


@pytest.mark.parametrize("data, match", [
    ({"seeds": 0}, r"seeds = 0: expected an integer ≥ 1"),
    ({"seeds": 2.5}, r"seeds = 2.5: expected an integer"),
    ({"scenarios": {"model_error": {"seed_spread": 1.5}}},
     r"scenarios.model_error.seed_spread = 1.5: expected a share in \[0, 1\]"),
])
def test_bad_seeds_are_config_errors(data, match):
    with pytest.raises(ConfigError, match=match):
        parse_config({"robot": {"urdf": "puma560_3dof.urdf"}, **data})


def test_seeds_on_worker_processes_equal_the_serial_suite(one_and_three, processes):
    _, three = one_and_three
    cfg = dataclasses.replace(three.experiment.config, seeds=3)
    parallel = run_suite(cfg, scenarios=SCENARIOS, executor=processes)
    assert len(parallel.seeded) == len(three.seeded)
    for (ka, a), (kb, b) in zip(parallel.seeded, three.seeded, strict=True):
        assert (ka, a.scenario, a.controller) == (kb, b.scenario, b.controller)
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.tau_dist, b.tau_dist)
    assert parallel.records == three.records


def test_jupyter_shows_the_means_of_a_seeded_scenario(one_and_three):
    import re

    _, three = one_and_three
    page = three._repr_html_()
    rows = re.findall(r"<tr class='[a-z]+'><td class='text'>([A-Z]+)</td>", page)
    assert rows == ["CTC", "FSMC"] * 3  # one row per controller and scenario, not per seed


# A realistic loop (issue: every seed saw the loop's one sensor-noise realisation)
LOOP = {"sensing": {"position_noise": 1e-4, "velocity_noise": 2e-3}, "jitter": 2e-4}


@pytest.fixture(scope="module")
def realistic():
    """The same realistic suite with seeds = 1, 2, 3, and seeds = 2 once more."""
    from gtctlc.study.realism_pair import with_realism

    cfg = with_realism(load_config("paper").with_duration(0.2).with_controllers(["CTC"]),
                       LOOP)
    runs = {n: run_suite(dataclasses.replace(cfg, seeds=n), scenarios=SCENARIOS, workers=1)
            for n in (1, 2, 3)}
    again = run_suite(dataclasses.replace(cfg, seeds=2), scenarios=SCENARIOS, workers=1)
    return cfg, runs, again


def _seeded(result) -> dict:
    return {(k, t.scenario): t for k, t in result.seeded}


def _by_hand(cfg, k: int, samples: int, n: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Seed k's position and velocity noise as the docs derive them: the loop stream
    SeedSequence(realism seed, spawn_key=(23, k, 2)), its first 64-bit word halved the
    loop's seed, whose children 0 and 1 are the position and velocity noise streams."""
    word = np.random.SeedSequence(cfg.realism.seed, spawn_key=(23, k, 2)).generate_state(
        1, np.uint64)[0]
    seed = int(word) // 2
    pos, vel, _ = np.random.SeedSequence(seed).spawn(3)
    return (1e-4 * np.random.default_rng(pos).standard_normal((samples, n)),
            2e-3 * np.random.default_rng(vel).standard_normal((samples, n)), seed)


def test_seed_k_of_a_realistic_loop_has_its_own_sensor_noise(realistic):
    cfg, runs, _ = realistic
    three = runs[3]
    seed0 = three.trace("disturbance", "CTC")
    for k in (1, 2):
        tr = _seeded(three)[k, "disturbance"]
        n_q, n_v, seed = _by_hand(cfg, k, tr.t.size, 3)
        assert not np.array_equal(tr.q_meas - tr.q, seed0.q_meas - seed0.q)
        assert not np.array_equal(tr.v_meas - tr.v, seed0.v_meas - seed0.v)
        np.testing.assert_array_equal(tr.q_meas, tr.q + n_q)  # q + n_q, no quantum
        np.testing.assert_array_equal(tr.v_meas, tr.v + n_v)
        assert tr.settings["realism"]["seed"] == seed != cfg.realism.seed
        plant_k = _seeded(three)[k, "model_error"]  # one loop per seed, whatever the plant
        np.testing.assert_array_equal(plant_k.q_meas, plant_k.q + n_q)
    assert seed0.settings["realism"]["seed"] == cfg.realism.seed


def test_seed_k_of_a_realistic_loop_is_the_same_whatever_n_and_reproducible(realistic):
    _, runs, again = realistic
    two, three = _seeded(runs[2]), _seeded(runs[3])
    assert set(two) == {(1, "disturbance"), (1, "model_error")}
    for key, tr in two.items():
        for other in (three[key], _seeded(again)[key]):
            for field in ("q", "v", "q_meas", "v_meas", "tau", "tau_dist"):
                np.testing.assert_array_equal(getattr(tr, field), getattr(other, field))


def test_seed_0_of_a_realistic_loop_is_the_run_without_seeds(realistic):
    _, runs, _ = realistic
    for n in (2, 3):
        assert len(runs[n].traces) == len(runs[1].traces) == 3
        for a, b in zip(runs[1].traces, runs[n].traces, strict=True):
            assert (a.scenario, a.controller) == (b.scenario, b.controller)
            assert a.settings == b.settings
            for field in ("q", "v", "q_meas", "v_meas", "tau", "tau_dist"):
                np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_seeded_loop_leaves_seed_0_and_an_ideal_loop_as_they_are():
    from gtctlc.sim.realism import IDEAL, Realism, Sensing
    from gtctlc.study.seeds import loop_seed, seeded_loop

    noisy = Realism(sensing=Sensing(position_noise=1e-4), seed=5)
    assert seeded_loop(noisy, 0) is noisy and seeded_loop(IDEAL, 3) is IDEAL
    third = seeded_loop(noisy, 3)
    assert third == dataclasses.replace(noisy, seed=loop_seed(5, 3)) and third.seed != 5
    assert 0 <= loop_seed(5, 3) < 2**63 and loop_seed(5, 3) != loop_seed(5, 4) != \
        loop_seed(6, 4)


def test_seed_k_of_a_realistic_loop_on_worker_processes_equals_the_serial_suite(realistic,
                                                                               processes):
    cfg, runs, _ = realistic
    parallel = run_suite(dataclasses.replace(cfg, seeds=3), scenarios=SCENARIOS,
                         executor=processes)
    serial = _seeded(runs[3])
    assert set(_seeded(parallel)) == set(serial)
    for key, tr in _seeded(parallel).items():
        for field in ("q", "q_meas", "v_meas"):
            np.testing.assert_array_equal(getattr(tr, field), getattr(serial[key], field))
