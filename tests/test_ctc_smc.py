"""CTC and SMC on the exact model: linear error dynamics, overshoot, chattering."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from gtctlc.analysis.metrics import trace_metrics
from gtctlc.controllers import CTC, SMC, Controller
from gtctlc.controllers.ctc import (
    DEFAULT_KP,
    DEFAULT_KV,
    ctc_damping_for_overshoot,
    damping_for_overshoot,
    overshoot_for_damping,
)
from gtctlc.controllers.smc import Saturation, saturation
from gtctlc.errors import ArgumentError, GainError
from gtctlc.sim import SimulationSettings, simulate
from gtctlc.sim.reference import RefSample, Sine, Step

from conftest import PUMA_HOME, random_states


def second_order_step_error(t, kp, kv):
    """e(t) of ë + kv ė + kp e = 0 with e(0) = 1, ė(0) = 0 (underdamped closed form)."""
    wn = math.sqrt(kp)
    zeta = kv / (2 * wn)
    wd = wn * math.sqrt(1 - zeta**2)
    return np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))


def test_ctc_torque_is_m_times_a_plus_n(puma, rng):
    """The one-RNEA evaluation equals M(q)(q̈_d + K_v ė + K_p e) + N(q, q̇) from CRBA/NLE."""
    ctc = CTC(puma, kp=[100, 80, 60], kv=[13, 12, 11])
    for _ in range(10):
        q, v = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        ref = RefSample(rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3))
        a = ref.a + ctc.kv * (ref.v - v) + ctc.kp * (ref.q - q)
        expected = puma.mass_matrix(q) @ a + puma.nonlinear_effects(q, v)
        np.testing.assert_allclose(ctc.torque(0.0, q, v, ref), expected, atol=1e-9)


def test_ctc_reproduces_linear_error_dynamics(puma):
    """Exact model, no saturation: each joint follows the analytic second-order response.

    The analytic response is continuous-time; the zero-order hold adds an O(control_dt)
    lag (2.7e-3 rad at 1 ms), so the comparison runs the controller at 0.1 ms.
    """
    kp, kv = 100.0, 13.15
    ref = Step(PUMA_HOME, 1.0)
    s = SimulationSettings(duration=2.0, control_dt=1e-4, saturate=False)
    tr = simulate(puma, CTC(puma, kp, kv), ref, s)
    e_expected = second_order_step_error(tr.t, kp, kv)
    for j in range(3):
        np.testing.assert_allclose(tr.e[:, j], e_expected, atol=1e-3, rtol=0)
    zeta = kv / (2 * math.sqrt(kp))
    os_expected = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    for rec in trace_metrics(tr):
        assert rec["overshoot_pct"] == pytest.approx(os_expected, abs=0.1)


def test_ctc_tracks_a_sine_on_the_exact_model(puma):
    ref = Sine(PUMA_HOME + 0.3, amplitude=0.2, frequency=0.5)
    tr = simulate(puma, CTC(puma), ref, SimulationSettings(duration=3.0, saturate=False),
                  q0=ref.start)
    assert np.max(np.abs(tr.e[1000:])) < 2e-3


def test_damping_for_overshoot_inverts_the_formula():
    for kp, os_pct in ((100.0, 6.44), (30.0, 1.32), (2.5, 20.0)):
        kv = ctc_damping_for_overshoot(kp, os_pct)
        zeta = kv / (2 * math.sqrt(kp))
        assert 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)) == pytest.approx(
            os_pct, rel=1e-12)


def test_the_default_ctc_gains_are_the_papers_6_44_percent(puma):
    """K_p = 100, K_v = 13.15 (module docstring): ζ = 0.6575, 6.44 % overshoot."""
    assert DEFAULT_KV == pytest.approx(ctc_damping_for_overshoot(DEFAULT_KP, 6.44), abs=5e-3)
    assert CTC(puma).gains() == {"kp": [100.0] * 3, "kv": [13.15] * 3}


def test_smc_tracks_the_step(puma):
    ref = Step(PUMA_HOME, 1.0)
    tr = simulate(puma, SMC(puma), ref, SimulationSettings(duration=4.0))
    for rec in trace_metrics(tr):
        assert abs(rec["steady_state_error_rad"]) < 1e-3
        assert rec["settling_time_s"] < 3.0


def test_smc_sgn_chatters_more_than_sat(puma):
    ref = Step(PUMA_HOME, 1.0)
    s = SimulationSettings(duration=2.0)
    sat = trace_metrics(simulate(puma, SMC(puma, phi=1.0), ref, s))
    sgn = trace_metrics(simulate(puma, SMC(puma, phi=0.0, name="SMC-sgn"), ref, s))
    for a, b in zip(sat, sgn, strict=True):
        assert b["chattering"] > 10 * a["chattering"]


@pytest.mark.parametrize("kwargs, match", [
    (dict(kp=0.0), r"kp \[1/s²\] = \[0.0, 0.0, 0.0\] must be finite and > 0"),
    (dict(kp=-5.0), r"kp.*-5.0"),
    (dict(kv=[1.0, 2.0]), r"kv.*has 2 values; expected a scalar or 3 values"),
    (dict(kv=float("nan")), r"kv.*nan"),
])
def test_bad_ctc_gains(puma, kwargs, match):
    with pytest.raises(GainError, match=match):
        CTC(puma, **kwargs)


def test_smc_rejects_negative_phi_but_accepts_zero(puma):
    SMC(puma, phi=0.0)
    with pytest.raises(GainError, match=r"phi.*≥ 0"):
        SMC(puma, phi=-0.1)


# ---------------------------------------------------------------------- SMC's law
def _sat_by_hand(S, phi):
    """sat(S/φ) by np.clip where φ > 0 and np.sign where φ = 0, element by element."""
    S, phi = np.broadcast_arrays(np.asarray(S, float), np.asarray(phi, float))
    out = np.empty(S.shape)
    for idx in np.ndindex(S.shape):
        out[idx] = np.sign(S[idx]) if phi[idx] == 0 else np.clip(S[idx] / phi[idx], -1, 1)
    return out


def _smc_by_hand(robot, lam, k, phi, q, v, ref):
    """M(q)(q̈_d + λė) + N(q, q̇) + K·sat(S/φ) with M from CRBA and N from NLE."""
    de = ref.v - v
    S = de + lam * (ref.q - q)
    a = ref.a + lam * de
    return (robot.mass_matrix(q) @ a + robot.nonlinear_effects(q, v)
            + k * _sat_by_hand(S, phi))


PHIS = {"phi > 0": [0.4, 1.0, 2.5], "phi = 0 (sgn)": [0.0, 0.0, 0.0],
        "mixed": [0.0, 0.7, 0.0]}


@pytest.mark.parametrize("phi", PHIS.values(), ids=PHIS.keys())
def test_smc_torque_is_the_law_from_crba_and_nle(puma, rng, phi):
    """Single runs: τ at random states (inside and outside the boundary layer) equals
    eq. 8 with M(q) from CRBA and N(q, q̇) from NLE, not the one-RNEA evaluation."""
    lam, k = np.array([8.0, 12.0, 20.0]), np.array([30.0, 45.0, 15.0])
    smc = SMC(puma, lam=lam, k=k, phi=phi)
    for q, v, a in random_states(puma, rng, 12):
        ref = RefSample(q + rng.normal(0, 0.3, 3), v + rng.normal(0, 1.0, 3), a)
        expected = _smc_by_hand(puma, lam, k, np.asarray(phi), q, v, ref)
        np.testing.assert_allclose(smc.torque(0.0, q, v, ref), expected, rtol=1e-12,
                                   atol=1e-9)


@pytest.mark.parametrize("phi", PHIS.values(), ids=PHIS.keys())
def test_smc_on_a_batch_is_each_members_law(puma, rng, phi):
    """A stacked SMC (per-member gains in rows) on (B, n) states and a per-member or a
    shared reference row gives each member's eq. 8 by hand."""
    B = 7
    lam = rng.uniform(5.0, 20.0, (B, 3))
    k = rng.uniform(10.0, 60.0, (B, 3))
    phis = np.asarray(phi) * rng.uniform(0.5, 2.0, (B, 3))
    law = Controller.stack([SMC(puma, lam=lam[b], k=k[b], phi=phis[b]) for b in range(B)])
    states = list(random_states(puma, rng, B))
    q, v = (np.array([s[i] for s in states]) for i in (0, 1))
    for shared in (False, True):
        rows = 1 if shared else B
        ref = RefSample(*(rng.normal(0.0, 0.5, (rows, 3)) + (q[:rows] if i == 0 else 0)
                          for i in range(3)))
        tau = law.torque(0.0, q, v, ref)
        assert tau.shape == (B, 3)
        for b in range(B):
            rb = RefSample(*(x[0 if shared else b] for x in ref))
            np.testing.assert_allclose(
                tau[b], _smc_by_hand(puma, lam[b], k[b], phis[b], q[b], v[b], rb),
                rtol=1e-12, atol=1e-9)


