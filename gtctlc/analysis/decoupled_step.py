"""A large-signal model of a law through a step: each joint alone, the others held.

The damping ratio of the loop linearised at its rest point
(:func:`gtctlc.analysis.static_offset.rest_damping_ratio`) predicts how a *small* step
ends. A unit step takes a nonlinear law far from that point: the fuzzy term saturates,
and the gain-tuned laws' α = A(S₀) falls to its floor (≈ 0.3 on the paper's supervisor),
which scales GTCTLC's K_p and K_v, and with them its damping ratio by √α, until the
error is small again. What such a law does through the whole step is what this model
integrates, with the law itself and nothing linearised:

* joint j moves alone, every other joint held at its reference (as if perfectly
  tracked), so the arm is a single rigid body turning about axis j. Its inertia about
  that axis, M_jj, does not depend on q_j (turning the distal links about their own axis
  leaves it), and neither does the Coriolis/centrifugal term of a lone joint
  (½·∂M_jj/∂q_j·q̇_j² = 0): M_jj·q̈_j = sat(τ_j) − g_j(q) − friction_j(q̇_j) is then the
  arm's exact equation of motion under that assumption;
* τ_j is the controller's own torque on the arm's state (the other joints with zero
  error), sampled every control_dt and held (zero-order hold), clipped at the effort
  limit when the settings saturate, as in the engine; gravity g_j is the robot's along
  joint j's path (a sinusoid in q_j, fitted once for the pose before and after the step);
* RK4 at plant_dt, the engine's step.

The one thing it leaves out is what the joints do to each other while they move together
(M's off-diagonal terms, the other joints' errors); the difference between its overshoot
(:func:`decoupled_overshoot`) and the run's is that coupling. All n joints are one batch
of the law (member j moves joint j).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from gtctlc.controllers.base import Controller
from gtctlc.sim.reference import RefSample

if TYPE_CHECKING:
    from gtctlc.robot.model import Robot
    from gtctlc.sim.reference import Step
    from gtctlc.sim.settings import SimulationSettings

__all__ = ["decoupled_overshoot", "decoupled_step"]

class _LoneJointGravity:
    """g_j(q) with joint j at q_j and the other joints at a pose, for every j at once.

    With the others fixed, the potential energy is a·cos q_j + b·sin q_j + c for a
    revolute joint (the distal centre of mass turns about axis j) and linear in q_j for a
    prismatic one, so g_j = ∂U/∂q_j = c₁·cos q_j + c₂·sin q_j + c₀ holds exactly for both;
    the three coefficients are fitted to the robot's g_j at seven angles.
    """

    def __init__(self, robot: Robot, pose: np.ndarray):
        probes = np.linspace(-1.5, 1.5, 7)
        self.coef = np.empty((3, robot.nv))
        for j in range(robot.nv):
            q = np.tile(np.asarray(pose, dtype=float), (probes.size, 1))
            q[:, j] += probes
            g = [robot.gravity(row)[j] for row in q]
            basis = np.column_stack([np.cos(q[:, j]), np.sin(q[:, j]), np.ones(probes.size)])
            self.coef[:, j] = np.linalg.lstsq(basis, g, rcond=None)[0]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """g_j at q_j = x[j] [N·m], per j."""
        return self.coef[0] * np.cos(x) + self.coef[1] * np.sin(x) + self.coef[2]


def decoupled_step(ctrl: Controller, robot: Robot, reference: Step,
                   settings: SimulationSettings, q0) -> tuple[np.ndarray, np.ndarray]:
    """Each joint's response to a step with the other joints held at their reference.

    Args:
        ctrl: The law (any controller on this arm's joints; it is reset first).
        robot: The arm (the plant the law runs on).
        reference: The step (:class:`~gtctlc.sim.reference.Step`).
        settings: control_dt, plant_dt, duration and saturation, as for a run.
        q0: The start pose [rad] (at rest).

    Returns:
        (t (N+1,) [s], q (N+1, n) [rad]): column j is joint j's position when it moves
        alone.
    """
    n, h = robot.nv, settings.control_dt / settings.substeps
    q0 = np.asarray(q0, dtype=float)
    poses = [np.asarray(reference.start, float), reference.start + reference.amplitude]
    gravity = [_LoneJointGravity(robot, p) for p in poses]
    m_jj = [np.diag(robot.mass_matrix(p)).copy() for p in poses]  # M_jj is free of q_j
    limit = robot.effort_limits if settings.saturate else np.full(n, np.inf)
    friction = bool(np.any(robot.viscous_friction) or np.any(robot.coulomb_friction))
    t = settings.times
    q_d, v_d, a_d = reference.evaluate(t)
    out = np.empty((t.size, n))
    own = (np.arange(n), np.arange(n))  # member j's joint j
    x, v = q0.copy(), np.zeros(n)
    Q, V = np.empty((n, n)), np.empty((n, n))
    ctrl.reset()
    for k, tk in enumerate(t):
        out[k] = x
        Q[:], V[:] = q_d[k], v_d[k]
        Q[own], V[own] = x, v
        ref = RefSample(q_d[k][None, :], v_d[k][None, :], a_d[k][None, :])
        tau = np.minimum(np.maximum(ctrl.torque(float(tk), Q, V, ref)[own], -limit), limit)
        after = int(tk >= reference.t0)
        g, m = gravity[after], m_jj[after]

        def accel(pos, vel, g=g, m=m, tau=tau):
            drive = tau - g(pos)
            return (drive - robot.friction_torque(vel) if friction else drive) / m

        for _ in range(settings.substeps):
            a1 = accel(x, v)
            a2 = accel(x + h / 2 * v, v + h / 2 * a1)
            a3 = accel(x + h / 2 * (v + h / 2 * a1), v + h / 2 * a2)
            a4 = accel(x + h * (v + h / 2 * a2), v + h * a3)
            x = x + h * v + h * h / 6 * (a1 + a2 + a3)
            v = v + h / 6 * (a1 + 2 * (a2 + a3) + a4)
    return t, out


def decoupled_overshoot(ctrl: Controller, robot: Robot, reference: Step,
                        settings: SimulationSettings, q0) -> np.ndarray:
    """Per joint, the overshoot [%] of :func:`decoupled_step` as ``stepinfo`` defines it
    (past the model's own settled value, the mean of its last 5 %; NaN without a step)."""
    from gtctlc.analysis.stepinfo import settled_value, step_overshoot

    _, q = decoupled_step(ctrl, robot, reference, settings, q0)
    q0 = np.asarray(q0, dtype=float)
    return np.array([step_overshoot(q[:, j], q0[j], settled_value(q[:, j]))
                     if reference.amplitude[j] != 0 else np.nan for j in range(q.shape[1])])
