"""One block of bench runs: a criterion's levels on one task, every controller, one batch.

A :class:`BenchBlock` is the picklable payload of one executor task, as a sweep's
block is (:mod:`gtctlc.study.sweep`): the task's config (its gains explicit), the
criterion, the block's levels and the controllers. The worker builds the task's
Experiment once (:mod:`gtctlc.study.cache`), each level's plant and disturbance once,
and runs every controller on every level as one batch of the engine (each controller's
members next to each other); each run is judged at once (:mod:`gtctlc.bench.spec`) and
only its verdict travels back. A member of a batch equals its run alone, so the rows do
not depend on the blocks, the backend or the worker count.

What a level changes (:class:`gtctlc.bench.criteria.Variation`):

* ``mass_scale``: every link's mass and rotational inertia (the plant; the
  model-based laws keep the nominal model);
* ``payload_mass``: a point mass at the payload frame (:mod:`gtctlc.robot.payload`), in
  the plant, and in the model-based laws' model when ``[bench] payload_known``;
* ``noise_share``: the paper's band-limited torque noise, variance = share × P_signal
  (:mod:`gtctlc.sim.disturbance`), the config's seed: the same realisation scaled;
* ``push_share``: ``push_count`` pushes per joint of amplitude share × the joint's effort
  limit and width ``push_width`` (:mod:`gtctlc.sim.pulses`), drawn from the config's
  seed in the first half of the post-transient window (the spec's window; the second
  half leaves time to recover before e_ss is measured): the same pushes, scaled;
* ``friction_scale``, ``position_noise``, ``lag``, ``delay_samples``: the member's
  digital loop (:func:`gtctlc.bench.loop_levels.level_realism`: the config's
  ``[realism]`` with that part changed), one Realism per member of the batch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.checks import joint_vector
from gtctlc.errors import ConfigError

if TYPE_CHECKING:
    from gtctlc.bench.criteria import Variation
    from gtctlc.config import Config
    from gtctlc.controllers.base import Controller
    from gtctlc.robot import Robot
    from gtctlc.study.experiment import Experiment

__all__ = ["PUSH_SEED_KEY", "BenchBlock", "level_disturbance", "level_plant",
           "post_transient_start", "run_bench_block", "travel"]

#: Mixed into the config's seed for the pushes' draws (the noise uses the seed itself).
PUSH_SEED_KEY = 29


@dataclass(frozen=True)
class BenchBlock:
    """One task of the bench's executor.

    Attributes:
        config: The task's config (gains explicit, the bench's duration).
        task: The task's name.
        criterion: The criterion's name.
        levels: (level index, level value) of each level of the block.
        controllers: Controller names.
        signal_power: P_signal per joint [N²·m²] that the noise's share multiplies, or
            None (no noise criterion).
    """

    config: Config
    task: str
    criterion: str
    levels: tuple[tuple[int, float], ...]
    controllers: tuple[str, ...]
    signal_power: tuple[float, ...] | None = None

    @property
    def runs(self) -> int:
        """Level × controller runs in the block."""
        return len(self.levels) * len(self.controllers)

    @property
    def plant_steps(self) -> int:
        """RK4 steps of its runs, runs × (N + 1) × substeps: the measure of its cost that
        orders the blocks (:func:`gtctlc.bench.run.run_bench`)."""
        sim = self.config.simulation
        return self.runs * (sim.n_steps + 1) * sim.substeps


def post_transient_start(config: Config) -> float:
    """Where the spec's post-transient window starts [s]: ``[bench] transient``, or half
    the run."""
    from gtctlc.bench.tasks import run_duration

    t = config.bench.transient
    return run_duration(config) / 2 if t is None else float(t)


def travel(config: Config, n: int) -> np.ndarray:
    """The tasks' travel a per joint (n,) [rad or m]."""
    from gtctlc.bench.tasks import task_amplitude

    return joint_vector(task_amplitude(config), n, "bench amplitude [rad or m]",
                        error=ConfigError)


