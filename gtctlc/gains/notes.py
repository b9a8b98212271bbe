"""The words of the automatic gains: rule lines, offset lines and softening notes.

Every derived number comes with one line saying which rule produced it and the numbers
it read; ``gtctlc config show`` prints them, and a softened fast mode is also issued as a
:class:`~gtctlc.errors.GainSofteningWarning`.
"""

from __future__ import annotations

import textwrap
import tomllib
from collections.abc import Mapping, Sequence

import numpy as np

from gtctlc.config.gain_rules import GainRules
from gtctlc.gains.facts import ArmFacts
from gtctlc.gains.fast_mode import room_factor

__all__ = ["annotate_toml", "fmt", "integral_offset_line", "linear_damping", "offset_cost",
           "offset_line", "scale_rule", "sliding_damping", "softening_note"]

#: Width of the comment lines ``gtctlc config show`` prints.
WIDTH = 96


def fmt(values, digits: int = 4) -> str:
    """A per-joint vector as ``(4.595, 5.289, 9.969)`` (one number when all are equal)."""
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.size and np.all(arr == arr[0]):
        return f"{arr[0]:.{digits}g}"
    return "(" + ", ".join(f"{v:.{digits}g}" for v in arr) + ")"


def _joints(facts: ArmFacts, mask) -> str:
    return ", ".join(n for n, m in zip(facts.joint_names, mask, strict=True) if m)


def scale_rule(choice, facts: ArmFacts, rules: GainRules, unit: str, cap_text: str) -> str:
    """The rule line of an input scale chosen by R7–R9."""
    parts = [f"input_scale [{unit}] = the largest scale ≤ the cap whose static offset under "
             f"gravity, τ_law(e) = g(q_d − e), is within {100 * rules.offset_share:g} % of "
             f"the step (R7); cap = {cap_text}"]
    if choice.capped.any():
        parts.append(f"at the cap on {_joints(facts, choice.capped)}")
    fast = choice.fast
    if fast.softened.any():
        parts.append(f"softened for the fast mode (R9) on {_joints(facts, fast.softened)}: "
                     f"k·dt·(M⁻¹)_jj {fmt(fast.per_joint, 3)} → {fmt(fast.per_joint_after, 3)}, "
                     f"dt·λ_max(M⁻¹K) {fast.coupled:.3g} → {fast.coupled_after:.3g}")
    else:
        parts.append(f"fast mode k·dt·(M⁻¹)_jj {fmt(fast.per_joint, 3)}, dt·λ_max(M⁻¹K) "
                     f"{fast.coupled:.3g} (≤ {rules.fast_mode_bound:g}, R9)")
    return "; ".join(parts)


def offset_line(offsets: np.ndarray, facts: ArmFacts) -> str:
    """The predicted static offsets, in rad and in % of the step."""
    return (f"predicted static offset e = q_d − q at rest: {fmt(offsets)} rad = "
            f"{fmt(100 * offsets / facts.step, 3)} % of the step")


def integral_offset_line(offsets: np.ndarray, memoryless: np.ndarray,
                         facts: ArmFacts) -> str:
    """The predicted static offsets of a law with integral action (``offsets``: 0 where
    the integral removes the memoryless law's ``memoryless`` offset), in rad and in % of
    the step."""
    return (f"predicted static offset e = q_d − q at rest with ki: {fmt(offsets)} rad = "
            f"{fmt(100 * offsets / facts.step, 3)} % of the step (the integral drives e to "
            f"0 where the law's offset without ki, {fmt(memoryless)} rad, lies within "
            "ki_band)")


