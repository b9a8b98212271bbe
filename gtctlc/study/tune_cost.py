"""The cost that gain tuning minimises, as a picklable function of the gains.

For one plant p, with the metrics of :mod:`gtctlc.analysis.metrics` per joint j,

    J_p = Σ_j [ w_itae · ITAE_j + w_os · overshoot_pct_j / 100 + w_ch · chattering_j ]

with ITAE [rad·s²] = ∫ t·|e| dt, overshoot_pct [%] (NaN, for a joint with no step, counts
0) and chattering [N·m] = RMS of the per-control-step torque increment. A run that
diverges costs ``w_div`` instead (default 1000, far above any finished run). The cost is
the mean over the plants: J = (1 / P) Σ_p J_p, the plants being the nominal robot
(undisturbed) and, with ``mc = M > 0``, M Monte Carlo plants drawn as ``gtctlc sweep``
draws them (:func:`gtctlc.study.plants.draw_plants`, with their disturbances). Default
weights (:class:`CostWeights`): w_itae = 10 1/(rad·s²), w_os = 1, w_ch = 0.01 1/(N·m),
w_div = 1000.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from gtctlc.checks import number
from gtctlc.errors import ConfigError

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.study.plants import PlantSpec

__all__ = ["CostBreakdown", "CostWeights", "GainCost"]


@dataclass(frozen=True)
class CostWeights:
    """Weights of the cost (see the module docstring).

    Attributes:
        itae: w_itae [1/(rad·s²)] on ITAE per joint.
        overshoot: w_os on overshoot_pct / 100 per joint.
        chattering: w_ch [1/(N·m)] on chattering per joint.
        diverged: Cost of a diverged run (replaces its J_p).
    """

    itae: float = 10.0
    overshoot: float = 1.0
    chattering: float = 0.01
    diverged: float = 1000.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            number(getattr(self, f.name), f"cost weight {f.name}", error=ConfigError,
                   sign="nonnegative")


@dataclass(frozen=True)
class CostBreakdown:
    """The cost of one gain set, and its parts (mean over the finished plants).

    Attributes:
        J: The cost.
        itae: Σ_j ITAE_j [rad·s²].
        overshoot_pct: Σ_j overshoot_j [%].
        chattering: Σ_j chattering_j [N·m].
        diverged: Plants on which the run diverged.
        plants: Plants evaluated.
    """

    J: float
    itae: float
    overshoot_pct: float
    chattering: float
    diverged: int
    plants: int


@dataclass(frozen=True)
class GainCost:
    """The picklable cost function x (ln factors) → J that DE evaluates.

    Attributes:
        config: The config at the tuning horizon.
        controller: Controller name.
        ctype: Its family.
        fixed: Gains of the config entry that are not tuned (e.g. m_hat).
        start: Starting value of every tuned key, per joint.
        variables: (key, joint index or None for shared) per dimension of x.
        plants: Nominal + Monte Carlo plants.
        noise_power: Disturbance power per joint [N²·m²·s] (None: no plant is disturbed).
        weights: Cost weights.
    """

    config: Config
    controller: str
    ctype: str
    fixed: dict[str, Any]
    start: dict[str, tuple[float, ...]]
    variables: tuple[tuple[str, int | None], ...]
    plants: tuple[PlantSpec, ...]
    noise_power: tuple[float, ...] | None
    weights: CostWeights

    def gains(self, x) -> dict[str, list[float]]:
        """The gains at ln-factors x (tuned keys as per-joint lists)."""
        out = {k: list(v) for k, v in self.start.items()}
        for (key, j), xi in zip(self.variables, x, strict=True):
            c = math.exp(float(xi))
            if j is None:
                out[key] = [g * c for g in self.start[key]]
            else:
                out[key][j] = self.start[key][j] * c
        return out

    def breakdown(self, gains: Mapping[str, Any]) -> CostBreakdown:
        """Simulate every plant with these gains (tuned keys; the rest fixed)."""
        return self.breakdowns([gains])[0]

    def breakdowns(self, gain_sets: Sequence[Mapping[str, Any]]) -> list[CostBreakdown]:
        """The cost of several gain sets, every plant with every set as one batch of the
        engine (members ordered plant by plant, so that each plant's runs share one
        Pinocchio pool). A member equals its run alone: the costs do not depend on which
        gain sets are evaluated together."""
        from gtctlc.config import ControllerConfig
        from gtctlc.study.cache import experiment_for
        from gtctlc.study.experiment import make_controller, run_batch
        from gtctlc.study.sweep import plant_noise

        per = self.sets_per_batch()
        if len(gain_sets) > per:
            return [b for i in range(0, len(gain_sets), per)
                    for b in self.breakdowns(gain_sets[i:i + per])]
        exp = experiment_for(self.config)
        ctrls = [make_controller(ControllerConfig(self.controller, self.ctype,
                                                  {**self.fixed, **dict(g)}),
                                 exp.robot, exp)  # CTC/SMC: the nominal model
                 for g in gain_sets]
        robots = [p.build(exp) for p in self.plants]
        noises = [plant_noise(exp, p, self.noise_power) for p in self.plants]
        members = [(p, g) for p in range(len(self.plants)) for g in range(len(ctrls))]
        outcomes = run_batch(exp, [ctrls[g] for _, g in members], ["tune"] * len(members),
                             [robots[p] for p, _ in members], [noises[p] for p, _ in members])
        runs: list[list] = [[] for _ in ctrls]
        for (_, g), (trace, failure) in zip(members, outcomes, strict=True):
            runs[g].append(None if failure is not None else _parts(trace))
        return [self._summary(r) for r in runs]

    def sets_per_batch(self) -> int:
        """Gain sets one batch holds with all the plants (the engine's batch limit)."""
        from gtctlc.study.batching import batch_limit

        n = len(next(iter(self.start.values())))
        return max(1, batch_limit(self.config.simulation, n) // len(self.plants))

    def _summary(self, runs: list[tuple[float, float, float] | None]) -> CostBreakdown:
        """The mean cost over the plants of (ITAE, overshoot, chattering) per run, None for
        a diverged one."""
        w = self.weights
        parts = [r for r in runs if r is not None]
        costs = [w.diverged if r is None else
                 w.itae * r[0] + w.overshoot * r[1] / 100.0 + w.chattering * r[2] for r in runs]
        mean = ([sum(v) / len(parts) for v in zip(*parts, strict=True)] if parts
                else [math.nan] * 3)
        return CostBreakdown(J=sum(costs) / len(costs), itae=mean[0], overshoot_pct=mean[1],
                             chattering=mean[2], diverged=len(runs) - len(parts),
                             plants=len(self.plants))

    def __call__(self, x) -> float:
        return self.breakdown(self.gains(x)).J

    def batch(self, xs: Sequence) -> list[float]:
        """J at several points x (ln factors), evaluated as one batch."""
        return [b.J for b in self.breakdowns([self.gains(x) for x in xs])]


def _parts(trace) -> tuple[float, float, float]:
    """Σ_j ITAE_j [rad·s²], Σ_j overshoot_j [%] and Σ_j chattering_j [N·m] of one run."""
    from gtctlc.analysis.metrics import trace_metrics

    m = trace_metrics(trace)
    return (sum(r["itae"] for r in m), sum(_zero_nan(r["overshoot_pct"]) for r in m),
            sum(_zero_nan(r["chattering"]) for r in m))


def _zero_nan(v: float) -> float:
    return 0.0 if not math.isfinite(v) else float(v)
