"""Fuzzy sliding-mode control (the paper's eqs. 16-24): no model at run time.

S = ė + λe
τ = τ_fuzzy(S) + K·sat(S/φ)

τ_fuzzy, the paper's single-input Mamdani system, replaces the model-based equivalent
control M(q)(q̈_d + λė) + N of SMC; the switching term K·sat(S/φ) is kept.

With an integral gain ``ki`` (k_i [1/s²]; default None, the paper's law), S = ė + λe + k_i z,
ż = e, held while the torque saturates or |e| exceeds the band ``ki_band``
(:mod:`gtctlc.controllers.integral`): the static offset under gravity is removed.
"""

from __future__ import annotations

from operator import add
from typing import ClassVar

import numpy as np

from gtctlc.controllers.fuzzy_common import (
    FLOAT_LAW_SIZE,
    FloatGains,
    FuzzyMap,
    ScaledFuzzy,
    errors_on_floats,
)
from gtctlc.controllers.integral import IntegralLaw
from gtctlc.controllers.registry import declared_defaults
from gtctlc.controllers.smc import Saturation
from gtctlc.sim.reference import RefSample

__all__ = ["FSMC"]


#: FSMC's declared gain defaults (its registry row).
DEFAULTS = declared_defaults("FSMC")


class FSMC(IntegralLaw):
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
        ki: Integral gain k_i [1/s²], ≥ 0; None (default): no integral (the paper's law).
        effort_limits: τ_max per joint [N·m] at which ki's integral is held (None: never).
        ki_band: The integration band [rad]: z integrates only where |e| ≤ ki_band, > 0
            (default inf: everywhere; given only with ki).
        control_dt: The period of the calls, which integrates z [s] (with ki only).
        name: Label.

    The defaults are generic (λ = 10 1/s, K = 50 N·m, φ = 0.5 rad/s, both scales 1);
    paper.toml gives the PUMA 560's per-joint gains and the rules behind them.
    """

    uses_model = False
    #: The most inputs (members × joints) of its float path (:data:`FLOAT_LAW_SIZE`).
    floats_up_to: ClassVar[int] = FLOAT_LAW_SIZE

    def __init__(self, n: int, tau_fuzzy: FuzzyMap | None = None, *, lam=DEFAULTS["lam"],
                 k=DEFAULTS["k"], phi=DEFAULTS["phi"], input_scale=DEFAULTS["input_scale"],
                 output_scale=DEFAULTS["output_scale"], ki=None, ki_band=None,
                 effort_limits=None, control_dt: float = 1e-3, name: str = "FSMC") -> None:
        super().__init__(n, name)
        self.lam = self.declared("lam", lam)
        self.k = self.declared("k", k)
        self.phi = self.declared("phi", phi, allow_zero=True)
        self.tau_fuzzy = ScaledFuzzy(tau_fuzzy, n, input_scale, output_scale, name)
        self._sat = Saturation(self.phi)
        self.init_integral(ki, ki_band, effort_limits, control_dt, "1/s²")
        self._floats = self._float_gains()

    def _float_gains(self) -> FloatGains | None:
        """The float path's shape and λ, K, 1/φ as Python floats (one per member and joint):
        for a law of at most FLOAT_LAW_SIZE inputs whose τ_fuzzy evaluates floats, φ > 0
        everywhere; else None."""
        gains = (self.lam, self.k, self._sat.inv_phi)
        size = self.tau_fuzzy.float_size
        if not 0 < size <= self.floats_up_to or self._sat.is_sign.any() or \
                any(g.size != size for g in gains):
            return None
        return (self.lam.shape, self.lam.ravel().tolist(), self.k.ravel().tolist(),
                self._sat.inv_phi.ravel().tolist())

    def law(self, S: np.ndarray) -> np.ndarray:
        """τ = τ_fuzzy(S) + K·sat(S/φ) for a surface value S [rad/s] → [N·m]."""
        return self.tau_fuzzy(S) + self.k * self._sat(S)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        if self.on_floats(q, ref):
            e, de = errors_on_floats(q, v, ref)
            lam = self._floats[1]  # type: ignore[index]
            # zip without strict= (0.25 µs a call): on_floats checked the shapes
            return self.law_on_floats(t, e, [d + m * x for d, m, x in zip(  # noqa: B905
                de, lam, e)], q.shape)
        if self.integrates:
            e = ref.q - q
            return self.integrated(t, e, (ref.v - v) + self.lam * e)
        S = (ref.v - v) + self.lam * (ref.q - q)
        return self.law(S)

    def on_floats(self, q: np.ndarray, ref: RefSample) -> bool:
        """Whether this call takes the float path: a state and reference of the gains'
        shape (a few members), an integral term (with ki) of that shape too. Its
        operations are the array path's, element by element in the same order: the same
        bits, without NumPy's per-call cost on a few numbers (FSMC at one member ~6
        instead of ~11 µs)."""
        return self._floats is not None and q.shape == ref.q.shape == ref.v.shape == \
            self._floats[0] and self.integral_on_floats(q.shape)

    def law_on_floats(self, t: float, e: list[float], surface: list[float],
                      shape: tuple[int, ...]) -> np.ndarray:
        """The law on S = surface (+ k_i z with ki, z then updated once: :meth:`integrated`)
        on Python floats, e [rad] and the surface [rad/s] in C order, as an array of
        ``shape`` [N·m]."""
        if not self.integrates:
            return np.array(self.law_floats(surface)).reshape(shape)
        integral = self.integral
        assert integral is not None
        tau = self.law_floats(list(map(add, surface, integral.term_floats(t, shape))))
        integral.update_floats(e, tau)
        return np.array(tau).reshape(shape)

    def law_floats(self, S: list[float]) -> list[float]:
        """:meth:`law` on Python floats (S [rad/s] in C order) [N·m]."""
        _, _, k, inv_phi = self._floats  # type: ignore[misc]
        tau = []
        for f, kk, s, ip in zip(self.tau_fuzzy.floats(S), k, S, inv_phi):  # noqa: B905
            x = s * ip  # sat: min(max(S/φ, −1), 1), NaN kept (as np.maximum / np.minimum)
            tau.append(f + kk * (-1.0 if x < -1.0 else 1.0 if x > 1.0 else x))
        return tau

    def integrated(self, t: float, e: np.ndarray, surface: np.ndarray) -> np.ndarray:
        """The law on S = surface + k_i z (surface = ė + λe, or GTFSMC's ė + αλe) [N·m],
        z updated once."""
        assert self.integral is not None
        tau = self.law(surface + self.integral.term(t, e))
        self.integral.update(e, tau)
        return tau

    def gains(self) -> dict[str, list]:
        return {"lam": self.lam.tolist(), "k": self.k.tolist(), "phi": self.phi.tolist(),
                "input_scale": self.tau_fuzzy.input_scale.tolist(),
                "output_scale": self.tau_fuzzy.output_scale.tolist(), **self.integral_gains()}

    def shared(self) -> tuple:
        return (self.tau_fuzzy.system,)

    def rebuild(self, gains: dict) -> FSMC:
        return FSMC(self.n, self.tau_fuzzy.system, name=self.name,
                    **{**self.integral_settings(), **gains})