def test_smc_switching_term_is_k_times_the_saturation_at_the_surface(puma):
    """On the surface's both sides and inside the layer: τ − (M(q̈_d + λė) + N) = K·sat."""
    smc = SMC(puma, lam=5.0, k=[10.0, 20.0, 40.0], phi=[1.0, 1.0, 0.0])
    q, v = PUMA_HOME, np.zeros(3)
    for e, expected in ((0.05, [2.5, 5.0, 40.0]), (-1.0, [-10.0, -20.0, -40.0]),
                        (0.0, [0.0, 0.0, 0.0])):
        ref = RefSample(q + e, np.zeros(3), np.zeros(3))  # S = λe = 5e
        tau = smc.torque(0.0, q, v, ref)
        eq = puma.mass_matrix(q) @ (5.0 * np.zeros(3)) + puma.nonlinear_effects(q, v)
        np.testing.assert_allclose(tau - eq, expected, atol=1e-9)


SAT_CASES = {
    "phi > 0, n = 3": (np.array([0.5, 1.0, 2.0]), (3,)),
    "phi = 0, n = 3": (np.zeros(3), (3,)),
    "mixed, n = 3": (np.array([0.0, 1.0, 0.3]), (3,)),
    "mixed, n = 12": (np.array([0.0, 0.2, 1.0, 0.0, 5.0, 0.5, 0.0, 1e-3, 2.0, 0.0, 0.7, 9.0]),
                      (12,)),
    "phi > 0, n = 12, 2-D": (np.linspace(0.1, 3.0, 12), (6, 12)),
    "mixed rows (B, n), 2-D": (np.array([[0.0, 1.0, 0.5], [2.0, 0.0, 0.0],
                                         [0.3, 0.3, 0.3], [0.0, 0.0, 0.0]]), (4, 3)),
    "phi = 0 rows (B, n), 2-D": (np.zeros((5, 9)), (5, 9)),
}


