"""Each built-in family's automatic gain rule, as its registry row names it.

Every function here is ``rule(given, ctx) -> AutoGains``: ``given`` the gains a config
gives (numbers; ``ki = "auto"`` where the config asks for the integral's rule), ``ctx`` the
arm and the constants (:class:`~gtctlc.gains.derive.Context`). The rules themselves live
in :mod:`gtctlc.gains.derive` (R1–R10, the paper's six), :mod:`gtctlc.gains.beyond`
(B1–B4, B6) and :mod:`gtctlc.gains.adaptation` (B5); the row of
:mod:`gtctlc.controllers.registry` says which family reads which.

The ``ki`` option of FSMC, CTLC, GTFSMC and GTCTLC (B6) is off unless the config gives
``ki``: a number keeps it and derives ``ki_band``; ``"auto"`` derives both, after the
family's own rule, from its λ or K_p and the offsets that rule predicts.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from gtctlc.errors import ConfigError
from gtctlc.gains.adaptation import apbc_gains as _apbc_with_robot
from gtctlc.gains.beyond import asmc_gains, integral_gains, ismc_gains, pbc_gains, stsmc_gains
from gtctlc.gains.derive import (
    AUTO,
    AutoGains,
    Context,
    ctc_gains,
    linear_gains,
    sliding_gains,
    smc_gains,
)
from gtctlc.gains.notes import integral_offset_line
from gtctlc.gains.offsets import offsets_with_integral

__all__ = ["apbc_gains", "asmc_gains", "ctc_gains", "ctlc_gains", "fsmc_gains",
           "gtctlc_gains", "gtfsmc_gains", "ismc_gains", "pbc_gains", "smc_gains",
           "stsmc_gains"]


def fsmc_gains(given: Mapping[str, Any], ctx: Context) -> AutoGains:
    """FSMC: R1–R2, R5, R7–R9 (:func:`~gtctlc.gains.derive.sliding_gains`), then B6."""
    return _with_ki("FSMC", sliding_gains(_numbers(given), ctx, tuned=False), given, ctx)


def gtfsmc_gains(given: Mapping[str, Any], ctx: Context) -> AutoGains:
    """GTFSMC: FSMC's rules and R10, then B6."""
    return _with_ki("GTFSMC", sliding_gains(_numbers(given), ctx, tuned=True), given, ctx)


def ctlc_gains(given: Mapping[str, Any], ctx: Context) -> AutoGains:
    """CTLC: R1–R3, R6–R9 (:func:`~gtctlc.gains.derive.linear_gains`), then B6."""
    return _with_ki("CTLC", linear_gains(_numbers(given), ctx, tuned=False), given, ctx)


def gtctlc_gains(given: Mapping[str, Any], ctx: Context) -> AutoGains:
    """GTCTLC: CTLC's rules and R10, then B6."""
    return _with_ki("GTCTLC", linear_gains(_numbers(given), ctx, tuned=True), given, ctx)


def apbc_gains(given: Mapping[str, Any], ctx: Context) -> AutoGains:
    """B5 on the context's nominal robot (APBC probes its regressor)."""
    if ctx.robot is None:
        raise ConfigError("APBC's automatic gains probe the nominal robot's regressor: "
                          "the gain rules were given no robot")
    return _apbc_with_robot(given, ctx, ctx.robot)


def _numbers(given: Mapping[str, Any]) -> dict[str, Any]:
    """The given gains without the ones left to the rules (``"auto"``), nor ki's (B6's)."""
    return {k: v for k, v in given.items() if v != AUTO and k not in ("ki", "ki_band")}


def _with_ki(family: str, out: AutoGains, given: Mapping[str, Any], ctx: Context
             ) -> AutoGains:
    """B6 on top of a family's rule, when the config gives ``ki`` (a number or "auto")."""
    if "ki" not in given:
        return out
    gains = {**out.gains, **{k: v for k, v in given.items() if v != AUTO}}
    extra = integral_gains(family, gains, ctx, out.offsets)
    out.gains.update(extra.gains)
    out.rules.update(extra.rules)
    if out.offsets is not None and out.offset_text:
        at_rest = offsets_with_integral(out.offsets, {**gains, **extra.gains}, ctx.facts.n)
        assert at_rest is not None  # offsets given: a rest point per joint
        out.offset_text = integral_offset_line(at_rest, out.offsets, ctx.facts)
    return out
