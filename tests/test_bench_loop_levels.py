"""The bench's digital-loop criteria (friction, measurement noise, actuator lag, delay):
each level's loop is the nominal one with only its part changed, a level's member of the
block's batch is that loop's run alone, bit for bit, and level 0 is the nominal run.

Small: the PUMA's three joints, 1 s step runs, CTC and SMC, three levels.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gtctlc.bench import loop_levels
from gtctlc.bench.criteria import PENDING, Variation, criterion
from gtctlc.bench.loop_levels import LOOP_CRITERIA, lag_plant_dt, level_realism, step_groups
from gtctlc.bench.runs import BenchBlock, run_bench_block
from gtctlc.bench.spec import judge_run
from gtctlc.config import parse_config
from gtctlc.config.bench import BenchConfig, check_bench
from gtctlc.errors import ConfigError
from gtctlc.sim.engine import simulate
from gtctlc.sim.realism import IDEAL, Actuation, Friction, Realism, Sensing
from gtctlc.study.cache import experiment_for
from gtctlc.study.experiment import resolved_config

pytestmark = [pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning"),
              pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning")]

#: The PUMA's friction in the puma-1khz preset (Corke's Puma560, link side).
PUMA_VISCOUS = [5.80, 9.50, 3.98]


def _config(**bench):
    return resolved_config(experiment_for(parse_config({
        "robot": {"urdf": "puma560_3dof.urdf", "home": [-0.5, -0.5, -1.0],
                  "armature": [0.784, 2.325, 0.577],
                  "known_nonphysical_inertias": ["link1", "link3"]},
        "simulation": {"duration": 1.0, "control_dt": 0.001, "saturate": True},
        "reference": {"amplitude": 0.5},
        "controllers": {"CTC": {}, "SMC": {}},
        "bench": {"levels": 3, "transient": 0.5, "quintic_duration": 0.5,
                  "friction_preset": "puma-1khz", **bench}})))


def test_no_criterion_is_pending():
    assert PENDING == {}
    for name in LOOP_CRITERIA:
        assert criterion(name).name == name


def test_each_level_changes_only_its_part():
    b = BenchConfig(friction_preset="puma-1khz", velocity_cutoff=80.0)
    fr = level_realism(IDEAL, Variation(friction_scale=1.5), b)
    assert fr.friction.scale == 1.5 and fr.friction.viscous == PUMA_VISCOUS
    assert fr.sensing is None and fr.actuation is None
    noisy = level_realism(IDEAL, Variation(position_noise=2e-4), b)
    assert noisy.sensing == Sensing(position_noise=2e-4, velocity="estimated",
                                    velocity_cutoff=80.0)
    assert noisy.friction is None and noisy.actuation is None
    lag = level_realism(IDEAL, Variation(lag=0.004), b)
    assert lag.actuation == Actuation(lag=0.004) and lag.sensing is None
    delayed = level_realism(IDEAL, Variation(delay_samples=7), b)
    assert delayed.actuation == Actuation(delay_samples=7) and delayed.friction is None
    # Level 0 is the nominal loop itself, for every criterion but the noise's (its
    # nominal estimates the velocity, without noise).
    for var in (Variation(friction_scale=0.0), Variation(lag=0.0), Variation(delay_samples=0)):
        assert level_realism(IDEAL, var, b) is IDEAL
    zero = level_realism(IDEAL, Variation(position_noise=0.0), b)
    assert zero.sensing.velocity == "estimated" and not np.any(zero.sensing.position_noise)


def test_a_nominal_loop_keeps_its_other_parts():
    """From a preset-like loop, a level changes its own part and keeps the others."""
    nominal = Realism(name="mine", sensing=Sensing(velocity="estimated", velocity_cutoff=50.0),
                      actuation=Actuation(delay_samples=1), friction=Friction(viscous=2.0))
    b = BenchConfig()
    assert loop_levels.reference_friction(nominal, b) is nominal.friction
    half = level_realism(nominal, Variation(friction_scale=0.5), b)
    assert half.friction == Friction(viscous=2.0, scale=0.5)
    assert half.sensing is nominal.sensing and half.actuation is nominal.actuation
    assert level_realism(nominal, Variation(friction_scale=0.0), b).friction is None
    lag = level_realism(nominal, Variation(lag=0.002), b)
    assert lag.actuation == Actuation(delay_samples=1, lag=0.002)
    noisy = level_realism(nominal, Variation(position_noise=1e-4), b)
    assert noisy.sensing.velocity_cutoff == 50.0 and noisy.sensing.position_noise == 1e-4
    assert level_realism(nominal, Variation(delay_samples=1), b) is nominal
    assert loop_levels.reference_friction(IDEAL, b) == Friction(urdf=True)  # no preset: the URDF's


def test_delay_levels_are_whole_samples_and_lag_levels_linear():
    b = BenchConfig()
    np.testing.assert_array_equal(criterion("delay").levels(b, 11), np.arange(11.0))
    np.testing.assert_allclose(criterion("actuator_lag").levels(b, 11),
                               np.arange(11) * 1e-3, rtol=0, atol=1e-15)
    np.testing.assert_allclose(criterion("friction").levels(b, 5), [0, 0.5, 1, 1.5, 2])


def test_the_lag_criterion_halves_the_step_under_the_least_lag():
    cfg = _config()
    assert cfg.simulation.substeps == 1
    two = lag_plant_dt(cfg, [0.0, 0.005, 0.01])  # T_a/2 = 2.5 ms ≥ 1 ms: unchanged
    assert two is cfg
    fine = lag_plant_dt(cfg, [0.0, 0.001, 0.002])  # 0.5 ms
    assert fine.simulation.substeps == 2 and fine.simulation.plant_dt == pytest.approx(5e-4)
    odd = lag_plant_dt(cfg, [0.0, 0.0007])  # 0.35 ms: 3 steps of 0.333 ms
    assert odd.simulation.substeps == 3


def test_each_lag_level_runs_at_its_own_step():
    """At 1 kHz, of 0…10 ms only the 1 ms lag needs h ≤ T_a/2 = 0.5 ms; the others keep
    the config's 1 ms (level 0: the config itself, the nominal run)."""
    cfg = _config()
    values = criterion("actuator_lag").levels(BenchConfig(), 11)
    groups = step_groups(cfg, "actuator_lag", values)
    assert [(g.simulation.substeps, levels) for g, levels in groups] == [
        (1, [0, *range(2, 11)]), (2, [1])]
    assert groups[0][0] is cfg
    assert groups[1][0].simulation.plant_dt == pytest.approx(5e-4, rel=1e-12)
    assert step_groups(cfg, "delay", values) == [(cfg, list(range(11)))]


