"""APBC's adaptation gain Γ (rule B5): one rate per inertial parameter, scaled by its effect.

The parameters θ (10 per body: kg, kg·m, kg·m²) move the torques by different amounts,
so one rate for all would adapt some in microseconds and others never. B5 takes
Γ = γ·diag(1/h_p), where h_p = Σ_states Σ_j Y_jp²/M_jj measures how strongly parameter p
moves the torques over a set of probe states (every parameter's own mode is then equally
fast), and sets γ by what the adaptation is for: learning a static model error (a
payload's weight). Near rest the loop is quasi-static, K_D s ≈ Y_g θ̃ with Y_g gravity's
regressor, so θ̃̇ = −ΓY_gᵀK_D⁻¹Y_g θ̃: the torque error is learnt at the rates of the
eigenvalues of K_D^-½ Y_g Γ Y_gᵀ K_D^-½ [1/s]. γ puts the fastest of them, at home and at
the goal, at b·Λ_min (b = :attr:`~gtctlc.gains.beyond.BeyondRules.learning_share`, 4).
The other directions of gravity's error are learnt more slowly, the less the two poses
tell the parameters apart: on the PUMA the second at 1/60th of the first, and it is the
one that carries the paper's model error on joint 3. With b = 4 APBC brings that
offset from 0.064 rad (PBC: 0.056) to 0.002 rad in 10 s; with b = 1, to 0.032; a Γ whose
fastest dynamic mode is critically damped beside K_D (b ≈ 0.05) leaves 0.06 after 30 s;
b ≈ 14 disturbs joint 1's step (it settles at 2.4 s instead of 1.1).

Near the surface the adaptive loop M ṡ = −K_D s + Yθ̃, θ̃̇ = −ΓYᵀs is also an oscillator
whose squared frequencies are the eigenvalues of M^-½ Y Γ Yᵀ M^-½ [1/s²] at a state with
regressor Y; the fastest over the probe states is stated (21 rad/s on the PUMA, ω·dt =
0.021) and held within :data:`SAMPLED_BOUND`/control_dt, γ lowered if need be. A
parameter no probe state moves (h_p = 0: the base link's mass on a fixed base, …) is not
adapted (Γ_p = 0): no torque could tell its value.

The probe states, at the home pose and at the goal: gravity alone, Y(q, 0, 0, 0); each
joint's acceleration a_k = ω_k²·|step_k| alone (CTC's demand at t = 0), Y(q, 0, 0, a_k e_k)
minus gravity's; and every joint at the velocity ω·|step|, Y(q, v, v, 0) minus gravity's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from gtctlc.gains.beyond import DEFAULT_RULES, BeyondRules, choose, pbc_gains
from gtctlc.gains.derive import AutoGains, Context
from gtctlc.gains.facts import ArmFacts

if TYPE_CHECKING:
    from gtctlc.robot import Robot

__all__ = ["Adaptation", "adaptation_gain", "apbc_gains", "probe_regressors"]

#: h_p below this share of the largest is "moves no torque" (Γ_p = 0).
UNMOVED = 1e-12
#: Largest ω·control_dt of the fastest adaptation mode (the sampled loop sees it whole).
SAMPLED_BOUND = 0.1
#: Probes per pose: gravity, one acceleration per joint, the velocity (gravity's first).
GRAVITY = 0


@dataclass(frozen=True)
class Adaptation:
    """Γ and what it was chosen from.

    Attributes:
        gamma: Γ's diagonal, (p,) [θ_p²/J].
        h: h_p per parameter [(N·m per unit θ_p)²/(kg·m²)].
        static_rate: The fastest rate of learning gravity's torque error [1/s].
        fastest_mode: The fastest oscillation over the probe states [rad/s].
        capped: Whether SAMPLED_BOUND lowered γ.
    """

    gamma: np.ndarray
    h: np.ndarray
    static_rate: float
    fastest_mode: float
    capped: bool


def probe_regressors(robot: Robot, facts: ArmFacts,
                     omega: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(Y, M) at every probe state (see the module docstring): Y (n, p) [N·m per unit of
    θ], M (n, n) [kg·m²] with armature; n + 2 per pose, gravity's first."""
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


