"""FSMC, CTLC, GTFSMC, GTCTLC: model-free at run time, α ≡ 1 reduces to the base law."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gtctlc.controllers import CTC, CTLC, FSMC, GTCTLC, GTFSMC, SMC
from gtctlc.errors import GainError
from gtctlc.fuzzy import paper_tau_fuzzy
from gtctlc.output.metrics import trace_metrics
from gtctlc.robot import Robot
from gtctlc.sim import SimulationSettings, simulate
from gtctlc.sim.reference import RefSample, Step
from gtctlc.study.experiment import build_experiment

from conftest import PUMA_HOME

FSMC_GAINS = dict(lam=10.0, k=50.0, phi=0.5, input_scale=1.0)
CTLC_GAINS = dict(kp=100.0, kv=13.15, input_scale=50.0)
MODEL_CALLS = ("crba", "rnea", "rneaInParallel", "nonLinearEffects",
               "computeGeneralizedGravity", "computeCoriolisMatrix", "computeAllTerms")


def ones(x):
    return np.ones_like(np.asarray(x, dtype=float))


@pytest.fixture()
def trapped_model(monkeypatch):
    """Every model-dynamics call raises; only the plant's ABA (in the simulator) works."""

    def trap(*args, **kwargs):
        raise AssertionError("a controller called the robot's dynamics")

    for name in MODEL_CALLS:
        monkeypatch.setattr(pin, name, trap)
    for name in ("mass_matrix", "nonlinear_effects", "gravity", "inverse_dynamics"):
        monkeypatch.setattr(Robot, name, trap)


def test_fuzzy_controllers_never_touch_m_or_n(puma, trapped_model):
    m_hat = [3.7, 4.2, 0.69]
    controllers = [FSMC(3, **FSMC_GAINS), CTLC(3, m_hat, **CTLC_GAINS),
                   GTFSMC(3, alpha_input_scale=10.0, **FSMC_GAINS),
                   GTCTLC(3, m_hat, alpha_input_scale=370.0, **CTLC_GAINS)]
    ref = Step(PUMA_HOME, 1.0)
    for ctrl in controllers:
        tr = simulate(puma, ctrl, ref, SimulationSettings(duration=2.0))
        for rec in trace_metrics(tr):  # and they really bring the arm to the step
            assert abs(rec["steady_state_error_rad"]) < 0.05, (ctrl.name, rec)
    with pytest.raises(AssertionError, match="dynamics"):  # the trap is armed
        simulate(puma, CTC(puma), ref, SimulationSettings(duration=0.01))


def test_gtfsmc_with_alpha_one_equals_fsmc(puma):
    ref = Step(PUMA_HOME, 1.0)
    s = SimulationSettings(duration=1.0)
    a = simulate(puma, FSMC(3, **FSMC_GAINS), ref, s)
    b = simulate(puma, GTFSMC(3, alpha=ones, **FSMC_GAINS), ref, s)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.tau_cmd, b.tau_cmd)


def test_gtctlc_with_alpha_one_equals_ctlc(puma):
    ref = Step(PUMA_HOME, 1.0)
    s = SimulationSettings(duration=1.0)
    m_hat = np.diag(puma.mass_matrix(PUMA_HOME))
    a = simulate(puma, CTLC(3, m_hat, **CTLC_GAINS), ref, s)
    b = simulate(puma, GTCTLC(3, m_hat, alpha=ones, **CTLC_GAINS), ref, s)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.tau_cmd, b.tau_cmd)


@pytest.mark.parametrize("scales, kp_factor, kv_factor", [
    (["kp", "kv"], 0.6, 0.6), (["kp"], 0.6, 1.0), (["kv"], 1.0, 0.6)])
def test_gtctlc_with_a_constant_alpha_is_ctlc_with_scaled_gains(puma, scales, kp_factor,
                                                                 kv_factor):
    """α ≡ 0.6 multiplies exactly the gains alpha_scales names, inside L (eqs. 31-32)."""
    ref = Step(PUMA_HOME, 1.0)
    s = SimulationSettings(duration=0.5)
    m_hat = np.diag(puma.mass_matrix(PUMA_HOME))
    kp, kv = np.array([21.0, 28.0, 99.0]), np.array([6.0, 7.0, 13.0])
    base = dict(input_scale=[78.0, 6.7, 68.0], output_scale=[0.19, 0.79, 0.22])
    a = simulate(puma, CTLC(3, m_hat, kp=kp_factor * kp, kv=kv_factor * kv, **base), ref, s)
    b = simulate(puma, GTCTLC(3, m_hat, alpha=lambda x: 0.6 * ones(x), kp=kp, kv=kv,
                              alpha_scales=scales, **base), ref, s)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.tau_cmd, b.tau_cmd, rtol=0, atol=1e-9)


