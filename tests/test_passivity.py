"""The Slotine–Li term M(q)a + C(q, q̇)r + g(q) and its regressor, against an explicit
Christoffel C built in the test from central differences of CRBA's M."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gtctlc.sim.passivity import (
    PER_BODY,
    SlotineLiRegressor,
    SlotineLiTerm,
    gravity_free,
    inertial_parameters,
    mass_columns,
)

from conftest import random_states
from reference_dynamics import explicit_term, mass_derivatives, model_with, slotine_li_reference


@pytest.mark.parametrize("arm", ["puma", "puma_bare", "planar2"])
def test_the_term_equals_m_a_plus_christoffel_c_r_plus_g(arm, request, rng):
    robot = request.getfixturevalue(arm)
    term = SlotineLiTerm(robot.model)
    for q, v, a in random_states(robot, rng, 6):
        r = rng.uniform(-2.0, 2.0, robot.nv)
        got = term(q[None], v[None], r[None], a[None])[0]
        np.testing.assert_allclose(got, slotine_li_reference(robot, q, v, r, a), rtol=0,
                                   atol=1e-7)


def test_rnea_at_the_reference_velocity_is_not_the_term(puma, rng):
    """rnea(q, q̇_r, q̈_r) = M q̈_r + C(q, q̇_r)q̇_r + g: wrong when q̇ ≠ q̇_r (the reason for
    the polarisation): the test above would catch it."""
    q, v, a = next(random_states(puma, rng, 1))
    r = v + 1.0
    wrong = pin.rnea(puma.model, puma.model.createData(), q, r, a)
    right = slotine_li_reference(puma, q, v, r, a)
    assert np.max(np.abs(wrong - right)) > 0.1


def test_m_dot_minus_2c_is_skew_for_the_terms_c(puma, rng):
    """xᵀ(Ṁ − 2C(q, q̇))x = 0 for any x, C(q, q̇)x read from the term as
    term(q, q̇, x, 0) − g(q), Ṁ = Σ_k ∂M/∂q_k q̇_k by central differences."""
    term = SlotineLiTerm(puma.model)
    for q, v, _ in random_states(puma, rng, 5):
        m_dot = sum(d * vk for d, vk in zip(mass_derivatives(puma.mass_matrix, q), v,
                                            strict=True))
        for _ in range(4):
            x = rng.normal(size=3)
            cx = term(q[None], v[None], x[None], np.zeros((1, 3)))[0] - puma.gravity(q)
            assert x @ m_dot @ x - 2 * x @ cx == pytest.approx(0.0, abs=1e-7)


def test_the_regressor_times_the_parameters_is_the_term_without_the_armature(puma, rng):
    regressor, term = SlotineLiRegressor(puma.model, chunk=3), SlotineLiTerm(puma.model)
    theta = inertial_parameters(puma.model)
    q, v, a = (np.array(x) for x in zip(*random_states(puma, rng, 7), strict=True))
    r = rng.uniform(-2.0, 2.0, q.shape)
    Y = regressor(q, v, r, a)
    assert Y.shape == (7, 3, 30)
    np.testing.assert_allclose(Y @ theta + puma.armature * a, term(q, v, r, a), rtol=0,
                               atol=1e-10)


def test_each_regressor_column_is_the_terms_change_with_that_parameter(puma_bare, rng):
    """Y_:p = ∂τ/∂θ_p: the explicit-Christoffel term with θ_p raised by 1 (its units)
    minus the term without (τ is linear in θ, and Y does not depend on θ: the base is
    the nominal θ with 1 kg more on the massless link 1, so that every body has a mass to
    carry its first moment)."""
    model = puma_bare.model
    theta = inertial_parameters(model)
    theta[0] += 1.0
    q, v, a = next(random_states(puma_bare, rng, 1))
    r = rng.uniform(-2.0, 2.0, 3)
    Y = SlotineLiRegressor(model)(q[None], v[None], r[None], a[None])[0]
    base = explicit_term(model_with(model, theta), q, v, r, a)
    for p in range(theta.size):
        raised = theta.copy()
        raised[p] += 1.0
        new = explicit_term(model_with(model, raised), q, v, r, a)
        np.testing.assert_allclose(Y[:, p], new - base, rtol=0, atol=1e-6, err_msg=f"θ_{p}")


@pytest.mark.parametrize("chunk", [1, 4, 8])
def test_a_member_gets_the_same_bits_in_any_batch(puma, rng, chunk):
    q, v, r, a = rng.uniform(-1.5, 1.5, (4, 11, 3))
    regressor, term = SlotineLiRegressor(puma.model, chunk=chunk), SlotineLiTerm(puma.model)
    Y, tau = regressor(q, v, r, a), term(q, v, r, a)
    for b in (0, 5, 10):
        alone = slice(b, b + 1)
        assert np.array_equal(SlotineLiRegressor(puma.model)(q[alone], v[alone], r[alone],
                                                             a[alone])[0], Y[b])
        assert np.array_equal(term(q[alone], v[alone], r[alone], a[alone])[0], tau[b])


@pytest.mark.parametrize("members, chunk", [(1, 8), (11, 4), (11, 8), (2, 1)])
def test_each_block_is_pinocchios_regressor_of_that_member_on_its_own_model(puma, rng,
                                                                         members, chunk):
    """The diagonal blocks taken from the stacked regressor: member b's (n, p) block is
    Pinocchio's regressor on the arm's own model at (q, ½(q̇ + r), a) minus the gravity-free
    one at (q, ½(q̇ − r), 0), bit for bit, in any chunk."""
    q, v, r, a = rng.uniform(-1.5, 1.5, (4, members, 3))
    Y = SlotineLiRegressor(puma.model, chunk=chunk)(q, v, r, a)
    model, free = puma.model, gravity_free(puma.model)
    data, free_data = model.createData(), free.createData()
    for b in range(members):
        u, w = 0.5 * (v[b] + r[b]), 0.5 * (v[b] - r[b])
        expected = pin.computeJointTorqueRegressor(model, data, q[b], u, a[b]) - \
            pin.computeJointTorqueRegressor(free, free_data, q[b], w, np.zeros(3))
        assert np.array_equal(Y[b], expected), b


def test_the_masses_are_every_tenth_parameter(puma):
    """APBC's projection clips the masses through the strided view θ[:, ::PER_BODY]."""
    p = inertial_parameters(puma.model).size
    np.testing.assert_array_equal(np.arange(p)[::PER_BODY], mass_columns(puma.model))


def test_a_reference_acceleration_shared_by_the_members_broadcasts(puma, rng):
    q, v, r = rng.uniform(-1.5, 1.5, (3, 5, 3))
    a = rng.uniform(-1.5, 1.5, (1, 3))
    regressor = SlotineLiRegressor(puma.model)
    np.testing.assert_array_equal(regressor(q, v, r, a),
                                  regressor(q, v, r, np.repeat(a, 5, axis=0)))


def test_the_parameters_are_the_bodies_inertias(puma):
    theta = inertial_parameters(puma.model)
    masses = [puma.model.inertias[j].mass for j in range(1, 4)]
    np.testing.assert_array_equal(theta[mass_columns(puma.model)], masses)
    assert masses == [0.0, 17.4, 4.8]  # the shipped URDF's link masses [kg]
    assert np.array_equal(gravity_free(puma.model).gravity.linear, np.zeros(3))
    assert np.linalg.norm(puma.model.gravity.linear) == pytest.approx(9.81)
