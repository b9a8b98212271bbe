"""The static offset a memoryless law leaves under gravity: its rest point.

At rest (q̇ = 0, a constant reference q_d, q̈_d = 0) the arm stays put only where the
law's torque equals gravity. A law that does not model gravity (FSMC, CTLC and the
gain-tuned GTFSMC, GTCTLC: τ is a function of e and ė alone) must therefore leave an
offset e = q_d − q with

    τ_law(e) = g(q_d − e)         (the exact rest point, every joint at once)

and its first-order, per-joint form τ_law,j(e_j) = g_j(q_d) (the other joints at e = 0).
For FSMC, S = λe at rest and τ_law(e) = os·F(λe/s) + K·sat(λe/φ); for CTLC,
L = M̂K_p e and τ_law(e) = os·F(M̂K_p e/s) + M̂K_p e; the gain-tuned laws add α(S₀) to
the same equations. Nothing here is written per family: :func:`rest_torque` asks the
controller itself for its torque in the rest state, so the solve holds for any law that
is a function of (e, ė, q̈_d), and for the model-based CTC and SMC it returns 0.

About that rest point the closed loop is, to first order, a PD on each joint: with
P_j = ∂(τ_j − g_j)/∂e_j (the law's stiffness net of gravity's), D_j = ∂τ_j/∂ė_j and the
arm's M_jj, the error obeys M_jj·ë + D_j·ė + P_j·e = 0, whose damping ratio
ζ_j = D_j/(2√(P_j·M_jj)) says how the step ends (:func:`rest_damping_ratio`;
ζ_j = K_v/(2√K_p) for CTC, 1 for the shipped SMC, whose K/φ = λM_jj).

This is what the comparison with the paper puts beside each model-free law's measured
steady-state error (and each law's overshoot beside its ζ), and what a gain rule uses to
choose the fuzzy input scale (the largest scale whose predicted offset stays under a
share of the step).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.controllers.base import Controller
from gtctlc.controllers.run_state import first_sample_torque
from gtctlc.errors import ArgumentError
from gtctlc.sim.reference import RefSample

if TYPE_CHECKING:
    from gtctlc.robot.model import Robot

__all__ = ["rest_damping_ratio", "rest_linearisation", "rest_torque", "static_offset"]

Gravity = Callable[[np.ndarray], np.ndarray]
#: Largest |e| [rad] searched: a law that cannot hold gravity within it has no rest point.
_MAX_OFFSET = 100.0


def rest_torque(ctrl: Controller, q_d: np.ndarray, e: np.ndarray,
                e_dot: np.ndarray | None = None) -> np.ndarray:
    """The law's torque [N·m] at rest with error e [rad]: q = q_d − e, q̇ = 0 (or −ė for
    an error rate ``e_dot`` [rad/s]), and the reference (q_d, 0, 0); a stateful law's at
    the first sample of a run (an integral at 0: its memoryless part), the law reset
    before and after (:func:`~gtctlc.controllers.run_state.first_sample_torque`)."""
    q_d = np.asarray(q_d, dtype=float)[None, :]  # a batch of one
    zero = np.zeros_like(q_d)
    v = zero if e_dot is None else -np.asarray(e_dot, dtype=float)[None, :]
    tau = first_sample_torque(ctrl, 0.0, q_d - np.asarray(e, dtype=float)[None, :], v,
                              RefSample(q_d, zero, zero))
    return np.asarray(tau, dtype=float).reshape(-1)


def _solve_joint(ctrl: Controller, q_d: np.ndarray, e: np.ndarray, j: int,
                 g_j: float) -> float:
    """e_j with τ_j(e) = g_j, the other joints' errors held at e (τ_j rises with e_j)."""
    from scipy.optimize import brentq

    def residual(x: float) -> float:
        trial = e.copy()
        trial[j] = x
        return float(rest_torque(ctrl, q_d, trial)[j]) - g_j

    r0 = residual(0.0)
    if r0 == 0.0:
        return 0.0
    sign = -1.0 if r0 > 0 else 1.0  # the torque must rise towards g_j
    hi = 1e-3
    while residual(sign * hi) * r0 > 0:
        hi *= 2.0
        if hi > _MAX_OFFSET:
            return sign * math.inf
    return float(brentq(residual, 0.0, sign * hi, xtol=1e-15, rtol=1e-13))


