"""Static offsets of the model-free laws, and the input scale that keeps them small (R7).

A memoryless law must supply the gravity torque at rest, so it settles where
τ_law,j(e_j; s_j) = g_j(q_d − e) for every joint at once (the coupled rest point;
solving each joint with g_j(q_d) alone is its first iteration). The offset grows with
the input scale s (a larger s makes the law softer near the surface), so R7 takes the
largest s, up to a cap, whose predicted offset stays within the target share of the
step.

The laws are :class:`~gtctlc.gains.laws.SlidingLaw` / :class:`~gtctlc.gains.laws.LinearLaw`
(``torque(e, s)``, increasing in e near 0, decreasing in s).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from gtctlc.errors import GainError
from gtctlc.gains.laws import Law

__all__ = ["coupled_offsets", "offsets_with_integral", "scale_for_offset", "static_offset"]

#: |g| below this [N·m] is no load: the offset is 0 at any scale.
NO_LOAD = 1e-12
#: Fixed-point iterations of the coupled rest point at most, and its tolerance [rad].
MAX_ITERATIONS = 200
TOLERANCE = 1e-13
#: Largest torque residual [N·m] of an accepted coupled rest point.
RESIDUAL = 1e-9


def static_offset(law: Law, g: float, s: float) -> float:
    """The offset e [rad] with τ_law(e; s) = g [N·m] (the smallest, in g's direction).

    Raises:
        GainError: the law cannot supply g at any offset (its output is bounded below it).
    """
    if abs(g) < NO_LOAD:
        return 0.0
    sign = math.copysign(1.0, g)
    holds = lambda e: sign * law.torque(sign * e, s) >= abs(g)  # noqa: E731
    hi = 1e-3
    while not holds(hi):
        hi *= 2.0
        if hi > 1e4:
            raise GainError(f"the law's torque stays below the {abs(g):.4g} N·m it must "
                            f"hold against gravity at input scale {s:.4g} {law.unit}")
    while hi > 1e-12 and holds(hi / 2):
        hi /= 2.0  # the bracket [hi/2, hi] of the first crossing
    lo = hi / 2 if hi > 1e-12 else 0.0
    from scipy.optimize import brentq  # here: importing SciPy's optimisers costs 0.35 s

    return float(brentq(lambda e: law.torque(e, s) - g, sign * lo, sign * hi, xtol=1e-15,
                        rtol=4 * np.finfo(float).eps, maxiter=500))


def scale_for_offset(law: Law, g: float, target: float, cap: float) -> float:
    """The largest input scale s ≤ cap whose offset under g is within target [rad].

    Raises:
        GainError: even a relay-like scale leaves more than the target (the law's torque
            at the target offset never reaches g).
    """
    if abs(g) < NO_LOAD:
        return cap
    e_star = math.copysign(target, g)
    excess = lambda s: abs(law.torque(e_star, s)) - abs(g)  # noqa: E731  ≥ 0: within target
    if excess(cap) >= 0:
        return cap
    lo = cap
    while excess(lo) < 0:
        lo /= 2.0
        if lo < 1e-12 * cap:
            raise GainError(
                f"no input scale holds {abs(g):.4g} N·m of gravity within {target:.4g} rad: "
                f"the law's torque at that offset stays below it")
    from scipy.optimize import brentq

    return float(brentq(excess, lo, cap, xtol=1e-13 * cap, rtol=4 * np.finfo(float).eps,
                        maxiter=500))


def coupled_offsets(laws: Sequence[Law], scales: Sequence[float] | np.ndarray, goal: np.ndarray,
                    gravity: Callable[[np.ndarray], np.ndarray],
                    names: Sequence[str] | None = None) -> np.ndarray:
    """The rest point e [rad] with τ_law,j(e_j; s_j) = g_j(goal − e) for all joints.

    Solved from the per-joint offsets under g(goal) (the first-order answer) with SciPy's
    hybrid Powell method, accepted when every torque residual is within :data:`RESIDUAL`;
    where it is not, by fixed-point iteration e ← τ_law⁻¹(g(goal − e)).

    Args:
        names: The joints' names, for the error (default: their indices).

    Raises:
        GainError: neither settles (the laws are too soft for the gravity coupling),
            naming the joint whose offset moved most in the last iteration.
    """
    from scipy.optimize import root

    def residual(e: np.ndarray) -> np.ndarray:
        g = gravity(goal - e)
        return np.array([law.torque(float(ej), s) - float(gj)
                         for law, ej, gj, s in zip(laws, e, g, scales, strict=True)])

    first = _fixed_point_step(laws, scales, goal, gravity, np.zeros(len(laws)))
    found = root(residual, first, method="hybr", options={"xtol": 1e-14})
    if np.all(np.isfinite(found.x)) and np.max(np.abs(residual(found.x))) <= RESIDUAL:
        return _clean(np.asarray(found.x, dtype=float))
    e, moved = first, np.zeros(len(laws))
    for _ in range(MAX_ITERATIONS):
        new = _fixed_point_step(laws, scales, goal, gravity, e)
        if np.max(np.abs(new - e)) <= TOLERANCE + 1e-12 * np.max(np.abs(new)):
            return _clean(new)
        moved, e = np.abs(new - e), new
    worst = int(np.argmax(moved))
    joint = repr(names[worst]) if names is not None else f"#{worst}"
    raise GainError(f"the static offsets under gravity do not settle to a rest point (joint "
                    f"{joint} moves most, {moved[worst]:.3g} rad per iteration): the "
                    "model-free laws are too soft for this arm's gravity; give their "
                    "input_scale explicitly, or choose a home pose and step that load that "
                    "joint less")


def _clean(e: np.ndarray) -> np.ndarray:
    """Round-off (|e| < 1e-14 rad, on joints that carry no gravity) to 0."""
    return np.where(np.abs(e) < 1e-14, 0.0, e)


def _fixed_point_step(laws, scales, goal, gravity, e: np.ndarray) -> np.ndarray:
    g = gravity(goal - e)
    return np.array([static_offset(law, float(gj), s)
                     for law, gj, s in zip(laws, g, scales, strict=True)])


def offsets_with_integral(offsets: np.ndarray | None, gains: dict, n: int
                          ) -> np.ndarray | None:
    """The static offset of a law with integral action: 0 on a joint with ki > 0 whose
    memoryless rest point (``offsets``) lies within ki_band [rad], where ż = e acts until
    e = 0; unchanged elsewhere, and without ki.

    Args:
        offsets: The memoryless law's static offsets [rad], or None (none predicted).
        gains: The law's gains (``ki`` and ``ki_band`` when it has integral action).
        n: Joints.
    """
    if "ki" not in gains:
        return offsets
    ki = np.broadcast_to(np.asarray(gains["ki"], dtype=float), (n,))
    band = np.broadcast_to(np.asarray(gains.get("ki_band", np.inf), dtype=float), (n,))
    if offsets is None:  # no memoryless rest to place in the band: only an unbanded ki
        return np.zeros(n) if np.all((ki > 0) & np.isinf(band)) else None
    return np.where((ki > 0) & (np.abs(offsets) <= band), 0.0, offsets)
