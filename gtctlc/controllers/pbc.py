"""Passivity-based control (Slotine–Li) on the nominal model.

q̇_r = q̇_d + Λe,  q̈_r = q̈_d + Λė,  s = ė + Λe = q̇_r − q̇
τ = M(q)q̈_r + C(q, q̇)q̇_r + g(q) + K_D s

with C the Christoffel Coriolis matrix, for which Ṁ − 2C is skew-symmetric. On the
exact model the closed loop is M ṡ + C s + K_D s = 0, and V = ½sᵀM(q)s decreases:
V̇ = −sᵀK_D s (the skew-symmetry cancels sᵀ(Ṁ − 2C)s). s → 0 exponentially, and then
ė + Λe = 0: e follows. The term M q̈_r + C(q, q̇)q̇_r + g is two RNEA passes by
polarisation (:class:`~gtctlc.sim.passivity.SlotineLiTerm`; not rnea(q, q̇_r, q̈_r),
which would be C(q, q̇_r)q̇_r).

With K_D = Λ·M_jj (the automatic rule, :mod:`gtctlc.gains.beyond`) each joint's s
decays at about Λ, the error dynamics are about (d/dt + Λ)²e = 0, and at t = 0 of a step
from rest τ = g + K_D Λ e(0), the torque SMC's rule asks for.
"""

from __future__ import annotations

import numpy as np

from gtctlc.controllers.base import Controller
from gtctlc.controllers.registry import declared_default
from gtctlc.robot import Robot
from gtctlc.sim.passivity import SlotineLiTerm
from gtctlc.sim.reference import RefSample

__all__ = ["PBC", "reference_velocity"]

#: Default Λ [1/s] and K_D [N·m·s/rad].
DEFAULT_LAMBDA = declared_default("PBC", "lam")
DEFAULT_KD = declared_default("PBC", "kd")


def reference_velocity(lam: np.ndarray, q: np.ndarray, v: np.ndarray,
                       ref: RefSample) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q̇_r, q̈_r, s) = (q̇_d + Λe, q̈_d + Λė, ė + Λe) [rad/s, rad/s², rad/s]."""
    e = ref.q - q
    de = ref.v - v
    lam_e = lam * e
    return ref.v + lam_e, ref.a + lam * de, de + lam_e


class PBC(Controller):
    """Slotine–Li passivity-based controller on a (nominal) model.

    Args:
        model: The robot model the controller believes in.
        lam: Λ per joint [1/s], > 0.
        kd: Damping K_D per joint [N·m·s/rad], > 0.
        name: Label in tables and plots.
    """

    uses_model = True

    def __init__(self, model: Robot, lam=DEFAULT_LAMBDA, kd=DEFAULT_KD,
                 name: str = "PBC") -> None:
        super().__init__(model.nv, name)
        self.model = model
        self.lam = self.declared("lam", lam)
        self.kd = self.declared("kd", kd)
        self._term = SlotineLiTerm(model.model)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        v_r, a_r, s = reference_velocity(self.lam, q, v, ref)
        tau = self._term(q, v, v_r, a_r)  # M(q)q̈_r + C(q, q̇)q̇_r + g(q)
        tau += self.kd * s
        return tau

    def gains(self) -> dict[str, list]:
        return {"lam": self.lam.tolist(), "kd": self.kd.tolist()}

    def shared(self) -> tuple[Robot]:
        return (self.model,)

    def rebuild(self, gains: dict) -> PBC:
        return PBC(self.model, name=self.name, **gains)
