"""Adaptive-gain sliding-mode control: the switching gain grows only where it is needed.

S = ė + λe
τ = M(q)(q̈_d + λė) + N(q, q̇) + K̂·sat(S/φ)
K̂̇ = γ|S| − σ(K̂ − K_min),  K_min ≤ K̂ ≤ K_max,  K̂(0) = K_min

SMC's law with its switching gain K adapted per joint: off the surface K̂ rises at
γ|S|, on it the leakage σ lets it fall back to K_min, so the gain (and the chattering it
makes) stays as small as the uncertainty allows instead of sized for the worst case. At
a steady |S| the gain settles at K_min + γ|S|/σ (K_max at |S| = φ with the automatic
rule, :mod:`gtctlc.gains.beyond`); 1/σ is the adaptation's time constant, slower than
the loop's 1/λ.

K̂ [N·m] is per member, (B, n): K_min at the first call of a run, then
K̂ ← clip(K̂ + control_dt·(γ|S| − σ(K̂ − K_min)), K_min, K_max) once per call (explicit
Euler, with the torque of that call computed with the K̂ before the update).
"""

from __future__ import annotations

import numpy as np

from gtctlc.controllers.base import Controller
from gtctlc.controllers.registry import declared_default
from gtctlc.controllers.run_state import RunClock
from gtctlc.controllers.smc import Saturation
from gtctlc.errors import GainError
from gtctlc.robot import Robot
from gtctlc.sim.dynamics import SharedModel
from gtctlc.sim.reference import RefSample

__all__ = ["ASMC"]

#: Default λ [1/s], K_min and K_max [N·m], γ [N·m/rad], σ [1/s], φ [rad/s].
DEFAULT_LAMBDA = declared_default("ASMC", "lam")
DEFAULT_K_MIN = declared_default("ASMC", "k_min")
DEFAULT_K_MAX = declared_default("ASMC", "k_max")
DEFAULT_GAMMA = declared_default("ASMC", "gamma")
DEFAULT_SIGMA = declared_default("ASMC", "sigma")
DEFAULT_PHI = declared_default("ASMC", "phi")


class ASMC(Controller):
    """Adaptive-gain sliding-mode controller on a (nominal) model.

    Args:
        model: The robot model the controller believes in.
        lam: Surface slope λ per joint [1/s], > 0.
        k_min: Least switching gain K_min [N·m], ≥ 0 (K̂'s start and floor).
        k_max: Largest switching gain K_max [N·m], ≥ K_min, > 0.
        gamma: Adaptation rate γ [N·m/rad] (K̂̇ = γ|S| − …), ≥ 0.
        sigma: Leakage σ [1/s], ≥ 0.
        phi: Boundary layer φ [rad/s], ≥ 0 (0 selects sgn).
        control_dt: The period of the calls, which integrates K̂ [s].
        name: Label in tables and plots.

    Raises:
        GainError: a gain out of its range, or K_min > K_max on some joint.
    """

    uses_model = True

    def __init__(self, model: Robot, lam=DEFAULT_LAMBDA, k_min=DEFAULT_K_MIN,
                 k_max=DEFAULT_K_MAX, gamma=DEFAULT_GAMMA, sigma=DEFAULT_SIGMA,
                 phi=DEFAULT_PHI, *, control_dt: float = 1e-3, name: str = "ASMC") -> None:
        super().__init__(model.nv, name)
        self.model = model
        self.lam = self.declared("lam", lam)
        self.k_min = self.declared("k_min", k_min, allow_zero=True)
        self.k_max = self.declared("k_max", k_max)
        self.gamma = self.declared("gamma", gamma, allow_zero=True)
        self.sigma = self.declared("sigma", sigma, allow_zero=True)
        self.phi = self.declared("phi", phi, allow_zero=True)
        if np.any(self.k_min > self.k_max):
            raise GainError(f"{name}: k_min = {self.k_min.tolist()} N·m exceeds k_max = "
                            f"{self.k_max.tolist()} N·m on some joint; expected "
                            "k_min ≤ k_max")
        self.clock = RunClock(control_dt, name)
        self.control_dt = self.clock.dt
        self._dynamics = SharedModel(model.model)
        self._sat = Saturation(self.phi)
        self.k_hat = np.zeros((0, self.n))  # set at the first call of a run

    def reset(self) -> None:
        self.clock.clear()
        self.k_hat = np.zeros((0, self.n))

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        de = ref.v - v
        S = de + self.lam * (ref.q - q)
        if self.clock.starts(t, S.shape):
            self.k_hat = np.broadcast_to(self.k_min, S.shape).copy()
        k_hat = self.k_hat
        tau = ref.a + self.lam * de
        self._dynamics.rnea(q, v, tau, tau)  # τ ← M(q)(q̈_d + λė) + N(q, q̇), in place
        tau += k_hat * self._sat(S)
        k_hat += self.control_dt * (self.gamma * np.abs(S) - self.sigma * (k_hat - self.k_min))
        np.maximum(k_hat, self.k_min, out=k_hat)
        np.minimum(k_hat, self.k_max, out=k_hat)
        return tau

    def gains(self) -> dict[str, list]:
        return {"lam": self.lam.tolist(), "k_min": self.k_min.tolist(),
                "k_max": self.k_max.tolist(), "gamma": self.gamma.tolist(),
                "sigma": self.sigma.tolist(), "phi": self.phi.tolist()}

    def shared(self) -> tuple[Robot]:
        return (self.model,)

    def rebuild(self, gains: dict) -> ASMC:
        return ASMC(self.model, control_dt=self.control_dt, name=self.name, **gains)