@pytest.mark.parametrize("phi, shape", SAT_CASES.values(), ids=SAT_CASES.keys())
def test_saturation_is_clip_and_sign_element_by_element(rng, phi, shape):
    """sat(S/φ) against np.clip / np.sign, for S inside and outside the layer, on every
    path (all sgn, all sat, mixed), long joint vectors and 2-D (batch) input."""
    draws = rng.normal(0.0, 2.0, (40, *shape)) * np.where(
        rng.uniform(size=(40, *shape)) < 0.5, 0.1, 3.0)
    draws[0].flat[0] = 0.0  # sign(0) = 0 and sat(0) = 0
    expected = _sat_by_hand(draws, phi)
    sat = np.asarray(phi) > 0
    inside = np.abs(expected) < 1.0
    assert np.all(np.isin(expected[..., ~sat] if sat.ndim == 1 else expected[:, ~sat],
                          (-1.0, 0.0, 1.0)))
    if sat.any():  # both sides of the boundary layer are exercised
        got = expected[..., sat] if sat.ndim == 1 else expected[:, sat]
        assert np.any(np.abs(got) == 1.0) and np.any(np.abs(got) < 1.0)
    assert inside.any()
    for S, want in zip(draws, expected, strict=True):  # one (n,) or (B, n) call each
        # S·(1/φ) may round one ulp away from S/φ
        np.testing.assert_allclose(Saturation(phi)(S), want, rtol=1e-15, atol=0)
        np.testing.assert_allclose(saturation(S, phi), want, rtol=1e-15, atol=0)


