"""The plant of a realistic loop, and RK4 on its state [q, q̇, τ_a].

At every RK4 stage, for every member (element-wise over the batch):

    base    = τ_a (a member with a lag) or u (the command due, held)
    acting  = ripple(envelope(base; q̇); q)            (:mod:`gtctlc.sim.actuation`)
    q̈       = ABA(q, q̇, acting + d − r(q̇))             (d the disturbance, r the friction)
    τ̇_a     = (u − τ_a)/T_a

(:mod:`gtctlc.sim.friction` for r). A member without realism gets q̈ = ABA(q, q̇, u + d −
r_robot(q̇)), the ideal loop's operations, so its bits. :class:`DriveRK4` is the
engine's RK4 (:class:`~gtctlc.sim.integrator.RK4`, the same operations on [q, q̇]) with
τ_a as further state, integrated by the same stages, and with a step of its own per
member for a period split by jitter (:meth:`DriveRK4.set_step`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from gtctlc.sim.actuation import BatchActuation
from gtctlc.sim.friction import JointFriction
from gtctlc.sim.integrator import RK4
from gtctlc.sim.plant import BatchPlant

__all__ = ["DrivePlant", "DriveRK4"]


class DrivePlant:
    """B plants with their actuators and friction.

    Args:
        plant: The batch's arms (their batched ABA, effort limits).
        actuation: The members' actuators.
        friction: The members' friction.
        disturbance: The disturbance held over the period, (B, n) [N·m], or None.
    """

    def __init__(self, plant: BatchPlant, actuation: BatchActuation, friction: JointFriction,
                 disturbance: np.ndarray | None) -> None:
        self.plant, self.actuation, self.friction = plant, actuation, friction
        self.disturbance = disturbance
        self.lagged = bool(actuation.lagged.any())

    def stage(self, u: np.ndarray, stage: np.ndarray, lag: np.ndarray | None
              ) -> Callable[[], None]:
        """The call writing one RK4 stage's derivatives.

        Args:
            u: The command due, held over the period, (B, n) [N·m] (read at every call).
            stage: The stage buffer [q, q̇, q̈], (3, B, n): reads q [rad] and q̇ [rad/s],
                writes q̈ [rad/s²].
            lag: The stage's [τ_a, τ̇_a], (2, B, n) [N·m, N·m/s]: reads τ_a, writes τ̇_a;
                None when no member has a lag.
        """
        q, v, a = stage
        act = self.actuation
        mixed = lag is not None and not act.lagged.all()  # some members without a lag
        base = u if lag is None else np.empty_like(u) if mixed else lag[0]
        acting = np.empty_like(u) if act.shapes else base
        shape = act.bind(q, v, base, acting) if act.shapes else None
        total = acting if self.disturbance is None else np.empty_like(u)
        applied = np.empty_like(u) if self.friction.any else total
        r_out = np.empty_like(u)
        resistance = self.friction.bind(v, r_out) if self.friction.any else None
        aba = self.plant.dynamics.bind_aba(q, v, applied, a)
        d, lagged, inv_lag = self.disturbance, act.lagged, act.inv_lag
        tau_a, dtau = (u, None) if lag is None else lag  # tau_a read only with a lag

        def derivatives() -> None:
            if mixed:
                np.copyto(base, u)
                np.copyto(base, tau_a, where=lagged)
            if shape is not None:
                shape()
            if d is not None:
                np.add(acting, d, total)
            if resistance is not None:
                resistance()
                np.subtract(total, r_out, applied)
            aba()
            if dtau is not None:
                np.subtract(u, tau_a, dtau)
                np.multiply(dtau, inv_lag, dtau)          # τ̇_a = (u − τ_a)/T_a

        return derivatives


class DriveRK4(RK4):
    """RK4 on the drive plant's state: [q, q̇] as :class:`RK4` steps it (the same
    operations) and, when a member has a lag, τ_a (B, n) [N·m] through the same stages.

    Args:
        drive: The plant with its actuators and friction.
        u: The held command buffer, (B, n) [N·m].
        h: The step [s].
        substeps: Steps per control period.
    """

    def __init__(self, drive: DrivePlant, u: np.ndarray, h: float, substeps: int = 1) -> None:
        self.drive = drive
        B, n = u.shape
        self.lag = np.zeros((4, 2, B, n)) if drive.lagged else None
        super().__init__(drive.plant, u, h, substeps)
        self.tau_a = None if self.lag is None else self.lag[0, 0]
        if self.lag is not None:
            z = [stage[0] for stage in self.lag]    # τ_a,i
            dz = [stage[1] for stage in self.lag]   # k_i = τ̇_a,i
            self._lag_step = (*z, np.empty_like(u), *dz)

    def derivative(self, plant: BatchPlant, u: np.ndarray, i: int):
        """Stage i's call: the drive plant's derivatives (q̈ and τ̇_a)."""
        return self.drive.stage(u, self.stages[i], None if self.lag is None else self.lag[i])

    def set_step(self, h: np.ndarray) -> None:
        """Make the step h per member, (B,) [s] (a period split by jitter)."""
        np.copyto(self.h, h[None, :, None])
        np.divide(self.h, 2.0, self.half_h)
        np.divide(self.h, 6.0, self.sixth_h)

    def step(self) -> None:
        """One RK4 step of h on [q, q̇] and τ_a."""
        if self.lag is None:
            super().step()
            return
        x, total, x2, x3, x4, k1, k2, k3, k4, f1, f2, f3, f4, half_h, h, sixth_h, two = \
            self._step
        z, z2, z3, z4, ztotal, kz1, kz2, kz3, kz4 = self._lag_step
        hh, h1, sh, tw = half_h[0], h[0], sixth_h[0], two[0]
        multiply, add = np.multiply, np.add
        f1()                                                   # k1 = f(x)
        add(x, multiply(half_h, k1, x2), x2)
        add(z, multiply(hh, kz1, z2), z2)
        f2()                                                   # k2 = f(x + h/2·k1)
        add(x, multiply(half_h, k2, x3), x3)
        add(z, multiply(hh, kz2, z3), z3)
        f3()                                                   # k3 = f(x + h/2·k2)
        add(x, multiply(h, k3, x4), x4)
        add(z, multiply(h1, kz3, z4), z4)
        f4()                                                   # k4 = f(x + h·k3)
        for xs, ks, out, hs, two_ in ((x, (k1, k2, k3, k4), total, sixth_h, two),
                                      (z, (kz1, kz2, kz3, kz4), ztotal, sh, tw)):
            add(ks[1], ks[2], out)
            multiply(two_, out, out)
            add(ks[0], out, out)
            add(out, ks[3], out)                               # k1 + 2(k2 + k3) + k4
            add(xs, multiply(hs, out, out), xs)
