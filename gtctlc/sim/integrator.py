"""Integrating the batch of plants over one control period, torque held.

The state of member b is x_b = [q_b, q̇_b]; the batch's state is one (2, B, n) array
x = [q, q̇] (q and q̇ each (B, n)), and the plant is ẋ = f(x) = [q̇, q̈(q, q̇, u)] with u
the torque held over the period.

* :class:`RK4`: the classical fixed-step Runge–Kutta method, ``substeps`` steps of
  h = control_dt / substeps, on the whole batch at once; :class:`LoneRK4`, the same
  steps for a run alone (one member without friction) with Pinocchio called in line.
* :class:`AdaptiveDOP853`: SciPy's adaptive ``solve_ivp`` (DOP853) per member, at the
  settings' tolerances: the reference integrator, for checking RK4, not for speed.

Every operation of RK4 is element-wise, so a member's result does not depend on the
batch it is in (a matrix product or a reduction over members could round differently
at different B).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from gtctlc.errors import ArgumentError
from gtctlc.sim.dynamics import WORLD, SharedModel
from gtctlc.sim.plant import BatchPlant
from gtctlc.sim.settings import SimulationSettings

__all__ = ["RK4", "AdaptiveDOP853", "Integrator", "LoneRK4", "make_integrator"]


class Integrator:
    """Advances the batch's state ``x`` (2, B, n) in place by one control period."""

    x: np.ndarray

    def advance(self) -> None:  # pragma: no cover - every integrator overrides it
        """x ← x(t + control_dt), the torque held at ``u``."""
        raise NotImplementedError


class RK4(Integrator):
    """Classical Runge–Kutta for ẋ = f(x) on the batch, as the textbook writes it::

        k1 = f(x)
        k2 = f(x + h/2·k1)
        k3 = f(x + h/2·k2)
        k4 = f(x + h·k3)
        x ← x + h/6·(k1 + 2(k2 + k3) + k4)

    Stage i lives in ``stages[i] = [q_i, q̇_i, q̈_i]`` (each (B, n)): its state
    x_i = [q_i, q̇_i] is ``stages[i, :2]`` and its derivative k_i = f(x_i) = [q̇_i, q̈_i]
    is ``stages[i, 1:]``, so no velocity is ever copied; stage 1's state is the state x.

    Args:
        plant: The batch of plants.
        u: The held torque buffer, (B, n) [N·m], read at every stage.
        h: The step [s].
        substeps: Steps per control period.
    """

    def __init__(self, plant: BatchPlant, u: np.ndarray, h: float, substeps: int = 1) -> None:
        self.stages = np.zeros((4, 3, plant.size, plant.n))
        self.x = self.stages[0, :2]
        self.xs = [stage[:2] for stage in self.stages]  # x_i = [q_i, q̇_i]
        self.ks = [stage[1:] for stage in self.stages]  # k_i = [q̇_i, q̈_i]
        self.f = [self.derivative(plant, u, i) for i in range(4)]
        self.substeps = range(substeps)
        # constants of the operands' shapes: a ufunc on equal shapes has the least overhead
        # (a Python float operand costs twice as much on a few numbers)
        self.h, self.half_h, self.sixth_h, self.two = (np.full_like(self.x, c) for c in
                                                       (h, h / 2, h / 6, 2.0))
        self.total = np.empty_like(self.x)
        # everything a step reads, bound once (a step is ~12 ufuncs on a few numbers: the
        # look-ups would be a tenth of it at one member)
        self._step: tuple[Any, ...] = (self.x, self.total, *self.xs[1:], *self.ks, *self.f,
                                       self.half_h, self.h, self.sixth_h, self.two)
        if substeps == 1:
            self.advance = self.step  # type: ignore[method-assign]

    def derivative(self, plant: BatchPlant, u: np.ndarray, i: int) -> Any:
        """The call writing stage i's derivative (q̈ into ``stages[i, 2]``): the plant's
        ABA with friction, the torque held in ``u``."""
        return plant.acceleration(u, self.stages[i])

    def step(self) -> None:
        """One RK4 step of h. (The ufuncs' outputs are given by position: a keyword costs
        ~0.05 µs more per call.)"""
        x, total, x2, x3, x4, k1, k2, k3, k4, f1, f2, f3, f4, half_h, h, sixth_h, two = \
            self._step
        multiply, add = np.multiply, np.add
        f1()                                                   # k1 = f(x)
        add(x, multiply(half_h, k1, x2), x2)
        f2()                                                   # k2 = f(x + h/2·k1)
        add(x, multiply(half_h, k2, x3), x3)
        f3()                                                   # k3 = f(x + h/2·k2)
        add(x, multiply(h, k3, x4), x4)
        f4()                                                   # k4 = f(x + h·k3)
        add(k2, k3, total)
        multiply(two, total, total)
        add(k1, total, total)
        add(total, k4, total)                                  # k1 + 2(k2 + k3) + k4
        add(x, multiply(sixth_h, total, total), x)

    def advance(self) -> None:
        for _ in self.substeps:
            self.step()