def test_saturation_keeps_nan():
    """A NaN surface stays NaN on every path, so the engine sees the divergence."""
    for phi in ([0.0, 1.0, 0.5], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]):
        out = Saturation(np.array(phi))(np.array([np.nan, 0.5, np.nan]))
        assert np.isnan(out[0]) and np.isnan(out[2]) and not np.isnan(out[1])


# ------------------------------------------------ the overshoot of a second-order step
@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.2, 0.45, 0.6575, 0.8, 0.95, 0.999])
def test_overshoot_for_damping_is_the_closed_form(zeta):
    """100·exp(−πζ/√(1−ζ²)) for 0 ≤ ζ < 1, and the inverse of damping_for_overshoot."""
    expected = 100.0 * math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta * zeta))
    assert overshoot_for_damping(zeta) == pytest.approx(expected, rel=1e-12, abs=0)
    if zeta > 0:
        assert damping_for_overshoot(overshoot_for_damping(zeta)) == pytest.approx(zeta,
                                                                                   rel=1e-9)


def test_overshoot_for_damping_matches_python_control_step_info():
    """The peak of the simulated step of ω²/(s² + 2ζωs + ω²) (python-control)."""
    control = pytest.importorskip("control")
    for zeta in (0.3, 0.6575):
        sys_ = control.tf([100.0], [1.0, 2.0 * zeta * 10.0, 100.0])
        t = np.linspace(0.0, 3.0, 3001)
        info = control.step_info(sys_, T=t)
        assert overshoot_for_damping(zeta) == pytest.approx(info["Overshoot"], abs=1e-3)


@pytest.mark.parametrize("zeta, expected", [(1.0, 0.0), (1.0 + 1e-12, 0.0), (1.5, 0.0),
                                            (2.5, 0.0), (math.inf, 0.0)])
def test_no_overshoot_at_or_above_critical_damping(zeta, expected):
    assert overshoot_for_damping(zeta) == expected


def test_overshoot_for_nan_damping_is_nan():
    assert math.isnan(overshoot_for_damping(math.nan))


# ------------------------------------------------ what every Controller does
class _Gainless(Controller):
    """A law with no gains: τ = 0."""

    def torque(self, t, q, v, ref):
        return np.zeros_like(q)


class _Stiff(Controller):
    """A law with a gain that does not override rebuild: τ = kp·e."""

    def __init__(self, n, kp=1.0):
        super().__init__(n, "stiff")
        self.kp = np.full(n, float(kp))

    def torque(self, t, q, v, ref):
        return self.kp * (ref.q - q)

    def gains(self):
        return {"kp": self.kp.tolist()}


def test_with_gains_of_a_law_without_gains_is_the_law_itself():
    law = _Gainless(3, "zero")
    assert law.with_gains() is law


def test_a_law_that_does_not_say_how_to_rebuild_itself_is_an_argument_error():
    with pytest.raises(ArgumentError, match=r"^_Stiff does not say how to rebuild itself "
                                            r"with other gains \(override Controller"
                                            r"\.rebuild\)$"):
        _Stiff(3).with_gains(kp=2.0)


def test_with_gains_replaces_only_the_named_gains(puma, rng):
    ctc = CTC(puma, kp=[100.0, 80.0, 60.0], kv=[13.0, 12.0, 11.0], name="mine")
    new = ctc.with_gains(kp=[10.0, 20.0, 30.0])
    assert new is not ctc and type(new) is CTC and new.name == "mine"
    assert new.gains() == {"kp": [10.0, 20.0, 30.0], "kv": [13.0, 12.0, 11.0]}
    assert ctc.gains()["kp"] == [100.0, 80.0, 60.0]  # the original is unchanged
    q, v = PUMA_HOME, rng.normal(0, 1, 3)
    ref = RefSample(PUMA_HOME + 0.3, np.zeros(3), np.zeros(3))
    a = [10.0, 20.0, 30.0] * (ref.q - q) + np.array([13.0, 12.0, 11.0]) * (ref.v - v)
    expected = puma.mass_matrix(q) @ a + puma.nonlinear_effects(q, v)
    np.testing.assert_allclose(new.torque(0.0, q, v, ref), expected, atol=1e-9)


def test_with_an_unknown_gain_is_a_type_error_naming_the_gains(puma):
    with pytest.raises(TypeError, match=r"^CTC\.with_gains\(\) got unexpected gains "
                                        r"\['kd', 'ki'\]; its gains are \['kp', 'kv'\]$"):
        CTC(puma).with_gains(ki=1.0, kp=5.0, kd=2.0)


