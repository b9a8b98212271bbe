"""Automatic gains of the laws beyond the paper: ISMC, STSMC, ASMC, PBC, and ``ki``.

From the same facts as R1–R10 (:mod:`gtctlc.gains`), per joint j: ω the bandwidth of
R1–R2 (:mod:`.bandwidth`), M_jj = M(home)_jj with armature, g_max = max(|g_j(home)|,
|g_j(goal)|), τ_max the effort limit, |step|, the torque margin m (0.8) and the offset
target (2 % of the step); r = :attr:`BeyondRules.adaptation_ratio` (4):

B1  ISMC: λ = ω; K = τ_max − (M_jj·λ²·|step| + g_max), the room the equivalent part's
    demand at t = 0 leaves ((1 − m)·τ_max where R1's torque bound binds); φ = K/(λ·M_jj)
    (inside the layer Ṡ ≈ −λS); z_max = (2λ·|step| + φ)/λ² (the step's |z(0)| = 2|step|/λ
    and the φ/λ² that holds a matched disturbance up to K at rest);
B2  STSMC: λ = ω; L = (1 − m)·τ_max·ω/M_jj [rad/s³] (a matched disturbance of (1 − m)·τ_max
    varying at ω); k₁ = 1.5√L, k₂ = 1.1·L (Levant–Moreno); w_max = τ_max/M_jj; ε = 0;
B3  ASMC: λ = ω; K_max = m·τ_max − g_max (SMC's K where the torque bound binds);
    φ = K_max/k_R9, the thinnest layer whose slope at K̂ = K_max, k_R9, keeps the
    sampled fast mode within R9's bound (k·dt·(M⁻¹)_jj and dt·λ_max(M⁻¹K) ≤ 0.5 at home
    and goal): the switching gain, not a wide layer, does the robust work;
    K_min = :attr:`BeyondRules.k_min_share`·K_max; σ = λ/r; γ = σ·(K_max − K_min)/φ (K̂
    settles at K_max where |S| stays at φ);
B4  PBC: Λ = ω, K_D = Λ·M_jj (each s decays at Λ; τ(0) = g + K_D·Λ·|step| as SMC's);
B5  APBC: Λ, K_D as B4; Γ = γ·diag(1/h_p), h_p how strongly parameter p moves the
    torques over probe states, γ so that gravity's torque error is learnt near rest at
    4·Λ_min at most (:mod:`gtctlc.gains.adaptation`);
B6  ki: FSMC, GTFSMC k_i = λ·ω/r [1/s²]; CTLC, GTCTLC K_i = K_p·ω/r [1/s³] (the integral's
    pole near −ω/r, r times slower than the loop); ki_band = max(b·|step|,
    2·|predicted offset|), b = :attr:`BeyondRules.integral_band_share` (10 %): the
    integral sums the last tenth of the step, not the transient (its windup then adds
    about b/4 to the overshoot), and removes any offset up to it, a model error's too.

Each function takes the gains a config gives (kept, gain by gain, and read by the rules
after them) and the :class:`~gtctlc.gains.derive.Context`, and returns
:class:`~gtctlc.gains.derive.AutoGains`: the derived gains with one rule line each.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from gtctlc.checks import number
from gtctlc.config.gain_rules import GainRules
from gtctlc.controllers.base import gain_vector
from gtctlc.controllers.stsmc import levant_moreno_gains
from gtctlc.errors import ConfigError
from gtctlc.gains.derive import AutoGains, Context
from gtctlc.gains.facts import ArmFacts
from gtctlc.gains.fast_mode import FastMode, limit_fast_mode
from gtctlc.gains.notes import fmt

__all__ = ["DEFAULT_RULES", "BeyondRules", "asmc_gains", "choose", "integral_gains", "ismc_gains",
           "pbc_gains", "stiffest_layer", "stsmc_gains"]


@dataclass(frozen=True)
class BeyondRules:
    """The constants of B1–B6 besides :class:`~gtctlc.config.gain_rules.GainRules`'.

    Attributes:
        adaptation_ratio: How many times slower than the loop (ω) the laws' memories act:
            ASMC's leakage σ = λ/r and the ki integral's pole ω/r.
        k_min_share: ASMC's least switching gain as a share of K_max, in [0, 1).
        learning_share: APBC learns gravity's torque error near rest at this multiple of
            Λ_min at most, in its fastest direction (B5).
        integral_band_share: The ki integral's band as a share of the step, in (0, 1].
    """

    adaptation_ratio: float = 4.0
    k_min_share: float = 0.25
    learning_share: float = 4.0
    integral_band_share: float = 0.1

    def __post_init__(self) -> None:
        for key in ("adaptation_ratio", "learning_share"):
            number(getattr(self, key), key, error=ConfigError, sign="positive")
        share = number(self.k_min_share, "k_min_share", error=ConfigError,
                       sign="nonnegative")
        if not share < 1.0:
            raise ConfigError(f"k_min_share = {share}: expected a share of K_max in [0, 1)")
        band = number(self.integral_band_share, "integral_band_share", error=ConfigError,
                      sign="positive")
        if band > 1.0:
            raise ConfigError(f"integral_band_share = {band}: expected a share of the step "
                              "in (0, 1]")


#: The constants as the rules were worked out with.
DEFAULT_RULES = BeyondRules()


def choose(out: AutoGains, given: Mapping[str, Any], key: str, n: int,
           value: Callable[[], Any], rule: Callable[[], str], *,
           allow_zero: bool = False) -> np.ndarray:
    """The given gain (validated), or the rule's value, recorded in ``out`` with its line."""
    if key in given:
        return np.asarray(gain_vector(given[key], n, key, allow_zero=allow_zero))
    return out.put(key, value(), rule())


