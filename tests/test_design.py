"""Each controller's design (gtctlc.gains.design) and the health flags judged against it:
overshoot, offset, softened, each at its threshold on hand-built records, on real bad
runs, and never on the paper's runs (test_health checks all 54 of those)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.analysis.health import (
    RunDesign,
    design_flags,
    offset_limits,
    overshoot_limits,
    records_with_health,
)
from gtctlc.config import HealthConfig, load_config, parse_config
from gtctlc.gains.design import ControllerDesign
from gtctlc.sim.trace import Trace

pytestmark = [pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning"),
              pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning")]

DT = 1e-3


def step_trace(T=2.0, *, q=None, dist=None, q_d=None, controller="X", scenario="step"):
    """One joint stepping 0 → 1 rad: q is a ramp reaching 1 at 0.5 s unless given."""
    t = np.arange(0.0, T + DT / 2, DT)
    col = np.zeros((t.size, 1))
    q = np.clip(t / 0.5, 0.0, 1.0)[:, None] if q is None else np.asarray(q)[:, None]
    return Trace(t=t, q=q, v=col, q_d=np.ones_like(col) if q_d is None else q_d[:, None],
                 v_d=col, tau_cmd=col, tau=col, tau_dist=col if dist is None else dist[:, None],
                 saturated=col != 0, controller=controller, scenario=scenario,
                 joint_names=["j"], settings={"effort_limits": [100.0]})


def design(overshoot=None, offset=0.0, softened=()):
    return ControllerDesign(None if overshoot is None else np.array([overshoot]), "",
                            None if offset is None else np.array([offset]), np.array([0.02]),
                            np.array([1.0]), tuple(softened))


def rec(os_=0.0, e_ss=0.0, settling=0.5):
    return [{"overshoot_pct": os_, "steady_state_error_rad": e_ss, "settling_time_s": settling}]


# ---------------------------------------------------------------- thresholds, by hand
@pytest.mark.parametrize("design_pct, limit", [
    (6.44, 9.66),    # 1.5 × R3's 6.44 %
    (0.0, 5.0),      # SMC's or R8's 0 %: the 5 % floor
    (2.0, 5.0),      # 3 % < 5 %: the floor again
    (None, 10.0),    # no design value: the absolute default
])
def test_overshoot_at_its_threshold(design_pct, limit):
    d = design(design_pct)
    assert overshoot_limits(d, HealthConfig())[0] == pytest.approx(limit)
    tr = step_trace()
    assert design_flags(tr, rec(limit - 1e-6), RunDesign(d)) == []
    assert design_flags(tr, rec(limit + 1e-6), RunDesign(d)) == ["overshoot"]


def test_overshoot_thresholds_are_the_configs():
    d, tr = design(6.44), step_trace()
    cfg = HealthConfig(overshoot_share=0.25, overshoot_min_pct=1.0, overshoot_default_pct=3.0)
    assert overshoot_limits(d, cfg)[0] == pytest.approx(8.05)
    assert design_flags(tr, rec(8.1), RunDesign(d), cfg) == ["overshoot"]
    assert design_flags(tr, rec(2.9), RunDesign(design(None)), cfg) == []
    assert design_flags(tr, rec(3.1), RunDesign(design(None)), cfg) == ["overshoot"]


def test_overshoot_only_on_an_undisturbed_step_on_the_nominal_plant():
    d, big = design(6.44), rec(50.0)
    assert design_flags(step_trace(), big, RunDesign(d, nominal=False)) == []
    noise = np.zeros(2001)
    noise[100:] = 1.0
    assert design_flags(step_trace(dist=noise), big, RunDesign(d)) == []
    ramp = np.clip(np.arange(2001) * DT, 0.0, 1.0)  # a reference that moves: not a step
    assert design_flags(step_trace(q_d=ramp), big, RunDesign(d)) == []
    late = np.where(np.arange(2001) >= 300, 1.0, 0.0)  # a step at 0.3 s is a step
    assert design_flags(step_trace(q_d=late), big, RunDesign(d)) == ["overshoot"]


@pytest.mark.parametrize("predicted, limit", [
    (0.0, 0.04),     # CTC, SMC: 0 predicted, the 2 % target + 2 %
    (0.02, 0.04),    # R7's 2 % offset: the same
    (-0.15, 0.17),   # a softened law's 15 %: its prediction + 2 %
    (None, 0.04),    # no predicted rest point: the target + 2 %
])
def test_offset_at_its_threshold(predicted, limit):
    d = design(0.0, predicted)
    assert offset_limits(d, HealthConfig())[0] == pytest.approx(limit)
    tr = step_trace()
    for sign in (1, -1):
        assert design_flags(tr, rec(e_ss=sign * (limit - 1e-9)), RunDesign(d), rest=0.5) == []
        assert design_flags(tr, rec(e_ss=sign * (limit + 1e-9)), RunDesign(d), rest=0.5) \
            == ["offset"]
    cfg = HealthConfig(offset_margin_pct=10.0)
    assert design_flags(tr, rec(e_ss=limit + 0.05), RunDesign(d), cfg, rest=0.5) == []


def test_offset_only_at_rest_on_the_nominal_plant():
    d, far, tr = design(0.0, 0.0), rec(e_ss=0.5), step_trace()  # last 5 % from 1.9 s
    assert design_flags(tr, far, RunDesign(d), rest=1.9) == ["offset"]
    assert design_flags(tr, far, RunDesign(d), rest=1.91) == []  # not at rest by then
    assert design_flags(tr, far, RunDesign(d), rest=None) == []
    assert design_flags(tr, far, RunDesign(d, nominal=False), rest=0.5) == []


def test_a_creep_that_stepinfo_calls_settled_is_not_an_offset():
    """e = 0.3·exp(−t/1.5) ends at 0.079 rad, past the 0.04 rad limit, within 2 % of its
    own end value from 1.69 s (stepinfo settles) but still moving by 0.0055 rad over the
    last 5 %, more than a tenth of the limit: no offset check; the same end error held
    still is an offset."""
    t = np.arange(0.0, 2.0 + DT / 2, DT)
    fast = 0.7 * np.exp(-t / 0.05)
    creep = step_trace(q=1.0 - 0.3 * np.exp(-t / 1.5) - fast)
    held = step_trace(q=np.minimum(1.0 - 0.3 * np.exp(-t / 1.5) - fast, 0.9))  # from 1.65 s
    runs = {("step", "X"): RunDesign(design(0.0, 0.0))}
    [creep_record] = records_with_health([creep], designs=runs)
    assert 1.6 < creep_record["settling_time_s"] < 1.8
    assert creep_record["steady_state_error_rad"] > 0.07 and creep_record["flags"] == []
    flags = records_with_health([held], designs=runs)[0]["flags"]
    assert flags == ["offset"]


def test_softened_on_every_scenario_of_that_controller():
    d = design(0.0, 0.0, softened=("j",))
    for nominal in (True, False):
        assert design_flags(step_trace(), rec(), RunDesign(d, nominal)) == ["softened"]
    assert design_flags(step_trace(), rec(), RunDesign(design(0.0, 0.0))) == []


def test_a_disturbed_run_is_checked_against_its_undisturbed_twin():
    """The twin at rest by 0.5 s: the disturbed run's e_ss counts (flagged past 0.04 rad);
    without a twin, or with a twin still moving at its end, it does not."""
    t = np.arange(0.0, 2.0 + DT / 2, DT)
    noise = 0.3 * np.sin(40 * t)
    q_dist = np.clip(t / 0.5, 0.0, 1.0) - 0.05
    twin, dist = step_trace(), step_trace(q=q_dist, dist=noise, scenario="disturbance")
    runs = {("step", "X"): RunDesign(design(0.0, 0.0)),
            ("disturbance", "X"): RunDesign(design(0.0, 0.0))}
    out = records_with_health([twin, dist], designs=runs)
    assert [r["flags"] for r in out] == [[], ["offset"]]
    assert records_with_health([dist], designs=runs)[0]["flags"] == []
    moving = step_trace(q=np.clip(t / 2.2, 0.0, 1.0))  # never settles: no rest, no check
    assert records_with_health([moving, dist], designs=runs)[1]["flags"] == []
    # a model-error run (an undisturbed step too, on another plant) is not the twin
    perturbed = step_trace(q=np.clip(t / 2.2, 0.0, 1.0), scenario="model_error")
    runs[("model_error", "X")] = RunDesign(design(0.0, 0.0), nominal=False)
    out = records_with_health([twin, dist, perturbed], designs=runs)
    assert [r["flags"] for r in out] == [[], ["offset"], ["unsettled"]]


# ---------------------------------------------------------------- designs, by family
def test_designs_of_the_paper_by_hand(paper_suite):
    """CTC, CTLC, GTCTLC: exp(−πζ/√(1−ζ²)) with ζ = K_v/(2√K_p) (6.44 % to rounding);
    SMC 0; paper.toml's own FSMC and GTFSMC gains: no design value. Offsets: 0 for the
    model-based laws, each model-free law's rest point (+0.0200 rad on joint 2)."""
    designs = paper_suite.designs
    kp, kv = np.array([21.1151, 27.9730, 99.3884]), np.array([6.04401, 6.95661, 13.1128])
    zeta = kv / (2 * np.sqrt(kp))
    expected = 100 * np.exp(-math.pi * zeta / np.sqrt(1 - zeta**2))
    for name in ("CTC", "CTLC", "GTCTLC"):
        np.testing.assert_allclose(designs[name].overshoot_pct, expected, rtol=1e-9)
        np.testing.assert_allclose(designs[name].overshoot_pct, 6.44, atol=0.01)
    np.testing.assert_array_equal(designs["SMC"].overshoot_pct, 0.0)
    assert designs["FSMC"].overshoot_pct is None and designs["GTFSMC"].overshoot_pct is None
    for name in ("CTC", "SMC"):
        np.testing.assert_array_equal(designs[name].offset_rad, 0.0)
    for name in ("FSMC", "CTLC", "GTFSMC", "GTCTLC"):
        assert designs[name].offset_rad[1] == pytest.approx(0.0200, abs=5e-5)
        final = paper_suite.trace("step", name).e[-1]  # the run settles on it
        np.testing.assert_allclose(final, designs[name].offset_rad, atol=2e-6)
    for d in designs.values():
        np.testing.assert_array_equal(d.offset_target_rad, 0.02)
        assert d.softened == ()


