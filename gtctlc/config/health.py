"""The ``[health]`` table: the thresholds of the run-health flags.

:class:`HealthConfig` is a config's ``[health]`` table (re-exported by
:mod:`gtctlc.config.schema`); :mod:`gtctlc.analysis.health` defines each flag. Like the
other tables it is validated on construction and imports nothing heavy.
"""

from __future__ import annotations

from dataclasses import dataclass

from gtctlc.errors import ConfigError

__all__ = ["HEALTH_FLAGS", "HealthConfig"]

#: The run-health flags, in the order they are reported (a controller's
#: ``expected_flags`` names some of them).
HEALTH_FLAGS = ("saturated", "chattering", "unsettled", "over_velocity", "overshoot",
                "offset", "softened")


@dataclass(frozen=True)
class HealthConfig:
    """Thresholds of the run-health flags (:mod:`gtctlc.analysis.health` defines each).

    Attributes:
        window: Span of the windows that the shares below are taken over [s].
        saturated_pct: ``saturated`` when |τ_cmd| exceeds the effort limit on more than
            this share [%] of the samples of some window.
        chattering_share: ``chattering`` when more than this share of the post-transient
            samples reverse the torque increment by more than ``chattering_step_pct``.
        chattering_step_pct: A reversal counts when |Δτ| exceeds this share [%] of the
            effort limit.
        over_velocity: Check ``over_velocity`` at all.
        over_velocity_factor: ``over_velocity`` when the peak |q̇| exceeds this multiple
            of the URDF velocity limit ...
        over_velocity_pct: ... or |q̇| exceeds the limit on more than this share [%] of
            the samples of some window.
        overshoot_share: ``overshoot`` (an undisturbed step on the nominal arm) when a
            joint's overshoot exceeds its design value by more than this share of it
            (0.5: CTC's 6.44 % allows 9.66 %) ...
        overshoot_min_pct: ... or this [%], whichever is larger (a design of 0 % allows
            it: SMC on a coupled arm) ...
        overshoot_default_pct: ... or, for a law with no design value, this [%].
        offset_margin_pct: ``offset`` (on the nominal arm, towards a constant reference)
            when a joint's |e_ss| exceeds the larger of its predicted static offset and
            the rules' target (offset_share of the step) by more than this share [%] of
            its step.
    """

    window: float = 2.0
    saturated_pct: float = 5.0
    chattering_share: float = 0.10
    chattering_step_pct: float = 1.0
    over_velocity: bool = True
    over_velocity_factor: float = 5.0
    over_velocity_pct: float = 50.0
    overshoot_share: float = 0.5
    overshoot_min_pct: float = 5.0
    overshoot_default_pct: float = 10.0
    offset_margin_pct: float = 2.0

    def __post_init__(self) -> None:
        for name in ("window", "over_velocity_factor"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"health.{name} = {getattr(self, name)}: expected > 0")
        if not self.overshoot_share >= 0:
            raise ConfigError(f"health.overshoot_share = {self.overshoot_share}: expected ≥ 0")
        for name in ("saturated_pct", "chattering_step_pct", "over_velocity_pct",
                     "overshoot_min_pct", "overshoot_default_pct", "offset_margin_pct"):
            if not 0 <= getattr(self, name) <= 100:
                raise ConfigError(f"health.{name} = {getattr(self, name)}: expected a share "
                                  "in [0, 100] %")
        if not 0 <= self.chattering_share <= 1:
            raise ConfigError(f"health.chattering_share = {self.chattering_share}: expected "
                              "a share in [0, 1]")
