"""Fuzzy sliding-mode control (the paper's eqs. 16-24): no model at run time.

S = ė + λe
τ = τ_fuzzy(S) + K·sat(S/φ)

τ_fuzzy, the paper's single-input Mamdani system, replaces the model-based equivalent
control M(q)(q̈_d + λė) + N of SMC; the switching term K·sat(S/φ) is kept.
"""

from __future__ import annotations

import numpy as np

from gtctlc.controllers.base import Controller, gain_vector
from gtctlc.controllers.fuzzy_common import FuzzyMap, ScaledFuzzy
from gtctlc.controllers.smc import Saturation
from gtctlc.sim.reference import RefSample

__all__ = ["FSMC"]


class FSMC(Controller):
    """Fuzzy sliding-mode controller.

    Args:
        n: Number of joints.
        tau_fuzzy: The fuzzy system F on a normalised input (default: the paper's
            Table 1, :func:`gtctlc.fuzzy.paper_tau_fuzzy`).
        lam: Surface slope λ [1/s], > 0.
        k: Switching gain K [N·m], > 0.
        phi: Boundary layer φ [rad/s], ≥ 0 (0 selects sgn).
        input_scale: |S| [rad/s] mapped to the edge of F's input universe.
        output_scale: Factor on F's output torque (dimensionless).
        name: Label.

    The defaults are generic (λ = 10 1/s, K = 50 N·m, φ = 0.5 rad/s, both scales 1);
    paper.toml gives the PUMA 560's per-joint gains and the rules behind them.
    """

    uses_model = False

    def __init__(self, n: int, tau_fuzzy: FuzzyMap | None = None, *, lam=10.0, k=50.0,
                 phi=0.5, input_scale=1.0, output_scale=1.0, name: str = "FSMC") -> None:
        super().__init__(n, name)
        self.lam = gain_vector(lam, n, f"{name} lam [1/s]")
        self.k = gain_vector(k, n, f"{name} k [N·m]")
        self.phi = gain_vector(phi, n, f"{name} phi [rad/s]", allow_zero=True)
        self.tau_fuzzy = ScaledFuzzy(tau_fuzzy, n, input_scale, output_scale, name)
        self._sat = Saturation(self.phi)

    def law(self, S: np.ndarray) -> np.ndarray:
        """τ = τ_fuzzy(S) + K·sat(S/φ) for a surface value S [rad/s] → [N·m]."""
        return self.tau_fuzzy(S) + self.k * self._sat(S)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        S = (ref.v - v) + self.lam * (ref.q - q)
        return self.law(S)

    def gains(self) -> dict[str, list]:
        return {"lam": self.lam.tolist(), "k": self.k.tolist(), "phi": self.phi.tolist(),
                "input_scale": self.tau_fuzzy.input_scale.tolist(),
                "output_scale": self.tau_fuzzy.output_scale.tolist()}

    def shared(self) -> tuple:
        return (self.tau_fuzzy.system,)

    def rebuild(self, gains: dict) -> FSMC:
        return FSMC(self.n, self.tau_fuzzy.system, name=self.name, **gains)
