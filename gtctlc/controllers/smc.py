"""Sliding-mode control with the model-based equivalent part (the paper's eqs. 4-8).

S = ė + λe
τ = M(q)(q̈_d + λė) + N(q, q̇) + K·sat(S/φ)

sat is the unit saturation (a boundary layer of width φ around S = 0); with φ = 0 it is
``sign(S)``, the discontinuous law whose chattering the fuzzy controllers aim to remove.
The equivalent part M(q)(q̈_d + λė) + N is evaluated as one RNEA pass (for a batch, one
``pin.rneaInParallel`` call over every member).
"""

from __future__ import annotations

import numpy as np

from gtctlc.controllers.base import Controller
from gtctlc.controllers.registry import declared_default
from gtctlc.robot import Robot
from gtctlc.sim.dynamics import SharedModel
from gtctlc.sim.reference import RefSample

__all__ = ["SMC", "Saturation", "saturation"]

#: Default sliding-surface slope λ [1/s], switching gain K [N·m], boundary layer φ [rad/s]
#: (as the registry row declares them).
DEFAULT_LAMBDA = declared_default("SMC", "lam")
DEFAULT_K = declared_default("SMC", "k")
DEFAULT_PHI = declared_default("SMC", "phi")


def saturation(S: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """sat(S/φ) clipped to [−1, 1] element-wise; sign(S) where φ = 0."""
    return Saturation(phi)(S)


class Saturation:
    """The switching function sat(S/φ) for fixed per-joint φ ≥ 0 (sign where φ = 0).

    φ is (n,) or (B, n); S any array that broadcasts against it; the result is float64 in
    their broadcast shape. NaN stays NaN, ±inf gives ±1.
    """

    def __init__(self, phi: np.ndarray) -> None:
        phi = np.asarray(phi, dtype=float)
        self.is_sign = phi == 0
        self.sign_only = bool(np.all(self.is_sign))
        self.mixed = bool(np.any(self.is_sign)) and not self.sign_only
        # 1/φ, and 1 where φ = 0 (those joints take sign(S); S·1 is finite where S is, so a
        # diverging S = ±inf gives no 0·inf warning)
        self.inv_phi = 1.0 / np.where(self.is_sign, 1.0, phi)
        # bounds of φ's shape: a ufunc on equal shapes has the least overhead
        self._one, self._minus_one = np.ones_like(self.inv_phi), -np.ones_like(self.inv_phi)

    def __call__(self, S: np.ndarray) -> np.ndarray:
        if self.sign_only:  # in φ's broadcast shape and float64, like the other paths
            return np.sign(S if S.shape == self._one.shape and S.dtype is self._one.dtype
                           else S * self._one)  # (S·1 = S, bit for bit: one ufunc less)
        out = np.minimum(np.maximum(S * self.inv_phi, self._minus_one), self._one)
        return np.where(self.is_sign, np.sign(S), out) if self.mixed else out


class SMC(Controller):
    """Sliding-mode controller with equivalent control from a (nominal) model.

    Args:
        model: The robot model the controller believes in.
        lam: Surface slope λ per joint [1/s], > 0.
        k: Switching gain K per joint [N·m], > 0.
        phi: Boundary-layer width φ per joint [rad/s], ≥ 0; 0 selects sgn.
        name: Label in tables and plots.
    """

    uses_model = True

    def __init__(self, model: Robot, lam=DEFAULT_LAMBDA, k=DEFAULT_K, phi=DEFAULT_PHI,
                 name: str = "SMC") -> None:
        super().__init__(model.nv, name)
        self.model = model
        self.lam = self.declared("lam", lam)
        self.k = self.declared("k", k)
        self.phi = self.declared("phi", phi, allow_zero=True)
        self._dynamics = SharedModel(model.model)
        self._sat = Saturation(self.phi)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        de = ref.v - v
        S = de + self.lam * (ref.q - q)
        tau = ref.a + self.lam * de
        self._dynamics.rnea(q, v, tau, tau)  # τ ← M(q)(q̈_d + λė) + N(q, q̇), in place
        tau += self.k * self._sat(S)
        return tau

    def gains(self) -> dict[str, list]:
        return {"lam": self.lam.tolist(), "k": self.k.tolist(), "phi": self.phi.tolist()}

    def shared(self) -> tuple[Robot]:
        return (self.model,)

    def rebuild(self, gains: dict) -> SMC:
        return SMC(self.model, name=self.name, **gains)
