"""``gains = "auto"`` for a config: which controllers need rules, and their gains.

A controller's gains are automatic unless its config gives them: every gain key of its
family that the config leaves out is derived (:func:`gtctlc.gains.derive.derive`), the
given ones are kept, gain by gain. :func:`auto_gains` does it for every controller of a
config once, when the experiment is built, and issues a
:class:`~gtctlc.errors.GainSofteningWarning` for every softened fast mode.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.controllers.registry import family
from gtctlc.errors import ConfigError, GainSofteningWarning
from gtctlc.gains.derive import AUTO, AutoGains, Context, derive
from gtctlc.gains.facts import arm_facts, check_effort_limits, check_gravity_within_limits

if TYPE_CHECKING:
    from gtctlc.config import Config, ControllerConfig
    from gtctlc.robot import Robot
    from gtctlc.sim.reference import Reference

__all__ = ["auto_gains", "check_torque_room", "merged", "needs_rules", "step_goal"]


def needs_rules(cc: ControllerConfig) -> bool:
    """Whether a controller's config leaves some gain to its family's rule: one the rule
    derives (:attr:`~gtctlc.controllers.registry.Family.auto_keys`) not given, or one
    given as ``"auto"``."""
    fam = family(cc.type)
    return (any(k not in cc.gains for k in fam.auto_keys)
            or any(v == AUTO for v in cc.gains.values()))


def step_goal(reference: Reference, what: str) -> np.ndarray:
    """The pose a step or point-to-point (quintic, trapezoid) reference goes to [rad].

    Raises:
        ConfigError: another reference kind (the rules are a step's).
    """
    from gtctlc.sim.reference import Quintic, Step
    from gtctlc.sim.trapezoid import Trapezoid

    if isinstance(reference, Step):
        return reference.start + reference.amplitude
    if isinstance(reference, Quintic | Trapezoid):
        return reference.goal.copy()
    raise ConfigError(
        f"{what}: the automatic gains are worked out for a step (or a quintic or "
        f"trapezoid) reference, not reference.kind = {reference.describe()['kind']!r}; give "
        "every gain of these controllers explicitly")


def check_torque_room(cfg: Config, robot: Robot, home: np.ndarray,
                      reference: Reference) -> None:
    """With saturation on: every effort limit > 0 and, for a step or quintic, gravity
    within the limits at home and at the goal (else no gain can track the step).

    Raises:
        ConfigError: naming the joint, the torque needed and the limit, and the fix.
    """
    if not cfg.simulation.saturate:
        return
    check_effort_limits(robot.joint_names, robot.effort_limits,
                        "the torque saturation (simulation.saturate)")
    try:
        goal = step_goal(reference, "")
    except ConfigError:
        return  # a sine: no single goal pose
    check_gravity_within_limits(robot.joint_names, robot.gravity(home), robot.gravity(goal),
                                robot.effort_limits)


def auto_gains(cfg: Config, robot: Robot, home: np.ndarray, reference: Reference,
               m_hat: np.ndarray, tau_fuzzy, alpha) -> dict[str, AutoGains]:
    """The derived gains of every controller of ``cfg`` that leaves some to the rules.

    Args:
        cfg: The config.
        robot: The nominal robot.
        home: The home pose [rad].
        reference: The reference (a step or quintic when rules are needed).
        m_hat: The default inertia estimate of CTLC/GTCTLC [kg·m²].
        tau_fuzzy: τ_fuzzy on its normalised input.
        alpha: The supervisor A on its normalised input.

    Returns:
        Controller name → its :class:`~gtctlc.gains.derive.AutoGains`.

    Raises:
        ConfigError: the arm or the step rules out the rules (naming joint and fix).
    """
    auto = [cc for cc in cfg.controllers if needs_rules(cc)]
    if not auto:
        return {}
    names = ", ".join(cc.name for cc in auto)
    goal = step_goal(reference, f"controllers {names} leave gains to the rules")
    facts = arm_facts(robot, home, goal, cfg.simulation.control_dt)
    ctx = Context(facts, cfg.auto_gains, tau_fuzzy, alpha, m_hat, robot)
    out = {}
    for cc in auto:
        try:
            derived = derive(cc.type, cc.gains, ctx)
        except ConfigError as exc:
            raise type(exc)(f"controllers.{cc.name} (automatic gains): {exc}") from None
        for note in derived.notes:
            warnings.warn(GainSofteningWarning(f"controllers.{cc.name}: {note}",
                                               f"controllers.{cc.name}: {derived.summary}"),
                          stacklevel=3)
        out[cc.name] = derived
    return out


def merged(cc: ControllerConfig, auto: Mapping[str, AutoGains]) -> dict:
    """The controller's keyword gains: the derived ones, then the given ones on top (but
    for those given as ``"auto"``)."""
    derived = auto.get(cc.name)
    base = {} if derived is None else {k: v.tolist() for k, v in derived.gains.items()}
    return {**base, **{k: v for k, v in cc.gains.items() if v != AUTO}}
