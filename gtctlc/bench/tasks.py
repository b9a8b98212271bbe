"""The bench's task set: a step, a quintic move and a sum of sines, from the home pose.

Every task has the same travel a per joint (``[bench] amplitude``, default the config's
``reference.amplitude``) and starts at rest at home:

* ``step``: q_d = home + a from t = 0;
* ``quintic``: rest to rest from home to home + a over ``quintic_duration`` [s];
* ``sines``: 0.3·a·(1 − cos 2πf₁t) + 0.2·a·(1 − cos 2πf₂t) (two sines starting at rest,
  ``sine_frequencies`` f₁, f₂), whose excursion from home is at most a.

A task is the config with its reference replaced and its duration the bench's
(:func:`task_config`); it is built and checked on the arm like any config's reference
(joint limits, velocity limits, the torque to follow it): a task the arm cannot follow is
a config error naming it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

from gtctlc.config.references import ReferenceConfig, SineComponent

if TYPE_CHECKING:
    from gtctlc.config import Config

__all__ = ["SINE_SHARES", "run_duration", "task_amplitude", "task_config", "task_reference"]

#: The two sines' amplitudes as shares of the travel a: 2·(0.3 + 0.2) = 1.
SINE_SHARES = (0.3, 0.2)


def task_amplitude(cfg: Config) -> float | list[float]:
    """The tasks' travel a per joint [rad or m] (a scalar for every joint)."""
    a = cfg.bench.amplitude if cfg.bench.amplitude is not None else cfg.reference.amplitude
    return float(a) if isinstance(a, int | float) else [float(x) for x in a]


def run_duration(cfg: Config) -> float:
    """Simulated time of every bench run [s]."""
    return cfg.simulation.duration if cfg.bench.duration is None else cfg.bench.duration


def _scaled(a: float | list[float], share: float) -> float | list[float]:
    return a * share if isinstance(a, float) else [x * share for x in a]


def task_reference(cfg: Config, task: str) -> ReferenceConfig:
    """The ``[reference]`` of one task (module docstring)."""
    a = task_amplitude(cfg)
    if task == "step":
        return ReferenceConfig(kind="step", amplitude=a, t0=0.0)
    if task == "quintic":
        return ReferenceConfig(kind="quintic", amplitude=a, t0=0.0,
                               duration=cfg.bench.quintic_duration)
    f1, f2 = cfg.bench.sine_frequencies
    return ReferenceConfig(kind="sines", sines=[
        SineComponent(_scaled(a, share), f, -math.pi / 2)
        for share, f in zip(SINE_SHARES, (f1, f2), strict=True)])


def task_config(cfg: Config, task: str) -> Config:
    """The config of one task: its reference, the bench's duration (also its own
    horizon: the noise's signal is measured over the bench's runs), no figures."""
    sim = dataclasses.replace(cfg.simulation, duration=run_duration(cfg))
    return dataclasses.replace(cfg, reference=task_reference(cfg, task), simulation=sim,
                               own_duration=None)
