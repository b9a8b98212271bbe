"""Seeded torque pulses: pushes on the joints, as a disturbance on the control grid.

A push is a rectangular torque pulse of amplitude ±A_j [N·m] and width w [s] on joint
j. Each joint gets ``count`` pushes at its own times, drawn (with their signs) from a
seeded generator, uniformly in the window [t_start, t_end − w]; a joint's pushes may
overlap (their torques then add). On the control grid t_k = k·dt, sample k carries a
push starting at t_p when t_p ≤ t_k < t_p + w: the zero-order hold of the controller
applies it over [t_k, t_{k+1}), so that a push lasts round(w / dt) samples.

The profile is a pure function of the seed, the grid and the parameters: the same seed
gives the same times and signs for every amplitude, so that pushes of growing amplitude
(:func:`pulse_profile` with a larger ``amplitude``) are the same pushes, scaled.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gtctlc.checks import integer, number
from gtctlc.errors import ArgumentError

__all__ = ["PulseTrain", "draw_pulses", "pulse_profile"]


@dataclass(frozen=True)
class PulseTrain:
    """The drawn pushes of every joint: start times [s] and signs (±1), (count, n) each."""

    starts: np.ndarray
    signs: np.ndarray
    width: float


def draw_pulses(n_joints: int, count: int, width: float, window: tuple[float, float],
                seed: int | np.random.SeedSequence) -> PulseTrain:
    """Draw ``count`` push times and signs per joint.

    Args:
        n_joints: Joints of the arm.
        count: Pushes per joint, ≥ 0.
        width: Duration of each push [s], > 0.
        window: (t_start, t_end) [s]: every push starts and ends inside it.
        seed: Seed of the draws.

    Returns:
        The times, uniform in [t_start, t_end − width], and the signs, ±1 with equal
        probability (times drawn first, then signs, joint by joint in columns).

    Raises:
        ArgumentError: a count < 0, a width ≤ 0, or a window shorter than the width.
    """
    integer(count, "push count", minimum=0)
    number(width, "push width", sign="positive", unit="s")
    lo, hi = (float(v) for v in window)
    if not hi - width >= lo:
        raise ArgumentError(f"push window [{lo:g}, {hi:g}] s is shorter than the push width "
                            f"{width:g} s: expected t_end - t_start >= width")
    rng = np.random.default_rng(seed)
    starts = rng.uniform(lo, hi - width, (count, n_joints))
    signs = np.where(rng.random((count, n_joints)) < 0.5, -1.0, 1.0)
    return PulseTrain(starts, signs, float(width))


def pulse_profile(train: PulseTrain, amplitude: float | Sequence[float] | np.ndarray,
                  n_samples: int, control_dt: float) -> np.ndarray:
    """The pushes' torque on the control grid.

    Args:
        train: The drawn pushes (:func:`draw_pulses`).
        amplitude: A_j per joint [N·m] (a scalar for every joint), ≥ 0.
        n_samples: Rows of the output (control samples N + 1).
        control_dt: Control period dt [s].

    Returns:
        (n_samples, n) torques [N·m]: Σ_p sign_pj·A_j over the pushes p with
        t_pj ≤ k·dt < t_pj + width.
    """
    n = train.starts.shape[1]
    amp = np.broadcast_to(np.asarray(amplitude, dtype=float), (n,))
    if not np.all(np.isfinite(amp)) or np.any(amp < 0):
        raise ArgumentError(f"push amplitude = {amp.tolist()}: expected finite numbers >= 0 "
                            "[N·m], one per joint or one for all")
    t = np.arange(n_samples) * control_dt
    out = np.zeros((n_samples, n))
    # a sample is inside a push when t_p <= t_k < t_p + w (a tolerance of 1e-9 dt keeps a
    # start that falls on a sample on it, whatever the rounding of k·dt)
    eps = 1e-9 * control_dt
    for start, sign in zip(train.starts, train.signs, strict=True):
        on = (t[:, None] >= start[None, :] - eps) & (t[:, None] < start[None, :] + train.width
                                                     - eps)
        out += on * (sign * amp)[None, :]
    return out