def test_a_lag_level_is_its_run_alone_at_its_step():
    """Through run_bench: lag 0 scores as the delay's level 0 (both the nominal run), the
    1 ms level as its run alone at 0.5 ms, the 2 ms level as its run alone at 1 ms."""
    from gtctlc.bench import run_bench

    cfg = dataclasses.replace(_config(), bench=dataclasses.replace(
        _config().bench, tasks=["step"], lag_max=0.002))
    result = run_bench(cfg, criteria=["actuator_lag", "delay"])
    rows = {(r["criterion"], r["level_index"], r["controller"]): r for r in result.rows}
    a, keys = np.full(3, 0.5), ("rms_pct", "ess_pct", "overshoot_pct", "saturation_pct")
    for name in ("CTC", "SMC"):
        lag0, delay0 = rows["actuator_lag", 0, name], rows["delay", 0, name]
        assert repr([lag0[k] for k in keys]) == repr([delay0[k] for k in keys])  # exactly
        for i, lag, dt in ((1, 0.001, 5e-4), (2, 0.002, 1e-3)):
            at = lag_plant_dt(cfg, [lag])
            s = at.simulation
            assert s.control_dt / s.substeps == pytest.approx(dt, rel=1e-12)
            exp = experiment_for(at)
            alone = simulate(exp.robot, exp.controller(name), exp.reference, exp.settings,
                             q0=exp.home, scenario="bench",
                             realism=level_realism(IDEAL, Variation(lag=lag), cfg.bench))
            verdict = judge_run(alone, None, "step", a, 0.5, cfg.bench, cfg.health)
            assert repr({k: rows["actuator_lag", i, name][k] for k in verdict}) == repr(
                verdict)  # bit for bit