def _lam(out: AutoGains, given, ctx: Context, symbol: str = "λ") -> np.ndarray:
    """λ (or Λ) = ω, or the given ``lam``."""
    return choose(out, given, "lam", ctx.facts.n, lambda: ctx.bandwidth.omega,
                  lambda: f"{symbol} = ω, CTC's bandwidth (R1–R2) = "
                          f"{fmt(ctx.bandwidth.omega)} rad/s")


def ismc_gains(given: Mapping[str, Any], ctx: Context) -> AutoGains:
    """B1: ISMC's λ, K, φ and z_max."""
    out, f = AutoGains(), ctx.facts
    m = f.inertia_diag
    lam = _lam(out, given, ctx)
    demand = m * lam**2 * f.step + f.gravity_max
    k = choose(out, given, "k", f.n, lambda: _room(f.effort_limits - demand, f, "ISMC"),
               lambda: f"K = τ_max − (M_jj·λ²·|step| + g_max) = τ_max − {fmt(demand)} N·m: the "
                       "room the equivalent part's demand at t = 0 leaves (B1)")
    phi = choose(out, given, "phi", f.n, lambda: k / (lam * m),
                 lambda: f"φ = K/(λ·M_jj), M_jj = {fmt(m)} kg·m²: inside the layer Ṡ ≈ −λS (B1)",
                 allow_zero=True)
    choose(out, given, "z_max", f.n, lambda: (2 * lam * f.step + phi) / lam**2,
           lambda: "z_max = (2λ·|step| + φ)/λ²: the step's |z(0)| = 2|step|/λ and the φ/λ² "
                   "that holds a matched disturbance up to K at rest (B1)")
    return out


def _room(room: np.ndarray, facts, law: str) -> np.ndarray:
    """A switching gain that must be > 0 (ConfigError naming the joint otherwise)."""
    for j, name in enumerate(facts.joint_names):
        if not room[j] > 0:
            raise ConfigError(
                f"joint {name!r}: {law}'s demand at t = 0 takes the whole effort limit "
                f"{facts.effort_limits[j]:.4g} N·m, leaving no room for a switching gain; "
                f"give {law}'s lam (smaller) or k explicitly")
    return room


def stsmc_gains(given: Mapping[str, Any], ctx: Context) -> AutoGains:
    """B2: STSMC's λ, k₁, k₂, w_max and ε."""
    out, f, r = AutoGains(), ctx.facts, ctx.rules
    m, omega = f.inertia_diag, ctx.bandwidth.omega
    _lam(out, given, ctx)
    share = 1.0 - r.torque_margin
    bound = share * f.effort_limits * omega / m
    k1, k2 = levant_moreno_gains(bound)
    line = (f"for L = {share:g}·τ_max·ω/M_jj = {fmt(bound)} rad/s³, the rate of a matched "
            f"disturbance of {share:g}·τ_max varying at ω (B2)")
    choose(out, given, "k1", f.n, lambda: k1, lambda: "k₁ = 1.5√L (Levant–Moreno) " + line)
    choose(out, given, "k2", f.n, lambda: k2, lambda: "k₂ = 1.1·L (Levant–Moreno) " + line)
    choose(out, given, "w_max", f.n, lambda: f.effort_limits / m,
           lambda: "w_max = τ_max/M_jj: the acceleration the whole effort limit gives (B2)")
    choose(out, given, "eps", f.n, lambda: np.zeros(f.n),
           lambda: "ε = 0: sgn itself (the control u is continuous already) (B2)",
           allow_zero=True)
    return out


