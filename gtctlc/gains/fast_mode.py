"""The model-free laws' fast mode at the sampling rate (R9).

Near the surface a model-free law acts like a damper, M·Ṡ ≈ −K·S with K = diag(k_j) the
law's slope in ė [N·m·s/rad]. Sampled with the torque held for control_dt, that mode's
pole is 1 − control_dt·λ(M⁻¹K): stable below 2, free of sign alternation below 1. R9 keeps
both k_j·control_dt·(M⁻¹)_jj and control_dt·λ_max(M⁻¹K) within ``fast_mode_bound`` (0.5),
at the home pose and at the goal. Where a law would exceed it, its k is lowered
("softened": the input scale is raised), first per joint, then on the joints that take
part in the coupled mode's eigenvector, until both bounds hold.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["FastMode", "coupled_fast_mode", "limit_fast_mode", "measure", "room_factor"]

#: Factor on k per softening pass of the coupled bound, and the passes at most.
SOFTEN_FACTOR = 0.97
MAX_PASSES = 2000
#: A joint takes part in the coupled mode when its share of the eigenvector is at least this
#: fraction of the largest share.
PARTICIPATION = 0.25


@dataclass(frozen=True)
class FastMode:
    """The fast-mode numbers of one law on an arm.

    Attributes:
        k: The slopes after softening [N·m·s/rad].
        k_before: The slopes before softening [N·m·s/rad].
        softened: Joints whose k was lowered.
        per_joint: k_j·control_dt·(M⁻¹)_jj before softening (the largest over home, goal).
        coupled: control_dt·λ_max(M⁻¹K) before softening.
        per_joint_after: The same after softening.
        coupled_after: The same after softening.
    """

    k: np.ndarray
    k_before: np.ndarray
    softened: np.ndarray
    per_joint: np.ndarray
    coupled: float
    per_joint_after: np.ndarray
    coupled_after: float


def coupled_fast_mode(k: np.ndarray, inverse_inertias: Sequence[np.ndarray],
                      dt: float) -> tuple[float, np.ndarray]:
    """dt·λ_max(M⁻¹K) over the poses, and the (squared) eigenvector of the worst one."""
    root = np.sqrt(k)
    worst, vector = -np.inf, np.zeros_like(k)
    for m_inv in inverse_inertias:
        values, vectors = np.linalg.eigh(dt * (root[:, None] * m_inv * root[None, :]))
        if values[-1] > worst:
            worst, vector = float(values[-1]), vectors[:, -1] ** 2
    return worst, vector


def measure(k: np.ndarray, inverse_inertias: Sequence[np.ndarray],
            dt: float) -> tuple[np.ndarray, float]:
    """(k_j·dt·(M⁻¹)_jj, the largest over the poses; dt·λ_max(M⁻¹K) over the poses)."""
    m_inv_diag = np.max([np.diag(m) for m in inverse_inertias], axis=0)
    return k * dt * m_inv_diag, coupled_fast_mode(k, inverse_inertias, dt)[0]


def limit_fast_mode(k: np.ndarray, inverse_inertias: Sequence[np.ndarray], dt: float,
                    bound: float) -> FastMode:
    """Lower k until k_j·dt·(M⁻¹)_jj ≤ bound and dt·λ_max(M⁻¹K) ≤ bound at every pose.

    Args:
        k: The laws' slopes near the surface [N·m·s/rad], one per joint.
        inverse_inertias: M⁻¹ at the poses to check (home, goal) [1/(kg·m²)].
        dt: control_dt [s].
        bound: The largest allowed value (0.5).
    """
    k = np.asarray(k, dtype=float)
    m_inv_diag = np.max([np.diag(m) for m in inverse_inertias], axis=0)
    per_joint, coupled = measure(k, inverse_inertias, dt)
    limited = np.minimum(k, bound / (dt * m_inv_diag))
    softened = limited < k
    for _ in range(MAX_PASSES):
        worst, share = coupled_fast_mode(limited, inverse_inertias, dt)
        if worst <= bound * (1 + 1e-9):
            break
        part = share >= PARTICIPATION * share.max()
        limited = np.where(part, limited * SOFTEN_FACTOR, limited)
        softened |= part
    return FastMode(limited, k, softened, per_joint, coupled,
                    *measure(limited, inverse_inertias, dt))


def room_factor(fast: FastMode, inverse_inertias: Sequence[np.ndarray], dt: float,
                bound: float, joints: np.ndarray) -> float:
    """By how much control_dt must shrink for ``joints`` to keep their unsoftened slopes.

    The slopes are those ``joints`` wanted before softening and the others' softened ones;
    at the same k the fast mode scales with dt, so the factor brings it to the bound.
    """
    k = np.where(joints, fast.k_before, fast.k)
    worst, _ = coupled_fast_mode(k, inverse_inertias, dt)
    m_inv_diag = np.max([np.diag(m) for m in inverse_inertias], axis=0)
    worst = max(worst, float(np.max(k * dt * m_inv_diag)))
    return bound / worst
