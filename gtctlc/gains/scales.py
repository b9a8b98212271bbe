"""Choosing the model-free laws' input scales: R7 (offset target) with R9 (fast mode).

Per joint j: s_j = the largest scale ≤ cap_j whose static offset under g_j stays within
``offset_share``·|step_j| (R7); then the fast mode at control_dt is checked and, where
it would exceed its bound, k_j is lowered and s_j raised to match (R9, softening). The
gravity the offsets are solved under is g(q_d − e) at the coupled rest point e, so the
choice is repeated from the rest point of the previous choice until the gravity stops
changing (two or three rounds).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gtctlc.config.gain_rules import GainRules
from gtctlc.errors import GainError
from gtctlc.gains.facts import ArmFacts
from gtctlc.gains.fast_mode import FastMode, limit_fast_mode, measure
from gtctlc.gains.laws import Law
from gtctlc.gains.offsets import coupled_offsets, scale_for_offset, static_offset

__all__ = ["ScaleChoice", "choose_scales", "predict"]

#: Rounds of "choose under g(q_d − e), find the new rest point e" at most.
MAX_ROUNDS = 8


@dataclass(frozen=True)
class ScaleChoice:
    """The input scales of one law on an arm, and what they predict.

    Attributes:
        scales: Input scale per joint (the law's unit).
        offsets: Predicted static offset at the coupled rest point [rad].
        first_order: Predicted offset with g_j(goal) alone, per joint [rad].
        fast: The fast-mode numbers (k, softened joints, before and after).
        capped: Joints whose scale is the cap (the offset target does not bind there).
    """

    scales: np.ndarray
    offsets: np.ndarray
    first_order: np.ndarray
    fast: FastMode
    capped: np.ndarray


def predict(laws: Sequence[Law], scales: np.ndarray, facts: ArmFacts) -> ScaleChoice:
    """The offsets and fast mode of given scales (no choice made)."""
    k = np.array([law.stiffness(s) for law, s in zip(laws, scales, strict=True)])
    per_joint, coupled = measure(k, facts.inverse_inertias, facts.control_dt)
    fast = FastMode(k, k, np.zeros(facts.n, dtype=bool), per_joint, coupled, per_joint,
                    coupled)
    return ScaleChoice(np.asarray(scales, dtype=float),
                       coupled_offsets(laws, scales, facts.goal, facts.gravity, facts.joint_names),
                       _first_order(laws, scales, facts), fast,
                       np.zeros(facts.n, dtype=bool))


def choose_scales(laws: Sequence[Law], caps: np.ndarray, facts: ArmFacts,
                  rules: GainRules) -> ScaleChoice:
    """R7 and R9 for one law on every joint.

    The rounds stop when the gravity at the rest point stops changing, or after
    :data:`MAX_ROUNDS` (softening moves in discrete steps, so a softened joint may go back
    and forth by a step); the offsets returned are always the rest point of the scales
    returned.

    Raises:
        GainError: no scale meets the bounds (naming the joint).
    """
    target = rules.offset_share * facts.step
    g_rest = facts.gravity_goal.copy()
    for _ in range(MAX_ROUNDS):
        scales = _per_joint_scales(laws, g_rest, target, caps, facts)
        k = np.array([law.stiffness(s) for law, s in zip(laws, scales, strict=True)])
        fast = limit_fast_mode(k, facts.inverse_inertias, facts.control_dt,
                               rules.fast_mode_bound)
        scales = np.where(fast.softened, _soft_scales(laws, fast, facts), scales)
        offsets = coupled_offsets(laws, scales, facts.goal, facts.gravity, facts.joint_names)
        g_new = facts.gravity(facts.goal - offsets)
        if np.allclose(g_new, g_rest, rtol=1e-9, atol=1e-10):
            break
        g_rest = g_new
    capped = (scales >= caps * (1 - 1e-12)) & ~fast.softened
    return ScaleChoice(scales, offsets, _first_order(laws, scales, facts), fast, capped)


def _per_joint_scales(laws, g_rest, target, caps, facts: ArmFacts) -> np.ndarray:
    out = np.empty(facts.n)
    for j, (law, cap) in enumerate(zip(laws, caps, strict=True)):
        try:
            out[j] = scale_for_offset(law, float(g_rest[j]), float(target[j]), float(cap))
        except GainError as exc:
            raise GainError(f"joint {facts.joint_names[j]!r}: {exc}") from None
    return out


def _soft_scales(laws, fast: FastMode, facts: ArmFacts) -> np.ndarray:
    scales = np.array([law.scale_for_stiffness(k) for law, k in zip(laws, fast.k, strict=True)])
    for j in np.flatnonzero(fast.softened & ~np.isfinite(scales)):
        raise GainError(
            f"joint {facts.joint_names[j]!r}: the law's linear part alone exceeds the "
            f"fast-mode bound at control_dt = {facts.control_dt:g} s (k·dt·(M⁻¹)_jj = "
            f"{fast.per_joint[j]:.3g}); choose a smaller control_dt, or give the gains "
            "explicitly")
    return scales


def _first_order(laws, scales, facts: ArmFacts) -> np.ndarray:
    return np.array([static_offset(law, float(g), float(s)) if math.isfinite(s) else math.nan
                     for law, g, s in zip(laws, facts.gravity_goal, scales, strict=True)])
