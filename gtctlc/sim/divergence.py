"""Finding the members of a batch whose run went bad, and stopping them alone.

A run has diverged at the first sample k where its state is not finite or leaves the
sane bound (|q| ≤ ``max_position``, |q̇| ≤ ``max_velocity``), or where the torque its
controller computed at the sample before is not finite. The engine records every sample
and looks back over blocks of :data:`CHECK_EVERY` samples, vectorised over members; a
member found bad is frozen at its last good state (its trace ends before k) while the
others go on. The first bad sample does not depend on when the block is checked, so a
member stops where it would stop alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gtctlc.sim.settings import SimulationSettings

__all__ = ["CHECK_EVERY", "Divergence", "DivergenceWatch"]

#: Samples between two looks back over the recorded runs.
CHECK_EVERY = 64


@dataclass(frozen=True)
class Divergence:
    """Where and why one member stopped.

    Attributes:
        member: Its index in the batch.
        k: The first bad sample; the member's trace holds samples 0 … k − 1.
        time: t_k [s].
        joint: Index of the first joint that went bad.
        why: What went bad, with the values.
    """

    member: int
    k: int
    time: float
    joint: int
    why: str


class DivergenceWatch:
    """Watches the recorded samples of a batch and freezes the members that diverged.

    Args:
        X: The recorded states [q, q̇], (N+1, 2, B, n), filled as the loop goes.
        tau_cmd: The recorded commanded torques, (N+1, B, n).
        x: The live state (2, B, n) the integrator advances.
        times: The sample times t_k [s].
        settings: The bounds.
    """

    def __init__(self, X: np.ndarray, tau_cmd: np.ndarray, x: np.ndarray, times: np.ndarray,
                 settings: SimulationSettings) -> None:
        self.X, self.tau_cmd, self.x, self.times, self.s = X, tau_cmd, x, times, settings
        self.alive = np.ones(x.shape[1], dtype=bool)
        self.dead: list[int] = []
        self.found: dict[int, Divergence] = {}
        self.frozen = np.empty_like(x)
        # |q| and |q̇| bounds in the recorded blocks' shape, at most the largest finite
        # float, so that an infinite state is never within them
        self._bounds = np.minimum([settings.max_position, settings.max_velocity],
                                  np.finfo(float).max)[None, :, None, None]

    def check(self, k0: int, k1: int) -> None:
        """Stop the alive members whose state in samples [k0, k1), or whose torque in
        [k0, k1 − 1), went bad."""
        if self._all_good(k0, k1):
            return
        s = self.s
        block = self.X[k0:k1]  # (m, 2, B, n)
        bad = ~np.all(np.isfinite(block), axis=(1, 3))  # (m, B)
        bad |= np.any(np.abs(block[:, 0]) > s.max_position, axis=2)
        bad |= np.any(np.abs(block[:, 1]) > s.max_velocity, axis=2)
        bad_tau = ~np.all(np.isfinite(self.tau_cmd[k0:k1 - 1]), axis=2)  # (m − 1, B)
        hit = (bad.any(axis=0) | bad_tau.any(axis=0)) & self.alive
        for b in np.flatnonzero(hit).tolist():
            k_state = int(np.argmax(bad[:, b])) if bad[:, b].any() else math.inf
            k_tau = int(np.argmax(bad_tau[:, b])) if bad_tau[:, b].any() else math.inf
            if k_tau < k_state:
                found = self._bad_torque(b, k0 + int(k_tau))
            else:
                found = self._bad_state(b, k0 + int(k_state))
            self._freeze(found, k1)

    def _all_good(self, k0: int, k1: int) -> bool:
        """The quick look that usually ends a check (5 NumPy calls instead of ~15): every
        state of the block within its bound (NaN is not), every torque finite."""
        every = np.logical_and.reduce
        return bool(every(np.abs(self.X[k0:k1]) <= self._bounds, axis=None)) and \
            bool(every(np.isfinite(self.tau_cmd[k0:k1 - 1]), axis=None))

    def hold(self) -> None:
        """Put the frozen members back where they stopped (after the integrator ran)."""
        if self.dead:
            self.x[:, self.dead] = self.frozen[:, self.dead]

    def _bad_torque(self, b: int, k: int) -> Divergence:
        tau = self.tau_cmd[k, b]
        j = int(np.flatnonzero(~np.isfinite(tau))[0])
        return Divergence(b, k, float(self.times[k]), j,
                          f"controller torque is not finite ({tau.tolist()})")

    def _bad_state(self, b: int, k: int) -> Divergence:
        s = self.s
        q, v = self.X[k, 0, b], self.X[k, 1, b]
        values = f"q = {q.tolist()}, v = {v.tolist()}"
        not_finite = ~np.isfinite(q) | ~np.isfinite(v)
        if np.any(not_finite):
            j, why = int(np.flatnonzero(not_finite)[0]), f"state is not finite ({values})"
        else:
            out = (np.abs(q) > s.max_position) | (np.abs(v) > s.max_velocity)
            j = int(np.flatnonzero(out)[0])
            why = (f"state left the sane bound |q| ≤ {s.max_position} rad, "
                   f"|v| ≤ {s.max_velocity} rad/s ({values})")
        return Divergence(b, k, float(self.times[k]), j, why)

    def _freeze(self, found: Divergence, k1: int) -> None:
        b, k = found.member, found.k
        self.found[b] = found
        self.alive[b] = False
        self.dead.append(b)
        self.frozen[:, b] = self.X[max(k - 1, 0), :, b]
        self.x[:, b] = self.frozen[:, b]
        self.X[k:k1, :, b] = self.frozen[:, b]  # what the member shows from then on
