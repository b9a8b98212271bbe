"""The plants of a batch: B arms, their batched dynamics, friction and torque limits.

Member b is the Robot ``robots[b]``; members given the same Robot object share its
model in one Pinocchio pool call, the others are stacked (:mod:`gtctlc.sim.dynamics`).
Friction and effort limits are (B, n) arrays, one row per member.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from gtctlc.robot import Robot
from gtctlc.robot.model import COULOMB_SMOOTHING
from gtctlc.sim.dynamics import DEFAULT_THREADS, BatchDynamics, batch_dynamics

__all__ = ["BatchPlant"]


class BatchPlant:
    """B plants stepped together.

    Args:
        robots: One Robot per member (repeat the same object for members sharing a plant).
        threads: OpenMP threads inside each Pinocchio call.

    Attributes:
        robots: The members' Robots.
        dynamics: Their batched ABA/RNEA.
        viscous: Viscous friction B per member and joint, (B, n) [N·m·s/rad].
        coulomb: Coulomb friction T_c, (B, n) [N·m] (smoothed as T_c·tanh(q̇ / 0.01 rad/s)).
        effort: Effort limits, (B, n) [N·m]; inf where the URDF gives none (0).
    """

    def __init__(self, robots: Sequence[Robot], threads: int = DEFAULT_THREADS) -> None:
        self.robots = list(robots)
        self.dynamics: BatchDynamics = batch_dynamics([r.model for r in self.robots], threads)
        self.viscous = np.array([r.viscous_friction for r in self.robots], dtype=float)
        self.coulomb = np.array([r.coulomb_friction for r in self.robots], dtype=float)
        effort = np.array([r.effort_limits for r in self.robots], dtype=float)
        self.effort = np.where(effort > 0, effort, np.inf)

    @property
    def size(self) -> int:
        """B, the number of members."""
        return len(self.robots)

    @property
    def n(self) -> int:
        """Joints per member."""
        return self.robots[0].nv

    @property
    def has_friction(self) -> bool:
        """Whether any member has friction."""
        return bool(np.any(self.viscous) or np.any(self.coulomb))

    def acceleration(self, u: np.ndarray, stage: np.ndarray) -> Callable[[], None]:
        """A call with no arguments writing q̈ = ABA(q, q̇, u − τ_f(q̇)) for one RK4 stage.

        Args:
            u: The held torque, (B, n) [N·m] (read at every call).
            stage: The stage buffer [q, q̇, q̈], (3, B, n); the call reads q = stage[0]
                [rad] and q̇ = stage[1] [rad/s], and writes q̈ into stage[2] [rad/s²].

        τ_f(q̇) = B q̇ + T_c tanh(q̇ / 0.01) is the friction, as :meth:`Robot.friction_torque`
        computes it (the same operations, so the same bits).
        """
        q, v, a = stage
        if not self.has_friction:
            return self.dynamics.bind_aba(q, v, u, a)
        applied, tmp = np.empty_like(u), np.empty_like(u)
        aba = self.dynamics.bind_aba(q, v, applied, a)
        viscous, coulomb, smoothing = self.viscous, self.coulomb, np.array(COULOMB_SMOOTHING)

        def acceleration_with_friction() -> None:
            np.divide(v, smoothing, out=tmp)
            np.tanh(tmp, out=tmp)
            np.multiply(coulomb, tmp, out=tmp)  # T_c tanh(q̇ / ε)
            np.multiply(viscous, v, out=applied)
            np.add(applied, tmp, out=applied)  # τ_f = B q̇ + T_c tanh(q̇ / ε)
            np.subtract(u, applied, out=applied)
            aba()

        return acceleration_with_friction
