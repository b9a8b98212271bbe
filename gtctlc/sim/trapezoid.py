"""The trapezoidal velocity profile: rest to rest with bounded velocity and acceleration.

Each joint j travels D_j = goal_j − start_j from ``t0`` in three phases (the standard
"linear segment with parabolic blends"): it accelerates at a_j for t_a,j, cruises at
v_j, and decelerates at a_j for t_a,j, arriving at t0 + T_j with

    v_j = a_j·t_a,j,   |D_j| = v_j·(T_j − t_a,j),   T_j ≥ 2·t_a,j.

With T_j = 2·t_a,j there is no cruise: the profile is a triangle. The phases follow from
what is given (:meth:`Trapezoid.time_optimal` and :meth:`Trapezoid.timed`):

* the largest velocity v_max and acceleration a_max: each joint as fast as they allow,
  t_a = v_max/a_max and T = |D|/v_max + v_max/a_max; a triangle with t_a = √(|D|/a_max)
  and a peak velocity √(|D|·a_max) < v_max when |D| < v_max²/a_max (the joints arrive at
  different times);
* a duration T (every joint arrives at t0 + T) and a_max: v = (a_max·T −
  √(a_max²T² − 4·a_max·|D|))/2, possible only where a_max ≥ 4|D|/T² (the triangle);
* T and v_max: t_a = T − |D|/v_max, a = v_max/t_a, possible where |D|/T < v_max ≤ 2|D|/T;
* T alone: the blends take a third of the move each, v = 1.5·|D|/T, a = 4.5·|D|/T².

The acceleration jumps at the phase boundaries (it is piecewise constant); position and
velocity are continuous.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gtctlc.checks import joint_vector
from gtctlc.errors import TrajectoryError
from gtctlc.sim.reference import Reference, RefSample

__all__ = ["Trapezoid"]


class Trapezoid(Reference):
    """A rest-to-rest trapezoidal velocity profile per joint (module docstring).

    Build it with :meth:`time_optimal` or :meth:`timed`; the constructor takes the
    phases themselves.

    Args:
        start: Initial position [rad], (n,).
        goal: Final position [rad], (n,) or scalar.
        blend: Acceleration (and deceleration) time t_a per joint [s], ≥ 0.
        duration: Transfer time T per joint [s], ≥ 2·blend (> 0 where the joint moves).
        t0: Start time [s], ≥ 0.
    """

    point_to_point = True

    def __init__(self, start, goal, blend, duration, t0: float = 0.0) -> None:
        self.start = _vector(start, "trapezoid start")
        self.goal = _vector(goal, "trapezoid goal", self.n)
        self.blend = _vector(blend, "trapezoid blend time [s]", self.n)
        self.duration = _vector(duration, "trapezoid duration [s]", self.n)
        if not (math.isfinite(t0) and t0 >= 0):
            raise TrajectoryError(f"trapezoid t0 = {t0!r} must be a finite value ≥ 0 s")
        self.t0 = float(t0)
        moves = self.goal != self.start
        bad = (self.blend < 0) | (self.duration < 2 * self.blend * (1 - 1e-12)) | (
            moves & ((self.duration <= 0) | (self.blend <= 0)))
        if np.any(bad):
            j = int(np.argmax(bad))
            raise TrajectoryError(
                f"trapezoid on joint {j + 1}: blend {self.blend[j]:g} s and duration "
                f"{self.duration[j]:g} s; expected 0 < blend ≤ duration/2")
        self.blend = np.minimum(self.blend, self.duration / 2)
        distance = np.abs(self.goal - self.start)
        cruise = self.duration - self.blend
        self.peak_velocity = np.divide(distance, cruise, out=np.zeros(self.n),
                                       where=cruise > 0)
        self.acceleration = np.divide(self.peak_velocity, self.blend, out=np.zeros(self.n),
                                      where=self.blend > 0)

    @classmethod
    def time_optimal(cls, start, goal, max_velocity, max_acceleration,
                     t0: float = 0.0) -> Trapezoid:
        """Each joint as fast as v_max [rad/s] and a_max [rad/s²] allow (a triangle
        where the move is shorter than v_max²/a_max)."""
        start = _vector(start, "trapezoid start")
        goal = _vector(goal, "trapezoid goal", start.size)
        d = np.abs(goal - start)
        v = _vector(max_velocity, "trapezoid max_velocity [rad/s]", start.size, "positive")
        a = _vector(max_acceleration, "trapezoid max_acceleration [rad/s²]", start.size,
                    "positive")
        triangle = d < v**2 / a
        blend = np.where(triangle, np.sqrt(d / a), v / a)
        duration = np.where(triangle, 2 * blend, d / v + v / a)
        return cls(start, goal, blend, duration, t0)

    @classmethod
    def timed(cls, start, goal, duration: float, max_velocity=None, max_acceleration=None,
              t0: float = 0.0, names: Sequence[str] | None = None) -> Trapezoid:
        """Every joint arriving at t0 + duration [s]: accelerating at max_acceleration
        [rad/s²] (its cruise velocity follows), or cruising at max_velocity [rad/s] (its
        blend follows), or (neither given) with blends of a third of the move each.

        Args:
            names: Joint names for the messages (default: joint 1, 2 …).

        Raises:
            TrajectoryError: both given, or a value the move cannot keep in time (naming
                the joint and the bound that would do).
        """
        start = _vector(start, "trapezoid start")
        goal = _vector(goal, "trapezoid goal", start.size)
        d = np.abs(goal - start)
        if not (math.isfinite(duration) and duration > 0):
            raise TrajectoryError(f"trapezoid duration = {duration!r} must be a finite "
                                  "value > 0 s")
        T = float(duration)
        label = _labels(names, start.size)
        if max_velocity is not None and max_acceleration is not None:
            raise TrajectoryError("a trapezoid with a duration takes max_velocity or "
                                  "max_acceleration, not both (both and no duration: the "
                                  "time-optimal profile)")
        moves = d > 0
        if max_acceleration is not None:
            a = _vector(max_acceleration, "trapezoid max_acceleration [rad/s²]", start.size,
                        "positive")
            least = 4 * d / T**2  # the triangle's
            _refuse(moves & (a < least * (1 - 1e-12)), label, lambda j: (
                f"needs max_acceleration ≥ {least[j]:.4g} rad/s² to travel {d[j]:.4g} rad "
                f"in duration = {T:g} s (the triangle)"))
            v = (a * T - np.sqrt(np.maximum(a**2 * T**2 - 4 * a * d, 0.0))) / 2
            blend = v / a
        elif max_velocity is not None:
            v = _vector(max_velocity, "trapezoid max_velocity [rad/s]", start.size,
                        "positive")
            _refuse(moves & ((v * T <= d) | (v > 2 * d / T * (1 + 1e-12))), label,
                    lambda j: (f"cruises at max_velocity = {v[j]:.4g} rad/s: to travel "
                               f"{d[j]:.4g} rad in duration = {T:g} s it must lie in "
                               f"({d[j] / T:.4g}, {2 * d[j] / T:.4g}] rad/s (the upper "
                               "end the triangle)"))
            blend = np.where(moves, T - np.divide(d, v), 0.0)
        else:
            blend = np.full(start.size, T / 3)
        return cls(start, goal, blend, np.full(start.size, T), t0)

    @property
    def final(self) -> np.ndarray:
        """Position at the end of the move [rad]."""
        return self.goal.copy()

    def evaluate(self, t: np.ndarray) -> RefSample:
        tau = np.asarray(t, dtype=float)[:, None] - self.t0
        ta, T, v, a = self.blend, self.duration, self.peak_velocity, self.acceleration
        sign = np.sign(self.goal - self.start)
        rising = (tau >= 0) & (tau < ta)
        cruising = (tau >= ta) & (tau < T - ta)
        falling = (tau >= np.maximum(T - ta, ta)) & (tau < T)
        after = tau >= T
        left = T - tau
        travel = np.select([rising, cruising, falling, after],
                           [0.5 * a * tau**2, 0.5 * a * ta**2 + v * (tau - ta),
                            v * (T - ta) - 0.5 * a * left**2, v * (T - ta)], 0.0)
        speed = np.select([rising, cruising, falling], [a * tau, v, a * left], 0.0)
        accel = np.select([rising, falling], [a, -a], 0.0)
        return RefSample(self.start + sign * travel, sign * speed, sign * accel)

    def position_range(self) -> tuple[np.ndarray, np.ndarray]:
        return np.minimum(self.start, self.goal), np.maximum(self.start, self.goal)

    def describe(self) -> dict:
        return {"kind": "trapezoid", "start": self.start.tolist(), "goal": self.goal.tolist(),
                "t0": self.t0, "blend": self.blend.tolist(),
                "duration": self.duration.tolist(),
                "peak_velocity": self.peak_velocity.tolist(),
                "acceleration": self.acceleration.tolist()}


def _vector(value, what: str, n: int | None = None, sign=None) -> np.ndarray:
    return joint_vector(value, n, what, error=TrajectoryError, sign=sign).reshape(-1)


def _labels(names: Sequence[str] | None, n: int) -> list[str]:
    return [repr(x) for x in names] if names is not None else [str(j + 1) for j in range(n)]


def _refuse(bad: np.ndarray, label: list[str], why) -> None:
    """Raise for the first joint where ``bad`` holds, ``why(j)`` saying what it needs."""
    if np.any(bad):
        j = int(np.argmax(bad))
        raise TrajectoryError(f"trapezoid on joint {label[j]} {why(j)}; give another value "
                              "or another duration")
