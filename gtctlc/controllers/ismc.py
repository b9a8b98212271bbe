"""Integral sliding-mode control (Utkin–Shi): no reaching phase.

S = ė + 2λe + λ²z,  ż = e,  z(0) = −(ė(0) + 2λe(0))/λ²  (so that S(0) = 0)
τ = M(q)(q̈_d + 2λė + λ²e) + N(q, q̇) + K·sat(S/φ),  |z| ≤ z_max

On the exact model the equivalent part makes ë + 2λė + λ²e = −M⁻¹K·sat(S/φ) and
Ṡ = −M⁻¹K·sat(S/φ): S starts at 0 and stays there, so the error follows
ë + 2λė + λ²e = 0 from the first sample (critically damped at λ; no reaching phase, no
overshoot). A matched disturbance d moves S off 0; inside the boundary layer
M Ṡ ≈ −(K/φ)S + d, and the integral drives e to 0 while S settles where
K·sat(S/φ) = d (|d| ≤ K): the offset a model error leaves is removed.

z [rad·s] is per member, (B, n): set at the first call of a run from e(0), ė(0), then
z ← clip(z + control_dt·e, −z_max, z_max) once per call (explicit Euler; the clip is the
anti-windup: a z(0) beyond z_max is clipped too, and the run starts off the surface).
"""

from __future__ import annotations

import numpy as np

from gtctlc.controllers.base import Controller
from gtctlc.controllers.registry import declared_default
from gtctlc.controllers.run_state import RunClock
from gtctlc.controllers.smc import Saturation
from gtctlc.robot import Robot
from gtctlc.sim.dynamics import SharedModel
from gtctlc.sim.reference import RefSample

__all__ = ["ISMC"]

#: Default λ [1/s], K [N·m], φ [rad/s], z_max [rad·s].
DEFAULT_LAMBDA = declared_default("ISMC", "lam")
DEFAULT_K = declared_default("ISMC", "k")
DEFAULT_PHI = declared_default("ISMC", "phi")
DEFAULT_Z_MAX = declared_default("ISMC", "z_max")


class ISMC(Controller):
    """Integral sliding-mode controller with the model-based equivalent part.

    Args:
        model: The robot model the controller believes in.
        lam: λ per joint [1/s], > 0 (the error poles, both at −λ).
        k: Switching gain K [N·m], > 0.
        phi: Boundary layer φ [rad/s], ≥ 0 (0 selects sgn).
        z_max: Bound on the integral |z| [rad·s], > 0 (anti-windup).
        control_dt: The period of the calls, which integrates z [s].
        name: Label in tables and plots.
    """

    uses_model = True

    def __init__(self, model: Robot, lam=DEFAULT_LAMBDA, k=DEFAULT_K, phi=DEFAULT_PHI,
                 z_max=DEFAULT_Z_MAX, *, control_dt: float = 1e-3, name: str = "ISMC") -> None:
        super().__init__(model.nv, name)
        self.model = model
        self.lam = self.declared("lam", lam)
        self.k = self.declared("k", k)
        self.phi = self.declared("phi", phi, allow_zero=True)
        self.z_max = self.declared("z_max", z_max)
        self.clock = RunClock(control_dt, name)
        self.control_dt = self.clock.dt
        self._dynamics = SharedModel(model.model)
        self._sat = Saturation(self.phi)
        self._lam2 = self.lam * self.lam
        self._two_lam = 2.0 * self.lam
        self._neg_z_max = -self.z_max
        self.z = np.zeros((0, self.n))  # set at the first call of a run

    def reset(self) -> None:
        self.clock.clear()
        self.z = np.zeros((0, self.n))

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        e = ref.q - q
        de = ref.v - v
        surface = de + self._two_lam * e  # ė + 2λe
        if self.clock.starts(t, e.shape):  # S(0) = 0
            self.z = self._bounded(-surface / self._lam2)
        z = self.z
        S = surface + self._lam2 * z
        tau = ref.a + self._two_lam * de + self._lam2 * e
        self._dynamics.rnea(q, v, tau, tau)  # τ ← M(q)(q̈_d + 2λė + λ²e) + N, in place
        tau += self.k * self._sat(S)
        z += self.control_dt * e
        self._bounded(z)
        return tau

    def _bounded(self, z: np.ndarray) -> np.ndarray:
        """z clipped to [−z_max, z_max], in place."""
        np.maximum(z, self._neg_z_max, out=z)
        return np.minimum(z, self.z_max, out=z)

    def gains(self) -> dict[str, list]:
        return {"lam": self.lam.tolist(), "k": self.k.tolist(), "phi": self.phi.tolist(),
                "z_max": self.z_max.tolist()}

    def shared(self) -> tuple[Robot]:
        return (self.model,)

    def rebuild(self, gains: dict) -> ISMC:
        return ISMC(self.model, control_dt=self.control_dt, name=self.name, **gains)