def test_repr_names_the_class_the_label_and_the_gains(puma):
    assert repr(CTC(puma, kp=[1.0, 2.0, 3.0], kv=4.0, name="mine")) == (
        "CTC('mine', kp=[1.0, 2.0, 3.0], kv=[4.0, 4.0, 4.0])")
    assert repr(SMC(puma, lam=1.0, k=2.0, phi=0.0)) == (
        "SMC('SMC', lam=[1.0, 1.0, 1.0], k=[2.0, 2.0, 2.0], phi=[0.0, 0.0, 0.0])")


@pytest.mark.parametrize("cls, gains, other", [
    (CTC, dict(kp=[100.0, 80.0, 60.0], kv=[13.0, 12.0, 11.0]),
     dict(kp=[50.0, 40.0, 30.0], kv=[9.0, 8.0, 7.0])),
    (SMC, dict(lam=[8.0, 12.0, 20.0], k=[30.0, 45.0, 15.0], phi=[0.4, 0.0, 2.5]),
     dict(lam=[4.0, 6.0, 10.0], k=[10.0, 20.0, 30.0], phi=[0.0, 1.0, 0.5])),
])
def test_rebuild_is_the_controller_built_with_those_gains(puma, rng, cls, gains, other):
    """rebuild(g) keeps the model and the label and equals cls(model, **g, name=...)."""
    base = cls(puma, name="mine", **gains)
    rebuilt = base.rebuild(other)
    direct = cls(puma, name="mine", **other)
    assert type(rebuilt) is cls and rebuilt.name == "mine" and rebuilt.model is puma
    assert rebuilt.gains() == direct.gains() == {k: list(v) for k, v in other.items()}
    for q, v, a in random_states(puma, rng, 5):
        ref = RefSample(q + rng.normal(0, 0.3, 3), v + rng.normal(0, 1.0, 3), a)
        np.testing.assert_array_equal(rebuilt.torque(0.0, q, v, ref),
                                      direct.torque(0.0, q, v, ref))


def test_the_default_labels_are_the_family_names(puma):
    """A controller named like its family gets the family's colour (registry)."""
    assert CTC(puma).name == "CTC"
    assert SMC(puma).name == "SMC"


@pytest.mark.parametrize("kwargs, match", [
    (dict(lam=[1.0, 2.0]), r"^S lam \[1/s\] has 2 values; expected a scalar or 3 values"),
    (dict(lam=0.0), r"^S lam \[1/s\] = \[0.0, 0.0, 0.0\] must be finite and > 0"),
    (dict(k=[1.0, 2.0, 3.0, 4.0]), r"^S k \[N·m\] has 4 values"),
    (dict(k=-1.0), r"^S k \[N·m\] = \[-1.0, -1.0, -1.0\] must be finite and > 0"),
    (dict(phi=[1.0, 2.0]), r"^S phi \[rad/s\] has 2 values"),
    (dict(phi=[0.0, -1.0, 0.0]), r"^S phi \[rad/s\] = \[0.0, -1.0, 0.0\] must be finite and ≥ 0"),
])
def test_a_bad_smc_gain_names_the_controller_and_the_gain(puma, kwargs, match):
    with pytest.raises(GainError, match=match):
        SMC(puma, name="S", **kwargs)


def test_scalar_smc_gains_are_per_joint(puma):
    assert SMC(puma, lam=2.0, k=3.0, phi=0.0).gains() == {
        "lam": [2.0] * 3, "k": [3.0] * 3, "phi": [0.0] * 3}


@pytest.mark.parametrize("dtype", [np.float16, np.float32])
def test_saturation_uses_phi_at_double_precision(rng, dtype):
    """φ given in a narrow float type counts at its exact value, in float64 arithmetic."""
    phi = np.array([0.3, 0.0, 1.7, 0.01], dtype=dtype)
    S = rng.normal(0.0, 0.5, (50, 4))
    np.testing.assert_allclose(Saturation(phi)(S), _sat_by_hand(S, phi.astype(float)),
                               rtol=1e-15, atol=0)


