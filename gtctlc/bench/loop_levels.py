"""The bench's four digital-loop criteria: each level's :class:`~gtctlc.sim.realism.Realism`.

Friction, measurement noise, actuator lag and delay vary one part of the realistic loop
(:mod:`gtctlc.sim.realism`, issue 28) from the **nominal loop**: the config's own
``[realism]`` (the ideal loop in the shipped benches, as every other criterion runs).
A level's loop is the nominal one with only the varied part changed, so that the
criterion measures that part alone; level 0 leaves the nominal loop as it is (the same
object: the level-0 run is the nominal run, bit for bit), except where stated below or
where the nominal loop has the varied part itself (a preset's one-sample delay): the
levels replace it, so level 0 is the loop without it. The ideal nominal is chosen so
that each criterion's score measures its one effect, not a preset's others with it:

* ``friction`` (×0…``friction_max``): the reference friction ×x (its ``scale``); the
  reference is the nominal loop's friction, else the friction of the realism preset
  ``[bench] friction_preset`` (the PUMA's: Corke's, ``puma-1khz``), else the URDF's
  ``<dynamics>``. ×0 is the loop without friction (the nominal one when it has none).
* ``measurement_noise`` (σ_q 0…``position_noise_max`` [rad]): Gaussian noise on the
  measured positions, and the velocity **estimated** from them (backward difference,
  low-pass at ``velocity_cutoff``): a true velocity would carry none of the positions'
  noise. Its nominal (level 0) is therefore the nominal loop with the velocity estimated
  and no noise: the criterion separates the noise from the estimation, whose own cost is
  its level 0. The noise is the loop's seeded stream (one realisation, scaled).
* ``actuator_lag`` (T_a 0…``lag_max`` [s]): a first-order torque lag; each level's RK4
  step is at most its T_a / 2 (:func:`lag_plant_dt`), the config's own where that is
  already so, so that the levels run in one batch per step (:func:`step_groups`): at
  1 kHz and 0…10 ms only the 1 ms level takes 0.5 ms, and level 0 is the nominal run.
* ``delay`` (0…``delay_max`` samples, rounded to whole samples): the computation delay
  d_a (:class:`~gtctlc.sim.realism.Actuation`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

from gtctlc.errors import ConfigError
from gtctlc.sim.realism import Actuation, Friction, Realism, Sensing

if TYPE_CHECKING:
    from gtctlc.bench.criteria import Variation
    from gtctlc.config import Config
    from gtctlc.config.bench import BenchConfig

__all__ = ["LOOP_CRITERIA", "lag_plant_dt", "level_realism", "reference_friction",
           "step_groups"]

#: The criteria whose levels change the loop (the others change the plant or the
#: disturbance).
LOOP_CRITERIA = ("friction", "measurement_noise", "actuator_lag", "delay")


def reference_friction(nominal: Realism, bench: BenchConfig) -> Friction:
    """The friction that the friction criterion's ×x scales (see the module docstring).

    Raises:
        ConfigError: a ``friction_preset`` without a ``[friction]`` table.
    """
    if nominal.friction is not None:
        return nominal.friction
    if bench.friction_preset is None:
        return Friction(urdf=True)
    from gtctlc.config.realism import preset_table

    table = preset_table(bench.friction_preset).get("friction")
    if not isinstance(table, dict):
        raise ConfigError(f"bench.friction_preset = {bench.friction_preset!r}: that realism "
                          "preset gives no [friction] table")
    return Friction(**table)


def _sensing(nominal: Realism, sigma: float, bench: BenchConfig) -> Sensing:
    s = nominal.sensing or Sensing()
    if s.velocity == "estimated":
        return dataclasses.replace(s, position_noise=sigma)
    return dataclasses.replace(s, position_noise=sigma, velocity="estimated",
                               velocity_noise=0.0, velocity_cutoff=bench.velocity_cutoff)


def level_realism(nominal: Realism, var: Variation, bench: BenchConfig) -> Realism:
    """The loop of one level: the nominal loop with the level's part changed."""
    a = nominal.actuation or Actuation()
    if var.friction_scale is not None:
        if var.friction_scale == 0:
            return nominal if nominal.friction is None else \
                dataclasses.replace(nominal, friction=None, name=f"{nominal.name}+friction×0")
        ref = reference_friction(nominal, bench)
        return dataclasses.replace(
            nominal, friction=dataclasses.replace(ref, scale=ref.scale * var.friction_scale),
            name=f"{nominal.name}+friction×{var.friction_scale:.4g}")
    if var.position_noise is not None:
        return dataclasses.replace(nominal, sensing=_sensing(nominal, var.position_noise, bench),
                                   name=f"{nominal.name}+noise{var.position_noise:.3g}rad")
    if var.lag is not None:
        if var.lag == 0 and a.lag is None:
            return nominal
        return dataclasses.replace(
            nominal, actuation=dataclasses.replace(a, lag=var.lag or None),
            name=f"{nominal.name}+lag{var.lag * 1e3:.3g}ms")
    if var.delay_samples is not None:
        if var.delay_samples == a.delay_samples:
            return nominal
        return dataclasses.replace(
            nominal, actuation=dataclasses.replace(a, delay_samples=var.delay_samples),
            name=f"{nominal.name}+delay{var.delay_samples}")
    return nominal


def lag_plant_dt(config: Config, lags) -> Config:
    """The config with its RK4 step at most half the smallest positive lag [s] (dividing
    control_dt), as :meth:`Realism.check` asks; the config itself when it already is."""
    positive = [float(x) for x in lags if x > 0]
    s = config.simulation
    if not positive:
        return config
    h = s.control_dt / s.substeps
    need = min(positive) / 2
    if h <= need * (1 + 1e-9):
        return config
    substeps = math.ceil(s.control_dt / need * (1 - 1e-9))
    sim = dataclasses.replace(s, plant_dt=s.control_dt / substeps)
    return dataclasses.replace(config, simulation=sim)


def step_groups(config: Config, criterion: str, values) -> list[tuple[Config, list[int]]]:
    """The levels of a criterion by the config they run at: (config, level indices) in
    order of the first level of each. One group (the config itself) but for
    ``actuator_lag``, whose level x runs at :func:`lag_plant_dt` ``(config, [x])``.
    """
    if criterion != "actuator_lag":
        return [(config, list(range(len(values))))]
    groups: dict[int, tuple[Config, list[int]]] = {}
    for i, x in enumerate(values):
        own = lag_plant_dt(config, [x])
        groups.setdefault(own.simulation.substeps, (own, []))[1].append(i)
    return list(groups.values())
