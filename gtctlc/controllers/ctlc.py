"""Computed-torque-like control (the paper's eqs. 25-30): no model at run time.

S = ė + (K_p/K_v)e
τ = τ_fuzzy(S) + M̂(q̈_d + K_v ė + K_p e)

The fuzzy term τ_fuzzy(S) stands in for the nonlinear effects N(q, q̇) and the model
error; M̂ is a constant inertia estimate handed in at construction (by default the
diagonal of M at the home pose, computed once by the experiment builder), so the
controller never sees the robot.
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
    """Computed-torque-like controller.

    Args:
        n: Number of joints.
        m_hat: Constant inertia estimate M̂ [kg·m²], (n,) diagonal or (n, n).
        tau_fuzzy: Fuzzy system on a normalised input (default: the paper's Table 1).
        kp: K_p [1/s²], > 0.
        kv: K_v [1/s], > 0.
        input_scale: |S| [rad/s] mapped to the edge of the fuzzy input universe.
        output_scale: Factor on the fuzzy output torque.
        name: Label.

    The default gains are paper.toml's (chosen there for the PUMA 560).
    """

    uses_model = False

    def __init__(self, n: int, m_hat, tau_fuzzy: FuzzyMap | None = None, *, kp=100.0,
                 kv=13.15, input_scale=1.0, output_scale=1.0, name: str = "CTLC") -> None:
        super().__init__(n, name)
        self.m_hat = inertia_estimate(m_hat, n, f"{name} m_hat")
        self.kp = gain_vector(kp, n, f"{name} kp [1/s²]")
        self.kv = gain_vector(kv, n, f"{name} kv [1/s]")
        self.tau_fuzzy = ScaledFuzzy(tau_fuzzy, n, input_scale, output_scale, name)
        self._slope = self.kp / self.kv

    def law(self, e: np.ndarray, de: np.ndarray, a_d: np.ndarray,
            scale: np.ndarray | float = 1.0) -> np.ndarray:
        """τ = τ_fuzzy(S) + M̂(q̈_d + s·K_v ė + s·K_p e) with gain factor s [N·m]."""
        S = de + self._slope * e
        return self.tau_fuzzy(S) + self.m_hat @ (a_d + scale * (self.kv * de + self.kp * e))

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        return self.law(ref.q - q, ref.v - v, ref.a)

    def gains(self) -> dict[str, list]:
        return {"kp": self.kp.tolist(), "kv": self.kv.tolist(),
                "input_scale": self.tau_fuzzy.input_scale.tolist(),
                "output_scale": self.tau_fuzzy.output_scale.tolist(),
                "m_hat": self.m_hat.tolist()}