def static_offset(ctrl: Controller, q_d, gravity: Gravity, *, coupled: bool = True,
                  tol: float = 1e-12, max_iter: int = 100) -> np.ndarray:
    """The offset e [rad] at which the law holds the arm against gravity at rest.

    Args:
        ctrl: The controller (any memoryless law of e, ė and q̈_d).
        q_d: The constant reference [rad], (n,).
        gravity: g(q) [N·m], e.g. ``robot.gravity``.
        coupled: Solve τ_law(e) = g(q_d − e) for all joints at once (a fixed point of
            per-joint solves); False: the first-order per-joint form
            τ_law,j(e_j) = g_j(q_d).
        tol: Convergence of the fixed point [rad].
        max_iter: Iterations of the fixed point before giving up.

    Returns:
        e per joint; ±inf on a joint whose law cannot supply its gravity torque within
        100 rad (no rest point).

    Raises:
        ArgumentError: the fixed point did not converge.
    """
    q_d = np.asarray(q_d, dtype=float)
    e = np.zeros_like(q_d)
    for _ in range(max_iter if coupled else 1):
        g = np.asarray(gravity(q_d - e if np.all(np.isfinite(e)) else q_d), float)
        new = np.array([_solve_joint(ctrl, q_d, e, j, float(g[j])) for j in range(q_d.size)])
        if not coupled or not np.all(np.isfinite(new)):
            return new
        done = np.max(np.abs(new - e)) <= tol
        e = new
        if done:
            return e
    raise ArgumentError(f"the static offset of {ctrl.name} did not converge in {max_iter} "
                        f"iterations (last e = {e.tolist()} rad)")


def rest_linearisation(ctrl: Controller, q_d, e, robot: Robot, *, step: float = 1e-6
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, P, D) of the closed loop linearised at rest with error e: M·ë + D·ė + P·e = −d
    for a torque disturbance d [N·m] at the joints.

    P_ij = ∂(τ_i − g_i)/∂e_j (the law's stiffness net of the plant's gravity) and
    D_ij = ∂τ_i/∂ė_j, by central differences of ``step`` [rad, rad/s] about the rest state
    q = q_d − e, q̇ = 0 (ė = −q̇); M = M(q_d − e) [kg·m²] of ``robot``, whose gravity g(q)
    [N·m] the plant feels (the Coriolis term is second order in q̇ and drops out).

    Returns:
        M, P [N·m/rad] and D [N·m·s/rad], each (n, n).
    """
    q_d = np.asarray(q_d, dtype=float)
    e = np.asarray(e, dtype=float)
    n = q_d.size

    def net(err: np.ndarray) -> np.ndarray:
        return rest_torque(ctrl, q_d, err) - robot.gravity(q_d - err)

    p, d = np.empty((n, n)), np.empty((n, n))
    for j in range(n):
        h = np.zeros_like(q_d)
        h[j] = step
        p[:, j] = (net(e + h) - net(e - h)) / (2 * step)
        d[:, j] = (rest_torque(ctrl, q_d, e, h) - rest_torque(ctrl, q_d, e, -h)) / (2 * step)
    return robot.mass_matrix(q_d - e), p, d


def rest_damping_ratio(ctrl: Controller, q_d, e, robot: Robot, *,
                       step: float = 1e-6) -> np.ndarray:
    """ζ_j = D_jj/(2√(P_jj·M_jj)) of the closed loop linearised at rest with error e.

    Per joint j, with the other joints held: P_jj = ∂(τ_j − g_j)/∂e_j (the law's stiffness
    net of the plant's gravity) and D_jj = ∂τ_j/∂ė_j (:func:`rest_linearisation`'s
    diagonals), M_jj = M(q)_jj [kg·m²] of ``robot``, whose gravity g(q) [N·m] the plant
    feels. A *small-signal* figure: it says how a step ends near the rest point, not how a
    law that saturates or retunes itself far from it gets there.

    Returns:
        ζ per joint; NaN where P_jj ≤ 0 (no restoring torque: no oscillator).
    """
    m, p, d = rest_linearisation(ctrl, q_d, e, robot, step=step)
    zeta = np.full(m.shape[0], math.nan)
    for j in range(m.shape[0]):
        if p[j, j] > 0:
            zeta[j] = d[j, j] / (2 * math.sqrt(p[j, j] * m[j, j]))
    return zeta