@pytest.mark.parametrize("phi", [[0.0, 0.0, 0.0], [0.0, 1.0, 0.5], [0.3, 1.0, 0.5],
                                 [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                                 [[0.0, 1.0, 0.0], [2.0, 0.0, 1.0]]])
def test_saturation_is_float_in_the_broadcast_shape_on_every_path(phi):
    """sat(S/φ) element-wise on S and φ broadcast together, whichever φ = 0 joints (the
    all-sgn, all-sat and mixed paths alike), for an integer S too."""
    phi = np.asarray(phi)
    for S in (np.array([2, -3, 0]), np.array([[0.2, -0.1, 4.0]]), np.array([-0.5, 0.0, 9.0])):
        out = saturation(S, phi)
        shape = np.broadcast_shapes(S.shape, phi.shape)
        assert out.dtype == np.float64 and out.shape == shape
        np.testing.assert_array_equal(out, _sat_by_hand(np.broadcast_to(S, shape),
                                                        np.broadcast_to(phi, shape)))


@pytest.mark.parametrize("phi", [[0.0, 0.0, 0.0], [0.0, 1.0, 0.5], [0.3, 1.0, 0.5]])
def test_saturation_of_an_infinite_surface_is_one_without_warnings(phi):
    """±inf (a diverging run) gives ±1 on every joint, and no 0·inf or 1/0 warning,
    neither when the law is built with φ = 0 joints nor when it is called."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sat = Saturation(np.array(phi))
        out = sat(np.array([[np.inf, -np.inf, np.inf], [-np.inf, np.inf, -np.inf]]))
    np.testing.assert_array_equal(out, [[1.0, -1.0, 1.0], [-1.0, 1.0, -1.0]])


# ------------------------------------------------ gains as (B, n) rows, one per member
ROWS_BAD = {
    "a zero (positive)": ([[1.0, 2.0, 3.0], [1.0, 0.0, 2.0]], "positive",
                          r"^g \[1/s\] = \[1.0, 0.0, 2.0\] must be finite and > 0 on every joint"),
    "negative": ([[1.0, -2.0, 3.0], [1.0, 1.0, 2.0]], "nonnegative",
                 r"^g \[1/s\] = \[1.0, -2.0, 3.0\] must be finite and ≥ 0 on every joint"),
    "NaN": ([[1.0, 2.0, 3.0], [np.nan, 1.0, 2.0]], "positive", r"^g \[1/s\] = \[nan, 1.0"),
    "inf": ([[1.0, 2.0, np.inf], [1.0, 1.0, 2.0]], "nonnegative", r"^g \[1/s\] = \[1.0, 2.0, inf"),
    "bool": ([[True, True, True], [True, True, True]], "positive",
             r"^g \[1/s\] = \[True, True, True\] is not a number"),
    "3 joints of 2": ([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], "positive",
                      r"^g \[1/s\] has 3 values; expected a scalar or 2 values"),
}


@pytest.mark.parametrize("rows, sign, match", ROWS_BAD.values(), ids=ROWS_BAD.keys())
def test_a_bad_member_row_of_a_gain_is_a_gain_error(rows, sign, match):
    """(B, n) gains are checked like a joint vector, row by row: the first bad row says."""
    from gtctlc.controllers.base import gain_vector

    n = 2 if "or 2 values" in match else 3
    with pytest.raises(GainError, match=match):
        gain_vector(rows, n, "g [1/s]", allow_zero=sign == "nonnegative")


def test_member_rows_of_a_gain_are_a_read_only_float_array():
    from gtctlc.controllers.base import gain_vector

    for rows, allow_zero in (([[1, 2, 3], [4, 5, 6]], False), ([[0, 2, 0], [4, 0, 6]], True),
                             (np.array([[0.5, 1e-300, 7.0]]), False)):
        arr = gain_vector(rows, 3, "g", allow_zero=allow_zero)
        assert arr.dtype == np.float64 and not arr.flags.writeable
        assert arr.tolist() == np.asarray(rows, dtype=float).tolist()
        assert all(isinstance(x, float) for row in arr.tolist() for x in row)


def test_members_with_different_alpha_scales_are_an_argument_error():
    from gtctlc.controllers import GTCTLC

    a = GTCTLC(3, [1.0, 2.0, 3.0], alpha_scales=["kp"])
    b = GTCTLC(3, [1.0, 2.0, 3.0], alpha=a.alpha.system, tau_fuzzy=a.tau_fuzzy.system,
               alpha_scales=["kp", "kv"])
    with pytest.raises(ArgumentError, match=r"^the members of a batch differ in alpha_scales "
                                            r"\(\['kp'\] and others\); it cannot vary "
                                            r"within a batch$"):
        Controller.stack([a, b])


def test_a_ragged_gain_is_not_a_list_of_numbers():
    from gtctlc.controllers.base import gain_vector

    with pytest.raises(GainError, match=r"^g = \[\[1.0, 2.0, 3.0\], \[1.0, 2.0\]\] is not a "
                                        r"number or list of numbers$"):
        gain_vector([[1.0, 2.0, 3.0], [1.0, 2.0]], 3, "g")


# ------------------------------------------------ Controller.stack
def test_an_empty_batch_of_controllers_is_an_argument_error():
    with pytest.raises(ArgumentError, match=r"^a batch needs at least one controller$"):
        Controller.stack([])


def test_a_batch_of_two_families_is_an_argument_error(puma):
    with pytest.raises(ArgumentError, match=r"^one family per batch: 'a' is a CTC, 'b' a SMC$"):
        Controller.stack([CTC(puma, name="a"), SMC(puma, name="b")])


def test_a_batch_of_two_joint_counts_is_a_shape_error(puma, planar2):
    from gtctlc.errors import ShapeError

    with pytest.raises(ShapeError, match=r"^controllers 'a' and 'b' have 3 and 2 joints; a "
                                         r"batch has one joint count$"):
        Controller.stack([CTC(puma, name="a"), CTC(planar2, name="b")])


class _Parts(_Gainless):
    """A gainless law whose shared parts are whatever it is given."""

    def __init__(self, n, parts):
        super().__init__(n, "parts")
        self.parts = tuple(parts)

    def shared(self):
        return self.parts


def test_members_must_share_every_part():
    model = object()
    with pytest.raises(ArgumentError, match=r"^controllers 'parts' and 'parts' do not share"):
        Controller.stack([_Parts(3, [model]), _Parts(3, [object()])])
    with pytest.raises(ValueError):  # one has a part more: not the same parts
        Controller.stack([_Parts(3, [model]), _Parts(3, [model, object()])])
    first = _Parts(3, [model])
    assert Controller.stack([first, _Parts(3, [model])]) is first


def test_a_law_without_gains_runs_a_batch_as_one_object():
    first = _Gainless(3, "zero")
    assert Controller.stack([first, _Gainless(3, "zero"), _Gainless(3, "zero")]) is first


def test_a_law_that_cannot_rebuild_runs_a_batch_only_as_one_object():
    one = _Stiff(3)
    assert Controller.stack([one, one, one]) is one
    with pytest.raises(ArgumentError, match=r"^_Stiff cannot run members with different gains "
                                            r"in one batch \(it does not override "
                                            r"Controller\.rebuild\)$"):
        Controller.stack([one, _Stiff(3, kp=2.0)])


def test_a_batch_of_one_object_holds_its_gains_in_rows(puma):
    """A family that rebuilds gets (B, n) rows even when every member is one object."""
    ctc = CTC(puma, kp=[100.0, 80.0, 60.0], kv=[13.0, 12.0, 11.0])
    batch = Controller.stack([ctc, ctc])
    assert batch is not ctc and batch.kp.shape == (2, 3)
    assert batch.gains() == {"kp": [[100.0, 80.0, 60.0]] * 2, "kv": [[13.0, 12.0, 11.0]] * 2}


def test_a_joint_vector_gain_is_read_only():
    from gtctlc.controllers.base import gain_vector

    for value in (2.0, [1.0, 2.0, 3.0], np.array([0.0, 1.0, 2.0])):
        arr = gain_vector(value, 3, "g", allow_zero=True)
        assert arr.shape == (3,) and not arr.flags.writeable


def test_a_controller_has_at_least_one_joint():
    assert _Gainless(1, "one").n == 1
    with pytest.raises(GainError, match=r"^controller 'none' needs n ≥ 1 joints, got 0$"):
        _Gainless(0, "none")