def _largest(blocks, base: np.ndarray) -> float:
    """max over (Y, W) of λ_max(Wᵀ Y diag(base) Yᵀ W)."""
    return max(float(np.linalg.eigvalsh(((W.T @ Y) * base) @ (Y.T @ W))[-1])
               for Y, W in blocks)


def adaptation_gain(probes: list[tuple[np.ndarray, np.ndarray]], kd: np.ndarray,
                    rate: float, control_dt: float) -> Adaptation:
    """Γ for the probes' (Y, M): the fastest static learning rate at ``rate`` [1/s].

    Args:
        probes: (Y, M) per probe state, n + 2 per pose with gravity's first.
        kd: K_D per joint [N·m·s/rad].
        rate: The fastest rate of learning gravity's torque error [1/s].
        control_dt: The controller period [s] (the sampled bound on the fastest mode).
    """
    h = np.sum([np.sum(Y**2 / np.diag(M)[:, None], axis=0) for Y, M in probes], axis=0)
    moved = h > UNMOVED * np.max(h)
    base = np.where(moved, 1.0 / np.where(moved, h, 1.0), 0.0)
    per_pose = len(probes) // 2
    damper = np.diag(1.0 / np.sqrt(kd))
    static = _largest([(probes[k][0], damper) for k in (GRAVITY, GRAVITY + per_pose)], base)
    # M⁻¹ = LLᵀ: LᵀYΓYᵀL has the spectrum of M^-½ Y Γ Yᵀ M^-½
    dynamic = _largest([(Y, np.linalg.cholesky(np.linalg.inv(M))) for Y, M in probes], base)
    gamma = rate / static
    ceiling = (SAMPLED_BOUND / control_dt) ** 2 / dynamic
    capped = gamma > ceiling
    gamma = min(gamma, ceiling)
    return Adaptation(gamma * base, h, gamma * static, float(np.sqrt(gamma * dynamic)),
                      capped)


def apbc_gains(given: Mapping[str, Any], ctx: Context, robot: Robot,
               beyond: BeyondRules = DEFAULT_RULES) -> AutoGains:
    """B5: APBC's Λ and K_D (as PBC's, B4) and Γ."""
    out = pbc_gains(given, ctx)
    lam = np.asarray(given["lam"], dtype=float) * np.ones(ctx.facts.n) if "lam" in given \
        else out.gains["lam"]
    kd = np.asarray(given["kd"], dtype=float) * np.ones(ctx.facts.n) if "kd" in given \
        else out.gains["kd"]
    rate = beyond.learning_share * float(np.min(lam))
    probes = probe_regressors(robot, ctx.facts, ctx.bandwidth.omega)
    adapt = adaptation_gain(probes, kd, rate, ctx.facts.control_dt)
    p = adapt.gamma.size
    choose(out, given, "gamma", p, lambda: adapt.gamma,
           lambda: f"Γ_p = γ/h_p, h_p = Σ_probes Σ_j Y_jp²/M_jj over {len(probes)} probe "
                   f"states (gravity, each joint's ω²·|step|, every joint at ω·|step|, at home "
                   f"and goal; {int(np.sum(adapt.gamma == 0))} of {p} parameters move no "
                   f"torque there: Γ_p = 0); γ learns gravity's torque error near rest at "
                   f"{adapt.static_rate:.4g} /s at most in its fastest direction = "
                   f"{beyond.learning_share:g}·Λ_min"
                   + (" (lowered: " if adapt.capped else " (")
                   + f"the fastest adaptation mode {adapt.fastest_mode:.3g} rad/s, "
                     f"ω·dt = {adapt.fastest_mode * ctx.facts.control_dt:.3g} ≤ "
                     f"{SAMPLED_BOUND:g}) (B5)",
           allow_zero=True)
    return out
