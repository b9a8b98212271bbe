"""Computed-torque-like control (the paper's eqs. 25-30): no model at run time.

L = M̂(q̈_d + K_v ė + K_p e)        (eq. 26: a torque [N·m])
τ = τ_fuzzy(L) + L

L is CTC's law with the model replaced by a constant inertia estimate M̂ (by default the
diagonal of M at the home pose, computed once by the experiment builder) and without
N(q, q̇); the fuzzy term τ_fuzzy(L), whose input is L itself scaled per joint by an
input scale in N·m, stands in for N and the model error. The controller never sees the
robot.
"""

from __future__ import annotations

import numpy as np

from gtctlc.controllers.base import Controller, gain_vector
from gtctlc.controllers.fuzzy_common import FuzzyMap, ScaledFuzzy
from gtctlc.errors import GainError
from gtctlc.sim.reference import RefSample

__all__ = ["CTLC", "inertia_estimate"]


def inertia_estimate(m_hat, n: int, what: str = "m_hat") -> np.ndarray:
    """Validate M̂ [kg·m²]: an (n,) diagonal or (n, n) symmetric positive-definite matrix.

    Returns:
        The (n, n) matrix, read-only.
    """
    try:
        arr = np.asarray(m_hat, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GainError(f"{what} = {m_hat!r} is not a vector or a square matrix of numbers "
                        f"[kg·m²]") from exc
    if arr.ndim <= 1:
        diag = gain_vector(arr, n, f"{what} [kg·m²]")
        arr = np.diag(diag)
    if arr.shape != (n, n):
        raise GainError(f"{what} has shape {arr.shape}; expected ({n},) or ({n}, {n})")
    if not np.all(np.isfinite(arr)) or not np.allclose(arr, arr.T):
        raise GainError(f"{what} = {arr.tolist()} must be finite and symmetric")
    if np.min(np.linalg.eigvalsh(arr)) <= 0:
        raise GainError(f"{what} = {arr.tolist()} must be positive definite")
    arr = arr.copy()
    arr.setflags(write=False)
    return arr


class CTLC(Controller):
    """Computed-torque-like controller: τ = τ_fuzzy(L) + L, L = M̂(q̈_d + K_v ė + K_p e).

    Args:
        n: Number of joints.
        m_hat: Constant inertia estimate M̂ [kg·m²], (n,) diagonal or (n, n).
        tau_fuzzy: Fuzzy system on a normalised input (default: the paper's Table 1).
        kp: K_p [1/s²], > 0.
        kv: K_v [1/s], > 0.
        input_scale: |L| [N·m] mapped to the edge of the fuzzy input universe.
        output_scale: Factor on the fuzzy output torque (dimensionless).
        name: Label.

    The defaults are generic (CTC's ω = 10 rad/s, ζ = 0.6575; a fuzzy universe of
    ±50 N·m); paper.toml gives the PUMA 560's per-joint gains and the rule behind them.
    """

    uses_model = False

    def __init__(self, n: int, m_hat, tau_fuzzy: FuzzyMap | None = None, *, kp=100.0,
                 kv=13.15, input_scale=50.0, output_scale=1.0, name: str = "CTLC") -> None:
        super().__init__(n, name)
        self.m_hat = inertia_estimate(m_hat, n, f"{name} m_hat")
        self.kp = gain_vector(kp, n, f"{name} kp [1/s²]")
        self.kv = gain_vector(kv, n, f"{name} kv [1/s]")
        self.tau_fuzzy = ScaledFuzzy(tau_fuzzy, n, input_scale, output_scale, name)

    def linear_part(self, e: np.ndarray, de: np.ndarray, a_d: np.ndarray,
                    kp_factor: np.ndarray | float = 1.0,
                    kv_factor: np.ndarray | float = 1.0) -> np.ndarray:
        """L = M̂(q̈_d + f_v·K_v ė + f_p·K_p e) [N·m], the gains times factors f (eq. 26)."""
        return self.m_hat @ (a_d + kv_factor * self.kv * de + kp_factor * self.kp * e)

    def law(self, L: np.ndarray) -> np.ndarray:
        """τ = τ_fuzzy(L) + L [N·m]."""
        return self.tau_fuzzy(L) + L

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        return self.law(self.linear_part(ref.q - q, ref.v - v, ref.a))

    def gains(self) -> dict[str, list]:
        return {"kp": self.kp.tolist(), "kv": self.kv.tolist(),
                "input_scale": self.tau_fuzzy.input_scale.tolist(),
                "output_scale": self.tau_fuzzy.output_scale.tolist(),
                "m_hat": self.m_hat.tolist()}
