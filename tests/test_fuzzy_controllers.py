"""FSMC, CTLC, GTFSMC, GTCTLC: model-free at run time, α ≡ 1 reduces to the base law."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gtctlc.analysis.metrics import trace_metrics
from gtctlc.controllers import CTC, CTLC, FSMC, GTCTLC, GTFSMC, SMC
from gtctlc.errors import GainError
from gtctlc.fuzzy import default_alpha_supervisor, paper_tau_fuzzy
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


# ------------------------------------------------ defaults, labels, messages, rebuild
def test_the_documented_default_gains():
    """FSMC: λ = 10 1/s, K = 50 N·m, φ = 0.5 rad/s, unit scales. CTLC: CTC's ω = 10 rad/s,
    ζ = 0.6575 (K_p = ω², K_v = 2ζω), a fuzzy universe of ±50 N·m, unit output scale.
    GTFSMC's α input scale: λ·1 rad = 10 rad/s; GTCTLC's: CTLC's input scale, 50 N·m."""
    fsmc = dict(lam=[10.0] * 3, k=[50.0] * 3, phi=[0.5] * 3, input_scale=[1.0] * 3,
                output_scale=[1.0] * 3)
    assert FSMC(3).gains() == fsmc
    assert GTFSMC(3).gains() == {**fsmc, "alpha_input_scale": [10.0] * 3}
    omega, zeta = 10.0, 0.6575
    ctlc = CTLC(3, [1.0, 2.0, 3.0]).gains()
    assert ctlc.pop("m_hat") == np.diag([1.0, 2.0, 3.0]).tolist()
    assert ctlc.pop("kp") == pytest.approx([omega**2] * 3, rel=1e-15)
    assert ctlc.pop("kv") == pytest.approx([2 * zeta * omega] * 3, rel=1e-15)
    assert ctlc == {"input_scale": [50.0] * 3, "output_scale": [1.0] * 3}
    gt = GTCTLC(3, [1.0, 2.0, 3.0]).gains()
    assert gt["alpha_input_scale"] == [50.0] * 3 and gt["alpha_scales"] == ["kp", "kv"]


def test_the_default_labels_are_the_family_names():
    m_hat = [1.0, 2.0, 3.0]
    assert [c.name for c in (FSMC(3), CTLC(3, m_hat), GTFSMC(3), GTCTLC(3, m_hat))] == [
        "FSMC", "CTLC", "GTFSMC", "GTCTLC"]
    assert [c.name for c in (FSMC(3, name="a"), CTLC(3, m_hat, name="b"),
                             GTFSMC(3, name="c"), GTCTLC(3, m_hat, name="d"))] == list("abcd")


@pytest.mark.parametrize("build, match", [
    (lambda: FSMC(3, k=[1.0, 2.0], name="F"),
     r"^F k \[N·m\] has 2 values; expected a scalar or 3 values"),
    (lambda: FSMC(3, phi=[1.0, 2.0], name="F"), r"^F phi \[rad/s\] has 2 values"),
    (lambda: FSMC(3, phi=-0.5, name="F"),
     r"^F phi \[rad/s\] = \[-0.5, -0.5, -0.5\] must be finite and ≥ 0"),
    (lambda: FSMC(3, k=0.0, name="F"), r"^F k \[N·m\] = \[0.0, 0.0, 0.0\] must be finite"),
    (lambda: GTFSMC(3, lam=[1.0, 2.0], name="G"), r"^G lam \[1/s\] has 2 values"),
    (lambda: GTFSMC(3, alpha_input_scale=[1.0, 2.0], name="G"),
     r"^G alpha input_scale has 2 values"),
    (lambda: CTLC(3, [1.0] * 3, kp=[1.0, 2.0], name="C"), r"^C kp \[1/s²\] has 2 values"),
    (lambda: CTLC(3, [1.0] * 3, kp=-1.0, name="C"), r"^C kp \[1/s²\] = \[-1.0, -1.0, -1.0\]"),
    (lambda: CTLC(3, [1.0] * 3, kv=[1.0, 2.0], name="C"), r"^C kv \[1/s\] has 2 values"),
    (lambda: CTLC(3, [1.0] * 3, kv=0.0, name="C"), r"^C kv \[1/s\] = \[0.0, 0.0, 0.0\]"),
    (lambda: CTLC(3, [1.0] * 3, input_scale=[1.0, 2.0], name="C"),
     r"^C input_scale has 2 values"),
    (lambda: CTLC(3, [1.0] * 3, output_scale=-1.0, name="C"), r"^C output_scale = \[-1.0"),
    (lambda: CTLC(3, np.array([np.eye(3), -np.eye(3)]), name="C"),
     r"^C m_hat = .* must be positive definite"),
    (lambda: GTCTLC(3, [1.0] * 3, kp=[1.0, 2.0], name="H"), r"^H kp \[1/s²\] has 2 values"),
    (lambda: GTCTLC(3, [1.0] * 3, input_scale=0.0, name="H"), r"^H input_scale = \[0.0"),
    (lambda: GTCTLC(3, [1.0] * 3, alpha_input_scale=[1.0, 2.0], name="H"),
     r"^H alpha input_scale has 2 values"),
    (lambda: GTCTLC(3, [1.0] * 3, alpha_input_scale=-2.0, name="H"),
     r"^H alpha input_scale = \[-2.0, -2.0, -2.0\]"),
])
def test_a_bad_gain_names_the_controller_and_the_gain(build, match):
    with pytest.raises(GainError, match=match):
        build()


