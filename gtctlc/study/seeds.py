"""``seeds = N``: N noise realisations, N model-error plants and N sensor-noise
realisations of a realistic loop for a suite.

Seed 0 is today's suite exactly: the noise drawn from ``default_rng(config.seed)``, the
configured model-error plant and the loop's own streams (its ``[realism] seed``). Seed
k ≥ 1 draws from its own stream, ``SeedSequence(config.seed, spawn_key=(SEEDS_STREAM,
k))``, spawned into a noise stream, a plant stream and a loop stream (so that the noise
of seed k is the same whatever N and whichever plant it meets, and a shorter run sees
its first samples, as for seed 0):

* **noise** k: the band-limited white noise of scenario 2 at the same power (the signal is
  measured once), drawn from the noise stream;
* **plant** k: the configured model error with each deviation from the nominal scaled by
  its own factor u ~ U[1 − s, 1 + s], s = ``scenarios.model_error.seed_spread`` (0.5):
  mass_scale_j = 1 + (m_j − 1)·u, inertia_scale_j = 1 + (i_j − 1)·u' (when the config
  gives inertia scales; otherwise they follow the mass), payload_mass = p·u''. The draws
  are always 2n + 1 uniforms in that order. Every plant has the same kind of error as the
  configured one (the same links heavier, the same payload), of another size; a joint the
  config leaves at 1 stays at 1;
* **loop** k (a ``[realism]`` that is not ideal, on every run of seed k): the same loop
  with the seed :func:`loop_seed` derives from the loop stream of the family rooted at the
  loop's own seed (the config's unless ``[realism] seed`` gives another), so that its
  sensor noises and jitter (:func:`gtctlc.sim.sensing.member_streams`) are seed k's own;
  the trace records that seed (its settings' ``realism.seed``), with which the run
  alone gives the same numbers.

The step scenario is deterministic (nominal plant, no noise): it runs once, as seed 0,
and every seed's disturbance and model-error runs are paired with it
(:mod:`gtctlc.study.records`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from gtctlc.checks import joint_vector
from gtctlc.config import Config
from gtctlc.errors import ConfigError
from gtctlc.sim.realism import Realism

__all__ = ["SEEDS_STREAM", "PlantScales", "loop_seed", "noise_seed", "plant_scales",
           "seeded_loop", "seeded_runs"]

#: The first entry of seed k's spawn key: a stream apart from the sweep's plants
#: (whose keys are (i,)).
SEEDS_STREAM = 23


@dataclass(frozen=True)
class PlantScales:
    """One model-error plant's perturbation.

    Attributes:
        mass_scale: Factor on each link body's mass, one per joint.
        inertia_scale: Factor on each link's inertia, one per joint, or None (= mass).
        payload_mass: Payload [kg].
    """

    mass_scale: list[float]
    inertia_scale: list[float] | None
    payload_mass: float


def _streams(seed: int, k: int) -> tuple[np.random.SeedSequence, ...]:
    """Seed k's noise, plant and loop streams (spawned in that order: a child's draws do
    not depend on how many follow it)."""
    return tuple(np.random.SeedSequence(seed, spawn_key=(SEEDS_STREAM, k)).spawn(3))


def noise_seed(seed: int, k: int) -> int | np.random.SeedSequence:
    """What seeds seed k's noise: the config's seed itself for k = 0 (today's noise), else
    seed k's noise stream (``numpy.random.default_rng`` takes either)."""
    return seed if k == 0 else _streams(seed, k)[0]


def loop_seed(seed: int, k: int) -> int:
    """The ``Realism.seed`` of seed k's loop: the loop's own ``seed`` for k = 0 (today's
    streams), else the first 64-bit word of the loop stream of seed k's family rooted at
    it, ``SeedSequence(seed, spawn_key=(SEEDS_STREAM, k, 2)).generate_state(1, uint64)``,
    shifted right by one (a 63-bit int, as a config's ``[realism] seed`` may be)."""
    if k == 0:
        return seed
    return int(_streams(seed, k)[2].generate_state(1, np.uint64)[0]) >> 1


def seeded_loop(realism: Realism, k: int) -> Realism:
    """Seed k's digital loop: ``realism`` itself for k = 0 or an ideal loop (which draws
    nothing), else the same loop seeded with :func:`loop_seed`."""
    if k == 0 or realism.is_ideal:
        return realism
    return dataclasses.replace(realism, seed=loop_seed(realism.seed, k))


def plant_scales(cfg: Config, n: int, k: int) -> PlantScales:
    """The model-error perturbation of seed k on an arm of n joints (module docstring).

    Raises:
        ConfigError: a scale vector of the wrong length.
    """
    me = cfg.scenarios.model_error
    mass = joint_vector(me.mass_scale, n, "scenarios.model_error.mass_scale",
                        error=ConfigError)
    inertia = (None if me.inertia_scale is None else joint_vector(
        me.inertia_scale, n, "scenarios.model_error.inertia_scale", error=ConfigError))
    if k == 0:
        return PlantScales(mass.tolist(), None if inertia is None else inertia.tolist(),
                           float(me.payload_mass))
    s = me.seed_spread
    u = np.random.default_rng(_streams(cfg.seed, k)[1]).uniform(1 - s, 1 + s, 2 * n + 1)
    return PlantScales((1 + (mass - 1) * u[:n]).tolist(),
                       None if inertia is None else (1 + (inertia - 1) * u[n:2 * n]).tolist(),
                       float(me.payload_mass * u[2 * n]))


def seeded_runs(cfg: Config, scenarios: list[str]) -> list[tuple[str, int]]:
    """The (scenario, seed) runs each controller adds for seeds 1 … N − 1."""
    from gtctlc.config.scenario_registry import registered_scenarios

    seeded = [row.name for row in registered_scenarios(scenarios) if row.random]
    return [(s, k) for k in range(1, cfg.seeds) for s in seeded]