def test_alpha_matters_gtctlc_differs_from_ctlc_on_the_paper_step():
    """DESIGN: on the PUMA step GTCTLC and CTLC differ by more than 10 mrad (the old law,
    whose surface ė + (K_p/K_v)e ignored α, differed by about 5 mrad)."""
    exp = build_experiment("paper")
    s = SimulationSettings(duration=3.0)
    q = {n: simulate(exp.robot, exp.controller(n), exp.reference, s, q0=exp.home).q
         for n in ("CTLC", "GTCTLC")}
    gap = np.max(np.abs(q["GTCTLC"] - q["CTLC"]), axis=0)
    assert np.all(gap > 0.010), gap


def test_laws_match_the_design_table(rng):
    """Each torque equals its law in DESIGN.md ("Controllers"), evaluated by hand."""
    F = paper_tau_fuzzy()
    m_hat = np.array([[2.0, 0.1, 0.0], [0.1, 3.0, 0.2], [0.0, 0.2, 1.0]])
    alpha = lambda x: 0.5 + 0.4 * np.cos(np.clip(x, -1, 1))  # noqa: E731 a test supervisor
    for _ in range(20):
        q, v = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        ref = RefSample(rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3))
        e, de = ref.q - q, ref.v - v
        lam, k, phi, s_in = 4.0, 20.0, 0.7, 2.0
        S = de + lam * e
        expected = F(S / s_in) + k * np.clip(S / phi, -1, 1)
        got = FSMC(3, F, lam=lam, k=k, phi=phi, input_scale=s_in).torque(0, q, v, ref)
        np.testing.assert_allclose(got, expected, atol=1e-12)
        a = alpha(S / 3.0)
        S_t = de + a * lam * e
        expected = F(S_t / s_in) + k * np.clip(S_t / phi, -1, 1)
        got = GTFSMC(3, F, alpha, lam=lam, k=k, phi=phi, input_scale=s_in,
                     alpha_input_scale=3.0).torque(0, q, v, ref)
        np.testing.assert_allclose(got, expected, atol=1e-12)
        kp, kv = np.array([90.0, 60.0, 30.0]), np.array([12.0, 10.0, 8.0])
        l_in = np.array([40.0, 60.0, 20.0])  # [N·m]: CTLC's fuzzy input is a torque
        L = m_hat @ (ref.a + kv * de + kp * e)
        expected = 1.5 * F(L / l_in) + L
        got = CTLC(3, m_hat, F, kp=kp, kv=kv, input_scale=l_in,
                   output_scale=1.5).torque(0, q, v, ref)
        np.testing.assert_allclose(got, expected, atol=1e-12)
        a = alpha(L / 30.0)  # S₀ = L with the base gains
        for scales, fp, fv in ((["kp", "kv"], a, a), (["kp"], a, 1.0), (["kv"], 1.0, a)):
            L_t = m_hat @ (ref.a + fv * kv * de + fp * kp * e)
            expected = 1.5 * F(L_t / l_in) + L_t
            got = GTCTLC(3, m_hat, F, alpha, kp=kp, kv=kv, input_scale=l_in,
                         output_scale=1.5, alpha_input_scale=30.0,
                         alpha_scales=scales).torque(0, q, v, ref)
            np.testing.assert_allclose(got, expected, atol=1e-12, err_msg=str(scales))


def test_paper_config_fuzzy_controllers_reach_the_step():
    """The shipped defaults bring the PUMA to the step without divergence."""
    exp = build_experiment("paper")
    s = SimulationSettings(duration=3.0)
    for name in ("FSMC", "CTLC", "GTFSMC", "GTCTLC"):
        tr = simulate(exp.robot, exp.controller(name), exp.reference, s)
        for rec in trace_metrics(tr):
            assert abs(rec["steady_state_error_rad"]) < 0.05
            assert rec["overshoot_pct"] < 10


