"""The constants of the automatic gain rules: a config's ``[auto_gains]`` table.

:class:`GainRules` holds every number the rules of :mod:`gtctlc.gains` use besides the
arm's own (its inertia, gravity, effort limits, the step and ``control_dt``). The
defaults are the ones the rules were worked out with (the PUMA 560 of the paper, and
the UR5, UR10, Panda and double pendulum); a config may change any of them::

    [auto_gains]
    torque_margin = 0.8     # CTC's peak demand M_jj·K_p·|step| + max|g| ≤ 0.8·τ_max
    offset_share = 0.02     # model-free laws: static offset ≤ 2 % of the step

Like :class:`~gtctlc.sim.settings.SimulationSettings`, it is validated on construction
and imports nothing heavy, so that the config schema can hold it.
"""

from __future__ import annotations

from dataclasses import dataclass

from gtctlc.checks import number
from gtctlc.errors import ConfigError

__all__ = ["GainRules"]


@dataclass(frozen=True)
class GainRules:
    """The constants of ``gains = "auto"`` (see :mod:`gtctlc.gains` for the rules).

    Attributes:
        torque_margin: Share of the effort limit that CTC's peak demand
            M_jj·K_p·|step_j| + max(|g_j(home)|, |g_j(goal)|) may use (R1); the same share
            bounds SMC's and the fuzzy sliding-mode laws' torque.
        bandwidth_dt: Largest ω·control_dt (R1): the bandwidth stays a hundredth of the
            sampling rate, so the sampled loop keeps the designed overshoot.
        overshoot_pct: CTC's designed step overshoot [%] (R3): ζ from it, 6.44 % as the
            paper's CTC.
        switching_ratio: FSMC's switching gain over its output scale, K/output_scale
            [N·m] (R5): 50 N·m beside Table 1's ±85 N·m, as the paper's K = 50 N·m.
        ctlc_ceiling: Share of the effort limit that CTLC's L₀ plus its fuzzy plateau may
            use (R6).
        offset_share: Largest predicted static offset of a model-free law under gravity,
            as a share of the step (R7).
        damping_factor: FSMC's velocity gain near the surface is at least
            damping_factor·λ·M_jj (R8; 4: the linearised law is critically damped).
        fast_mode_bound: Largest k·control_dt·(M⁻¹)_jj and control_dt·λ_max(M⁻¹K) of a
            model-free law near the surface (R9): the sampled fast pole stays ≥ 1 − bound.
    """

    torque_margin: float = 0.8
    bandwidth_dt: float = 0.01
    overshoot_pct: float = 6.44
    switching_ratio: float = 50.0
    ctlc_ceiling: float = 0.95
    offset_share: float = 0.02
    damping_factor: float = 4.0
    fast_mode_bound: float = 0.5

    def __post_init__(self) -> None:
        for key in ("torque_margin", "ctlc_ceiling"):
            value = number(getattr(self, key), f"auto_gains.{key}", error=ConfigError,
                           sign="positive")
            if value > 1.0:
                raise ConfigError(f"auto_gains.{key} = {value}: expected a share of the "
                                  "effort limit in (0, 1]")
        if not self.torque_margin < self.ctlc_ceiling:
            raise ConfigError(
                f"auto_gains.ctlc_ceiling = {self.ctlc_ceiling} must exceed torque_margin = "
                f"{self.torque_margin}: CTLC's fuzzy term uses the room between the two")
        for key in ("bandwidth_dt", "switching_ratio", "offset_share", "damping_factor",
                    "fast_mode_bound"):
            number(getattr(self, key), f"auto_gains.{key}", error=ConfigError,
                   sign="positive")
        os_pct = number(self.overshoot_pct, "auto_gains.overshoot_pct", error=ConfigError,
                        sign="positive", unit="%")
        if not os_pct < 100.0:
            raise ConfigError(f"auto_gains.overshoot_pct = {os_pct}: expected 0 < % < 100")
        if not self.fast_mode_bound < 2.0:
            raise ConfigError(f"auto_gains.fast_mode_bound = {self.fast_mode_bound}: the "
                              "sampled fast pole is unstable from 2 on; expected < 2")