def _payload(exp: Experiment, mass: float):
    from gtctlc.robot.payload import PayloadVariation

    b, me = exp.config.bench, exp.config.scenarios.model_error
    if b.payload_frame:
        return PayloadVariation(mass, b.payload_frame, known=b.payload_known)
    ox, oy, oz = (float(v) for v in me.payload_offset)
    return PayloadVariation(mass, me.payload_frame or None, (ox, oy, oz) if me.payload_frame
                            else (0.0, 0.0, 0.0), known=b.payload_known)


def level_plant(exp: Experiment, var: Variation) -> tuple[Robot, Robot]:
    """(plant, the model-based laws' model) of one level."""
    plant = model = exp.robot
    if var.mass_scale != 1.0:
        plant = exp.robot.perturbed(mass_scale=var.mass_scale,
                                    name=f"{exp.robot.name}-mass{var.mass_scale:.4g}")
    if var.payload_mass > 0:
        p = _payload(exp, var.payload_mass)
        plant, model = p.plant(plant), p.model(model)
    return plant, model


def level_disturbance(exp: Experiment, var: Variation,
                      signal_power: tuple[float, ...] | None) -> np.ndarray | None:
    """The torque disturbance (N+1, n) [N·m] of one level, or None."""
    from gtctlc.sim.disturbance import noise_power
    from gtctlc.sim.pulses import draw_pulses, pulse_profile

    cfg, s = exp.config, exp.settings
    out = None
    if var.noise_share > 0:
        if signal_power is None:
            raise ConfigError("bench: a noise level without the signal's power")
        d = cfg.scenarios.disturbance
        out = exp.noise(noise_power(np.asarray(signal_power), var.noise_share, d.sample_time),
                        cfg.seed)
    if var.push_share > 0:
        b = cfg.bench
        t0 = post_transient_start(cfg)
        window = (t0, t0 + (s.duration - t0) / 2)
        train = draw_pulses(exp.robot.nv, b.push_count, b.push_width, window,
                            np.random.SeedSequence([cfg.seed, PUSH_SEED_KEY]))
        pushes = pulse_profile(train, var.push_share * exp.robot.effort_limits,
                               s.n_steps + 1, s.control_dt)
        out = pushes if out is None else out + pushes
    return out


def run_bench_block(block: BenchBlock) -> list[dict]:
    """Every controller on every level of a block, as one batch; the verdict rows.

    Returns:
        One row per run (criterion, level_index, level, unit, task, controller, the
        verdict of :func:`gtctlc.bench.spec.judge_run`), in controller × level order.
    """
    from gtctlc.bench.criteria import criterion
    from gtctlc.bench.loop_levels import level_realism
    from gtctlc.bench.spec import judge_run
    from gtctlc.study.cache import experiment_for
    from gtctlc.study.experiment import run_batch

    exp = experiment_for(block.config)
    crit = criterion(block.criterion)
    variations = [crit.variation(x, block.config.bench) for _, x in block.levels]
    nominal = exp.config.realism
    built = [(*level_plant(exp, v), level_disturbance(exp, v, block.signal_power),
              level_realism(nominal, v, block.config.bench)) for v in variations]
    laws: dict[tuple[str, int], Controller] = {}
    ctrls: list[Controller] = []
    plants, dists, loops = [], [], []
    for name in block.controllers:
        for plant, model, dist, loop in built:
            key = (name, id(model))
            if key not in laws:  # one object per law and model: one group in the batch
                laws[key] = exp.controller(name, model=model)
            ctrls.append(laws[key])
            plants.append(plant)
            dists.append(dist)
            loops.append(loop)
    outcomes = run_batch(exp, ctrls, ["bench"] * len(ctrls), plants, dists, realism=loops)
    a = travel(block.config, exp.robot.nv)
    t_tr = post_transient_start(block.config)
    rows = []
    for name in block.controllers:
        for i, x in block.levels:
            trace, failure = next(outcomes)
            rows.append({"criterion": crit.name, "level_index": i, "level": float(x),
                         "unit": crit.unit, "task": block.task, "controller": name,
                         **judge_run(trace, failure, block.task, a, t_tr,
                                     block.config.bench, block.config.health)})
    return rows