@pytest.mark.parametrize("name, values", [
    ("friction", (0.0, 2.0)),
    ("measurement_noise", (0.0, 5e-4)),
    ("actuator_lag", (0.0, 0.004)),
    ("delay", (0.0, 3.0)),
])
def test_a_level_of_the_block_is_its_run_alone(name, values):
    """The block's verdicts are those of each level's loop simulated alone, and that run
    is bit for bit the batch member's; level 0's loop is the nominal run."""
    cfg = _config()
    if name == "actuator_lag":
        cfg = lag_plant_dt(cfg, values)
    exp = experiment_for(cfg)
    crit = criterion(name)
    block = BenchBlock(cfg, "step", name, tuple(enumerate(values)), ("CTC", "SMC"))
    rows = run_bench_block(block)
    a = np.full(3, 0.5)
    for row in rows:
        loop = level_realism(IDEAL, crit.variation(row["level"], cfg.bench), cfg.bench)
        ctrl = exp.controller(row["controller"])
        alone = simulate(exp.robot, ctrl, exp.reference, exp.settings, q0=exp.home,
                         scenario="bench", realism=loop)
        verdict = judge_run(alone, None, "step", a, 0.5, cfg.bench, cfg.health)
        assert {k: row[k] for k in verdict} == pytest.approx(verdict, nan_ok=True)
        if row["level_index"] == 0 and name != "measurement_noise":
            nominal = simulate(exp.robot, exp.controller(row["controller"]), exp.reference,
                               exp.settings, q0=exp.home, scenario="bench")
            np.testing.assert_array_equal(alone.q, nominal.q)
            np.testing.assert_array_equal(alone.tau, nominal.tau)
    # The member of a mixed batch equals its run alone, bit for bit.
    from gtctlc.study.experiment import run_batch

    loops = [level_realism(IDEAL, crit.variation(x, cfg.bench), cfg.bench) for x in values]
    ctrl = exp.controller("CTC")
    batch = [tr for tr, _ in run_batch(exp, [ctrl, ctrl], ["bench"] * 2, [exp.robot] * 2,
                                       [None, None], realism=loops)]
    for tr, loop in zip(batch, loops, strict=True):
        alone = simulate(exp.robot, exp.controller("CTC"), exp.reference, exp.settings,
                         q0=exp.home, scenario="bench", realism=loop)
        np.testing.assert_array_equal(tr.q, alone.q)
        np.testing.assert_array_equal(tr.tau, alone.tau)
    assert not np.array_equal(batch[0].q, batch[1].q)  # the level did change the run


def test_the_noise_criterion_really_adds_noise():
    """The controller's measured positions at σ differ from the true ones by noise of
    that σ (within the quantisation-free loop's sampling error)."""
    cfg = _config()
    exp = experiment_for(cfg)
    sigma = 5e-4
    loop = level_realism(IDEAL, Variation(position_noise=sigma), cfg.bench)
    tr = simulate(exp.robot, exp.controller("CTC"), exp.reference, exp.settings,
                  q0=exp.home, scenario="bench", realism=loop)
    err = (tr.q_meas - tr.q)[1:]
    assert np.std(err) == pytest.approx(sigma, rel=0.05)


@pytest.mark.parametrize("key, value, words", [
    ("friction_preset", "puma-1kh", "did you mean 'puma-1khz'"),
    ("friction_max", 0.0, "bench.friction_max = 0.0"),
    ("lag_max", -0.01, "bench.lag_max"),
    ("position_noise_max", float("nan"), "bench.position_noise_max"),
])
def test_bad_loop_keys(key, value, words):
    with pytest.raises(ConfigError, match=words.replace("(", r"\(")):
        check_bench(dataclasses.replace(BenchConfig(), **{key: value}))
