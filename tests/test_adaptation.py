"""APBC's Γ (B5): h_p from the explicit-Christoffel term's change with each parameter at the
probe states written here, Γ_p·h_p equal, gravity's torque error learnt at 4·Λ_min at
most near rest, and the fastest adaptation mode within the sampled bound."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import sqrtm

from gtctlc.gains.adaptation import SAMPLED_BOUND, adaptation_gain, apbc_gains, probe_regressors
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


def largest_eigenvalue(blocks) -> float:
    """max over (W, A) of λ_max(W A Wᵀ), W a symmetric square root (scipy's sqrtm)."""
    return max(float(np.max(np.linalg.eigvalsh(W @ A @ W))) for W, A in blocks)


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
    adapt = adaptation_gain(probes, omega * ctx.facts.inertia_diag, 2.0, 1e-3)
    expected_h = sum(np.sum(Y**2 / np.diag(M)[:, None], axis=0) for Y, M in probes)
    np.testing.assert_allclose(adapt.h, expected_h, rtol=1e-12)
    moved = adapt.gamma > 0
    product = adapt.gamma[moved] * adapt.h[moved]
    np.testing.assert_allclose(product, product[0], rtol=1e-12)
    # link 1 turns about its own z axis on a fixed base: of its 10 parameters only I_zz
    # moves a torque; its mass and first moments, and I_xx … I_yz, move none
    assert not moved[:9].any() and moved[9]
    # link 2's mass sits at its frame's origin, on joint 1's axis and joint 2's: no torque;
    # nor does its first moment along joint 2's axis (m·c_z). The other 19 move some.
    assert not moved[10] and not moved[13]
    assert moved.sum() == 19


def test_gravitys_torque_error_is_learnt_at_the_requested_rate_at_most(rule):
    """max over home and goal of λ_max(K_D^-½ Y_g Γ Y_gᵀ K_D^-½) = the rate [1/s], and the
    fastest oscillation max λ_max(M^-½ Y Γ Yᵀ M^-½) over the probes is the stated one."""
    ctx, _, omega, probes = rule
    kd = omega * ctx.facts.inertia_diag
    for rate in (0.5, 18.0):
        adapt = adaptation_gain(probes, kd, rate, 1e-3)
        G = np.diag(adapt.gamma)
        static = largest_eigenvalue([(np.diag(kd ** -0.5), Y @ G @ Y.T)
                                     for Y, _ in (probes[0], probes[5])])
        assert static == pytest.approx(rate, rel=1e-9) and not adapt.capped
        dynamic = largest_eigenvalue([(np.real(sqrtm(np.linalg.inv(M))), Y @ G @ Y.T)
                                      for Y, M in probes])
        assert np.sqrt(dynamic) == pytest.approx(adapt.fastest_mode, rel=1e-9)
        assert adapt.static_rate == pytest.approx(rate, rel=1e-12)


def test_the_fastest_mode_is_held_within_the_sampled_bound(rule):
    ctx, _, omega, probes = rule
    kd = omega * ctx.facts.inertia_diag
    free = adaptation_gain(probes, kd, 18.0, 1e-3)
    slow_loop = adaptation_gain(probes, kd, 18.0, 1e-2)  # a 10 ms controller
    assert free.fastest_mode * 1e-2 > SAMPLED_BOUND  # it would be too fast there
    assert slow_loop.capped and slow_loop.fastest_mode * 1e-2 == pytest.approx(SAMPLED_BOUND)
    moved = free.gamma > 0
    np.testing.assert_allclose(slow_loop.gamma[moved] / free.gamma[moved],
                               (slow_loop.fastest_mode / free.fastest_mode) ** 2, rtol=1e-9)


def test_apbc_gains(rule):
    ctx, robot, omega, probes = rule
    out = apbc_gains({}, ctx, robot)
    kd = omega * ctx.facts.inertia_diag
    np.testing.assert_allclose(out.gains["lam"], omega, rtol=1e-12)
    np.testing.assert_allclose(out.gains["kd"], kd, rtol=1e-12)
    for share in (4.0, 1.0):
        gamma = apbc_gains({}, ctx, robot, BeyondRules(learning_share=share)).gains["gamma"]
        reference = adaptation_gain(probes, kd, share * float(np.min(omega)), 1e-3).gamma
        np.testing.assert_allclose(gamma, reference, rtol=1e-12)
    given = apbc_gains({"lam": 2.0, "gamma": 0.1}, ctx, robot)
    assert set(given.gains) == {"kd"}
    np.testing.assert_allclose(given.gains["kd"], 2.0 * ctx.facts.inertia_diag)
    line = apbc_gains({"lam": 2.0}, ctx, robot).rules["gamma"]
    assert "(B5)" in line and "8 /s at most in its fastest direction = 4·Λ_min" in line
