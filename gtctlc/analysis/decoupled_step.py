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
of the law (member j moves joint j), and several laws one batch of the model
(:func:`decoupled_steps`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.controllers.base import Controller
from gtctlc.errors import ArgumentError
from gtctlc.sim.reference import RefSample

if TYPE_CHECKING:
    from gtctlc.robot.model import Robot
    from gtctlc.sim.reference import Step
    from gtctlc.sim.settings import SimulationSettings

__all__ = ["decoupled_overshoot", "decoupled_overshoots", "decoupled_step", "decoupled_steps"]


def _lone_joint_gravity(robot: Robot, pose: np.ndarray) -> np.ndarray:
    """The coefficients (3, n) of g_j(q) = c₀·cos q_j + c₁·sin q_j + c₂ [N·m], joint j at
    q_j and the other joints at a pose, for every j.

    With the others fixed, the potential energy is a·cos q_j + b·sin q_j + c for a
    revolute joint (the distal centre of mass turns about axis j) and linear in q_j for a
    prismatic one, so g_j = ∂U/∂q_j is of that form exactly for both; the three
    coefficients are fitted to the robot's g_j at seven angles.
    """
    probes = np.linspace(-1.5, 1.5, 7)
    coef = np.empty((3, robot.nv))
    for j in range(robot.nv):
        q = np.tile(np.asarray(pose, dtype=float), (probes.size, 1))
        q[:, j] += probes
        g = [robot.gravity(row)[j] for row in q]
        basis = np.column_stack([np.cos(q[:, j]), np.sin(q[:, j]), np.ones(probes.size)])
        coef[:, j] = np.linalg.lstsq(basis, g, rcond=None)[0]
    return coef


class _LoneJoints:
    """The model's plant: each joint alone, M_jj·q̈_j = τ_j − g_j(q_j) − friction_j(q̇_j)
    with M_jj and g_j of the pose before the step or after it (module docstring), its
    state (L, n) for L laws; RK4 at plant_dt over one control period, the torque held.
    (Every operand has the state's shape: a ufunc on equal shapes has the least overhead,
    and the same numbers give the same bits.)"""

    def __init__(self, robot: Robot, reference: Step, settings: SimulationSettings,
                 laws: int):
        poses = [np.asarray(reference.start, float), reference.start + reference.amplitude]
        shape = (laws, robot.nv)
        self.gravity = [np.broadcast_to(_lone_joint_gravity(robot, p)[:, None, :],
                                        (3, *shape)).copy() for p in poses]
        self.m_jj = [np.broadcast_to(np.diag(robot.mass_matrix(p)), shape).copy()
                     for p in poses]  # M_jj is free of q_j
        self.friction = robot.friction_torque if bool(
            np.any(robot.viscous_friction) or np.any(robot.coulomb_friction)) else None
        h = settings.control_dt / settings.substeps
        self.substeps = settings.substeps
        self.h, self.half, self.sixth, self.h2_6, self.two = (
            np.full(shape, c) for c in (h, h / 2, h / 6, h * h / 6, 2.0))

    def advance(self, x: np.ndarray, v: np.ndarray, held: np.ndarray, after: int
                ) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) one control period later [rad, rad/s], ``held`` [N·m] applied, with the
        pose's model before the step (``after`` = 0) or after it (1)."""
        (c0, c1, c2), m, friction = self.gravity[after], self.m_jj[after], self.friction
        h, half, sixth, h2_6, two = self.h, self.half, self.sixth, self.h2_6, self.two
        cos, sin = np.cos, np.sin

        def accel(pos, vel):
            drive = held - (c0 * cos(pos) + c1 * sin(pos) + c2)  # − g_j(q_j)
            return (drive - friction(vel) if friction is not None else drive) / m

        for _ in range(self.substeps):
            a1 = accel(x, v)
            v1 = v + half * a1
            a2 = accel(x + half * v, v1)
            v2 = v + half * a2
            a3 = accel(x + half * v1, v2)
            a4 = accel(x + h * v2, v + h * a3)
            x = x + h * v + h2_6 * (a1 + a2 + a3)
            v = v + sixth * (a1 + two * (a2 + a3) + a4)
        return x, v


