"""The criteria that scale a reference of the arm: refused where that reference is zero.

Three criteria vary a *share* of something the arm or the config gives, not an absolute
value: ``friction`` scales the reference friction
(:func:`~gtctlc.bench.loop_levels.reference_friction`: the nominal loop's, the
``[bench] friction_preset``'s, or the URDF's ``<dynamics>``), ``noise`` scales the
signal's power P_signal, and ``pushes`` scales each joint's effort limit. Where that
reference is zero on every joint, every level is the nominal run (example-robot-data's
UR5: no friction in its URDF; the friction criterion would score the nominal run
``levels`` times and call it robustness); a joint without an effort limit (0 in a URDF
that gives none: unlimited) would never be pushed while the report says it was.
:func:`check_references` refuses both, as a config error naming the criterion, the arm
and what is expected.

The other criteria set absolute values (a payload [kg], σ_q [rad], a lag [s], a delay
[samples]) or scale the link masses, which a valid URDF gives (> 0), and need no guard.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.errors import ConfigError

if TYPE_CHECKING:
    from gtctlc.study.experiment import Experiment

__all__ = ["check_references", "friction_scales_something"]


def friction_scales_something(exp: Experiment) -> bool:
    """Whether the friction criterion's ×x changes the plant of ``exp``'s arm: its
    reference friction at its own scale differs from it at scale 0 on some joint."""
    from gtctlc.bench.loop_levels import reference_friction
    from gtctlc.sim.friction import joint_friction

    ref = reference_friction(exp.config.realism, exp.config.bench)
    scaled, none = (joint_friction([table], [exp.robot])
                    for table in (ref, dataclasses.replace(ref, scale=0.0)))
    return not all(np.array_equal(getattr(scaled, f.name), getattr(none, f.name))
                   for f in dataclasses.fields(scaled))


def _friction(exp: Experiment) -> str | None:
    from gtctlc.config.realism import PRESETS, preset_table

    if friction_scales_something(exp):
        return None
    b = exp.config.bench
    presets = [p for p in PRESETS if isinstance(preset_table(p).get("friction"), dict)]
    where = (f"the [realism] table's friction of {exp.config.realism.name!r}"
             if exp.config.realism.friction is not None else
             f"the realism preset {b.friction_preset!r}'s friction" if b.friction_preset
             else "the URDF's <dynamics> friction and damping")
    return (f"its reference ({where}) is zero on every joint, so friction ×0…"
            f"{b.friction_max:g} would score the nominal run {b.levels} times: expected "
            f"a [bench] friction_preset (the realism presets with friction: "
            f"{', '.join(presets) or 'none'}), a [realism.friction] table or friction in "
            "the URDF")


def _noise(power: Sequence[float] | None) -> str | None:
    if power is None or np.any(np.asarray(power) > 0):
        return None
    return ("its reference, the signal's power P_signal, is zero on every joint, so every "
            "level would be the nominal run: expected scenarios.disturbance.signal_power "
            "> 0 N²·m² (or none given: the signal controller's measured torque)")


def check_references(exp: Experiment, criteria: Sequence[str],
                     signal_power: Sequence[float] | None = None) -> None:
    """Refuse a criterion of ``criteria`` whose reference on ``exp``'s arm is zero on
    every joint (a push's: missing on any joint,
    :func:`~gtctlc.gains.facts.check_effort_limits`); the others pass.

    Args:
        exp: The nominal experiment (its arm, its ``[realism]`` and ``[bench]``).
        criteria: The criteria the bench runs.
        signal_power: P_signal per joint [N²·m²] (the noise criterion's reference).

    Raises:
        ConfigError: one line naming the criterion, the arm, the reference and what was
            expected (or that the criterion be left out of ``bench.criteria``).
    """
    from gtctlc.gains.facts import check_effort_limits

    checks = {"friction": lambda: _friction(exp), "noise": lambda: _noise(signal_power)}
    for name in criteria:
        if name == "pushes":  # a share of each joint's limit: every joint needs one
            check_effort_limits(exp.robot.joint_names, exp.robot.effort_limits,
                                f"the bench criterion 'pushes' on the arm {exp.robot.name!r} "
                                "(pushes as a share of each joint's effort limit)")
        problem = checks[name]() if name in checks else None
        if problem is not None:
            raise ConfigError(f"bench criterion {name!r} on the arm {exp.robot.name!r}: "
                              f"{problem}; or leave {name!r} out of bench.criteria")
