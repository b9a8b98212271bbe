"""APBC's Γ (B5): h_p from the explicit-Christoffel term's change with each parameter at the
probe states written here, Γ_p·h_p equal, and the fastest adaptation mode at Λ_min/2."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import sqrtm

from gtctlc.gains.adaptation import adaptation_gain, apbc_gains, probe_regressors
from gtctlc.gains.beyond import BeyondRules
from gtctlc.sim.passivity import inertial_parameters

from conftest import PUMA_HOME
from reference_dynamics import explicit_term, model_with, puma_context


def probe_states(omega: np.ndarray):
    """(q, v, a, minus gravity?) of the module docstring's probes, at home and goal."""
    for q in (PUMA_HOME, PUMA_HOME + 1.0):
        yield q, np.zeros(3), np.zeros(3), False
        for k in range(3):
            a = np.zeros(3)
            a[k] = omega[k] ** 2 * 1.0
            yield q, np.zeros(3), a, True
        yield q, omega * 1.0, np.zeros(3), True


def regressor_by_differences(model, q, v, a, minus_gravity: bool) -> np.ndarray:
    """Y_:p = term(θ + e_p) − term(θ), the term M a + C(q, v)v + g (minus g) explicit."""
    theta = inertial_parameters(model)
    theta[0] += 1.0  # a mass on link 1 to carry its first moments (Y does not depend on θ)

    def term(th):
        out = explicit_term(model_with(model, th), q, v, v, a)
        if minus_gravity:
            out -= explicit_term(model_with(model, th), q, 0 * v, 0 * v, 0 * a)
        return out

    base = term(theta)
    Y = np.zeros((3, theta.size))
    for p in range(theta.size):
        raised = theta.copy()
        raised[p] += 1.0
        Y[:, p] = term(raised) - base
    return Y


@pytest.fixture(scope="module")
def rule():
    ctx, robot = puma_context()
    omega = ctx.bandwidth.omega
    probes = probe_regressors(robot, ctx.facts, omega)
    return ctx, robot, omega, probes


def test_the_probe_regressors_are_the_terms_change_with_each_parameter(rule):
    ctx, robot, omega, probes = rule
    states = list(probe_states(omega))
    assert len(probes) == len(states) == 10
    for (Y, M), (q, v, a, minus) in zip(probes, states, strict=True):
        np.testing.assert_allclose(Y, regressor_by_differences(robot.model, q, v, a, minus),
                                   rtol=0, atol=1e-6)
        np.testing.assert_allclose(M, robot.mass_matrix(q), rtol=1e-12)


def test_gamma_equalises_every_parameters_own_mode_and_skips_the_unmoved(rule):
    ctx, robot, omega, probes = rule
    gamma, h, _ = adaptation_gain(probes, 2.0)
    expected_h = sum(np.sum(Y**2 / np.diag(M)[:, None], axis=0) for Y, M in probes)
    np.testing.assert_allclose(h, expected_h, rtol=1e-12)
    moved = gamma > 0
    product = gamma[moved] * h[moved]
    np.testing.assert_allclose(product, product[0], rtol=1e-12)
    # link 1 turns about its own z axis on a fixed base: of its 10 parameters only I_zz
    # moves a torque; its mass and first moments, and I_xx … I_yz, move none
    assert not moved[:9].any() and moved[9]
    # link 2's mass sits at its frame's origin, on joint 1's axis and joint 2's: no torque;
    # nor does its first moment along joint 2's axis (m·c_z). The other 19 move some.
    assert not moved[10] and not moved[13]
    assert moved.sum() == 19


def test_the_fastest_adaptation_mode_is_at_the_requested_frequency(rule):
    """max over the probes of λ_max(M^-½ Y Γ Yᵀ M^-½) = ω_a² (scipy's matrix square root)."""
    _, _, _, probes = rule
    for frequency in (0.5, 2.3):
        gamma, _, _ = adaptation_gain(probes, frequency)
        fastest = 0.0
        for Y, M in probes:
            root = np.real(sqrtm(np.linalg.inv(M)))
            fastest = max(fastest, np.max(np.linalg.eigvalsh(root @ Y @ np.diag(gamma) @ Y.T
                                                             @ root)))
        assert np.sqrt(fastest) == pytest.approx(frequency, rel=1e-9)


def test_apbc_gains(rule):
    ctx, robot, omega, _ = rule
    out = apbc_gains({}, ctx, robot)
    np.testing.assert_allclose(out.gains["lam"], omega, rtol=1e-12)
    np.testing.assert_allclose(out.gains["kd"], omega * ctx.facts.inertia_diag, rtol=1e-12)
    # Λ_min/(2ζ_a): critically damped beside K_D (ζ_a = 1), or as the constant says
    for zeta in (1.0, 2.0):
        gamma = apbc_gains({}, ctx, robot, BeyondRules(adaptation_damping=zeta)).gains["gamma"]
        _, _, unit = adaptation_gain(rule[3], 1.0)
        reference, _, _ = adaptation_gain(rule[3], float(np.min(omega)) / (2 * zeta))
        np.testing.assert_allclose(gamma, reference, rtol=1e-12)
        assert unit > 0
    given = apbc_gains({"lam": 2.0, "gamma": 0.1}, ctx, robot)
    assert set(given.gains) == {"kd"}
    np.testing.assert_allclose(given.gains["kd"], 2.0 * ctx.facts.inertia_diag)
    assert "(B5)" in apbc_gains({"lam": 2.0}, ctx, robot).rules["gamma"]