def test_fsmc_with_phi_zero_switches_by_sign(rng):
    """φ = 0 is allowed and selects sgn: τ = F(S/s) + K·sign(S)."""
    F = paper_tau_fuzzy()
    law = FSMC(3, F, lam=4.0, k=[20.0, 30.0, 40.0], phi=0.0, input_scale=2.0)
    for _ in range(5):
        q, v = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        ref = RefSample(rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), np.zeros(3))
        S = (ref.v - v) + 4.0 * (ref.q - q)
        np.testing.assert_allclose(law.torque(0.0, q, v, ref),
                                   F(S / 2.0) + np.array([20.0, 30.0, 40.0]) * np.sign(S),
                                   atol=1e-12)


def _built(puma, m_hat, F, A, cls, gains):
    """cls with these gains, the label "mine" and the given fuzzy systems."""
    if cls in (CTC, SMC):
        return cls(puma, name="mine", **gains)
    if cls is FSMC:
        return FSMC(3, F, name="mine", **gains)
    if cls is GTFSMC:
        return GTFSMC(3, F, A, name="mine", **gains)
    if cls is CTLC:
        return CTLC(3, tau_fuzzy=F, name="mine", **{"m_hat": m_hat, **gains})
    return GTCTLC(3, tau_fuzzy=F, alpha=A, name="mine", **{"m_hat": m_hat, **gains})


def test_rebuild_is_the_controller_built_directly_with_those_gains(puma, rng):
    """rebuild(g) of each family with a label of its own: the same label, fuzzy systems,
    gains and torques as the constructor called with g."""
    F, A = paper_tau_fuzzy(), lambda x: 0.5 + 0.4 * np.cos(np.clip(x, -1, 1))
    m_hat = puma.mass_matrix(PUMA_HOME)
    for c in _six(puma, m_hat):
        base = _built(puma, m_hat, F, A, type(c), {
            k: v for k, v in c.gains().items() if k != "m_hat"})
        other = {k: v if k in ("m_hat", "alpha_scales")
                 else (np.asarray(v) * rng.uniform(0.8, 1.25, 3)).tolist()
                 for k, v in base.gains().items()}
        other["m_hat"] = (1.1 * m_hat).tolist() if "m_hat" in other else None
        other = {k: v for k, v in other.items() if v is not None}
        rebuilt, direct = base.rebuild(other), _built(puma, m_hat, F, A, type(c), other)
        assert type(rebuilt) is type(c) and rebuilt.name == "mine", c.name
        assert rebuilt.gains() == direct.gains() == {
            k: np.asarray(v).tolist() if k != "alpha_scales" else v
            for k, v in other.items()}, c.name
        assert all(a is b for a, b in zip(rebuilt.shared(), direct.shared(), strict=True))
        q, v = PUMA_HOME + rng.normal(0, 0.4, 3), rng.normal(0, 2.0, 3)
        ref = RefSample(PUMA_HOME + rng.normal(0, 0.5, 3), rng.normal(0, 1, 3),
                        rng.normal(0, 1, 3))
        np.testing.assert_array_equal(rebuilt.torque(0.0, q, v, ref),
                                      direct.torque(0.0, q, v, ref), err_msg=c.name)


