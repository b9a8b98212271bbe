"""A circle in task space: a frame of the arm going round, through inverse kinematics.

The circle passes through where the frame is at the start pose p₀ (the home pose), so
that the run starts on it: it is given by its centre c = p₀ + ``centre`` (an offset from
p₀ in world axes [m]), which sets the radius r = |centre|, and the unit normal n̂ of its
plane (``centre`` must lie in that plane). With u = (p₀ − c)/r and w = n̂ × u, the frame
goes round counter-clockwise about n̂ (the right-hand rule):

    p_d(t) = c + r·(cos θ(t)·u + sin θ(t)·w),

starting at rest: the angular speed θ̇ rises from 0 to Ω = 2π/period over ``ramp`` [s]
as Ω·(3s² − 2s³), s = t/ramp (θ̈ continuous, at most 1.5·Ω/ramp), then stays Ω; so
θ = Ω·ramp·(s³ − s⁴/2) during the ramp and Ω·(t − ramp/2) after it.

The joint trajectory is solved once on the run's time grid (:mod:`gtctlc.sim.ik`): each
sample by damped least squares from the second-order Taylor step q + q̇h + ½q̈h² of the
sample before (a continuation from the start pose), then q̇_d = J⁺ṗ_d and q̈_d its exact
derivative from Pinocchio's J and J̇: the IK solution's own derivatives on a 3-joint arm,
those of the minimum-norm solution on a redundant one (its null-space drift per step is
O(h³)). A 2-joint arm solves in the circle's plane, which must be the one it moves the
frame in. A time off the grid is solved from the grid sample before it. The circle is refused
(:class:`~gtctlc.errors.TrajectoryError`, naming the time and the point) where the frame
cannot reach it (residual over :data:`REACH_TOLERANCE`) or the arm passes a singular
pose (J's condition number over :data:`CONDITION_LIMIT`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.errors import TrajectoryError
from gtctlc.sim.ik import frame_jacobian, frame_position, path_rates, solve_position
from gtctlc.sim.reference import Reference, RefSample

if TYPE_CHECKING:
    from gtctlc.robot import Robot

__all__ = ["CONDITION_LIMIT", "REACH_TOLERANCE", "TaskCircle"]

#: The largest distance [m] between the frame and its point on the circle that counts
#: as reached (the solver converges to ~1e-15 m where the point is reachable).
REACH_TOLERANCE = 1e-6
#: The largest condition number σ_max/σ_min of the frame's Jacobian on the circle: past
#: it the joint speeds J⁺ṗ_d blow up (a singular pose).
CONDITION_LIMIT = 1e3


def _vector3(value, what: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise TrajectoryError(f"circle {what} = {value!r}: expected 3 finite numbers [m]")
    return arr


class TaskCircle(Reference):
    """A frame of ``robot`` going round a circle through its start position (module
    docstring), solved on the grid ``times``.

    Args:
        robot: The arm (its nominal model: the controllers track the same q_d).
        frame: The frame that goes round (a link, a tool frame …).
        start: The start pose [rad], (n,): the run's home pose.
        centre: The centre's offset from the frame's start position, world axes [m].
        normal: The plane's normal, world axes (any length > 0).
        period: Time of one turn at full speed [s], > 0.
        ramp: Time to reach full speed from rest [s], > 0.
        times: The run's sample times [s], ascending from 0.
    """

    def __init__(self, robot: Robot, frame: str, start, centre, normal=(0.0, 0.0, 1.0), *,
                 period: float, ramp: float, times: np.ndarray) -> None:
        self.start = robot.check_vector(start, "circle start pose [rad]")
        self.frame, self._robot = frame, robot
        self._frame_id = robot.frame_id(frame)
        for what, value in (("period", period), ("ramp", ramp)):
            if not (math.isfinite(value) and value > 0):
                raise TrajectoryError(f"circle {what} = {value!r}: expected a finite value "
                                      "> 0 s")
        self.period, self.ramp = float(period), float(ramp)
        offset, n = _vector3(centre, "centre"), _vector3(normal, "normal")
        self.radius = float(np.linalg.norm(offset))
        if self.radius == 0 or np.linalg.norm(n) == 0:
            raise TrajectoryError(f"circle centre = {offset.tolist()} m and normal = "
                                  f"{n.tolist()}: expected both nonzero")
        self.normal = n / np.linalg.norm(n)
        if abs(offset @ self.normal) > 1e-9 * self.radius:
            raise TrajectoryError(
                f"circle centre = {offset.tolist()} m is not in the plane of normal = "
                f"{self.normal.tolist()} (centre·n̂ = {offset @ self.normal:.4g} m): the "
                "circle passes through the frame's start position, so the centre's offset "
                "from it must lie in the circle's plane")
        self.start_point = frame_position(robot, self.start, self._frame_id)
        self.centre = self.start_point + offset
        self._u = -offset / self.radius
        self._w = np.cross(self.normal, self._u)
        if self.n < 2:
            raise TrajectoryError(f"a circle needs an arm of at least 2 joints; "
                                  f"{robot.name} has {self.n}")
        #: The task's axes: the world's, or on a 2-joint arm the circle's plane's.
        self.basis = np.eye(3) if self.n >= 3 else np.array([self._u, self._w])
        if self.n == 2:
            J = frame_jacobian(robot, self.start, self._frame_id)
            if float(np.linalg.norm(self.normal @ J)) > 1e-9 * float(np.linalg.norm(J)):
                raise TrajectoryError(
                    f"a circle of normal {self.normal.tolist()} is not in the plane the 2 "
                    f"joints of {robot.name} move frame {frame!r} in: give its plane's "
                    f"normal (the frame moves along {np.round(J.T, 4).tolist()} per rad)")
        self.times = np.asarray(times, dtype=float)
        if self.times.ndim != 1 or self.times.size == 0 or self.times[0] != 0 or np.any(
                np.diff(self.times) <= 0):
            raise TrajectoryError("circle times: expected an ascending grid from 0 s")
        self._grid = self._solve_grid()

    # ------------------------------------------------------------------ the path
    def angle(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """θ [rad], θ̇ [rad/s] and θ̈ [rad/s²] at times t [s] (module docstring)."""
        t = np.asarray(t, dtype=float)
        W, T = 2 * np.pi / self.period, self.ramp
        s = np.clip(t / T, 0.0, 1.0)
        ramping = t < T
        theta = np.where(ramping, W * T * (s**3 - s**4 / 2), W * (t - T / 2))
        rate = np.where(ramping, W * (3 * s**2 - 2 * s**3), W)
        accel = np.where(ramping, W / T * (6 * s - 6 * s**2), 0.0)
        return theta, rate, accel

    def path(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The frame's desired position [m], velocity [m/s] and acceleration [m/s²] at
        times t, each (N, 3), world axes."""
        theta, rate, accel = self.angle(t)
        c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
        radial = c * self._u + s * self._w  # from the centre to the point
        tangent = -s * self._u + c * self._w
        r = self.radius
        return (self.centre + r * radial, r * rate[:, None] * tangent,
                r * accel[:, None] * tangent - r * rate[:, None] ** 2 * radial)

    # ------------------------------------------------------------------ solving
    def _solve_grid(self) -> RefSample:
        """q_d, q̇_d, q̈_d on every grid time by continuation (module docstring)."""
        p, p_dot, p_ddot = self.path(self.times)
        out = RefSample(*(np.empty((self.times.size, self.n)) for _ in range(3)))
        q = self.start
        for k, t in enumerate(self.times):
            if k:
                h = t - self.times[k - 1]
                q = self._reach(p[k], q + out.v[k - 1] * h + 0.5 * out.a[k - 1] * h**2, t)
            out.q[k] = q
            out.v[k], out.a[k] = self._rates(q, p_dot[k], p_ddot[k], t)
        return out

    def _reach(self, target: np.ndarray, seed: np.ndarray, t: float) -> np.ndarray:
        sol = solve_position(self._robot, self._frame_id, target, seed, basis=self.basis)
        if sol.residual > REACH_TOLERANCE:
            raise TrajectoryError(
                f"the circle is out of reach of frame {self.frame!r} at t = {t:.4g} s: its "
                f"point {np.round(target, 4).tolist()} m stays {sol.residual:.3g} m away "
                f"(the IK must come within {REACH_TOLERANCE:g} m); give a smaller radius or "
                "another centre")
        return sol.q

    def _rates(self, q: np.ndarray, p_dot: np.ndarray, p_ddot: np.ndarray, t: float
               ) -> tuple[np.ndarray, np.ndarray]:
        """q̇_d and q̈_d at the pose q, refused at a singular pose."""
        rates = path_rates(self._robot, q, self._frame_id, p_dot, p_ddot, self.basis)
        if rates.condition > CONDITION_LIMIT:
            raise TrajectoryError(
                f"the circle takes the arm through a singular pose at t = {t:.4g} s "
                f"(q = {np.round(q, 4).tolist()} rad: the frame {self.frame!r}'s Jacobian "
                f"has condition number {rates.condition:.3g} > {CONDITION_LIMIT:g}); give "
                "a smaller radius or another centre")
        return rates.v, rates.a

    # ------------------------------------------------------------------ Reference
    def evaluate(self, t: np.ndarray) -> RefSample:
        t = np.asarray(t, dtype=float)
        grid = self.times
        end = grid[-1] + (grid[-1] - grid[-2] if grid.size > 1 else 0.0)
        if t.size and (t.min() < 0 or t.max() > end):
            raise TrajectoryError(f"the circle was solved on [0, {grid[-1]:g}] s; t = "
                                  f"[{t.min():g}, {t.max():g}] s leaves it")
        k = np.clip(np.searchsorted(grid, t), 0, grid.size - 1)
        k = np.where(np.abs(grid[np.maximum(k - 1, 0)] - t) < np.abs(grid[k] - t),
                     np.maximum(k - 1, 0), k)
        on = np.abs(grid[k] - t) <= 1e-12 * np.maximum(1.0, np.abs(t))
        q, v, a = (x[k] for x in self._grid)
        if np.all(on):
            return RefSample(q, v, a)
        off = np.flatnonzero(~on)
        p, p_dot, p_ddot = self.path(t[off])
        for i, j in enumerate(off):
            before = int(np.searchsorted(grid, t[j], side="right")) - 1
            q[j] = self._reach(p[i], self._taylor(before, t[j]), t[j])
            v[j], a[j] = self._rates(q[j], p_dot[i], p_ddot[i], t[j])
        return RefSample(q, v, a)

    def _taylor(self, k: int, t: float) -> np.ndarray:
        h = t - self.times[k]
        q, v, a = (x[k] for x in self._grid)
        return q + v * h + 0.5 * a * h**2

    def position_range(self) -> tuple[np.ndarray, np.ndarray]:
        """Over the solved grid [rad]."""
        return self._grid.q.min(axis=0), self._grid.q.max(axis=0)

    def describe(self) -> dict:
        return {"kind": "circle", "frame": self.frame, "start": self.start.tolist(),
                "start_point": self.start_point.tolist(), "centre": self.centre.tolist(),
                "radius": self.radius, "normal": self.normal.tolist(),
                "period": self.period, "ramp": self.ramp}
