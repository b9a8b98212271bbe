"""A ``[reference]`` table made concrete: the reference of a run, checked on the arm.

:func:`reference_from_config` is a function of a :class:`~gtctlc.config.ReferenceConfig`,
the arm, the home pose and the simulation settings alone, so that anything carrying its
own reference table (a scenario) builds it the same way. Every kind is relative to the
home pose and starts there at rest (a step jumps), and every one is checked
(:func:`gtctlc.sim.reference_checks.check_reference`): the joint limits, the start at
rest, the URDF velocity limits times ``velocity_limit_factor``, and (with the torque
saturated) the effort limits against the torque that follows it exactly. A reference
the arm cannot follow is a :class:`~gtctlc.errors.TrajectoryError`, a config error.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.sim.reference import Quintic, Reference, Sine, Step
from gtctlc.sim.reference_checks import check_reference

if TYPE_CHECKING:
    from gtctlc.config import ReferenceConfig
    from gtctlc.robot import Robot
    from gtctlc.sim.settings import SimulationSettings

__all__ = ["reference_from_config"]


def reference_from_config(rc: ReferenceConfig, robot: Robot, home: np.ndarray,
                          settings: SimulationSettings) -> Reference:
    """The reference a table describes, from ``home`` [rad], checked on ``robot`` over
    the runs' time grid (module docstring).

    Raises:
        TrajectoryError: a reference the arm cannot follow, or bad parameters (naming
            the key, the joint and the time).
        RobotError: a per-joint value of the wrong length, an unknown frame.
    """
    home = np.asarray(home, dtype=float)
    ref = _BUILDERS[rc.kind](rc, robot, home, settings)
    check_reference(ref, robot, settings.times, q0=home,
                    velocity_factor=rc.velocity_limit_factor, torque=settings.saturate)
    return ref


def _step(rc: ReferenceConfig, robot: Robot, home: np.ndarray, _s) -> Reference:
    return Step(home, rc.amplitude, rc.t0)


def _quintic(rc: ReferenceConfig, robot: Robot, home: np.ndarray, _s) -> Reference:
    amp = robot.check_vector(rc.amplitude, "reference.amplitude")
    return Quintic(home, home + amp, rc.duration, rc.t0)


def _trapezoid(rc: ReferenceConfig, robot: Robot, home: np.ndarray, _s) -> Reference:
    from gtctlc.sim.trapezoid import Trapezoid

    goal = home + robot.check_vector(rc.amplitude, "reference.amplitude")
    v = (None if rc.max_velocity is None else
         robot.check_vector(rc.max_velocity, "reference.max_velocity [rad/s]",
                            sign="positive"))
    a = (None if rc.max_acceleration is None else
         robot.check_vector(rc.max_acceleration, "reference.max_acceleration [rad/s²]",
                            sign="positive"))
    if v is not None and a is not None:
        return Trapezoid.time_optimal(home, goal, v, a, rc.t0)
    return Trapezoid.timed(home, goal, rc.duration, v, a, rc.t0, names=robot.joint_names)


def _sine(rc: ReferenceConfig, robot: Robot, home: np.ndarray, _s) -> Reference:
    return Sine(home, rc.amplitude, rc.frequency, rc.phase)


def _sines(rc: ReferenceConfig, robot: Robot, home: np.ndarray, _s) -> Reference:
    from gtctlc.sim.periodic import SumOfSines

    assert rc.sines is not None  # the config requires them
    each = [(robot.check_vector(c.amplitude, f"reference.sines[{k}].amplitude [rad]"),
             robot.check_vector(c.frequency, f"reference.sines[{k}].frequency [Hz]",
                                sign="positive"),
             robot.check_vector(c.phase, f"reference.sines[{k}].phase [rad]"))
            for k, c in enumerate(rc.sines)]
    amplitudes, frequencies, phases = (list(x) for x in zip(*each, strict=True))
    return SumOfSines(home, amplitudes, frequencies, phases)


def _fourier(rc: ReferenceConfig, robot: Robot, home: np.ndarray, _s) -> Reference:
    from gtctlc.sim.periodic import FourierSeries

    assert rc.base_frequency is not None  # the config requires it
    return FourierSeries(home, rc.base_frequency, rc.a, rc.b)


def _circle(rc: ReferenceConfig, robot: Robot, home: np.ndarray,
            settings: SimulationSettings) -> Reference:
    from gtctlc.sim.circle import TaskCircle

    assert rc.frame is not None and rc.period is not None and rc.ramp is not None
    return TaskCircle(robot, rc.frame, home, rc.centre, rc.normal, period=rc.period,
                      ramp=rc.ramp, times=settings.times)


_BUILDERS: dict[str, Callable[..., Reference]] = {
    "step": _step, "quintic": _quintic, "trapezoid": _trapezoid, "sine": _sine,
    "sines": _sines, "fourier": _fourier, "circle": _circle}
