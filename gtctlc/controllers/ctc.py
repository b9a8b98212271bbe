"""Computed-torque control (the paper's eq. 14).

τ = M(q)(q̈_d + K_v ė + K_p e) + N(q, q̇)

On the exact model this linearises and decouples the arm: every joint's error obeys
ë + K_v ė + K_p e = 0, a second-order system with ω_n = √K_p and ζ = K_v / (2√K_p).

The default gains K_p = 100 s⁻², K_v = 13.15 s⁻¹ (ω_n = 10 rad/s, ζ = 0.6575) give a
step overshoot exp(−πζ/√(1−ζ²)) = 6.44 %, the paper's CTC figure.

M(q)·a + N(q, q̇) is evaluated as one RNEA pass: the same quantity as CRBA's M times a
plus the nonlinear effects, in O(n) and without forming M; for a batch, one
``pin.rneaInParallel`` call over every member (:class:`~gtctlc.sim.dynamics.SharedModel`).
"""

from __future__ import annotations

import math

import numpy as np

from gtctlc.controllers.base import Controller
from gtctlc.controllers.registry import declared_default
from gtctlc.robot import Robot
from gtctlc.sim.dynamics import SharedModel
from gtctlc.sim.reference import RefSample

__all__ = ["CTC", "ctc_damping_for_overshoot", "damping_for_overshoot", "overshoot_for_damping"]

#: Default CTC stiffness K_p [1/s²] and damping K_v [1/s] (ζ = 0.6575 → 6.44 % overshoot).
DEFAULT_KP = declared_default("CTC", "kp")
DEFAULT_KV = declared_default("CTC", "kv")


def ctc_damping_for_overshoot(kp: float, overshoot_pct: float) -> float:
    """K_v [1/s] that gives a step overshoot ``overshoot_pct`` [%] with stiffness kp [1/s²].

    K_v = 2ζ√K_p with ζ = :func:`damping_for_overshoot`.
    """
    return 2.0 * damping_for_overshoot(overshoot_pct) * math.sqrt(kp)


def damping_for_overshoot(overshoot_pct: float) -> float:
    """The damping ratio whose second-order step overshoots by ``overshoot_pct`` [%]:
    ζ = −ln(OS)/√(π² + ln²(OS)), OS = overshoot_pct/100."""
    ln_os = math.log(overshoot_pct / 100.0)
    return -ln_os / math.sqrt(math.pi**2 + ln_os**2)


def overshoot_for_damping(zeta: float) -> float:
    """The overshoot [%] of a second-order step with damping ratio ζ: 100·exp(−πζ/√(1−ζ²)),
    0 for ζ ≥ 1 (NaN for NaN)."""
    if not zeta < 1.0:
        return 0.0 if zeta >= 1.0 else math.nan
    return 100.0 * math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2))


class CTC(Controller):
    """Computed-torque controller on a (nominal) model.

    Args:
        model: The robot model the controller believes in (nominal; may differ from the
            plant in the model-error scenario).
        kp: Stiffness K_p per joint [1/s²] (scalar broadcast; (B, n) for a batch), > 0.
        kv: Damping K_v per joint [1/s], > 0.
        name: Label in tables and plots.
    """

    uses_model = True

    def __init__(self, model: Robot, kp=DEFAULT_KP, kv=DEFAULT_KV, name: str = "CTC") -> None:
        super().__init__(model.nv, name)
        self.model = model
        self.kp = self.declared("kp", kp)
        self.kv = self.declared("kv", kv)
        self._dynamics = SharedModel(model.model)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        tau = ref.a + self.kv * (ref.v - v) + self.kp * (ref.q - q)  # a = q̈_d + K_v ė + K_p e
        self._dynamics.rnea(q, v, tau, tau)  # τ ← M(q)a + N(q, q̇), in place
        return tau

    def gains(self) -> dict[str, list]:
        return {"kp": self.kp.tolist(), "kv": self.kv.tolist()}

    def shared(self) -> tuple[Robot]:
        return (self.model,)

    def rebuild(self, gains: dict) -> CTC:
        return CTC(self.model, name=self.name, **gains)