def test_automatic_sliding_laws_are_designed_critically_damped(paper_suite):
    """With every gain left to the rules (R8 holds on the PUMA) FSMC's design is 0 %."""
    from gtctlc.study.designs import controller_designs
    from gtctlc.study.experiment import build_experiment

    data = load_config("paper").to_dict()
    data["controllers"] = {"order": ["CTC", "FSMC"], "gains": "auto"}
    exp = build_experiment(parse_config(data, source=load_config("paper").source))
    designs = controller_designs(exp)
    np.testing.assert_array_equal(designs["FSMC"].overshoot_pct, 0.0)
    np.testing.assert_allclose(designs["FSMC"].offset_rad, exp.auto_gains["FSMC"].offsets)
    np.testing.assert_allclose(designs["CTC"].overshoot_pct, 6.44, atol=1e-9)


# ---------------------------------------------------------------- real bad runs
def test_the_issues_so101_cases_are_flagged():
    """README's minimal config on the SO-101 (issue 23): SMC's undisturbed step overshoots
    by > 300 % on the gripper (M⁻¹ couples its S to the arm's: 0 % in the decoupled
    design), flagged overshoot; under the noise CTC ends far off (e_ss, the mean e over
    the last 5 %, by hand, > 0.02 + 0.01 rad), flagged offset, its undisturbed step ok;
    the fuzzy laws are softened at a cost. A suite of the disturbance alone judges CTC
    the same, against the step it runs as the twin."""
    from gtctlc.study.suite import run_suite

    cfg = parse_config({"robot": {"example_robot_data": "so101"},
                        "reference": {"amplitude": 0.5}, "simulation": {"duration": 10.0},
                        "controllers": {"order": ["CTC", "SMC", "FSMC"]}})
    result = run_suite(cfg, scenarios=["step", "disturbance"], workers=1)
    status = {(r["scenario"], r["controller"]): r["flags"] for r in result.records}
    smc = result.trace("step", "SMC")
    gripper = smc.joint_names.index("gripper")
    y = smc.q[:, gripper]
    y_f = float(np.mean(y[-500:]))
    assert 100 * (np.max(y) - y_f) / (y_f - y[0]) > 300  # the step is +0.5 rad
    assert status[("step", "SMC")] == ["overshoot"]
    assert status[("step", "CTC")] == []
    dist = result.trace("disturbance", "CTC")
    e_ss = np.abs(np.mean(dist.e[-500:], axis=0))
    assert np.max(e_ss) > 0.03
    assert status[("disturbance", "CTC")] == ["offset"]
    assert "softened" in status[("step", "FSMC")]
    # without the step in the suite, its twin (run for the pairs) is the offset's rest
    alone = run_suite(cfg, scenarios=["disturbance"], controllers=["CTC"], workers=1)
    assert alone.records == [r for r in result.records
                             if (r["scenario"], r["controller"]) == ("disturbance", "CTC")]