# ------------------------------------------------ M̂ and the product M̂x
def test_an_inertia_estimate_is_read_only_whatever_its_form():
    from gtctlc.controllers.ctlc import inertia_estimate

    full = np.array([[2.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 0.3]])
    for m_hat in (full, full.tolist(), [1.0, 2.0, 3.0], np.array([1.0, 2.0, 3.0])):
        arr = inertia_estimate(m_hat, 3)
        assert arr.shape == (3, 3) and not arr.flags.writeable
    src = full.copy()
    inertia_estimate(src, 3)
    assert src.flags.writeable  # the caller's array is left alone


def test_a_singular_inertia_estimate_is_not_positive_definite():
    from gtctlc.controllers.ctlc import inertia_estimate

    with pytest.raises(GainError, match=r"^M = \[\[1.0, 0.0, 0.0\], \[0.0, 0.0, 0.0\], "
                                        r"\[0.0, 0.0, 2.0\]\] must be positive definite"):
        inertia_estimate(np.diag([1.0, 0.0, 2.0]), 3, "M")


def test_a_bad_member_of_a_batch_of_inertia_estimates_is_named_by_the_callers_label():
    from gtctlc.controllers.ctlc import inertia_estimate

    with pytest.raises(GainError, match=r"^GT m_hat = \[\[-1.0, -0.0, -0.0\]"):
        inertia_estimate(np.array([np.eye(3), -np.eye(3)]), 3, "GT m_hat")


def _product_by_hand(m_hat, x):
    """Σ_j M̂_ij x_j, skipping the zero entries of M̂ (what an element-wise product of a
    diagonal M̂ gives, inf and NaN included)."""
    m_hat, x = np.asarray(m_hat), np.asarray(x)
    out = np.zeros(np.broadcast_shapes(m_hat.shape[:-1], x.shape))
    for idx in np.ndindex(out.shape):
        *b, i = idx
        mb = m_hat[tuple(b)] if m_hat.ndim == 3 else m_hat
        xb = x[tuple(b)] if x.ndim == 2 else x
        out[idx] = sum(mb[i, j] * xb[j] for j in range(mb.shape[1]) if mb[i, j] != 0)
    return out


@pytest.mark.parametrize("B", [None, 2, 3, 4])
def test_a_diagonal_inertia_estimate_multiplies_joint_by_joint(rng, B):
    """A diagonal M̂ (one, or one per member) is an element-wise product: an inf or NaN on
    one joint stays on that joint (a matrix product would spread 0·inf = NaN)."""
    from gtctlc.controllers.ctlc import InertiaProduct

    shape = (3,) if B is None else (B, 3)
    d = rng.uniform(0.5, 4.0, shape)
    m_hat = d[..., :, None] * np.eye(3)
    x = rng.normal(0.0, 3.0, shape)
    x[..., 0] = np.inf
    x[..., 2] = np.nan
    got = InertiaProduct(m_hat)(x)
    np.testing.assert_array_equal(got, d * x)
    np.testing.assert_array_equal(got, _product_by_hand(m_hat, x))
    assert np.all(np.isfinite(got[..., 1]))