def decoupled_steps(ctrls: Sequence[Controller], robot: Robot, reference: Step,
                    settings: SimulationSettings, q0) -> tuple[np.ndarray, np.ndarray]:
    """Each law's response of each joint to a step, the other joints held at their
    reference: every law and joint one batch of the model.

    The members (law i, joint j) are stepped together: each law's torque is one call on
    its n members, the RK4 of all of them one set of element-wise operations, so that law
    i's columns equal its run alone (:func:`decoupled_step`), bit for bit.

    Args:
        ctrls: The laws (distinct objects, on this arm's joints; each is reset first).
        robot: The arm (the plant the laws run on).
        reference: The step (:class:`~gtctlc.sim.reference.Step`).
        settings: control_dt, plant_dt, duration and saturation, as for a run.
        q0: The start pose [rad] (at rest).

    Returns:
        (t (N+1,) [s], q (N+1, L, n) [rad]): q[:, i, j] is joint j's position when it
        moves alone under law i.

    Raises:
        ArgumentError: A law given twice (its state would be stepped twice per sample).
    """
    if len({id(c) for c in ctrls}) < len(ctrls):
        raise ArgumentError(f"decoupled_steps: a law given twice among {len(ctrls)} "
                            "(pass distinct controller objects, e.g. with_gains())")
    n, laws = robot.nv, len(ctrls)
    plant = _LoneJoints(robot, reference, settings, laws)
    limit = np.tile(robot.effort_limits if settings.saturate else np.full(n, np.inf),
                    (laws, 1))
    low = -limit
    t = settings.times
    q_d, v_d, a_d = reference.evaluate(t)
    out = np.empty((t.size, laws, n))
    own = (np.arange(n), np.arange(n))  # member j's joint j
    x, v = np.tile(np.asarray(q0, dtype=float), (laws, 1)), np.zeros((laws, n))
    Q, V = np.empty((laws, n, n)), np.empty((laws, n, n))  # law i's members' states
    tau = np.empty((laws, n))
    for c in ctrls:
        c.reset()
    for k, tk in enumerate(t):
        out[k] = x
        Q[:], V[:] = q_d[k], v_d[k]
        Q[:, own[0], own[1]], V[:, own[0], own[1]] = x, v
        ref = RefSample(q_d[k][None, :], v_d[k][None, :], a_d[k][None, :])
        for i, c in enumerate(ctrls):
            tau[i] = c.torque(float(tk), Q[i], V[i], ref)[own]
        x, v = plant.advance(x, v, np.minimum(np.maximum(tau, low), limit),
                             int(tk >= reference.t0))
    return t, out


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
        alone (:func:`decoupled_steps` with one law).
    """
    t, q = decoupled_steps([ctrl], robot, reference, settings, q0)
    return t, q[:, 0]


def decoupled_overshoots(ctrls: Sequence[Controller], robot: Robot, reference: Step,
                         settings: SimulationSettings, q0) -> np.ndarray:
    """Per law and joint, the overshoot [%] of :func:`decoupled_steps` as ``stepinfo``
    defines it (past the model's own settled value, the mean of its last 5 %; NaN without
    a step), (L, n)."""
    from gtctlc.analysis.stepinfo import settled_value, step_overshoot

    _, q = decoupled_steps(ctrls, robot, reference, settings, q0)
    q0 = np.asarray(q0, dtype=float)
    return np.array([[step_overshoot(q[:, i, j], q0[j], settled_value(q[:, i, j]))
                      if reference.amplitude[j] != 0 else np.nan for j in range(q.shape[2])]
                     for i in range(q.shape[1])]).reshape(q.shape[1], q.shape[2])


def decoupled_overshoot(ctrl: Controller, robot: Robot, reference: Step,
                        settings: SimulationSettings, q0) -> np.ndarray:
    """Per joint, the overshoot [%] of :func:`decoupled_step` as ``stepinfo`` defines it
    (past the model's own settled value, the mean of its last 5 %; NaN without a step)."""
    return decoupled_overshoots([ctrl], robot, reference, settings, q0)[0]
