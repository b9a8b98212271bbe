"""The result of a batch: every member's samples, and each member's Trace on demand.

:func:`gtctlc.sim.engine.simulate_batch` records the batch as (N+1, B, n) arrays (sample
× member × joint). :meth:`BatchResult.trace` cuts member b out as the
:class:`~gtctlc.sim.trace.Trace` that :func:`~gtctlc.sim.engine.simulate` returns for the
same run alone (the same fields; a member that diverged ends before its first bad
sample), so metrics, plots and reports read batches and single runs alike. Traces are
made when asked for: a study turns each into metrics and lets it go.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.errors import SimulationDiverged
from gtctlc.robot import Robot
from gtctlc.sim.divergence import Divergence
from gtctlc.sim.realism import Realism
from gtctlc.sim.reference import Reference
from gtctlc.sim.settings import SimulationSettings
from gtctlc.sim.trace import Trace

if TYPE_CHECKING:  # the engine sits below the controllers: it only calls them
    from gtctlc.controllers.base import Controller

__all__ = ["BatchResult", "Member"]


@dataclass(frozen=True)
class Member:
    """What one member of a batch ran.

    Attributes:
        plant: The arm it controlled.
        controller: Its controller (its name and gains go into the Trace).
        reference: Its desired trajectory.
        scenario: Scenario name recorded in the Trace.
        disturbance: Its torque disturbance (N+1, n) [N·m], or None.
        realism: Its digital loop (:class:`~gtctlc.sim.realism.Realism`); None: ideal.
    """

    plant: Robot
    controller: Controller
    reference: Reference
    scenario: str
    disturbance: np.ndarray | None
    realism: Realism | None = None


@dataclass
class BatchResult:
    """The samples of B runs stepped together.

    Attributes:
        settings: The simulation settings they shared.
        members: What each member ran, in batch order.
        t: Sample times, (N+1,) [s].
        X: States [q, q̇] per sample, (N+1, 2, B, n) [rad, rad/s] (a diverged member's
            rows from its first bad sample on hold its last good state).
        tau_cmd: Commanded torques, (N+1, B, n) [N·m].
        tau: Applied torques, (N+1, B, n) [N·m]: after saturation, and in a realistic
            loop as they act (after delay, lag, envelope and ripple).
        limit: Effort limit per member and joint, (B, n) [N·m] (inf: none or no
            saturation).
        q_d, v_d: The references, (N+1, 1, n) when shared, else (N+1, B, n).
        diverged: The members that stopped early, by index.
        X_seen: What the controllers saw [q_meas, q̇_meas], (N+1, 2, B, n), or None: the
            true state (the ideal loop).
        clipped: Where the torque–speed envelope bounded the torque acting, (N+1, B, n)
            bool, or None (no envelope).
    """

    settings: SimulationSettings
    members: list[Member]
    t: np.ndarray
    X: np.ndarray
    tau_cmd: np.ndarray
    tau: np.ndarray
    limit: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    diverged: dict[int, Divergence]
    X_seen: np.ndarray | None = None
    clipped: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.members)

    @property
    def q(self) -> np.ndarray:
        """Joint positions, (N+1, B, n) [rad]."""
        return self.X[:, 0]

    @property
    def v(self) -> np.ndarray:
        """Joint velocities, (N+1, B, n) [rad/s]."""
        return self.X[:, 1]

    def trace(self, b: int) -> Trace:
        """Member b's Trace, as :func:`~gtctlc.sim.engine.simulate` gives it alone."""
        m, s = self.members[b], self.settings
        found = self.diverged.get(b)
        k = self.t.size if found is None else found.k
        names = m.plant.joint_names
        ref = 0 if self.q_d.shape[1] == 1 else b
        dist = m.disturbance if m.disturbance is not None else np.zeros((self.t.size, len(names)))
        settings = {**asdict(s), "plant": m.plant.name,
                    "controller_class": type(m.controller).__name__,
                    "gains": m.controller.gains(), "reference": m.reference.describe(),
                    "effort_limits": m.plant.effort_limits.tolist(),
                    "velocity_limits": m.plant.velocity_limits.tolist()}
        if m.realism is not None and not m.realism.is_ideal:
            settings["realism"] = m.realism.table()
        saturated = np.abs(self.tau_cmd[:k, b]) > self.limit[b]
        if self.clipped is not None:
            saturated |= self.clipped[:k, b]
        seen = self.X_seen  # None: the true state (the Trace's q_meas, v_meas are q, v)
        tr = Trace(t=self.t[:k].copy(), q=self.X[:k, 0, b].copy(), v=self.X[:k, 1, b].copy(),
                   q_d=self.q_d[:k, ref].copy(), v_d=self.v_d[:k, ref].copy(),
                   tau_cmd=self.tau_cmd[:k, b].copy(), tau=self.tau[:k, b].copy(),
                   tau_dist=np.array(dist[:k], dtype=float),
                   saturated=saturated, controller=m.controller.name, scenario=m.scenario,
                   joint_names=list(names), settings=settings,
                   q_meas=None if seen is None else seen[:k, 0, b].copy(),  # type: ignore[arg-type]
                   v_meas=None if seen is None else seen[:k, 1, b].copy())  # type: ignore[arg-type]
        if found is not None:
            tr.success = False
            tr.message = (f"{m.controller.name} diverged at t = {found.time:.6g} s on joint "
                          f"{names[found.joint]!r}: {found.why}")
        return tr

    def traces(self) -> list[Trace]:
        """Every member's Trace, in batch order."""
        return [self.trace(b) for b in range(len(self))]

    def __iter__(self) -> Iterator[Trace]:
        return (self.trace(b) for b in range(len(self)))

    def error(self, b: int) -> SimulationDiverged | None:
        """Member b's divergence as the error a single run raises (with its trace), or
        None if it finished."""
        found = self.diverged.get(b)
        if found is None:
            return None
        tr = self.trace(b)
        m = self.members[b]
        return SimulationDiverged(tr.message, time=found.time,
                                  joint=m.plant.joint_names[found.joint],
                                  controller=m.controller.name, trace=tr)
