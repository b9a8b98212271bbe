"""The sampled-data simulator: energy, zero-order hold, saturation, divergence, the loop."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.controllers import CTC, Controller
from gtctlc.errors import ArgumentError, SimulationDiverged
from gtctlc.sim import SimulationSettings, simulate
from gtctlc.sim.reference import Step

from conftest import PUMA_HOME


class Constant(Controller):
    """τ = a constant vector (a test double, no model)."""

    def __init__(self, tau, name="const"):
        super().__init__(len(tau), name)
        self.tau = np.asarray(tau, dtype=float)

    def torque(self, t, q, v, ref):
        return self.tau.copy()


class Clock(Controller):
    """τ = t on every joint: shows when the controller ran."""

    def torque(self, t, q, v, ref):
        return np.full(self.n, t)


def _energy(robot, q, v):
    return robot.kinetic_energy(q, v) + robot.potential_energy(q)


def test_rk4_conserves_energy_with_zero_torque(puma_bare):
    """τ = 0, no friction, no limits: total energy constant to 1e-6 relative over 2 s."""
    q0 = np.array([0.3, -0.2, -0.8])
    s = SimulationSettings(duration=2.0, saturate=False)  # default plant_dt = control_dt
    tr = simulate(puma_bare, Constant(np.zeros(3)), Step(q0, 0.0), s)
    E = np.array([_energy(puma_bare, q, v) for q, v in zip(tr.q, tr.v, strict=True)])
    scale = np.max(np.abs([puma_bare.kinetic_energy(q, v) for q, v in zip(tr.q, tr.v,
                                                                            strict=True)]))
    assert scale > 10.0  # the arm really falls: a meaningful test
    assert np.max(np.abs(E - E[0])) / scale <= 1e-6


def test_rk4_matches_adaptive_scipy(puma):
    """Fixed-step RK4 and DOP853 at tight tolerance agree on the same closed loop."""
    ref = Step(PUMA_HOME, 1.0)
    a = simulate(puma, CTC(puma), ref, SimulationSettings(duration=0.5, plant_dt=2.5e-4))
    b = simulate(puma, CTC(puma), ref, SimulationSettings(duration=0.5, integrator="scipy"))
    np.testing.assert_allclose(a.q, b.q, atol=1e-8)


def test_zero_order_hold_and_sample_grid(planar2):
    """The controller runs at t_k = k·control_dt; its torque is held in between."""
    s = SimulationSettings(duration=0.05, control_dt=0.01, plant_dt=0.001, saturate=False)
    tr = simulate(planar2, Clock(2, "clock"), Step(np.zeros(2), 0.0), s)
    np.testing.assert_allclose(tr.t, np.arange(6) * 0.01, atol=1e-15)
    np.testing.assert_allclose(tr.tau[:, 0], tr.t, atol=1e-15)
    # Held torque: integrate one period with a constant τ = t_0 = 0 from rest and compare
    # with a 10x finer RK4 of the same held torque.
    fine = SimulationSettings(duration=0.01, control_dt=0.01, plant_dt=0.0001,
                              saturate=False)
    tr2 = simulate(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0), fine)
    np.testing.assert_allclose(tr.q[1], tr2.q[1], atol=1e-10)


def test_saturation_clips_and_is_reported(puma):
    big = Constant([1e4, -1e4, 10.0])
    tr = simulate(puma, big, Step(PUMA_HOME, 0.0), SimulationSettings(duration=0.01))
    lim = puma.effort_limits
    np.testing.assert_allclose(tr.tau[0], [lim[0], -lim[1], 10.0])
    np.testing.assert_array_equal(tr.saturated[0], [True, True, False])
    np.testing.assert_allclose(tr.tau_cmd[0], [1e4, -1e4, 10.0])


def test_disturbance_is_added_to_the_applied_torque(planar2):
    s = SimulationSettings(duration=0.02, control_dt=0.01, saturate=False)
    d = np.array([[1.0, 2.0], [0.0, 0.0], [0.0, 0.0]])
    a = simulate(planar2, Constant([1.0, 2.0]), Step(np.zeros(2), 0.0), s)
    b = simulate(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0), s, disturbance=d)
    np.testing.assert_allclose(a.q[1], b.q[1], atol=1e-14)
    np.testing.assert_array_equal(b.tau_dist, d)


def test_divergence_names_time_joint_controller_and_keeps_trace(planar2):
    s = SimulationSettings(duration=5.0, saturate=False, max_velocity=50.0)
    with pytest.raises(SimulationDiverged, match=r"runaway diverged at t = .* joint") as info:
        simulate(planar2, Constant([0.0, 500.0], "runaway"), Step(np.zeros(2), 0.0), s)
    exc = info.value
    assert exc.controller == "runaway" and exc.joint == "joint2"
    assert 0 < exc.time < 5.0
    assert exc.trace.t[-1] < exc.time and not exc.trace.success
    assert np.all(np.abs(exc.trace.v) <= 50.0)


def test_nan_torque_is_divergence(planar2):
    with pytest.raises(SimulationDiverged, match="not finite"):
        simulate(planar2, Constant([np.nan, 0.0]), Step(np.zeros(2), 0.0),
                 SimulationSettings(duration=0.01))


def test_nan_in_q0_is_rejected(planar2):
    with pytest.raises(ArgumentError, match=r"q0 = \[nan, 0.0\]"):
        simulate(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0),
                 SimulationSettings(duration=0.01), q0=[np.nan, 0.0])


def _plain_simulation(plant, controller, reference, s, q0, disturbance):
    """The straightforward sampled-data loop: ZOH, saturation, textbook RK4 substeps."""
    t = s.times
    ref = reference.evaluate(t)
    q, v = np.array(q0, float), np.zeros(plant.nv)
    lim = plant.effort_limits
    h = s.control_dt / s.substeps
    qs, taus = [], []
    for k in range(t.size):
        qs.append(q.copy())
        from gtctlc.sim.reference import RefSample

        tau = np.clip(controller.torque(t[k], q.copy(), v.copy(),
                                        RefSample(ref.q[k], ref.v[k], ref.a[k])), -lim, lim)
        taus.append(tau)
        u = tau + disturbance[k]
        for _ in range(s.substeps):
            def f(q_, v_, u=u):
                return v_, plant.forward_dynamics(q_, v_, u)
            k1q, k1v = f(q, v)
            k2q, k2v = f(q + h / 2 * k1q, v + h / 2 * k1v)
            k3q, k3v = f(q + h / 2 * k2q, v + h / 2 * k2v)
            k4q, k4v = f(q + h * k3q, v + h * k3v)
            q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
            v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return np.array(qs), np.array(taus)


@pytest.mark.parametrize("friction", [False, True])
def test_optimised_loop_equals_plain_loop_sample_for_sample(puma, friction):
    """The fused-buffer RK4 loop gives the same samples as the textbook loop."""
    from gtctlc.controllers import GTFSMC

    plant = puma.perturbed(viscous_friction=[2.0, 3.0, 1.0],
                           coulomb_friction=[1.0, 2.0, 0.5]) if friction else puma
    s = SimulationSettings(duration=0.3, control_dt=2e-3, plant_dt=1e-3)
    rng = np.random.default_rng(5)
    dist = rng.normal(0, 20.0, (s.n_steps + 1, 3))
    ref = Step(PUMA_HOME, 1.0)
    for ctrl in (CTC(puma), GTFSMC(3, lam=10.0, k=50.0, phi=0.5, input_scale=1.0)):
        tr = simulate(plant, ctrl, ref, s, disturbance=dist)
        q_plain, tau_plain = _plain_simulation(plant, ctrl, ref, s, PUMA_HOME, dist)
        assert np.any(tr.saturated)  # the comparison covers saturation
        np.testing.assert_allclose(tr.q, q_plain, atol=1e-11, rtol=0)
        np.testing.assert_allclose(tr.tau, tau_plain, atol=1e-8, rtol=0)
