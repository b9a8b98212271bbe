"""Reference trajectories: desired joint positions, velocities and accelerations.

Every reference gives q_d [rad], q̇_d [rad/s] and q̈_d [rad/s²] at time t for any
number of joints, one sample at a time (:meth:`Reference.sample`) or for a whole time
grid at once (:meth:`Reference.evaluate`, which the simulator uses).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from gtctlc.checks import joint_vector
from gtctlc.errors import TrajectoryError

__all__ = ["POINT_TO_POINT", "Quintic", "RefSample", "Reference", "Sine", "Step"]

#: The kinds (:meth:`Reference.describe`'s ``kind``) that go to one pose and stay there,
#: whose runs the step-response metrics describe (:mod:`gtctlc.analysis.metrics`).
POINT_TO_POINT = ("step", "quintic", "trapezoid")


class RefSample(NamedTuple):
    """The reference at one instant (or on a time grid, with a leading time axis).

    Attributes:
        q: Desired positions [rad].
        v: Desired velocities [rad/s].
        a: Desired accelerations [rad/s²].
    """

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


def _vector(value, what: str, n: int | None = None) -> np.ndarray:
    """A per-joint vector (scalar broadcast); with n None, the pose that sets n."""
    return joint_vector(value, n, what, error=TrajectoryError).reshape(-1)


class Reference(ABC):
    """A desired joint trajectory for n joints."""

    #: The reference's base pose [rad], shape (n,): the step's and the quintic's start
    #: position, the sine's centre. Runs start here unless given another q0.
    start: np.ndarray
    #: Whether it goes to one pose and stays (a step, a point-to-point move): then the
    #: step-response metrics apply (:data:`POINT_TO_POINT` lists these kinds).
    point_to_point: bool = False

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.start.size)

    @abstractmethod
    def evaluate(self, t: np.ndarray) -> RefSample:
        """The reference on a time grid.

        Args:
            t: Times, shape (N,) [s].

        Returns:
            q, v, a each of shape (N, n).
        """

    def sample(self, t: float) -> RefSample:
        """The reference at one time t [s]: q, v, a each of shape (n,)."""
        q, v, a = self.evaluate(np.array([float(t)]))
        return RefSample(q[0], v[0], a[0])

    @abstractmethod
    def position_range(self) -> tuple[np.ndarray, np.ndarray]:
        """Smallest and largest desired position per joint over all time [rad]."""

    def check_limits(self, lower: np.ndarray, upper: np.ndarray,
                     joint_names: Sequence[str], units: Sequence[str] | None = None) -> None:
        """Raise :class:`TrajectoryError` if the reference leaves [lower, upper] on a joint
        (``units``: each joint's position unit for the message, default rad)."""
        if self.n != len(joint_names):
            raise TrajectoryError(
                f"reference has {self.n} joints; the robot has {len(joint_names)} "
                f"({', '.join(joint_names)})"
            )
        lo, hi = self.position_range()
        for i, name in enumerate(joint_names):
            if lo[i] < lower[i] - 1e-12 or hi[i] > upper[i] + 1e-12:
                u = "rad" if units is None else units[i]
                raise TrajectoryError(
                    f"reference on joint {name!r} spans [{lo[i]:.4g}, {hi[i]:.4g}] {u}, "
                    f"outside the joint limits [{lower[i]:.4g}, {upper[i]:.4g}] {u}"
                )

    def describe(self) -> dict:
        """A JSON/TOML-friendly description of the reference."""
        return {"kind": type(self).__name__.lower()}


class Step(Reference):
    """A step of given amplitude on every joint: q_d = start + amplitude·1(t ≥ t0).

    Args:
        start: Position before the step [rad], shape (n,) (the home pose).
        amplitude: Step size [rad], scalar or (n,).
        t0: Step time [s], ≥ 0.
    """

    point_to_point = True

    def __init__(self, start, amplitude=1.0, t0: float = 0.0) -> None:
        self.start = _vector(start, "step start")
        self.amplitude = _vector(amplitude, "step amplitude", self.n)
        if not (np.isfinite(t0) and t0 >= 0):
            raise TrajectoryError(f"step time t0 = {t0!r} must be a finite value ≥ 0 s")
        self.t0 = float(t0)

    @property
    def final(self) -> np.ndarray:
        """Position after the step [rad]."""
        return self.start + self.amplitude

    def evaluate(self, t: np.ndarray) -> RefSample:
        t = np.asarray(t, dtype=float)
        after = (t >= self.t0)[:, None]
        q = self.start + self.amplitude * after
        zeros = np.zeros_like(q)
        return RefSample(q, zeros, zeros.copy())

    def position_range(self) -> tuple[np.ndarray, np.ndarray]:
        return np.minimum(self.start, self.final), np.maximum(self.start, self.final)

    def describe(self) -> dict:
        return {"kind": "step", "start": self.start.tolist(),
                "amplitude": self.amplitude.tolist(), "t0": self.t0}


class Quintic(Reference):
    """A rest-to-rest quintic from ``start`` to ``goal`` over ``duration`` from ``t0``.

    q_d = start + (goal − start)·(10s³ − 15s⁴ + 6s⁵), s = (t − t0)/duration ∈ [0, 1],
    with zero velocity and acceleration at both ends.

    Args:
        start: Initial position [rad], (n,).
        goal: Final position [rad], (n,) or scalar.
        duration: Transfer time [s], > 0.
        t0: Start time [s], ≥ 0.
    """

    point_to_point = True

    def __init__(self, start, goal, duration: float, t0: float = 0.0) -> None:
        self.start = _vector(start, "quintic start")
        self.goal = _vector(goal, "quintic goal", self.n)
        if not (np.isfinite(duration) and duration > 0):
            raise TrajectoryError(f"quintic duration = {duration!r} must be a finite value > 0 s")
        if not (np.isfinite(t0) and t0 >= 0):
            raise TrajectoryError(f"quintic t0 = {t0!r} must be a finite value ≥ 0 s")
        self.duration = float(duration)
        self.t0 = float(t0)

    def evaluate(self, t: np.ndarray) -> RefSample:
        T = self.duration
        s = np.clip((np.asarray(t, dtype=float) - self.t0) / T, 0.0, 1.0)[:, None]
        d = self.goal - self.start
        pos = 10 * s**3 - 15 * s**4 + 6 * s**5
        vel = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        acc = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        return RefSample(self.start + d * pos, d * vel, d * acc)

    def position_range(self) -> tuple[np.ndarray, np.ndarray]:
        return np.minimum(self.start, self.goal), np.maximum(self.start, self.goal)

    def describe(self) -> dict:
        return {"kind": "quintic", "start": self.start.tolist(), "goal": self.goal.tolist(),
                "duration": self.duration, "t0": self.t0}


class Sine(Reference):
    """q_d = start + amplitude·sin(2π·frequency·t + phase).

    Args:
        start: Centre position [rad], (n,).
        amplitude: Amplitude [rad], scalar or (n,).
        frequency: Frequency [Hz], scalar or (n,), > 0.
        phase: Phase [rad], scalar or (n,).
    """

    def __init__(self, start, amplitude=0.5, frequency=0.5, phase=0.0) -> None:
        self.start = _vector(start, "sine centre")
        self.amplitude = _vector(amplitude, "sine amplitude", self.n)
        self.frequency = _vector(frequency, "sine frequency", self.n)
        self.phase = _vector(phase, "sine phase", self.n)
        if np.any(self.frequency <= 0):
            raise TrajectoryError(f"sine frequency {self.frequency.tolist()} must be > 0 Hz")

    def evaluate(self, t: np.ndarray) -> RefSample:
        w = 2 * np.pi * self.frequency
        arg = np.asarray(t, dtype=float)[:, None] * w + self.phase
        A = self.amplitude
        return RefSample(self.start + A * np.sin(arg), A * w * np.cos(arg),
                         -A * w**2 * np.sin(arg))

    def position_range(self) -> tuple[np.ndarray, np.ndarray]:
        a = np.abs(self.amplitude)
        return self.start - a, self.start + a

    def describe(self) -> dict:
        return {"kind": "sine", "start": self.start.tolist(),
                "amplitude": self.amplitude.tolist(), "frequency": self.frequency.tolist(),
                "phase": self.phase.tolist()}