@pytest.mark.parametrize("build, match", [
    (lambda: FSMC(3, input_scale=[1.0, 2.0]),
     r"FSMC input_scale has 2 values; expected a scalar or 3 values"),
    (lambda: FSMC(3, output_scale=[1.0, 1.0, 1.0, 1.0]), r"output_scale has 4 values"),
    (lambda: GTFSMC(3, alpha_input_scale=[1.0, 0.0, 1.0]),
     r"GTFSMC alpha input_scale = \[1.0, 0.0, 1.0\] must be finite and > 0"),
    (lambda: CTLC(3, m_hat=[1.0, 2.0]), r"CTLC m_hat \[kg·m²\] has 2 values"),
    (lambda: CTLC(3, m_hat=[[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
     "symmetric"),
    (lambda: CTLC(3, m_hat=[1.0, -2.0, 1.0]), r"m_hat.*-2.0"),
    (lambda: FSMC(3, lam=-1.0), r"FSMC lam \[1/s\] = \[-1.0, -1.0, -1.0\]"),
    (lambda: GTCTLC(3, [1.0] * 3, alpha_scales=["kp", "kd"]),
     r"GTCTLC alpha_scales = \['kp', 'kd'\]: expected a non-empty list of distinct names "
     r"from \['kp', 'kv'\]"),
    (lambda: GTCTLC(3, [1.0] * 3, alpha_scales=[]), r"alpha_scales = \[\]"),
    (lambda: GTCTLC(3, [1.0] * 3, alpha_scales=["kp", "kp"]), r"distinct"),
    (lambda: GTCTLC(3, [1.0] * 3, alpha_scales="kp"), r"alpha_scales = 'kp'"),
])
def test_bad_fuzzy_controller_gains(build, match):
    with pytest.raises(GainError, match=match):
        build()


def test_scaled_fuzzy_and_saturation_are_the_formulas(rng):
    """ScaledFuzzy = output_scale · F(x / input_scale) and sat = clip(S/φ, −1, 1), on a
    joint vector and on (B, n) rows alike, NaN and ±inf included."""
    from gtctlc.controllers.fuzzy_common import ScaledFuzzy
    from gtctlc.controllers.smc import Saturation

    F = paper_tau_fuzzy()
    scaled = ScaledFuzzy(F, 3, input_scale=[0.5, 1.0, 2.0], output_scale=[1.0, 1.5, 0.3])
    sat = Saturation(np.array([0.5, 1.0, 2.0]))
    for S in (rng.normal(0, 2.0, 3), rng.normal(0, 2.0, (40, 3))):
        np.testing.assert_array_equal(scaled(S), scaled.output_scale * F(S / [0.5, 1.0, 2.0]))
        np.testing.assert_array_equal(sat(S), np.clip(S / [0.5, 1.0, 2.0], -1.0, 1.0))
    special = np.array([np.nan, np.inf, -np.inf])
    np.testing.assert_array_equal(sat(special), [np.nan, 1.0, -1.0])
    assert np.isnan(scaled(special)[0])
    mixed = Saturation(np.array([0.0, 2.0, 0.0]))  # φ = 0 selects sgn on those joints
    np.testing.assert_array_equal(mixed(np.array([[-3.0, 1.0, 0.0]])), [[-1.0, 0.5, 0.0]])


def _six(puma, m_hat):
    return [CTC(puma), SMC(puma, lam=10.0, k=30.0, phi=1.0), FSMC(3, **FSMC_GAINS),
            CTLC(3, m_hat, **CTLC_GAINS), GTFSMC(3, alpha_input_scale=10.0, **FSMC_GAINS),
            GTCTLC(3, m_hat, alpha_input_scale=7.6, **CTLC_GAINS)]


def test_a_stacked_controller_computes_each_member_as_its_own(puma, rng):
    """Controller.stack: row b of the batch's torque is member b's torque alone, bit for
    bit, with gains (and a full M̂) differing per member."""
    m_full = puma.mass_matrix(PUMA_HOME)
    for base in _six(puma, m_full):
        scaled = [k for k in base.gains() if k not in ("m_hat", "alpha_scales")]
        members = [base.with_gains(**{k: np.asarray(base.gains()[k]) * rng.uniform(0.8, 1.25, 3)
                                      for k in scaled}) for _ in range(6)]
        batch = type(base).stack(members)
        assert type(batch) is type(base)
        assert all(np.shape(batch.gains()[k])[0] == 6 for k in scaled)
        q = PUMA_HOME + rng.normal(0, 0.4, (6, 3))
        v = rng.normal(0, 2.0, (6, 3))
        ref = RefSample(*(rng.normal(0, 1.0, (1, 3)) + [PUMA_HOME, 0, 0][i] for i in range(3)))
        tau = batch.torque(0.0, q, v, ref)
        one = RefSample(ref.q[0], ref.v[0], ref.a[0])
        for b, m in enumerate(members):
            np.testing.assert_array_equal(tau[b], m.torque(0.0, q[b], v[b], one),
                                          err_msg=base.name)