def softening_note(choice, facts: ArmFacts, rules: GainRules) -> str:
    """One line for a softened fast mode: where, the cost, the way out."""
    fast = choice.fast
    share = np.abs(choice.offsets) / facts.step
    worst = int(np.argmax(share))
    note = (f"fast mode softened on {_joints(facts, fast.softened)} to stay stable at "
            f"control_dt = {facts.control_dt:g} s (dt·λ_max(M⁻¹K) {fast.coupled:.3g} → "
            f"{fast.coupled_after:.3g}, bound {rules.fast_mode_bound:g}); ")
    over = fast.softened & (share > rules.offset_share * (1 + 1e-6))
    if not over.any():
        return note + (f"the predicted static offsets stay within "
                       f"{100 * rules.offset_share:g} % of the step")
    factor = room_factor(fast, facts.inverse_inertias, facts.control_dt,
                         rules.fast_mode_bound, over)
    return note + (
        f"predicted static offsets now up to {100 * share[worst]:.3g} % of the step "
        f"({facts.joint_names[worst]}; target {100 * rules.offset_share:g} %); keeping the "
        f"target on {_joints(facts, over)} would take control_dt ≈ "
        f"{facts.control_dt * factor:.2g} s with auto_gains.bandwidth_dt = "
        f"{rules.bandwidth_dt * factor:.2g} (the same bandwidth)")


def sliding_damping(choice, lam: np.ndarray, omega: np.ndarray, facts: ArmFacts,
                    rules: GainRules) -> tuple[str, tuple[str, ...]]:
    """What a softened FSMC/GTFSMC pays in damping: R8 kept by a lower λ (where, from and
    to what), or the damping ratio ζ = ½√(k/(λ·M_jj)) of the linearised law where the
    config's λ leaves it below 1.

    Returns:
        (the words, appended to the softening note; the costs: ``"bandwidth"`` where λ was
        lowered, ``"damping"`` where ζ < 1).
    """
    fast = choice.fast
    zeta = 0.5 * np.sqrt(fast.k / (rules.damping_factor / 4 * lam * facts.inertia_diag))
    short = fast.softened & (zeta < 1 - 1e-6)
    if short.any():
        return (f"; R8 is not kept on {_joints(facts, short)}: the linearised law's damping "
                f"ratio falls to ζ = {fmt(zeta[short], 3)} (R8: ≥ 1; λ is the config's), so "
                "expect overshoot there"), ("damping",)
    lowered = lam < omega * (1 - 1e-9)
    if not lowered.any():
        return "; R8 holds (the linearised law stays critically damped)", ()
    return (f"; R8 kept: λ lowered on {_joints(facts, lowered)} from {fmt(omega[lowered])} to "
            f"{fmt(lam[lowered])} rad/s so that k ≥ {rules.damping_factor:g}·λ·M_jj (a slower "
            "approach, and the offsets above)"), ("bandwidth",)


def offset_cost(choice, facts: ArmFacts, rules: GainRules) -> tuple[str, ...]:
    """``("offset",)`` when a softened law's predicted offsets exceed the target."""
    share = np.abs(choice.offsets) / facts.step
    return ("offset",) if np.any(share > rules.offset_share * (1 + 1e-6)) else ()


def linear_damping(rules: GainRules) -> str:
    """What a softened CTLC/GTCTLC pays in damping: nothing below R3's (its slope k falls
    towards M̂_jj·K_v, whose damping ratio is R3's)."""
    return ("; the linearised law's damping stays at least R3's (the ζ of a "
            f"{rules.overshoot_pct:g} % overshoot)")


def annotate_toml(text: str, lines: Mapping[str, Sequence[str]]) -> str:
    """A config's TOML text with comment lines under each controller's table header.

    Args:
        text: The TOML (as :meth:`Config.to_toml <gtctlc.config.Config.to_toml>` writes it).
        lines: Controller name → its lines (:meth:`AutoGains.lines
            <gtctlc.gains.derive.AutoGains.lines>`).

    Returns:
        The same TOML, still valid (the additions are comments).
    """
    out = []
    for line in text.splitlines():
        out.append(line)
        name = _controller_header(line)
        if name is not None and name in lines:
            for entry in lines[name]:
                out.extend(textwrap.wrap(entry, WIDTH, initial_indent="# ",
                                         subsequent_indent="#     "))
    return "\n".join(out) + "\n"


def _controller_header(line: str) -> str | None:
    """The controller name of a ``[controllers.NAME]`` header line, else None."""
    if not line.startswith("[controllers."):
        return None
    try:
        table = tomllib.loads(line + "\n")["controllers"]
    except (tomllib.TOMLDecodeError, KeyError):
        return None
    return next(iter(table), None) if len(table) == 1 else None
