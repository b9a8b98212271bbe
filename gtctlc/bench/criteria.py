"""The bench's criteria: one row each, varied one at a time from the nominal plant.

A criterion is a :class:`Criterion` row: its name, title and unit, its levels (from the
``[bench]`` table and the level count) and a function from a level to the
:class:`Variation` a run applies. A new criterion is one more row of :data:`CRITERIA`;
the runner, the tables and the report take it from there.

The four criteria of the realistic digital loop (friction, measurement noise, actuator
lag, delay) change the run's :class:`~gtctlc.sim.realism.Realism`; their nominal loop and
levels are :mod:`gtctlc.bench.loop_levels`'. :data:`PENDING` lists criteria of the
protocol not yet run (none today); the bench lists those as not run, never as passed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from gtctlc.config.bench import BenchConfig

__all__ = ["CRITERIA", "CRITERION_NAMES", "PENDING", "Criterion", "Variation", "criterion"]


@dataclass(frozen=True)
class Variation:
    """What one level changes from the nominal run (the nominal run: every default).

    Attributes:
        mass_scale: Factor on every link's mass and rotational inertia (plant only).
        payload_mass: A point mass at the payload frame [kg] (plant; model too if known).
        noise_share: Torque noise as the disturbance scenario's power share.
        push_share: Push amplitude as a share of each joint's effort limit.
        friction_scale: Factor on the reference friction (None: the nominal loop's).
        position_noise: σ_q of the measured positions [rad], the velocity estimated.
        lag: First-order torque lag T_a [s] (0: none).
        delay_samples: Computation delay d_a [samples].
    """

    mass_scale: float = 1.0
    payload_mass: float = 0.0
    noise_share: float = 0.0
    push_share: float = 0.0
    friction_scale: float | None = None
    position_noise: float | None = None
    lag: float | None = None
    delay_samples: int | None = None

    @property
    def loop(self) -> bool:
        """Whether the level changes the digital loop."""
        return not (self.friction_scale is None and self.position_noise is None
                    and self.lag is None and self.delay_samples is None)


@dataclass(frozen=True)
class Criterion:
    """One criterion of the bench.

    Attributes:
        name: Its key (``bench.criteria``, bench.csv, score.csv).
        title: What it varies, for the report.
        unit: The unit of its levels.
        levels: ``levels(bench, n)``: the n level values, increasing.
        variation: ``variation(level, bench)``: what a run at that level changes.
    """

    name: str
    title: str
    unit: str
    levels: Callable[[BenchConfig, int], np.ndarray]
    variation: Callable[[float, BenchConfig], Variation]


def _mass_levels(b: BenchConfig, n: int) -> np.ndarray:
    """Geometric from min to max: ×0.5…2 in an odd count has the nominal ×1 in the middle."""
    return np.geomspace(b.mass_scale_min, b.mass_scale_max, n)


def _linear(key: str) -> Callable[[BenchConfig, int], np.ndarray]:
    def levels(b: BenchConfig, n: int) -> np.ndarray:
        return np.linspace(0.0, float(getattr(b, key)), n)

    return levels


def _delay_levels(b: BenchConfig, n: int) -> np.ndarray:
    """0…delay_max in n levels, rounded to whole samples (repeated where n > max + 1)."""
    return np.round(np.linspace(0.0, float(b.delay_max), n))


#: The criteria the engine can run today, in report order.
CRITERIA: tuple[Criterion, ...] = (
    Criterion("mass", "Link masses and inertias (plant only)", "×",
              _mass_levels, lambda x, b: Variation(mass_scale=float(x))),
    Criterion("payload", "Payload at the tool (a point mass)", "kg",
              _linear("payload_max"), lambda x, b: Variation(payload_mass=float(x))),
    Criterion("noise", "Torque noise (band-limited, share of the signal's power)", "share",
              _linear("noise_max"), lambda x, b: Variation(noise_share=float(x))),
    Criterion("pushes", "Torque pushes (seeded pulses, share of the effort limit)",
              "× τ_max", _linear("push_max"), lambda x, b: Variation(push_share=float(x))),
    Criterion("friction", "Joint friction (× the reference friction, in the plant)", "×",
              _linear("friction_max"), lambda x, b: Variation(friction_scale=float(x))),
    Criterion("measurement_noise", "Position measurement noise σ (velocity estimated)",
              "rad", _linear("position_noise_max"),
              lambda x, b: Variation(position_noise=float(x))),
    Criterion("actuator_lag", "First-order actuator (torque) lag", "s", _linear("lag_max"),
              lambda x, b: Variation(lag=float(x))),
    Criterion("delay", "Computation delay of the torque", "samples", _delay_levels,
              lambda x, b: Variation(delay_samples=int(round(x)))),
)

#: Names of :data:`CRITERIA`.
CRITERION_NAMES: tuple[str, ...] = tuple(c.name for c in CRITERIA)

#: The protocol's criteria not yet run, by name: what each will vary (none today).
PENDING: dict[str, str] = {}


def criterion(name: str) -> Criterion:
    """The criterion row called ``name`` (ConfigError with a did-you-mean otherwise)."""
    from gtctlc.names import resolve_name

    return CRITERIA[CRITERION_NAMES.index(resolve_name(name, CRITERION_NAMES, "criterion"))]
