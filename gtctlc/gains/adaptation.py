"""APBC's adaptation gain Γ (rule B5): one rate per inertial parameter, scaled by its effect.

The parameters θ (10 per body: kg, kg·m, kg·m²) move the torques by different amounts,
so one rate for all would adapt some in microseconds and others never. Near the surface
the adaptive loop is, at a state with regressor Y and inertia M,

    M ṡ = −K_D s + Y θ̃,  θ̃̇ = −ΓYᵀs,

an oscillator whose squared frequencies are the eigenvalues of M^-½ Y Γ Yᵀ M^-½ [1/s²].
B5 chooses Γ = γ·diag(1/h_p), where h_p = Σ_states Σ_j Y_jp²/M_jj measures how strongly
parameter p moves the torques over a set of probe states (so that every parameter's own
mode is equally fast), and γ so that the fastest mode over the probe states has the
frequency ω_a = Λ_min/(2ζ_a) (ζ_a =
:attr:`~gtctlc.gains.beyond.BeyondRules.adaptation_damping`, 1): beside K_D = Λ·M_jj
that mode's damping ratio is Λ/(2ω_a) = ζ_a, critically damped, half the loop's rate.
Slower modes (parameters that move the torques along nearly the same directions) adapt
at about ω²/Λ, the more slowly the less the trajectory tells them apart. A parameter no
probe state moves (h_p = 0: the base link's mass on a fixed base, …) is not adapted
(Γ_p = 0): no torque could tell its value.

The probe states, at the home pose and at the goal: gravity alone, Y(q, 0, 0, 0); each
joint's acceleration a_k = ω_k²·|step_k| alone (CTC's demand at t = 0), Y(q, 0, 0, a_k e_k)
minus gravity's; and every joint at the velocity ω·|step|, Y(q, v, v, 0) minus gravity's.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from gtctlc.gains.beyond import DEFAULT_RULES, BeyondRules, choose, pbc_gains
from gtctlc.gains.derive import AutoGains, Context
from gtctlc.gains.facts import ArmFacts
from gtctlc.gains.notes import fmt

if TYPE_CHECKING:
    from gtctlc.robot import Robot

__all__ = ["adaptation_gain", "apbc_gains", "probe_regressors"]

#: h_p below this share of the largest is "moves no torque" (Γ_p = 0).
UNMOVED = 1e-12


def probe_regressors(robot: Robot, facts: ArmFacts,
                     omega: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(Y, M) at every probe state (see the module docstring): Y (n, p) [N·m per unit of
    θ], M (n, n) [kg·m²] with armature."""
    from gtctlc.sim.passivity import SlotineLiRegressor

    regressor = SlotineLiRegressor(robot.model, chunk=1)
    n = facts.n
    zero = np.zeros((1, n))
    out = []
    for q, inertia in ((facts.home, facts.inertia_home), (facts.goal, facts.inertia_goal)):
        q = q.reshape(1, n)
        gravity = regressor(q, zero, zero, zero)[0]
        out.append((gravity, inertia))
        for k in range(n):
            a = np.zeros((1, n))
            a[0, k] = omega[k] ** 2 * facts.step[k]
            out.append((regressor(q, zero, zero, a)[0] - gravity, inertia))
        v = (omega * facts.step).reshape(1, n)
        out.append((regressor(q, v, v, zero)[0] - gravity, inertia))
    return out


def adaptation_gain(probes: list[tuple[np.ndarray, np.ndarray]],
                    frequency: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Γ's diagonal for the probes' (Y, M): γ/h_p, the fastest mode at ``frequency``.

    Returns:
        (Γ (p,), h (p,), the fastest mode's frequency with Γ₀ = diag(1/h) [rad/s]).
    """
    h = np.sum([np.sum(Y**2 / np.diag(M)[:, None], axis=0) for Y, M in probes], axis=0)
    moved = h > UNMOVED * np.max(h)
    base = np.where(moved, 1.0 / np.where(moved, h, 1.0), 0.0)
    fastest = 0.0
    for Y, M in probes:
        root = np.linalg.cholesky(np.linalg.inv(M))  # M⁻¹ = LLᵀ: same spectrum as M^-½
        Z = root.T @ Y
        fastest = max(fastest, float(np.linalg.eigvalsh((Z * base) @ Z.T)[-1]))
    return base * frequency**2 / fastest, h, float(np.sqrt(fastest))


def apbc_gains(given: Mapping[str, Any], ctx: Context, robot: Robot,
               beyond: BeyondRules = DEFAULT_RULES) -> AutoGains:
    """B5: APBC's Λ and K_D (as PBC's, B4) and Γ."""
    out = pbc_gains(given, ctx)
    lam = np.asarray(given["lam"], dtype=float) if "lam" in given else out.gains["lam"]
    frequency = float(np.min(lam)) / (2.0 * beyond.adaptation_damping)
    probes = probe_regressors(robot, ctx.facts, ctx.bandwidth.omega)
    gamma, h, _ = adaptation_gain(probes, frequency)
    p = gamma.size
    choose(out, given, "gamma", p, lambda: gamma,
           lambda: f"Γ_p = γ/h_p, h_p = Σ_probes Σ_j Y_jp²/M_jj over {len(probes)} probe "
                   f"states (gravity, each joint's ω²·|step|, every joint at ω·|step|, at home "
                   f"and goal): γ puts the fastest adaptation mode at Λ_min/(2ζ_a) = "
                   f"{frequency:.4g} rad/s, ζ_a = {beyond.adaptation_damping:g} beside K_D; "
                   f"{int(np.sum(gamma == 0))} of {p} parameters move no torque there "
                   f"(Γ_p = 0); h_p from {fmt(np.min(h[h > 0]), 3)} to {fmt(np.max(h), 3)} (B5)",
           allow_zero=True)
    return out
