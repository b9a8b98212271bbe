"""The bandwidth rule (R1–R3): as large as the torque budget and the sampling allow.

Per joint j, with M = M(home) (armature included), τ_max the effort limit and
g_max = max(|g_j(home)|, |g_j(goal)|) (CTC's torque at t = 0 holds g(home), its settled
torque g(goal)):

* R1, torque: CTC's peak demand M_jj·K_p·|step_j| + g_max within ``torque_margin``·τ_max,
  ω_τ = √((margin·τ_max − g_max) / (M_jj·|step_j|)) [rad/s];
  sampling: ω_s = ``bandwidth_dt`` / control_dt [rad/s]; ω = min(ω_τ, ω_s).
* R2, coupling: Σ_k |M_jk|·K_p,k·|step_k| + g_max,j ≤ τ_max,j (the worst sign pattern of
  the step); a joint over it has its K_p lowered to fit (or, where the other joints'
  demand alone exceeds its room, that row's K_p all scaled by one factor), repeated until
  all fit.
* R3: K_p = ω², K_v = 2ζω, ζ from the designed overshoot (6.44 %: ζ = 0.657655).

SMC (R4) shares ω: λ = ω, φ = λ·|step| (the step starts on the layer's edge) and
K = λ·φ·M_jj = M_jj·K_p·|step| (inside the layer Ṡ ≈ −λS: critically damped at ω).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gtctlc.config.gain_rules import GainRules
from gtctlc.controllers.ctc import ctc_damping_for_overshoot
from gtctlc.errors import ConfigError
from gtctlc.gains.facts import ArmFacts

__all__ = ["Bandwidth", "bandwidth", "damping", "zeta"]

#: Passes of R2 at most (each lowers every joint still over its limit).
MAX_COUPLED_PASSES = 200


@dataclass(frozen=True)
class Bandwidth:
    """The outcome of R1 and R2.

    Attributes:
        omega_torque: ω_τ per joint [rad/s] (R1's torque bound).
        omega_sampling: ω_s [rad/s] (R1's sampling bound, the same on every joint).
        omega: The bandwidth ω = √K_p after R2 [rad/s].
        kp: K_p = ω² [1/s²].
        lowered: Joints whose K_p R2 lowered.
        coupled_demand: Σ_k |M_jk|·K_p,k·|step_k| + g_max,j [N·m], with the final K_p.
    """

    omega_torque: np.ndarray
    omega_sampling: float
    omega: np.ndarray
    kp: np.ndarray
    lowered: np.ndarray
    coupled_demand: np.ndarray

    def binding(self) -> list[str]:
        """Which bound set each joint's ω: ``"torque"``, ``"sampling"`` or ``"coupling"``."""
        return ["coupling" if low else ("torque" if wt <= self.omega_sampling else "sampling")
                for low, wt in zip(self.lowered, self.omega_torque, strict=True)]


def zeta(rules: GainRules) -> float:
    """ζ of the designed overshoot: −ln(OS)/√(π² + ln²OS) (0.657655 for 6.44 %)."""
    return ctc_damping_for_overshoot(1.0, rules.overshoot_pct) / 2.0


def damping(kp: np.ndarray, rules: GainRules) -> np.ndarray:
    """K_v = 2ζ√K_p [1/s] (R3)."""
    return np.array([ctc_damping_for_overshoot(float(k), rules.overshoot_pct) for k in kp])


def bandwidth(facts: ArmFacts, rules: GainRules) -> Bandwidth:
    """R1 and R2 on an arm.

    Raises:
        ConfigError: gravity alone takes the whole budget of a joint (the joint, the
            torque it needs and the limit), or R2 finds no positive K_p.
    """
    budget = rules.torque_margin * facts.effort_limits - facts.gravity_max
    for j, name in enumerate(facts.joint_names):
        if budget[j] <= 0:
            raise ConfigError(
                f"joint {name!r}: holding the step against gravity needs "
                f"{facts.gravity_max[j]:.4g} N·m, beyond {rules.torque_margin:g} × its effort "
                f"limit {facts.effort_limits[j]:.4g} N·m = "
                f"{rules.torque_margin * facts.effort_limits[j]:.4g} N·m that the automatic "
                "gains may use: no gain tracks this step within the limits; choose another "
                "home pose or a smaller step, or raise auto_gains.torque_margin")
    m, step = facts.inertia_diag, facts.step
    omega_torque = np.sqrt(budget / (m * step))
    omega_sampling = rules.bandwidth_dt / facts.control_dt
    kp = np.minimum(omega_torque, omega_sampling) ** 2
    kp, lowered = _coupled_check(facts, kp)
    demand = np.abs(facts.inertia_home) @ (kp * step) + facts.gravity_max
    return Bandwidth(omega_torque, omega_sampling, np.sqrt(kp), kp, lowered, demand)


def _coupled_check(facts: ArmFacts, kp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """R2: lower K_p where the worst-sign coupled demand exceeds the effort limit.

    A joint over its limit has its own K_p lowered to fit; where the other joints'
    demand alone leaves it no room (the own K_p would be ≤ 0), every K_p of that row
    (the joints coupled to it, itself included) is scaled by one factor so the row fits.
    """
    m_abs, step, limit = np.abs(facts.inertia_home), facts.step, facts.effort_limits
    kp = kp.copy()
    lowered = np.zeros(facts.n, dtype=bool)
    for _ in range(MAX_COUPLED_PASSES):
        demand = m_abs @ (kp * step) + facts.gravity_max
        over = demand > limit * (1 + 1e-12)
        if not over.any():
            return kp, lowered
        for j in np.flatnonzero(over):
            own = m_abs[j, j] * kp[j] * step[j]
            room = limit[j] - facts.gravity_max[j]
            if room - (demand[j] - facts.gravity_max[j] - own) > 0:
                kp[j] *= (room - (demand[j] - facts.gravity_max[j] - own)) / own
                lowered[j] = True
            else:
                row = m_abs[j] > 0
                kp[row] *= room / (demand[j] - facts.gravity_max[j])
                lowered |= row
    raise ConfigError("automatic gains: the coupled CTC demand check (R2) did not settle in "
                      f"{MAX_COUPLED_PASSES} passes; give CTC's gains explicitly")