@pytest.mark.parametrize("B", [None, 3, 5])
def test_a_full_inertia_estimate_is_the_matrix_product(rng, B):
    from gtctlc.controllers.ctlc import InertiaProduct

    shape = (3,) if B is None else (B, 3)
    a = rng.normal(0.0, 1.0, (*shape, 3))
    m_hat = a @ np.swapaxes(a, -1, -2) + np.eye(3)  # SPD, not diagonal
    x = rng.normal(0.0, 3.0, shape)
    np.testing.assert_allclose(InertiaProduct(m_hat)(x), _product_by_hand(m_hat, x),
                               rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("rows", [False, True], ids=["(n,) scales", "(1, n) scales"])
def test_a_scaled_fuzzy_on_one_runs_joints_gives_the_array_paths_bits(rng, rows):
    """A few inputs go through Python floats: bit for bit the array path's products and
    system (here forced by a system without evaluate_floats), NaN, ±inf and inputs past
    the universe included; larger inputs and other shapes take the array path."""
    from gtctlc.controllers.fuzzy_common import ScaledFuzzy

    F = paper_tau_fuzzy()
    seen = []

    def array_only(x):
        seen.append(np.shape(x))
        return F(x)

    scales = {k: rng.uniform(0.3, 3.0, (1, 3) if rows else 3) for k in ("input_scale",
                                                                        "output_scale")}
    fast, reference = ScaledFuzzy(F, 3, **scales), ScaledFuzzy(array_only, 3, **scales)
    inputs = [*rng.normal(0.0, 3.0, (200, 1, 3)), rng.normal(0.0, 3.0, (1, 3)) * 1e3,
              np.array([[np.nan, np.inf, -np.inf]]), np.array([[-0.0, 1e-300, 5.0]])]
    if not rows:
        inputs.append(rng.normal(0.0, 3.0, 3))
    for x in inputs:
        got = fast(x)
        assert got.shape == x.shape and got.dtype == np.float64
        np.testing.assert_array_equal(got, reference(x))
        assert np.array_equal(np.signbit(got), np.signbit(reference(x)))
    assert set(seen) == {x.shape for x in inputs}  # the reference ran on arrays
    many = rng.normal(0.0, 3.0, (50, 3))  # a batch: the array path
    np.testing.assert_array_equal(fast(many), reference(many))
    unit = ScaledFuzzy(F, 3)  # no scaling at all, on floats too
    np.testing.assert_array_equal(unit(inputs[0]), F(inputs[0]))


def test_scaled_fuzzy_defaults_are_unit_scales():
    from gtctlc.controllers.fuzzy_common import ScaledFuzzy

    F = paper_tau_fuzzy()
    x = np.linspace(-2.0, 2.0, 41)
    unit = ScaledFuzzy(F, 3)
    assert unit.input_scale.tolist() == [1.0] * 3 and unit.output_scale.tolist() == [1.0] * 3
    np.testing.assert_array_equal(unit(x[:, None] * np.ones(3)), F(x[:, None] * np.ones(3)))
    with pytest.raises(GainError, match=r"^fuzzy input_scale = \[0.0, 0.0, 0.0\]"):
        ScaledFuzzy(F, 3, input_scale=0.0)


@pytest.mark.parametrize("input_scale, output_scale", [
    (0.5, 1.0), (1.0, 2.0), (0.5, 2.0), (2.0, 0.5), ([0.5, 0.5, 1.0], [2.0, 2.0, 1.0])])
def test_scaled_fuzzy_with_equal_scales_on_every_joint(rng, input_scale, output_scale):
    """output_scale · F(x / input_scale) when every joint has the same scale (not 1)."""
    from gtctlc.controllers.fuzzy_common import ScaledFuzzy

    F = paper_tau_fuzzy()
    x = rng.normal(0.0, 0.6, (30, 3))
    np.testing.assert_allclose(
        ScaledFuzzy(F, 3, input_scale, output_scale)(x),
        np.asarray(output_scale) * F(x / np.asarray(input_scale)), rtol=1e-15, atol=1e-13)


#: The laws with a float path, GTCTLC with each choice of alpha_scales (_members_of).
FLOAT_FAMILIES = ["FSMC", "CTLC", "GTFSMC", "GTCTLC:kp+kv", "GTCTLC:kp", "GTCTLC:kv"]


def _members_of(family: str, count: int, rng) -> list:
    """``count`` controllers of one family sharing their fuzzy systems, other gains each."""
    tau, alpha = paper_tau_fuzzy(), default_alpha_supervisor()
    m_hat = [3.7, 4.2, 0.69]
    out = []
    for _ in range(count):
        g = {k: rng.uniform(0.5, 2.0, 3) * v for k, v in (("input_scale", 1.0),
                                                          ("output_scale", 1.0))}
        if family in ("FSMC", "GTFSMC"):
            g |= {"lam": rng.uniform(2.0, 20.0, 3), "k": rng.uniform(5.0, 60.0, 3),
                  "phi": rng.uniform(0.1, 1.0, 3)}
        else:
            g |= {"kp": rng.uniform(20.0, 200.0, 3), "kv": rng.uniform(5.0, 30.0, 3),
                  "input_scale": rng.uniform(5.0, 60.0, 3)}
        if family == "FSMC":
            out.append(FSMC(3, tau, **g))
        elif family == "GTFSMC":
            out.append(GTFSMC(3, tau, alpha, alpha_input_scale=rng.uniform(2.0, 20.0, 3), **g))
        elif family == "CTLC":
            out.append(CTLC(3, m_hat, tau, **g))
        else:
            out.append(GTCTLC(3, m_hat, tau, alpha, alpha_input_scale=rng.uniform(20.0, 400.0, 3),
                              alpha_scales=family.split(":")[1].split("+"), **g))
    return out


def _extreme_states(rng, B: int, cases: int = 120) -> list[tuple]:
    """(q, v, ref) samples, (B, 3) each: ordinary, saturating the fuzzy inputs and the
    boundary layer, and with NaN, ±inf and −0.0 among them."""
    samples = []
    for i in range(cases):
        scale = (0.05, 0.5, 5.0, 500.0)[i % 4]
        q, v = rng.normal(0.0, scale, (B, 3)), rng.normal(0.0, scale, (B, 3))
        ref = RefSample(*(rng.normal(0.0, scale, (B, 3)) for _ in range(3)))
        if i % 10 == 9:
            q.flat[rng.integers(q.size)] = (np.nan, np.inf, -np.inf, -0.0)[(i // 10) % 4]
            ref.v.flat[rng.integers(q.size)] = -0.0
        samples.append((q, v, ref))
    return samples


@pytest.mark.parametrize("family", FLOAT_FAMILIES)
@pytest.mark.parametrize("B", [1, 2, 3, 4])
def test_a_few_members_law_on_floats_gives_the_array_paths_bits(rng, family, B):
    """The float path of a law of a few members (gains per member, stacked) against the
    same members' rows of a batch of 12 copies each (the array path, NumPy's vectorised
    centroid): equal, NaN and the sign of zero included; which calls take it."""
    from gtctlc.controllers.base import Controller

    members = _members_of(family, B, rng)
    small = Controller.stack(members)
    large = Controller.stack(members * 12)  # 36 members: arrays throughout
    floats_up_to = type(small).floats_up_to
    for q, v, ref in _extreme_states(rng, B):
        assert small.on_floats(q, ref) == (3 * B <= floats_up_to)
        tile = RefSample(*(np.tile(a, (12, 1)) for a in ref))
        assert not large.on_floats(np.tile(q, (12, 1)), tile)
        got = small.torque(0.0, q, v, ref)
        want = large.torque(0.0, np.tile(q, (12, 1)), np.tile(v, (12, 1)), tile)[:B]
        assert got.shape == (B, 3) and got.dtype == np.float64
        np.testing.assert_array_equal(got, want)
        assert np.array_equal(np.signbit(got), np.signbit(want))


def _with_ki(members: list, rng, limits) -> list:
    """The members with an integral: ki per joint (0 on joint 2 of the first), a band
    [rad] per member and joint, shared effort limits [N·m]."""
    out = []
    for b, m in enumerate(members):
        ki = rng.uniform(5.0, 50.0, 3) * (10.0 if isinstance(m, CTLC) else 1.0)
        out.append(m.rebuild({**m.gains(), "ki": ki * [1.0, 0.0 if b == 0 else 1.0, 1.0],
                              "ki_band": rng.uniform(0.05, 0.5, 3), "effort_limits": limits}))
    return out


def _run_states(rng, B: int, steps: int) -> list[tuple]:
    """(q, v, ref) of one run's calls, (B, 3) each: errors within and beyond a band of
    0.05-0.5 rad, torques within and beyond the limits, and in the last fifth NaN, ±inf
    and −0.0 among them (a NaN or an infinite error leaves z NaN on its joint)."""
    samples = []
    for i in range(steps):
        scale = (0.02, 0.2, 2.0)[i % 3]
        q, v = rng.normal(0.0, 0.5, (B, 3)), rng.normal(0.0, scale, (B, 3))
        ref = RefSample(q + rng.normal(0.0, scale, (B, 3)), rng.normal(0.0, scale, (B, 3)),
                        rng.normal(0.0, 10 * scale, (B, 3)))
        if i >= steps * 4 // 5 and i % 6 == 0:
            q.flat[rng.integers(q.size)] = (np.nan, np.inf, -np.inf, -0.0)[(i // 6) % 4]
            ref.v.flat[rng.integers(q.size)] = -0.0
        samples.append((q, v, ref))
    return samples


@pytest.mark.parametrize("family", FLOAT_FAMILIES)
@pytest.mark.parametrize("B", [1, 2, 3, 4])
@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")  # inf · 0 in the batch
def test_a_few_members_ki_law_on_floats_gives_the_array_paths_bits(rng, family, B):
    """With ki (S or L + k_i z, z held at saturation and beyond the band): a run of a law
    of a few members on floats against the same members' rows of a batch of 12 copies
    each on arrays, call by call: the torques and z equal, NaN and the sign of zero
    included, through every hold case (each seen alone). (Not a NaN's sign: where two
    NaNs meet, e and z in S + k_i z, the compiled code picks one: NumPy's loops the first
    operand, CPython's float sum here the second.)"""
    from gtctlc.controllers.base import Controller

    limits = [30.0, 60.0, 15.0]
    members = _with_ki(_members_of(family, B, rng), rng, limits)
    small = Controller.stack(members)
    large = Controller.stack(members * 12)  # 36 members: arrays throughout
    band = small.integral.band
    seen = {"band alone": 0, "saturation alone": 0, "integrated": 0, "at the edge": 0}
    for k, (q, v, ref) in enumerate(_run_states(rng, B, 300)):
        if k % 2 == 0:  # an error at the band's edge: |e| = band integrates
            b, j = rng.integers(B), rng.integers(3)
            q[b, j], ref.q[b, j] = 0.0, rng.choice([-1.0, 1.0]) * band[b, j]
        assert small.integrates and small.on_floats(q, ref) == (3 * B <= small.floats_up_to)
        tile = RefSample(*(np.tile(a, (12, 1)) for a in ref))
        assert not large.on_floats(np.tile(q, (12, 1)), tile)
        got = small.torque(k * 1e-3, q, v, ref)
        want = large.torque(k * 1e-3, np.tile(q, (12, 1)), np.tile(v, (12, 1)), tile)[:B]
        assert got.shape == (B, 3) and got.dtype == np.float64
        z, z_rows = small.integral.z, large.integral.z[:B]
        for mine, theirs in ((got, want), (z, z_rows)):
            np.testing.assert_array_equal(mine, theirs)  # NaN where NaN
            number = ~np.isnan(theirs)
            assert np.array_equal(np.signbit(mine[number]), np.signbit(theirs[number]))
        e = ref.q - q
        outside = np.abs(e) > band
        saturating = (np.abs(want) >= limits) & (e * want > 0)
        seen["band alone"] += int(np.sum(outside & ~saturating))
        seen["saturation alone"] += int(np.sum(saturating & ~outside))
        seen["integrated"] += int(np.sum(~outside & ~saturating & np.isfinite(e)))
        seen["at the edge"] += int(np.sum((np.abs(e) == band) & ~saturating))
    assert all(count > 10 for count in seen.values()), seen
    assert np.isnan(small.integral.z).any()  # the NaN / ±inf errors reached z


def test_the_float_path_is_left_to_the_arrays_where_it_does_not_apply(rng):
    """φ = 0 on a joint (sgn), a full M̂ (with ki too), a reference row shared by members
    (1, n) and a single joint vector: the array path, whose bits it keeps."""
    tau = paper_tau_fuzzy()
    q, v = rng.normal(0.0, 0.3, (1, 3)), rng.normal(0.0, 0.3, (1, 3))
    ref = RefSample(*(rng.normal(0.0, 0.3, (1, 3)) for _ in range(3)))
    full = np.array([[3.7, 0.2, 0.0], [0.2, 4.2, 0.1], [0.0, 0.1, 0.69]])
    for law in (FSMC(3, tau, phi=[0.5, 0.0, 0.5]), CTLC(3, full, tau),
                FSMC(3, tau, phi=[0.5, 0.0, 0.5], ki=5.0), CTLC(3, full, tau, ki=5.0)):
        law = type(law).stack([law])
        assert not law.on_floats(q, ref)
    for law in (FSMC(3, tau, ki=5.0), CTLC(3, [3.7, 4.2, 0.69], tau, ki=5.0)):
        assert type(law).stack([law]).on_floats(q, ref)  # ki: floats too
    law = type(FSMC(3, tau)).stack([FSMC(3, tau), FSMC(3, tau, lam=7.0)])
    two = np.vstack([q, q])
    assert law.on_floats(two, RefSample(*(np.vstack([a, a]) for a in ref)))
    assert not law.on_floats(two, ref)  # (1, n) rows for (2, n) members
    np.testing.assert_array_equal(law.torque(0.0, two, np.vstack([v, v]), ref),
                                  law.torque(0.0, two, np.vstack([v, v]),
                                             RefSample(*(np.vstack([a, a]) for a in ref))))
    one = FSMC(3, tau)  # (n,) gains, a joint vector: arrays, (n,) out
    assert one.torque(0.0, q[0], v[0], RefSample(*(a[0] for a in ref))).shape == (3,)
