"""Super-twisting sliding-mode control (Levant's second-order sliding mode).

S = ė + λe
τ = M(q)(q̈_d + λė + u) + N(q, q̇),  u = k₁|S|^½·sgn(S) + w,  ẇ = k₂·sgn(S)

On the nominal model the equivalent part leaves Ṡ = −u + ρ, with ρ the matched
disturbance (model error, torque noise) seen as an acceleration [rad/s²]. The
super-twisting algorithm drives S and Ṡ to 0 in finite time for any ρ whose rate is
bounded, |ρ̇| ≤ L [rad/s³], with Levant–Moreno's gains k₁ = 1.5√L, k₂ = 1.1L; w
converges to ρ. The control u is continuous (the discontinuity is integrated into w):
no boundary layer is needed against chattering, yet the surface is reached exactly.

``eps`` > 0 smooths both sgn into sat(S/ε) (a boundary of width ε [rad/s]); 0 keeps sgn.
w [rad/s²] is per member, (B, n): 0 at the first call of a run, then
w ← clip(w + control_dt·k₂·sgn(S), −w_max, w_max) once per call (explicit Euler; the
bound keeps M_jj·|w| within the torque budget when the arm cannot follow).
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

__all__ = ["STSMC", "levant_moreno_gains"]

#: Default λ [1/s], k₁ [√(rad/s³)], k₂ [rad/s³], w_max [rad/s²].
DEFAULT_LAMBDA = declared_default("STSMC", "lam")
DEFAULT_K1 = declared_default("STSMC", "k1")
DEFAULT_K2 = declared_default("STSMC", "k2")
DEFAULT_W_MAX = declared_default("STSMC", "w_max")
DEFAULT_EPS = declared_default("STSMC", "eps")


def levant_moreno_gains(bound) -> tuple[np.ndarray, np.ndarray]:
    """k₁ = 1.5√L [√(rad/s³)] and k₂ = 1.1·L [rad/s³] for a disturbance-rate bound L
    [rad/s³] (Levant 1998; Moreno & Osorio 2012)."""
    L = np.asarray(bound, dtype=float)
    return 1.5 * np.sqrt(L), 1.1 * L


class STSMC(Controller):
    """Super-twisting sliding-mode controller on a (nominal) model.

    Args:
        model: The robot model the controller believes in.
        lam: Surface slope λ per joint [1/s], > 0.
        k1: Gain on |S|^½ [√(rad/s³)], > 0.
        k2: Gain of the integral term, ẇ = k₂·sgn(S) [rad/s³], > 0.
        w_max: Bound on |w| [rad/s²], > 0.
        eps: Boundary ε of the smoothed sgn [rad/s], ≥ 0 (0: sgn itself).
        control_dt: The period of the calls, which integrates w [s].
        name: Label in tables and plots.
    """

    uses_model = True

    def __init__(self, model: Robot, lam=DEFAULT_LAMBDA, k1=DEFAULT_K1, k2=DEFAULT_K2,
                 w_max=DEFAULT_W_MAX, eps=DEFAULT_EPS, *, control_dt: float = 1e-3,
                 name: str = "STSMC") -> None:
        super().__init__(model.nv, name)
        self.model = model
        self.lam = self.declared("lam", lam)
        self.k1 = self.declared("k1", k1)
        self.k2 = self.declared("k2", k2)
        self.w_max = self.declared("w_max", w_max)
        self.eps = self.declared("eps", eps, allow_zero=True)
        self.clock = RunClock(control_dt, name)
        self.control_dt = self.clock.dt
        self._dynamics = SharedModel(model.model)
        self._sgn = Saturation(self.eps)
        self._step = self.control_dt * self.k2
        self._neg_w_max = -self.w_max
        self.w = np.zeros((0, self.n))  # set at the first call of a run

    def reset(self) -> None:
        self.clock.clear()
        self.w = np.zeros((0, self.n))

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        de = ref.v - v
        S = de + self.lam * (ref.q - q)
        if self.clock.starts(t, S.shape):
            self.w = np.zeros(S.shape)
        w = self.w
        sgn = self._sgn(S)
        tau = ref.a + self.lam * de + self.k1 * np.sqrt(np.abs(S)) * sgn + w
        self._dynamics.rnea(q, v, tau, tau)  # τ ← M(q)(q̈_d + λė + u) + N, in place
        w += self._step * sgn
        np.maximum(w, self._neg_w_max, out=w)
        np.minimum(w, self.w_max, out=w)
        return tau

    def gains(self) -> dict[str, list]:
        return {"lam": self.lam.tolist(), "k1": self.k1.tolist(), "k2": self.k2.tolist(),
                "w_max": self.w_max.tolist(), "eps": self.eps.tolist()}

    def shared(self) -> tuple[Robot]:
        return (self.model,)

    def rebuild(self, gains: dict) -> STSMC:
        return STSMC(self.model, control_dt=self.control_dt, name=self.name, **gains)
