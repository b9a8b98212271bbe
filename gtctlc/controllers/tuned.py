"""The gain-tuned fuzzy controllers GTFSMC and GTCTLC (the paper's section 6, eqs. 31-32).

A second Mamdani system, the supervisor A(·), maps the distance to the sliding surface
S₀ to a gain factor α ∈ (0, 1] (near 1 close to the surface, smaller far from it):

* GTFSMC: S₀ = ė + λe; α = A(S₀); S = ė + αλe; then the FSMC law on S.
* GTCTLC: S₀ = ė + (K_p/K_v)e; α = A(S₀); K_p ← αK_p, K_v ← αK_v; then the CTLC law.
  (Scaling both gains leaves the surface slope K_p/K_v, hence S, unchanged; α scales
  the PD part of the M̂ term.)

With α ≡ 1 each equals its base controller sample for sample.
"""

from __future__ import annotations

import numpy as np

from gtctlc.controllers.ctlc import CTLC
from gtctlc.controllers.fsmc import FSMC
from gtctlc.controllers.fuzzy_common import FuzzyMap, ScaledFuzzy
from gtctlc.sim.reference import RefSample

__all__ = ["GTCTLC", "GTFSMC"]


def _supervisor(alpha: FuzzyMap | None, n: int, scale, name: str) -> ScaledFuzzy:
    if alpha is None:
        from gtctlc.fuzzy import default_alpha_supervisor

        alpha = default_alpha_supervisor()
    return ScaledFuzzy(alpha, n, scale, 1.0, f"{name} alpha")


class GTFSMC(FSMC):
    """FSMC whose surface slope is tuned online: S = ė + A(S₀)·λe.

    Args:
        n: Number of joints.
        tau_fuzzy: As for :class:`~gtctlc.controllers.fsmc.FSMC`.
        alpha: The supervisor A on a normalised input (default:
            :func:`gtctlc.fuzzy.default_alpha_supervisor`).
        alpha_input_scale: |S₀| [rad/s] mapped to the edge of A's input universe.
        **gains: lam, k, phi, input_scale, output_scale as for FSMC.
    """

    def __init__(self, n: int, tau_fuzzy: FuzzyMap | None = None,
                 alpha: FuzzyMap | None = None, *, alpha_input_scale=10.0,
                 name: str = "GTFSMC", **gains) -> None:
        super().__init__(n, tau_fuzzy, name=name, **gains)
        self.alpha = _supervisor(alpha, n, alpha_input_scale, name)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        e = ref.q - q
        de = ref.v - v
        a = self.alpha(de + self.lam * e)
        return self.law(de + a * self.lam * e)

    def gains(self) -> dict[str, list]:
        return {**super().gains(), "alpha_input_scale": self.alpha.input_scale.tolist()}


class GTCTLC(CTLC):
    """CTLC whose PD gains are tuned online: K_p ← A(S₀)K_p, K_v ← A(S₀)K_v.

    Args:
        n: Number of joints.
        m_hat: Constant inertia estimate [kg·m²].
        tau_fuzzy: As for :class:`~gtctlc.controllers.ctlc.CTLC`.
        alpha: The supervisor A on a normalised input (default supervisor).
        alpha_input_scale: |S₀| [rad/s] mapped to the edge of A's input universe.
        **gains: kp, kv, input_scale, output_scale as for CTLC.
    """

    def __init__(self, n: int, m_hat, tau_fuzzy: FuzzyMap | None = None,
                 alpha: FuzzyMap | None = None, *, alpha_input_scale=7.6,
                 name: str = "GTCTLC", **gains) -> None:
        super().__init__(n, m_hat, tau_fuzzy, name=name, **gains)
        self.alpha = _supervisor(alpha, n, alpha_input_scale, name)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        e = ref.q - q
        de = ref.v - v
        a = self.alpha(de + self._slope * e)
        return self.law(e, de, ref.a, a)

    def gains(self) -> dict[str, list]:
        return {**super().gains(), "alpha_input_scale": self.alpha.input_scale.tolist()}
