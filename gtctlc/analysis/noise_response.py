"""How much a torque noise moves the loop linearised at rest: a small-signal prediction.

About its rest point the closed loop is M·ë + D·ė + P·e = −w for a torque disturbance w
at the joints (:func:`gtctlc.analysis.static_offset.rest_linearisation`; e = q_d − q,
so the disturbance's effect on q, q − q⁰, is −e's). For white noise of intensity W =
diag(power) [N²·m²·s] (E[w(t)w(s)ᵀ] = W·δ(t − s)), the stationary covariance X of the
state x = (e, ė) solves the Lyapunov equation

    A·X + X·Aᵀ + B·W·Bᵀ = 0,   A = [[0, I], [−M⁻¹P, −M⁻¹D]],   B = [[0], [−M⁻¹]],

and the RMS of e_j is √X_jj. For one joint this is the closed form W/(2·D·P). The
band-limited noise of the disturbance scenario (samples of variance power/T_s held for
T_s) has that intensity, W = power, at frequencies well below 1/T_s (its spectrum is
power·sinc²(ωT_s/2)), which is where these loops live.

What it predicts holds where the loop is near its rest point: after the transient, for a
noise small enough not to push a nonlinear law off its linearisation.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["stationary_rms"]


def stationary_rms(m: np.ndarray, p: np.ndarray, d: np.ndarray, power) -> np.ndarray:
    """RMS [rad] of each joint's error in the stationary response of M·ë + D·ė + P·e = −w
    to white noise w of intensity diag(power) [N²·m²·s].

    Args:
        m: Inertia M (n, n) [kg·m²].
        p: Stiffness P (n, n) [N·m/rad].
        d: Damping D (n, n) [N·m·s/rad].
        power: The noise intensity per joint [N²·m²·s] (Simulink's noise power), (n,).

    Returns:
        (n,) RMS per joint; NaN everywhere when the linear loop is not stable (no
        stationary response).
    """
    from scipy.linalg import solve_continuous_lyapunov

    n = m.shape[0]
    m_inv = np.linalg.inv(m)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ p, -m_inv @ d]])
    if not np.all(np.isfinite(a)) or np.max(np.linalg.eigvals(a).real) >= 0:
        return np.full(n, math.nan)
    b = np.vstack([np.zeros((n, n)), -m_inv])
    w = np.diag(np.broadcast_to(np.asarray(power, dtype=float), (n,)))
    x = solve_continuous_lyapunov(a, -b @ w @ b.T)
    return np.sqrt(np.clip(np.diag(x)[:n], 0.0, None))
