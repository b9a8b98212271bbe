"""The gain that gives a target overshoot, found by simulating the step on the arm itself.

A closed form such as K_v = 2ζ√K_p is exact for a law that linearises the arm (CTC with
its exact model); for a model-free law it is a small-signal figure, and through a unit
step it can be far off (the gain-tuned GTCTLC runs at α ≈ 0.3 of its gains early in the
step). :func:`gain_for_overshoot` finds, per joint, the factor f_j on one gain (K_v by
default) whose step run overshoots ``target`` per cent, all joints at once on the arm
the run used:

1. one batch of the engine with the gain times each factor of a geometric grid
   (×1/8 … ×8, the same factor on every joint): on each joint the overshoot falls as
   the gain rises, so the grid brackets f_j where it crosses the target;
2. regula falsi on log f per joint, each step one run with every joint at its current
   estimate (so the joints' coupling is in it), until every bracketed joint is within
   ``tol`` points of the target or ``iterations`` runs were made.

The search may run over a shorter horizon than the experiment's (long enough to settle);
the gains found then run once over the experiment's own, and that run's overshoots are
returned beside them: the suggestion is what was simulated, not an extrapolation. A joint
whose overshoot does not cross the target on the grid gets NaN (its gain stays as
configured in the runs).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from gtctlc.controllers.base import Controller
    from gtctlc.study.experiment import Experiment

__all__ = ["GRID", "gain_for_overshoot"]

#: The factors of the first batch (one member each), ×2^(1/2) apart.
GRID = np.geomspace(1 / 8, 8, 13)


def _overshoots(exp: Experiment, members: list[Controller]) -> np.ndarray:
    """(members, n) overshoots [%] of the step runs (NaN for one that diverged)."""
    from gtctlc.analysis.stepinfo import settled_value, step_overshoot
    from gtctlc.study.experiment import run_batch

    out = np.full((len(members), exp.robot.nv), math.nan)
    k = len(members)
    for i, (tr, failure) in enumerate(run_batch(exp, members, ["step"] * k,
                                                [exp.robot] * k, [None] * k)):
        if failure is None:
            out[i] = [step_overshoot(tr.q[:, j], tr.q[0, j], settled_value(tr.q[:, j]))
                      for j in range(tr.n)]
    return out


def _brackets(os_grid: np.ndarray, target: float) -> list[tuple[int, int] | None]:
    """Per joint, the grid indices (i, i+1) where the overshoot falls through the target."""
    out: list[tuple[int, int] | None] = []
    for j in range(os_grid.shape[1]):
        col = os_grid[:, j]
        found = None
        for i in range(col.size - 1):
            if math.isfinite(col[i]) and math.isfinite(col[i + 1]) and \
                    col[i] >= target > col[i + 1]:
                found = (i, i + 1)
                break
        out.append(found)
    return out


def _ends(found: list[tuple[int, int] | None], os_grid: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per joint, the bracket's factors and overshoots (1 and NaN where none was found)."""
    lo = np.array([GRID[b[0]] if b else 1.0 for b in found])
    hi = np.array([GRID[b[1]] if b else 1.0 for b in found])
    os_lo = np.array([os_grid[b[0], j] if b else math.nan for j, b in enumerate(found)])
    os_hi = np.array([os_grid[b[1], j] if b else math.nan for j, b in enumerate(found)])
    return lo, hi, os_lo, os_hi


def gain_for_overshoot(exp: Experiment, ctrl: Controller, target: float, *,
                       key: str = "kv", horizon: float | None = None, tol: float = 0.05,
                       iterations: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """The gain ``key`` per joint whose step run on ``exp``'s arm overshoots ``target`` %.

    Args:
        exp: The experiment (arm, reference, settings, home pose) of the step run.
        ctrl: The controller as it ran.
        target: The overshoot wanted [%], as ``stepinfo`` defines it.
        key: The gain varied (the others stay as they are).
        horizon: Simulate the search's runs over this long [s] (default: the
            experiment's duration); long enough for the runs to settle, the overshoot is
            the same. The gains found then run once over the experiment's own duration,
            and that run's overshoots are returned.
        tol: Stop when every joint found is within this many points of the target.
        iterations: Runs after the grid's batch, at most.

    Returns:
        (gain per joint, in the gain's unit; the overshoot [%] that run gave): NaN on a
        joint whose overshoot does not cross the target for a gain within ×1/8 … ×8.
    """
    import dataclasses

    full = exp
    dt = exp.settings.control_dt
    if horizon is not None and horizon < exp.settings.duration:
        steps = max(1, math.ceil(horizon / dt))  # a whole number of control periods
        exp = dataclasses.replace(exp, settings=dataclasses.replace(exp.settings,
                                                                    duration=steps * dt))
    base = np.broadcast_to(np.asarray(ctrl.gains()[key], dtype=float), (exp.robot.nv,))
    os_grid = _overshoots(exp, [ctrl.with_gains(**{key: base * f}) for f in GRID])
    found = _brackets(os_grid, target)
    n = base.size
    lo, hi, os_lo, os_hi = _ends(found, os_grid)  # overshoot ≥ the target at lo, < at hi
    ok = np.array([b is not None for b in found])
    factor, got = np.ones(n), np.full(n, math.nan)
    kept = np.zeros(n, dtype=int)  # +1: the low end kept twice in a row, −1: the high end
    for _ in range(iterations):
        if not np.any(ok):
            break
        w = (os_lo - target) / (os_lo - os_hi)
        factor = np.where(ok, np.exp(np.log(lo) + w * (np.log(hi) - np.log(lo))), 1.0)
        got = _overshoots(exp, [ctrl.with_gains(**{key: base * factor})])[0]
        if np.all(np.abs(got[ok] - target) <= tol):
            break
        above = ok & (got >= target)
        below = ok & ~above
        # Illinois: an end kept twice has its distance to the target halved, so that a
        # curved overshoot (flat at 0 past critical damping) does not stall the bracket
        os_hi = np.where(above & (kept < 0), target + (os_hi - target) / 2, os_hi)
        os_lo = np.where(below & (kept > 0), target + (os_lo - target) / 2, os_lo)
        kept = np.where(above, np.minimum(kept, 0) - 1, np.where(below, np.maximum(kept, 0) + 1,
                                                                 0))
        lo, os_lo = np.where(above, factor, lo), np.where(above, got, os_lo)
        hi, os_hi = np.where(below, factor, hi), np.where(below, got, os_hi)
    if np.any(ok) and exp is not full:
        got = _overshoots(full, [ctrl.with_gains(**{key: base * factor})])[0]
    return np.where(ok, base * factor, math.nan), np.where(ok, got, math.nan)
