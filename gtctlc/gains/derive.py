"""Every family's automatic gains, with the gains a config gives substituted (R1–R10).

:func:`derive` takes one controller's family and the gains its config gives, and derives
every other gain by the rules, in dependency order, each rule reading the given value
where there is one (so a given λ sets FSMC's input scale rule, a given K_p CTC's K_v).
It returns :class:`AutoGains`: the derived values, one line per derived gain saying the
rule and its numbers, the predicted static offsets of the model-free laws and a note for
every joint whose fast mode was softened.

=============== =========================================================================
family          rules
=============== =========================================================================
CTC             R1–R2 K_p = ω²; R3 K_v = 2ζ√K_p
SMC             R4 λ = ω, φ = λ·|step|, K = λ·φ·M_jj
FSMC, GTFSMC    λ = ω; R5 os = margin·τ_max/(F_SAT + K/os), K = switching_ratio·os;
                R7–R9 input_scale; φ = input_scale; R10 (GTFSMC) ais = λ·|step|; where
                R9 softens k below R8's 4·λ·M_jj, λ lowered to k/(4·M_jj), all again
CTLC, GTCTLC    K_p, K_v as CTC; R6 os = (ceiling·τ_max − L₀)/F_SAT, L₀ = M̂_jj·K_p·|step|;
                R7–R9 input_scale [N·m]; R10 (GTCTLC) ais = L₀
=============== =========================================================================
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from gtctlc.config.gain_rules import GainRules
from gtctlc.errors import ConfigError, GainError, UserCodeError
from gtctlc.gains.bandwidth import Bandwidth, bandwidth, damping, zeta
from gtctlc.gains.facts import ArmFacts
from gtctlc.gains.laws import FuzzyShape, LinearLaw, SlidingLaw, scalar
from gtctlc.gains.notes import (
    fmt,
    linear_damping,
    offset_cost,
    offset_line,
    scale_rule,
    sliding_damping,
    softening_note,
)
from gtctlc.gains.scales import ScaleChoice, choose_scales, predict

if TYPE_CHECKING:
    from gtctlc.robot import Robot

__all__ = ["AUTO", "AutoGains", "Context", "ctc_gains", "derive", "linear_gains",
           "sliding_gains", "smc_gains"]

#: A gain's value that leaves it to the rule (``ki = "auto"`` asks for ki's).
AUTO = "auto"


@dataclass
class AutoGains:
    """One controller's derived gains.

    Attributes:
        gains: Derived value per gain key (the keys its config does not give).
        rules: Per derived key, the rule that produced it, with its numbers.
        offsets: Predicted static offset at the coupled rest point [rad] (model-free laws).
        step: |step_j| [rad] the offsets are a share of.
        offset_text: The offsets in words (rad and % of the step).
        notes: One line per softened fast mode (also issued as a warning).
        softened: The joints whose fast mode R9 softened.
        costs: What the softening costs the design: ``"offset"`` (predicted offsets
            beyond the target), ``"bandwidth"`` (λ lowered to keep R8), ``"damping"``
            (R8 not kept); none: softened at no cost, or not softened.
        defaults: Per key the rules read but leave to the controller's own default (CTLC's
            M̂), what that default is, with its numbers.
    """

    gains: dict[str, np.ndarray] = field(default_factory=dict)
    rules: dict[str, str] = field(default_factory=dict)
    defaults: dict[str, str] = field(default_factory=dict)
    offsets: np.ndarray | None = None
    step: np.ndarray | None = None
    offset_text: str = ""
    notes: list[str] = field(default_factory=list)
    softened: tuple[str, ...] = ()
    costs: tuple[str, ...] = ()

    @property
    def summary(self) -> str:
        """The softening in a few words, for a console line: ``softened (R9): offsets to
        14.8 %, λ lowered`` (the largest offset in % of the step)."""
        if not self.softened:
            return ""
        words = []
        if "offset" in self.costs and self.offsets is not None and self.step is not None:
            words.append(f"offsets to {100 * np.max(np.abs(self.offsets) / self.step):.3g} %")
        words += [{"bandwidth": "λ lowered", "damping": "ζ < 1"}[c]
                  for c in self.costs if c != "offset"]
        return "softened (R9): " + ", ".join(words) if words else "softened (R9) at no cost"

    def lines(self) -> list[str]:
        """What ``gtctlc config show`` prints: each derived gain's rule, the offsets, the
        notes."""
        out = [f"{key} (default): {text}" for key, text in self.defaults.items()]
        out += [f"{key} (auto): {rule}" for key, rule in self.rules.items()]
        if self.offset_text:
            out.append(self.offset_text)
        return out + [f"note: {note}" for note in self.notes]

    def put(self, key: str, value, rule: str) -> np.ndarray:
        """Record a derived gain and its rule; returns the value as an array."""
        self.gains[key] = np.asarray(value, dtype=float)
        self.rules[key] = rule
        return self.gains[key]


@dataclass
class Context:
    """What every family's rules read: the arm, the constants, F, A and M̂.

    Attributes:
        facts: The arm (:func:`~gtctlc.gains.facts.arm_facts`).
        rules: The constants (``[auto_gains]``).
        tau_fuzzy: τ_fuzzy on its normalised input.
        alpha: The supervisor A on its normalised input.
        m_hat: The default constant inertia estimate of CTLC/GTCTLC [kg·m²], (n,) or (n, n).
        robot: The nominal robot (APBC's rule probes its regressor), or None.
    """

    facts: ArmFacts
    rules: GainRules
    tau_fuzzy: Callable[[np.ndarray], np.ndarray]
    alpha: Callable[[np.ndarray], np.ndarray]
    m_hat: np.ndarray
    robot: Robot | None = None

    @cached_property
    def bandwidth(self) -> Bandwidth:
        """R1–R2 on this arm."""
        return bandwidth(self.facts, self.rules)

    @cached_property
    def shape(self) -> FuzzyShape:
        """F's facts (plateau, slope at 0)."""
        return FuzzyShape(self.tau_fuzzy)

    @cached_property
    def alpha_of(self) -> Callable[[float], float]:
        """α = A(x) for one normalised input."""
        return scalar(self.alpha)


def _given(given: Mapping[str, Any], key: str, n: int) -> np.ndarray | None:
    if key not in given:
        return None
    from gtctlc.controllers.base import gain_vector

    return np.asarray(gain_vector(given[key], n, f"{key}", allow_zero=key == "phi"))


def _pick(out: AutoGains, given, key: str, ctx: Context, value: Callable[[], Any],
          rule: Callable[[], str]) -> np.ndarray:
    """The given gain, or the rule's value (recorded in out)."""
    have = _given(given, key, ctx.facts.n)
    return have if have is not None else out.put(key, value(), rule())


def ctc_gains(given, ctx: Context) -> AutoGains:
    """R1–R3: CTC's K_p and K_v."""
    out = AutoGains()
    _kp_kv(out, given, ctx)
    return out


def _kp_kv(out: AutoGains, given, ctx: Context) -> tuple[np.ndarray, np.ndarray]:
    f, r = ctx.facts, ctx.rules

    def kp_rule() -> str:
        bw = ctx.bandwidth
        return (f"K_p = ω² with ω = min(ω_τ, ω_s) (R1): ω_τ = √(({r.torque_margin:g}·τ_max − "
                f"max|g(home)|,|g(goal)|)/(M_jj(home)·|step|)) = {fmt(bw.omega_torque)} rad/s, "
                f"ω_s = {r.bandwidth_dt:g}/control_dt = {bw.omega_sampling:.4g} rad/s; "
                f"bound: {', '.join(bw.binding())}; coupled demand Σ_k|M_jk|K_p,k|step_k| + "
                f"max|g| = {fmt(100 * bw.coupled_demand / f.effort_limits)} % of τ_max (R2)")

    kp = _pick(out, given, "kp", ctx, lambda: ctx.bandwidth.kp, kp_rule)
    kv = _pick(out, given, "kv", ctx, lambda: damping(kp, r),
               lambda: f"K_v = 2ζ√K_p, ζ = {zeta(r):.6f} for a {r.overshoot_pct:g} % "
                       "overshoot (R3)")
    return kp, kv


def smc_gains(given, ctx: Context) -> AutoGains:
    """R4: SMC's λ, φ and K."""
    out, f = AutoGains(), ctx.facts
    lam = _pick(out, given, "lam", ctx, lambda: ctx.bandwidth.omega,
                lambda: "λ = ω, CTC's bandwidth (R1–R2; R4)")
    phi = _pick(out, given, "phi", ctx, lambda: lam * f.step,
                lambda: "φ = λ·|step|: the step starts on the boundary layer's edge (R4)")
    _pick(out, given, "k", ctx, lambda: lam * phi * f.inertia_diag,
          lambda: f"K = λ·φ·M_jj(home), M_jj = {fmt(f.inertia_diag)} kg·m²: inside the layer "
                  "Ṡ ≈ −λS, critically damped at ω (R4)")
    return out


def sliding_gains(given, ctx: Context, tuned: bool) -> AutoGains:
    """FSMC/GTFSMC; where R9 softens a joint below R8's k ≥ damping_factor·λ·M_jj, λ is
    lowered there to k/(damping_factor·M_jj) and the rules run again (R8 kept), unless
    the config gives λ (then the note says the damping R8 loses)."""
    out, choice = _sliding_at(given, ctx, tuned, None)
    lam = _given(given, "lam", ctx.facts.n)
    if lam is None:
        lam = out.gains["lam"]
        for _ in range(MAX_DAMPING_ROUNDS):  # λ only falls: R8 holds when it stops
            room = choice.fast.k / (ctx.rules.damping_factor * ctx.facts.inertia_diag)
            low = choice.fast.softened & (room < lam * (1 - 1e-9))
            if not low.any():
                break
            out, choice = _sliding_at(given, ctx, tuned, np.where(low, room, lam))
            lam = out.gains["lam"]
    if out.notes:
        text, costs = sliding_damping(choice, lam, ctx.bandwidth.omega, ctx.facts, ctx.rules)
        out.notes[-1] += text
        out.costs += costs
    return out


#: Rounds of "lower λ where the softened law breaks R8, derive again" at most.
MAX_DAMPING_ROUNDS = 6


def _sliding_at(given, ctx: Context, tuned: bool, lam_kept: np.ndarray | None
                ) -> tuple[AutoGains, ScaleChoice]:
    """The sliding laws' rules with λ = ω, or λ lowered to ``lam_kept`` (R8 after R9)."""
    out, f, r = AutoGains(), ctx.facts, ctx.rules
    omega = ctx.bandwidth.omega
    lam_value = omega if lam_kept is None else lam_kept
    lowered = np.zeros(f.n, dtype=bool) if lam_kept is None else lam_kept < omega

    def lam_rule() -> str:
        text = "λ = ω, CTC's bandwidth (R1–R2)"
        if lowered.any():
            text += (f"; lowered on {', '.join(np.asarray(f.joint_names)[lowered])} from "
                     f"{fmt(omega[lowered])} to {fmt(lam_value[lowered])} rad/s = "
                     f"k/({r.damping_factor:g}·M_jj), k the softened slope (R9): the "
                     "linearised law stays critically damped (R8)")
        return text

    lam = _pick(out, given, "lam", ctx, lambda: lam_value, lam_rule)
    os_ = _pick(out, given, "output_scale", ctx,
                lambda: r.torque_margin * f.effort_limits / (ctx.shape.plateau
                                                             + r.switching_ratio),
                lambda: f"os = {r.torque_margin:g}·τ_max/(F_SAT + {r.switching_ratio:g} N·m), "
                        f"F_SAT = {ctx.shape.plateau:.4f} N·m: |τ| ≤ os·F_SAT + K ≤ "
                        f"{r.torque_margin:g}·τ_max whatever the state (R5)")
    k = _pick(out, given, "k", ctx, lambda: r.switching_ratio * os_,
              lambda: f"K = {r.switching_ratio:g}·os [N·m] (R5)")
    ais = None
    if tuned:
        ais = _pick(out, given, "alpha_input_scale", ctx, lambda: lam * f.step,
                    lambda: "alpha_input_scale = λ·|step| = |S₀(0)|: α starts at its floor "
                            "(R10)")
    phi = _given(given, "phi", f.n)
    laws = [SlidingLaw(ctx.shape, lam[j], k[j], os_[j], None if phi is None else phi[j],
                       ctx.alpha_of if tuned else None, None if ais is None else ais[j])
            for j in range(f.n)]
    caps = np.array([min(lam[j] * f.step[j],
                         laws[j].scale_for_stiffness(r.damping_factor * lam[j]
                                                     * f.inertia_diag[j])) for j in range(f.n)])
    choice = _scales(out, given, laws, caps, ctx,
                     cap_text=f"min(λ·|step|, the scale at which k = {r.damping_factor:g}·λ·"
                              "M_jj: the linearised law critically damped) (R8)")
    if phi is None:
        out.put("phi", choice.scales, "φ = input_scale: the boundary layer and the rule "
                                      "base saturate together")
    return out, choice


def linear_gains(given, ctx: Context, tuned: bool) -> AutoGains:
    """R1–R3, R6–R10: CTLC's (GTCTLC's) K_p, K_v, output and input scales."""
    out, f, r = AutoGains(), ctx.facts, ctx.rules
    kp, kv = _kp_kv(out, given, ctx)
    m_hat = np.asarray(given.get("m_hat", ctx.m_hat), dtype=float)
    m_diag = np.diag(m_hat) if m_hat.ndim == 2 else np.broadcast_to(m_hat, (f.n,))
    if "m_hat" not in given:
        out.defaults["m_hat"] = (f"M̂ = diag M(home), armature included = {fmt(m_diag)} "
                                 "kg·m² (the inertia estimate in L = M̂(q̈_d + K_v ė + K_p e))")
    l0 = m_diag * kp * f.step
    os_ = _pick(out, given, "output_scale", ctx,
                lambda: (r.ctlc_ceiling * f.effort_limits - l0) / ctx.shape.plateau,
                lambda: f"os = ({r.ctlc_ceiling:g}·τ_max − L₀)/F_SAT with L₀ = M̂_jj·K_p·|step| "
                        f"= {fmt(l0)} N·m: |τ(0)| ≤ {r.ctlc_ceiling:g}·τ_max (R6)")
    _check_plateau(os_, ctx)
    ais = None
    if tuned:
        ais = _pick(out, given, "alpha_input_scale", ctx, lambda: l0,
                    lambda: "alpha_input_scale = L₀ = M̂_jj·K_p·|step| = |L₀(0)| [N·m]: α "
                            "starts at its floor (R10)")
    laws = [LinearLaw(ctx.shape, m_diag[j] * kp[j], m_diag[j] * kv[j], os_[j],
                      ctx.alpha_of if tuned else None, None if ais is None else ais[j])
            for j in range(f.n)]
    _scales(out, given, laws, l0, ctx, cap_text="L₀: the rule base covers the initial L (R8)")
    if out.notes:
        out.notes[-1] += linear_damping(ctx.rules)
    return out


def _check_plateau(os_: np.ndarray, ctx: Context) -> None:
    f = ctx.facts
    for j, name in enumerate(f.joint_names):
        if not os_[j] * ctx.shape.plateau >= f.gravity_max[j]:
            raise GainError(
                f"joint {name!r}: CTLC's fuzzy term tops out at os·F_SAT = "
                f"{os_[j] * ctx.shape.plateau:.4g} N·m, below the {f.gravity_max[j]:.4g} N·m "
                "of gravity it stands in for (K_p leaves no room below the effort limit): "
                "give a smaller kp, or the output_scale explicitly")


def _scales(out: AutoGains, given, laws, caps, ctx: Context, cap_text: str) -> ScaleChoice:
    """input_scale by R7–R9 (or the given one), the predicted offsets and the notes."""
    f, r = ctx.facts, ctx.rules
    fixed = _given(given, "input_scale", f.n)
    choice = (predict(laws, fixed, f) if fixed is not None
              else choose_scales(laws, caps, f, r))
    if fixed is None:
        out.put("input_scale", choice.scales,
                scale_rule(choice, f, r, laws[0].unit, cap_text))
    out.offsets, out.step = choice.offsets, f.step
    out.offset_text = offset_line(choice.offsets, f)
    if choice.fast.softened.any():
        out.notes.append(softening_note(choice, f, r))
        out.softened = tuple(np.asarray(f.joint_names)[choice.fast.softened].tolist())
        out.costs = offset_cost(choice, f, r)
    return choice


def derive(family: str, given: Mapping[str, Any], ctx: Context) -> AutoGains:
    """The automatic gains of one controller of ``family`` whose config gives ``given``,
    by the family's rule (its registry row, :mod:`gtctlc.controllers.registry`).

    ``given`` may say ``key = "auto"``: a gain the rule derives anyway is then left to it,
    a gain the rule derives only when asked (``ki``) is derived.

    Raises:
        ConfigError: the family has no rule (naming the gains to give); the arm or the
            step rules out every gain (naming the joint).
        GainError: a rule finds no value within its bounds (naming the joint).
    """
    from gtctlc.controllers.registry import family as family_of

    fam = family_of(family)
    rule = fam.rule_function
    if rule is None:
        missing = [k for k in fam.gain_keys if k not in given or given[k] == AUTO]
        raise ConfigError(
            f"the {fam.type} family has no automatic gain rule: give its gains "
            f"{', '.join(missing)} explicitly")
    kept = {k: v for k, v in given.items() if not (v == AUTO and fam.gain(k).auto is True)}
    out = rule(kept, ctx)
    label = getattr(rule, "user_label", None)
    return out if label is None else _users_gains(out, kept, label)


def _users_gains(out: Any, given: Mapping[str, Any], label: str) -> AutoGains:
    """A user's rule's result as AutoGains: an AutoGains as it is, a mapping {gain key:
    value} for the keys the config did not give, each with the rule line naming it.

    Raises:
        UserCodeError: it returned anything else (naming the rule and the type).
    """
    if isinstance(out, AutoGains):
        return out
    if not isinstance(out, Mapping):
        raise UserCodeError(f"{label}.gain_rule returned {type(out).__name__}: expected "
                            "a mapping {gain key: value} or an AutoGains")
    auto = AutoGains()
    for key, value in out.items():
        if key not in given:
            auto.put(key, value, f"{label}.gain_rule (the user's rule)")
    return auto
