"""Can the arm follow a reference? The checks a reference passes before a run.

:func:`check_reference` evaluates the reference once on the run's time grid and raises
:class:`~gtctlc.errors.TrajectoryError` (a config error: one line, exit 2 on the
command line), naming the joint, the time and what was expected, where

* the reference has another number of joints than the arm;
* it leaves the joint limits (a step or point-to-point move: anywhere, its whole range;
  any other: at a sample of the run);
* it does not start where the run starts, at rest at q0 (every kind but the step, whose
  jump is its point): |q_d(0) − q0| > :data:`REST_POSITION` or |q̇_d(0)| >
  :data:`REST_VELOCITY`;
* it asks a joint for more than ``velocity_factor`` × its URDF velocity limit (joints
  without one, 0 or inf in the URDF, are not checked);
* (``torque = True``, for a run whose torque saturates) the torque that follows it
  exactly on the nominal model, τ = M(q_d)q̈_d + C(q_d, q̇_d)q̇_d + g(q_d) + friction
  (RNEA), exceeds an effort limit: no controller could track it. A step's torque is
  gravity at the start and at the goal, which the gain rules check
  (:func:`gtctlc.gains.auto.check_torque_room`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.errors import TrajectoryError
from gtctlc.robot.units import joint_units
from gtctlc.sim.reference import Reference, Step

if TYPE_CHECKING:
    from gtctlc.robot import Robot

__all__ = ["REST_POSITION", "REST_VELOCITY", "check_reference"]

#: The largest |q_d(0) − q0| [rad] that counts as starting where the run starts.
REST_POSITION = 1e-9
#: The largest |q̇_d(0)| [rad/s] that counts as a start at rest: an initial velocity
#: error this small moves the arm by less than 1e-4·(1/λ) rad for a bandwidth λ.
REST_VELOCITY = 1e-4

#: How each kind starts at rest, said where one does not.
_REST_HINTS = {
    "sine": "kind 'sine' starts on its centre with q̇_d(0) = A·2πf·cos φ (never at rest "
            "at the home pose): use kind = 'sines', whose phases default to a start at rest",
    "sines": "give phases whose velocities cancel at t = 0 (Σ_k A_k·2πf_k·cos φ_k = 0; "
             "every phase −π/2, the default, starts each component at rest)",
    "fourier": "make each joint's coefficients a sum to 0 (q̇_d(0) = Σ_l a_jl)",
}


def check_reference(reference: Reference, robot: Robot, times: np.ndarray, *,
                    q0: np.ndarray, velocity_factor: float = 1.0,
                    torque: bool = True) -> None:
    """Raise :class:`TrajectoryError` if the arm cannot follow ``reference`` from rest at
    ``q0`` over ``times`` (module docstring).

    Args:
        reference: The reference.
        robot: The nominal arm (limits, dynamics).
        times: The run's sample times [s].
        q0: Where the run starts [rad], at rest.
        velocity_factor: The share of the URDF velocity limits the reference may use.
        torque: Check the effort limits (for a run that saturates its torque).
    """
    names = robot.joint_names
    if reference.point_to_point:  # its range in closed form, the existing messages
        reference.check_limits(robot.lower_limits, robot.upper_limits, names,
                               [u.position for u in joint_units(robot.model)])
    elif reference.n != len(names):
        raise TrajectoryError(f"reference has {reference.n} joints; the robot has "
                              f"{len(names)} ({', '.join(names)})")
    times = np.asarray(times, dtype=float)
    q, v, a = reference.evaluate(times)
    kind = reference.describe()["kind"]
    _within(q, times, robot.lower_limits, robot.upper_limits, names, kind)
    if not isinstance(reference, Step):
        _at_rest(q[0], v[0], np.asarray(q0, dtype=float), names, kind)
    _velocities(v, times, robot.velocity_limits, velocity_factor, names, kind)
    if torque and not isinstance(reference, Step):
        _torques(robot, q, v, a, times, kind)


def _refuse(bad: np.ndarray, names: Sequence[str], kind: str,
            why: Callable[[int, int], str]) -> None:
    """Raise at the first (sample k, joint j) where the (N, n) mask ``bad`` holds:
    "reference (kind) on joint 'name' <why(k, j)>"."""
    if np.any(bad):
        k, j = (int(x) for x in np.argwhere(bad)[0])
        raise TrajectoryError(f"reference ({kind}) on joint {names[j]!r} {why(k, j)}")


def _within(q, times, lower, upper, names: Sequence[str], kind: str) -> None:
    def beyond(bound: np.ndarray, side: str) -> Callable[[int, int], str]:
        return lambda k, j: (f"reaches {q[k, j]:.4g} rad at t = {times[k]:.4g} s, {side} "
                             f"joint limit {bound[j]:.4g} rad")

    _refuse(q < lower - 1e-12, names, kind, beyond(lower, "below the lower"))
    _refuse(q > upper + 1e-12, names, kind, beyond(upper, "above the upper"))


def _at_rest(q: np.ndarray, v: np.ndarray, q0: np.ndarray, names: Sequence[str],
             kind: str) -> None:
    off = np.abs(q - q0) > REST_POSITION
    moving = np.abs(v) > REST_VELOCITY
    if not (np.any(off) or np.any(moving)):
        return
    hint = _REST_HINTS.get(kind, "")
    if np.any(off):
        j = int(np.argmax(off))
        said = f"starts at q_d(0) = {q[j]:.6g} rad on joint {names[j]!r}, not at {q0[j]:.6g}"
    else:
        j = int(np.argmax(moving))
        said = f"starts moving: q̇_d(0) = {v[j]:.4g} rad/s on joint {names[j]!r}"
    raise TrajectoryError(
        f"reference ({kind}) {said}, and the run starts at rest at the home pose "
        f"(|q_d(0) − q0| ≤ {REST_POSITION:g} rad and |q̇_d(0)| ≤ {REST_VELOCITY:g} rad/s "
        f"expected){'; ' + hint if hint else ''}")


def _velocities(v, times, limits, factor: float, names: Sequence[str], kind: str) -> None:
    if not (math.isfinite(factor) and factor > 0):
        raise TrajectoryError(f"velocity_limit_factor = {factor!r}: expected a finite "
                              "number > 0")
    limited = (limits > 0) & np.isfinite(limits)
    bad = limited & (np.abs(v) > factor * limits * (1 + 1e-12))
    _refuse(bad, names, kind, lambda k, j: (
        f"needs |q̇_d| = {abs(v[k, j]):.4g} rad/s at t = {times[k]:.4g} s, over {factor:g} × "
        f"its URDF velocity limit {limits[j]:.4g} rad/s (reference.velocity_limit_factor = "
        f"{factor:g}): slow the reference down, or allow a larger factor"))


def _torques(robot: Robot, q, v, a, times, kind: str) -> None:
    limits = robot.effort_limits
    limited = (limits > 0) & np.isfinite(limits)
    if not np.any(limited):
        return
    tau = np.array([robot.inverse_dynamics(qk, vk, ak) + robot.friction_torque(vk)
                    for qk, vk, ak in zip(q, v, a, strict=True)])
    _refuse(limited & (np.abs(tau) > limits), robot.joint_names, kind, lambda k, j: (
        f"needs τ = {tau[k, j]:.4g} N·m at t = {times[k]:.4g} s to be followed exactly on "
        f"the nominal model (M(q_d)q̈_d + C q̇_d + g + friction), over its effort limit "
        f"{limits[j]:.4g} N·m: no controller can track it; slow it down or shrink it"))
