"""Sliding-mode control with the model-based equivalent part (the paper's eqs. 4-8).

S = ė + λe
τ = M(q)(q̈_d + λė) + N(q, q̇) + K·sat(S/φ)

sat is the unit saturation (a boundary layer of width φ around S = 0); with φ = 0 it is
``sign(S)``, the discontinuous law whose chattering the fuzzy controllers aim to remove.
The equivalent part M(q)(q̈_d + λė) + N is evaluated as one RNEA pass.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from gtctlc.controllers.base import Controller, gain_vector
from gtctlc.robot import Robot
from gtctlc.sim.reference import RefSample

__all__ = ["SMC", "Saturation", "saturation"]

#: Default sliding-surface slope λ [1/s], switching gain K [N·m], boundary layer φ [1/s·rad].
DEFAULT_LAMBDA = 10.0
DEFAULT_K = 30.0
DEFAULT_PHI = 1.0


def saturation(S: np.ndarray, phi: np.ndarray) -> np.ndarray:
    """sat(S/φ) clipped to [−1, 1] element-wise; sign(S) where φ = 0."""
    return Saturation(phi)(S)


class Saturation:
    """The switching function sat(S/φ) for fixed per-joint φ ≥ 0 (sign where φ = 0)."""

    def __init__(self, phi: np.ndarray) -> None:
        phi = np.asarray(phi, dtype=float)
        self.sign_only = bool(np.all(phi == 0))
        self.mixed = bool(np.any(phi == 0)) and not self.sign_only
        self.is_sign = phi == 0
        self.inv_phi = np.where(phi > 0, 1.0 / np.where(phi > 0, phi, 1.0), 0.0)
        self._inv_phi_list = self.inv_phi.tolist() if phi.size <= 8 else None

    def __call__(self, S: np.ndarray) -> np.ndarray:
        if self.sign_only:
            return np.sign(S)
        if self._inv_phi_list is not None and not self.mixed and S.ndim == 1:
            # a joint vector: clip on Python floats (NaN propagates as in NumPy)
            return np.array([s * p if -1.0 <= s * p <= 1.0 or s != s else
                             (1.0 if s * p > 1.0 else -1.0)
                             for s, p in zip(S.tolist(), self._inv_phi_list)])  # noqa: B905
        out = np.minimum(np.maximum(S * self.inv_phi, -1.0), 1.0)
        if self.mixed:
            out[self.is_sign] = np.sign(S[self.is_sign])
        return out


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
        self.lam = gain_vector(lam, self.n, f"{name} lam [1/s]")
        self.k = gain_vector(k, self.n, f"{name} k [N·m]")
        self.phi = gain_vector(phi, self.n, f"{name} phi [rad/s]", allow_zero=True)
        self._pin_model = model.model
        self._pin_data = model.model.createData()
        self._sat = Saturation(self.phi)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        de = ref.v - v
        S = de + self.lam * (ref.q - q)
        tau = pin.rnea(self._pin_model, self._pin_data, q, v, ref.a + self.lam * de)
        tau += self.k * self._sat(S)
        return tau

    def gains(self) -> dict[str, list[float]]:
        return {"lam": self.lam.tolist(), "k": self.k.tolist(), "phi": self.phi.tolist()}