# ---------------------------------------------------------------- integral action (ki)
@pytest.mark.parametrize("name", ["FSMC", "CTLC", "GTFSMC", "GTCTLC"])
def test_a_law_with_ki_is_designed_without_an_offset(paper_suite, name):
    """controllers/integral: with ki > 0 on a joint whose memoryless rest point lies in
    ki_band, ż = e acts at rest and drives e to 0: the predicted offset is 0 there (the
    paper's laws: +0.0200 rad on joint 2). A joint without ki, or whose rest point lies
    outside the band (z held there), keeps the memoryless offset."""
    from gtctlc.analysis.static_offset import static_offset
    from gtctlc.gains.design import controller_design

    exp = paper_suite.experiment
    ctrl = exp.controller(name)
    goal = exp.reference.final
    inertia = np.diag(exp.robot.mass_matrix(exp.home))

    def offset(**given):
        law = ctrl.rebuild({**ctrl.gains(), **given})
        return controller_design(name, law, exp.auto_gains.get(name), exp.config.auto_gains,
                                 exp.tau_fuzzy, exp.home, goal, exp.robot.gravity,
                                 inertia).offset_rad

    memoryless = static_offset(ctrl, goal, exp.robot.gravity)  # the solver, independent
    assert memoryless[1] == pytest.approx(0.0200, abs=2e-4)
    np.testing.assert_allclose(offset(), memoryless, atol=1e-9)
    np.testing.assert_allclose(offset(ki=0.0), memoryless, atol=1e-9)  # ki = 0: no integral
    ki = [1.0, 2.0, 3.0]
    np.testing.assert_array_equal(offset(ki=ki), 0.0)  # no band: every joint
    np.testing.assert_array_equal(offset(ki=ki, ki_band=0.1), 0.0)  # 0.02 within 0.1 rad
    np.testing.assert_allclose(offset(ki=[0.0, 2.0, 0.0]), [memoryless[0], 0.0, memoryless[2]],
                               atol=1e-9)
    held = offset(ki=ki, ki_band=0.01)  # joint 2's 0.02 rad lies outside: z is held there
    assert held[1] == pytest.approx(memoryless[1], abs=1e-9)
    assert np.all(held[np.abs(memoryless) <= 0.01] == 0.0)


def test_the_ki_prediction_holds_in_the_simulated_step(paper_suite):
    """The prediction against the run: FSMC with ki (band 0.1 rad) ends the 10 s step at
    |e_ss| ≤ 1e-4 rad, and with a band of 0.01 rad (under its 0.02 rad rest point on
    joint 2, where the integral never acts) joint 2 ends at the memoryless 0.0200 rad."""
    from gtctlc.sim import SimulationSettings, simulate

    exp = paper_suite.experiment
    ctrl = exp.controller("FSMC")
    ki = [1.0, 8.0, 3.0]  # [1/s²], the integral pole near −k_i/λ ≈ 0.2-1.5 /s
    for band, want in ((0.1, 0.0), (0.01, 0.0200)):
        law = ctrl.rebuild({**ctrl.gains(), "ki": ki, "ki_band": band})
        tr = simulate(exp.robot, law, exp.reference, SimulationSettings())
        assert tr.e[-1, 1] == pytest.approx(want, abs=3e-4), band