class LoneRK4(RK4):
    """:class:`RK4` for a run alone: a batch of one member on a model of its own, without
    friction.

    The same operations as :meth:`RK4.step`, with the stage derivative's Pinocchio call
    made in line: ``pin.aba`` on the member's rows, in the WORLD convention, with the
    model and Data of its :class:`~gtctlc.sim.dynamics.SharedModel` (exactly what the
    plant's stage call does at one member), so the same bits, without four Python calls
    per step (~0.5 µs of a ~14 µs step).

    Args:
        plant: The batch of one plant (:func:`lone_dynamics` is not None for it).
        u: The held torque buffer, (1, n) [N·m].
        h: The step [s].
        substeps: Steps per control period.
    """

    def __init__(self, plant: BatchPlant, u: np.ndarray, h: float, substeps: int = 1) -> None:
        super().__init__(plant, u, h, substeps)
        dynamics = lone_dynamics(plant)
        if dynamics is None:
            raise ArgumentError("LoneRK4 integrates one member without friction on a model "
                                f"of its own, not {plant.size} (friction: {plant.has_friction}); "
                                "use RK4")
        rows = [(stage[0, 0], stage[1, 0], stage[2, 0]) for stage in self.stages]  # q_i, q̇_i, q̈_i
        self._lone: tuple[Any, ...] = (pin.aba, dynamics.model, dynamics.data, u[0], WORLD,
                                       *rows)

    def step(self) -> None:
        """One RK4 step of h, as :meth:`RK4.step` writes it."""
        x, total, x2, x3, x4, k1, k2, k3, k4, _, _, _, _, half_h, h, sixth_h, two = self._step
        aba, model, data, u, world, (q1, v1, a1), (q2, v2, a2), (q3, v3, a3), (q4, v4, a4) = \
            self._lone
        multiply, add = np.multiply, np.add
        a1[...] = aba(model, data, q1, v1, u, world)           # k1 = f(x)
        add(x, multiply(half_h, k1, x2), x2)
        a2[...] = aba(model, data, q2, v2, u, world)           # k2 = f(x + h/2·k1)
        add(x, multiply(half_h, k2, x3), x3)
        a3[...] = aba(model, data, q3, v3, u, world)           # k3 = f(x + h/2·k2)
        add(x, multiply(h, k3, x4), x4)
        a4[...] = aba(model, data, q4, v4, u, world)           # k4 = f(x + h·k3)
        add(k2, k3, total)
        multiply(two, total, total)
        add(k1, total, total)
        add(total, k4, total)                                  # k1 + 2(k2 + k3) + k4
        add(x, multiply(sixth_h, total, total), x)


def lone_dynamics(plant: BatchPlant) -> SharedModel | None:
    """The dynamics of a run alone (one member, no friction, a model of its own), whose
    ABA :class:`LoneRK4` calls in line; None for any other batch."""
    alone = plant.size == 1 and not plant.has_friction
    return plant.dynamics if alone and isinstance(plant.dynamics, SharedModel) else None


class AdaptiveDOP853(Integrator):
    """SciPy's DOP853 over each control period, member by member.

    Each member's plant is its own Robot's :meth:`~gtctlc.robot.Robot.forward_dynamics`
    (friction included). Members whose state or held torque is no longer finite are left
    as they are (the engine stops them at its next check).
    """

    def __init__(self, plant: BatchPlant, u: np.ndarray, settings: SimulationSettings) -> None:
        self.plant, self.u, self.settings = plant, u, settings
        self.x = np.zeros((2, plant.size, plant.n))

    def advance(self) -> None:
        from scipy.integrate import solve_ivp

        s, n = self.settings, self.plant.n
        for b, robot in enumerate(self.plant.robots):
            if not (np.all(np.isfinite(self.x[:, b])) and np.all(np.isfinite(self.u[b]))):
                continue  # solve_ivp would shrink its step forever on NaN derivatives

            def f(_t, y, tau, robot=robot):
                return np.concatenate([y[n:], robot.forward_dynamics(y[:n], y[n:], tau)])

            y0 = np.concatenate([self.x[0, b], self.x[1, b]])
            sol = solve_ivp(f, (0.0, s.control_dt), y0, method="DOP853", rtol=s.rtol,
                            atol=s.atol, args=(self.u[b].copy(),))
            self.x[0, b], self.x[1, b] = sol.y[:n, -1], sol.y[n:, -1]


def make_integrator(plant: BatchPlant, u: np.ndarray, settings: SimulationSettings
                    ) -> Integrator:
    """The settings' integrator for this batch, the torque held in ``u`` (B, n) [N·m]."""
    if settings.integrator == "scipy":
        return AdaptiveDOP853(plant, u, settings)
    rk4 = RK4 if lone_dynamics(plant) is None else LoneRK4
    return rk4(plant, u, settings.control_dt / settings.substeps, settings.substeps)
