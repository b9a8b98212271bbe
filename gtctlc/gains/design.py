"""What a controller's gains were designed to give on the nominal arm: the verdict's yardstick.

Run health (:mod:`gtctlc.analysis.health`) judges a run against its controller's design,
at the operating point the design holds for (the nominal plant, the step's goal):

* the **design overshoot** per joint [%], where the law has one:

  - CTC, CTLC, GTCTLC: the step overshoot of the second-order loop with
    ζ = K_v/(2√K_p), exp(−πζ/√(1 − ζ²)) (R3's 6.44 % when the rules chose K_v; CTC
    shows it on the exact model, the fuzzy laws add their relay and offset to it);
  - SMC: 0 (with the exact model and decoupled joints, e is a first-order filter of S,
    which keeps its sign; on a coupled arm M⁻¹ mixes the joints' S, which the
    threshold's floor allows for);
  - FSMC, GTFSMC whose input scales the rules chose (R7–R9, R8 holding on every
    joint): 0 (the linearised law at least critically damped, ζ = ½√(k/(λM_jj)) ≥ 1);
  - any other law or gains: none (health then uses an absolute default);

* the **predicted static offset** per joint [rad]: 0 for the model-based CTC and SMC;
  the rules' prediction (R7, :class:`~gtctlc.gains.derive.AutoGains`) for the model-free
  laws, or, where the config gives the input scale, the controller's own rest point
  under gravity (:func:`gtctlc.analysis.static_offset.static_offset`); 0 on a joint
  where the law has integral action (``ki`` > 0, :mod:`gtctlc.controllers.integral`)
  and that rest point lies within its integration band ``ki_band`` (the integral acts
  there and drives e to 0; outside the band z is held and the memoryless offset stays);
  and the rules' **offset target**, ``offset_share``·|step_j|;
* the joints whose fast mode the rules **softened** (R9) where that costs the design (the
  predicted offsets beyond the target, λ lowered to keep R8, or R8 not kept), and the
  warning that says so.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gtctlc.config.gain_rules import GainRules
from gtctlc.controllers.base import Controller
from gtctlc.controllers.ctc import overshoot_for_damping
from gtctlc.errors import ArgumentError
from gtctlc.gains.derive import AutoGains
from gtctlc.gains.laws import FuzzyShape
from gtctlc.gains.offsets import offsets_with_integral

__all__ = ["ControllerDesign", "controller_design"]

#: Families whose K_p, K_v set a second-order design overshoot.
SECOND_ORDER = ("CTC", "CTLC", "GTCTLC")
#: Families that model M and N exactly (no static offset on the nominal arm).
MODEL_BASED = ("CTC", "SMC")
#: The fuzzy sliding-mode families, whose R8 makes the linearised law critically damped.
SLIDING = ("FSMC", "GTFSMC")


@dataclass(frozen=True)
class ControllerDesign:
    """One controller's design on the nominal arm, per joint.

    Attributes:
        overshoot_pct: Design step overshoot per joint [%], or None (no design value).
        overshoot_basis: Where it comes from, in words ("" when None).
        offset_rad: Predicted static offset e = q_d − q at rest per joint [rad], or None
            (no rest point could be predicted); 0 where integral action removes it.
        offset_target_rad: The rules' target, offset_share·|step_j| [rad].
        step_rad: |step_j| [rad].
        softened: Joints whose fast mode the rules softened (R9) at a cost to the design
            (offsets beyond the target, a lower λ, or less damping than R8's); empty
            when the softening costs nothing (or there was none).
        softening: The softening warning's text ("" when none).
    """

    overshoot_pct: np.ndarray | None
    overshoot_basis: str
    offset_rad: np.ndarray | None
    offset_target_rad: np.ndarray
    step_rad: np.ndarray
    softened: tuple[str, ...] = ()
    softening: str = ""


def _second_order(gains: dict) -> np.ndarray | None:
    if "kp" not in gains or "kv" not in gains:
        return None
    kp, kv = np.broadcast_arrays(np.asarray(gains["kp"], float), np.asarray(gains["kv"], float))
    return np.array([overshoot_for_damping(float(d) / (2.0 * np.sqrt(float(p))))
                     for p, d in zip(kp.ravel(), kv.ravel(), strict=True)])


def _sliding_critical(gains: dict, auto: AutoGains | None, tau_fuzzy,
                      inertia_diag: np.ndarray) -> bool:
    """The rules chose the input scale and R8 holds on every joint: ζ = ½√(k/(λM_jj)) ≥ 1
    with k = os·F'(0)/s + K/φ the law's slope near the surface."""
    if auto is None or "input_scale" not in auto.gains:
        return False
    shape = FuzzyShape(tau_fuzzy)  # the rules ran on it: odd and increasing
    g = {key: np.asarray(value, dtype=float) for key, value in gains.items()
         if key in ("lam", "k", "phi", "input_scale", "output_scale")}
    with np.errstate(divide="ignore"):
        k = g["output_scale"] * shape.slope0 / g["input_scale"] + g["k"] / g["phi"]
    return bool(np.all(k >= 4.0 * g["lam"] * inertia_diag * (1 - 1e-9)))


def _design_overshoot(family: str, gains: dict, auto: AutoGains | None, tau_fuzzy,
                      inertia_diag: np.ndarray) -> tuple[np.ndarray | None, str]:
    n = inertia_diag.size
    if family in SECOND_ORDER:
        os_ = _second_order(gains)
        if os_ is not None:
            return (np.broadcast_to(os_, (n,)).copy(),
                    "the second-order step of ζ = K_v/(2√K_p)")
    if family == "SMC":
        return np.zeros(n), "SMC: e a first-order filter of S (exact model, decoupled)"
    if family in SLIDING and _sliding_critical(gains, auto, tau_fuzzy, inertia_diag):
        return np.zeros(n), "R8: the linearised law at least critically damped"
    return None, ""


def _offsets(family: str, ctrl: Controller, auto: AutoGains | None, goal: np.ndarray,
             gravity: Callable[[np.ndarray], np.ndarray]) -> np.ndarray | None:
    from gtctlc.analysis.static_offset import static_offset

    if family in MODEL_BASED:
        return np.zeros(goal.size)
    if auto is not None and auto.offsets is not None:
        return np.asarray(auto.offsets, dtype=float)
    try:
        e = static_offset(ctrl, goal, gravity)
    except ArgumentError:
        return None
    return e if np.all(np.isfinite(e)) else None


def controller_design(family: str, ctrl: Controller, auto: AutoGains | None,
                      rules: GainRules, tau_fuzzy, home: np.ndarray, goal: np.ndarray | None,
                      gravity: Callable[[np.ndarray], np.ndarray],
                      inertia_diag: np.ndarray) -> ControllerDesign:
    """The design of one controller (see the module docstring).

    Args:
        family: Its family (the config's ``type``).
        ctrl: The controller, with the gains it runs with.
        auto: Its automatic gains (None: the config gives every gain).
        rules: The constants of the rules (``[auto_gains]``: the offset target).
        tau_fuzzy: τ_fuzzy on its normalised input (F'(0) for R8's slope).
        home: The home pose [rad].
        goal: The step's (or quintic's) goal [rad]; None for a reference with no goal
            (no offset is predicted then).
        gravity: g(q) of the nominal arm [N·m].
        inertia_diag: M_jj(home), armature included [kg·m²].
    """
    step = np.abs(goal - home) if goal is not None else np.zeros_like(home)
    gains = ctrl.gains()
    overshoot, basis = _design_overshoot(family, gains, auto, tau_fuzzy,
                                         np.asarray(inertia_diag, dtype=float))
    offsets = (offsets_with_integral(_offsets(family, ctrl, auto, goal, gravity), gains,
                                     home.size) if goal is not None else None)
    softened = auto.softened if auto is not None and auto.costs else ()
    return ControllerDesign(overshoot, basis, offsets, rules.offset_share * step, step,
                            softened, auto.notes[0] if auto is not None and auto.notes else "")
