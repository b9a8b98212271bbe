"""Position inverse kinematics of a frame, and the joint motion that follows a task path.

Everything is Pinocchio's: the frame's placement (``framesForwardKinematics``), its
Jacobian J(q) = ∂p/∂q and that Jacobian's time variation J̇(q, q̇)
(``computeJointJacobiansTimeVariation``), both in ``LOCAL_WORLD_ALIGNED`` axes, whose
linear rows give the velocity ṗ = J·q̇ of the frame's origin in world axes, and
p̈ = J·q̈ + J̇·q̇.

* :func:`solve_position`: damped least squares (Levenberg-Marquardt), Δq =
  Jᵀ(JJᵀ + λ²I)⁻¹(p_d − p(q)) from a seed until the residual stops falling.
* :func:`path_rates`: q̇ and q̈ of the minimum-norm flow q̇ = J⁺ṗ_d, J⁺ = Jᵀ(JJᵀ)⁻¹,
  differentiated exactly: q̈ = J⁺(p̈_d − J̇q̇) + (I − J⁺J)·J̇ᵀ(JJᵀ)⁻¹ṗ_d. For an arm with
  as many joints as task coordinates (J square) this is the derivative of the IK
  solution itself, q̇ = J⁻¹ṗ_d and q̈ = J⁻¹(p̈_d − J̇q̇); for a redundant arm it is the
  derivative of the solution that follows that flow (the one a continuation of
  minimum-norm Newton steps tracks).

Both take the task's axes (``basis``): the world's three, or for a 2-joint arm the two
axes of the plane it moves the frame in.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from gtctlc.robot import Robot

__all__ = ["DAMPING", "IkSolution", "PathRates", "frame_jacobian", "frame_position",
           "jacobian_rate", "path_rates", "solve_position"]

#: The damping λ of the least-squares steps [m]: small beside the arm's Jacobian
#: (steps are Gauss-Newton where the arm is well conditioned), it bounds the step near a
#: singular pose.
DAMPING = 1e-4


class IkSolution(NamedTuple):
    """A joint pose and how far its frame is from the target.

    Attributes:
        q: Joint positions [rad], (n,).
        residual: |p_d − p(q)| [m].
    """

    q: np.ndarray
    residual: float


def frame_position(robot: Robot, q: np.ndarray, frame_id: int) -> np.ndarray:
    """The frame's origin in world axes [m], (3,)."""
    pin.framesForwardKinematics(robot.model, robot.data, q)
    return np.array(robot.data.oMf[frame_id].translation)


def frame_jacobian(robot: Robot, q: np.ndarray, frame_id: int) -> np.ndarray:
    """J(q) = ∂p/∂q of the frame's origin, world axes [m/rad], (3, n)."""
    J = pin.computeFrameJacobian(robot.model, robot.data, q, frame_id,
                                 pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return np.array(J[:3])


def jacobian_rate(robot: Robot, q: np.ndarray, v: np.ndarray, frame_id: int) -> np.ndarray:
    """J̇(q, q̇) = dJ/dt of :func:`frame_jacobian` along q̇ [m/(rad·s)], (3, n)."""
    pin.computeJointJacobiansTimeVariation(robot.model, robot.data, q, v)
    pin.updateFramePlacements(robot.model, robot.data)
    dJ = pin.getFrameJacobianTimeVariation(robot.model, robot.data, frame_id,
                                           pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return np.array(dJ[:3])


def solve_position(robot: Robot, frame_id: int, target: np.ndarray, seed: np.ndarray, *,
                   basis: np.ndarray | None = None, tolerance: float = 1e-13,
                   iterations: int = 100) -> IkSolution:
    """The pose nearest ``seed`` whose frame origin is at ``target`` [m], by damped least
    squares (Levenberg-Marquardt: a step that does not reduce the residual is retried
    with ten times the damping, a step that does lowers it again). It stops at
    ``tolerance`` [m], or where no damping up to 1 m reduces the residual (an
    unreachable target: the residual says how far it stayed).

    Args:
        basis: The task's axes, (m, 3) orthonormal rows (default: the world's three):
            the steps solve for p's components along them (a 2-joint arm: the two axes of
            its plane); the residual is always the whole distance.
    """
    B = np.eye(3) if basis is None else basis
    q = np.array(seed, dtype=float)
    err = target - frame_position(robot, q, frame_id)
    best, damping = float(np.linalg.norm(err)), DAMPING
    J = None
    for _ in range(iterations):
        if best <= tolerance or damping > 1.0:
            break
        J = B @ frame_jacobian(robot, q, frame_id) if J is None else J
        step = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(B.shape[0]), B @ err)
        trial = q + step
        err_trial = target - frame_position(robot, trial, frame_id)
        size = float(np.linalg.norm(err_trial))
        if size < best:
            q, err, best = trial, err_trial, size
            damping, J = max(damping / 10, DAMPING), None
        else:
            damping *= 10
    return IkSolution(q, best)


class PathRates(NamedTuple):
    """The joint motion that follows the frame's path at one pose.

    Attributes:
        v: q̇ = J⁺ṗ_d [rad/s], (n,).
        a: q̈ [rad/s²], (n,) (module docstring).
        condition: σ_max/σ_min of J at this pose (large near a singular pose).
    """

    v: np.ndarray
    a: np.ndarray
    condition: float


def path_rates(robot: Robot, q: np.ndarray, frame_id: int, p_dot: np.ndarray,
               p_ddot: np.ndarray, basis: np.ndarray | None = None) -> PathRates:
    """q̇ = J⁺ṗ_d and q̈ = J⁺(p̈_d − J̇q̇) + (I − J⁺J)J̇ᵀ(JJᵀ)⁻¹ṗ_d at the pose q
    (module docstring), J̇ taken along that q̇.

    Args:
        robot: The arm.
        q: The pose [rad], (n,), on the path.
        frame_id: The frame's id.
        p_dot: The path's velocity there [m/s], (3,).
        p_ddot: Its acceleration [m/s²], (3,).
        basis: The task's axes (m, 3), as :func:`solve_position`'s: J, J̇, ṗ_d and p̈_d
            are taken along them.
    """
    B = np.eye(3) if basis is None else basis
    J, p_dot, p_ddot = B @ frame_jacobian(robot, q, frame_id), B @ p_dot, B @ p_ddot
    JJt = J @ J.T
    eig = np.linalg.eigvalsh(JJt)  # σ² ascending
    condition = float(np.sqrt(eig[-1] / eig[0])) if eig[0] > 1e-14 * eig[-1] else math.inf
    if not math.isfinite(condition):  # singular to working precision: no rates
        return PathRates(np.full(q.size, math.nan), np.full(q.size, math.nan), condition)
    inv = np.linalg.inv(JJt)
    y = inv @ p_dot  # (JJᵀ)⁻¹ṗ
    v = J.T @ y
    J_dot = B @ jacobian_rate(robot, q, v, frame_id)
    drift = J_dot.T @ y  # J̇ᵀ(JJᵀ)⁻¹ṗ
    a = J.T @ (inv @ (p_ddot - J_dot @ v)) + drift - J.T @ (inv @ (J @ drift))
    return PathRates(v, a, condition)