def asmc_gains(given: Mapping[str, Any], ctx: Context,
               beyond: BeyondRules | None = None) -> AutoGains:
    """B3: ASMC's λ, K_max, φ, K_min, σ and γ."""
    out, f, r = AutoGains(), ctx.facts, ctx.rules
    beyond = beyond or DEFAULT_RULES
    ratio = beyond.adaptation_ratio
    lam = _lam(out, given, ctx)
    k_max = choose(out, given, "k_max", f.n,
                   lambda: _room(r.torque_margin * f.effort_limits - f.gravity_max, f, "ASMC"),
                   lambda: f"K_max = {r.torque_margin:g}·τ_max − g_max: the budget left after "
                           "gravity, SMC's K where the torque bound binds (B3)")
    fast = stiffest_layer(f, r)
    phi = choose(out, given, "phi", f.n, lambda: k_max / fast.k,
                 lambda: f"φ = K_max/k_R9, k_R9 = {fmt(fast.k)} N·m·s/rad the stiffest layer "
                         f"R9 allows (k·dt·(M⁻¹)_jj {fmt(fast.per_joint_after, 3)}, "
                         f"dt·λ_max(M⁻¹K) {fast.coupled_after:.3g} ≤ {r.fast_mode_bound:g}) (B3)",
                 allow_zero=True)
    k_min = choose(out, given, "k_min", f.n, lambda: beyond.k_min_share * k_max,
                   lambda: f"K_min = {beyond.k_min_share:g}·K_max (B3)", allow_zero=True)
    sigma = choose(out, given, "sigma", f.n, lambda: lam / ratio,
                   lambda: f"σ = λ/{ratio:g}: the adaptation's time constant {ratio:g}/λ, "
                           "slower than the loop's 1/λ (B3)", allow_zero=True)
    choose(out, given, "gamma", f.n, lambda: sigma * (k_max - k_min) / _positive(phi, f, "phi"),
           lambda: "γ = σ·(K_max − K_min)/φ: K̂ settles at K_min + γ|S|/σ = K_max where |S| "
                   "stays at φ (B3)", allow_zero=True)
    return out


def stiffest_layer(facts: ArmFacts, rules: GainRules) -> FastMode:
    """The largest slopes k [N·m·s/rad] near the surface that R9 allows: the per-joint
    bound k_j = bound/(dt·(M⁻¹)_jj), then lowered until the coupled bound holds."""
    inverse = facts.inverse_inertias
    per_joint = rules.fast_mode_bound / (facts.control_dt * facts.inverse_inertia_diag)
    return limit_fast_mode(per_joint, inverse, facts.control_dt, rules.fast_mode_bound)


def _positive(value: np.ndarray, facts: ArmFacts, key: str) -> np.ndarray:
    for j, name in enumerate(facts.joint_names):
        if not value[j] > 0:
            raise ConfigError(f"joint {name!r}: ASMC's γ rule divides by {key} = "
                              f"{value[j]:g}; give gamma explicitly with phi = 0")
    return value


def pbc_gains(given: Mapping[str, Any], ctx: Context) -> AutoGains:
    """B4: PBC's (and APBC's) Λ and K_D."""
    out, f = AutoGains(), ctx.facts
    m = f.inertia_diag
    lam = _lam(out, given, ctx, "Λ")
    choose(out, given, "kd", f.n, lambda: lam * m,
           lambda: f"K_D = Λ·M_jj, M_jj = {fmt(m)} kg·m²: each s decays at Λ, and "
                   "τ(0) = g + K_D·Λ·|step| as SMC's (B4)")
    return out


def integral_gains(family: str, gains: Mapping[str, Any], ctx: Context,
                   offsets: np.ndarray | None = None,
                   beyond: BeyondRules | None = None) -> AutoGains:
    """B6: ki and ki_band of FSMC, GTFSMC (from λ) or CTLC, GTCTLC (from K_p).

    Args:
        family: The family's name.
        gains: The controller's gains (given and derived): its ``lam`` or ``kp``, and
            ``ki`` / ``ki_band`` when given.
        ctx: The arm and the constants.
        offsets: The predicted static offsets of the law without ki [rad] (R7), or None.
        beyond: The constants of B1–B6.
    """
    out, f = AutoGains(), ctx.facts
    beyond = beyond or DEFAULT_RULES
    omega, ratio = ctx.bandwidth.omega, beyond.adaptation_ratio
    if family in ("FSMC", "GTFSMC"):
        lam = gain_vector(gains["lam"], f.n, "lam")
        choose(out, gains, "ki", f.n, lambda: lam * omega / ratio,
               lambda: f"k_i = λ·ω/{ratio:g} [1/s²]: the integral's pole near −k_i/λ = "
                       f"−ω/{ratio:g} (B6)", allow_zero=True)
    elif family in ("CTLC", "GTCTLC"):
        kp = gain_vector(gains["kp"], f.n, "kp")
        choose(out, gains, "ki", f.n, lambda: kp * omega / ratio,
               lambda: f"K_i = K_p·ω/{ratio:g} [1/s³]: the integral's pole near −K_i/K_p = "
                       f"−ω/{ratio:g} (B6)", allow_zero=True)
    else:
        raise ConfigError(f"ki is a gain of FSMC, GTFSMC, CTLC and GTCTLC, not of {family}")
    share = beyond.integral_band_share
    band = share * f.step if offsets is None else np.maximum(share * f.step,
                                                             2 * np.abs(offsets))
    if "ki_band" not in gains:
        out.put("ki_band", band,
                f"ki_band = max({100 * share:g} % of the step, 2·|predicted offset|) = "
                f"{fmt(band)} rad: z sums the end of the step, not the transient (its "
                f"windup adds about {100 * share / 4:g} % of the step to the overshoot), and "
                "removes any offset within it (B6)")
    return out
