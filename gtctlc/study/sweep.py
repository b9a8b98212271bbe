"""Monte Carlo robustness: every controller on N randomly perturbed plants.

A sweep draws N plants from a seeded distribution of model errors
(:mod:`gtctlc.study.plants`), runs every controller of a config on each (the config's
reference, from its home pose), and tabulates the metrics of :mod:`gtctlc.output.metrics` per
plant × controller × joint (:class:`~gtctlc.study.sweep_result.SweepResult`). Only the
plant changes: CTC and SMC keep the NOMINAL model (``Experiment.controller`` hands it to
them), so their errors grow with the perturbation while a model-free law's may not.
Explicit plants (``run_sweep(cfg, plants=[PlantSpec(...)])``) skip the distribution.

Each run (plant × controller) is one task of an
:class:`~gtctlc.study.executors.Executor`: the payload is the config and a
:class:`~gtctlc.study.plants.PlantSpec`; every worker process builds the Experiment once
(:mod:`gtctlc.study.cache`). A run that diverges gives rows with status ``"diverged"``
and NaN metrics; a task that raises gives rows with status ``"error"`` and the message;
neither stops the sweep. Ctrl-C keeps the finished runs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gtctlc.errors import ArgumentError, ConfigError, did_you_mean
from gtctlc.study.cache import build_and_cache, experiment_for
from gtctlc.study.plants import PlantSpec, SweepSpec, draw_plants
from gtctlc.study.sweep_result import STATUSES, SUMMARY_METRICS, SweepResult

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.study.executors import Completed, Executor
    from gtctlc.study.experiment import Experiment

__all__ = ["STATUSES", "SUMMARY_METRICS", "SweepTask", "plant_noise", "run_sweep", "run_task",
           "signal_noise_power"]


@dataclass(frozen=True)
class SweepTask:
    """The picklable payload of one run: config, plant, controller, noise power.

    Attributes:
        config: The (frozen) config; the worker builds its Experiment once.
        plant: The perturbation.
        plant_index: Row key of the plant in the table.
        controller: Controller name in the config.
        noise_power: Simulink noise power per joint [N²·m²·s], or None (no noise).
    """

    config: Config
    plant: PlantSpec
    plant_index: int
    controller: str
    noise_power: tuple[float, ...] | None = None


def plant_noise(exp: Experiment, plant: PlantSpec, power) -> Any:
    """This plant's torque noise on the control grid (N+1, n) [N·m], or None."""
    if plant.disturbance_seed is None or power is None:
        return None
    return exp.noise(power, plant.disturbance_seed)


def signal_noise_power(exp: Experiment) -> tuple[float, ...]:
    """Noise power per joint [N²·m²·s] as scenario 2 sets it, from the nominal run.

    power = power_fraction · P_signal · T_s with P_signal the mean-square torque of the
    signal controller's undisturbed step run on the nominal robot.

    Raises:
        ConfigError: the signal controller is missing or diverged.
    """
    from gtctlc.sim.disturbance import noise_power
    from gtctlc.study.experiment import signal_power_of

    d = exp.config.scenarios.disturbance
    power = noise_power(signal_power_of(exp), d.power_fraction, d.sample_time)
    return tuple(float(x) for x in power)


def run_task(task: SweepTask) -> list[dict]:
    """Run one controller on one plant; one row per joint (status ok or diverged).

    This is the function the executor ships to the workers.
    """
    from gtctlc.output.metrics import METRIC_KEYS, trace_metrics
    from gtctlc.study.experiment import run_one

    exp = experiment_for(task.config)
    plant = task.plant.build(exp)
    noise = plant_noise(exp, task.plant, task.noise_power)
    trace, failure = run_one(exp, "sweep", task.controller, plant, noise)
    joints = exp.robot.joint_names
    if failure is None:
        metrics = [{k: m[k] for k in METRIC_KEYS} for m in trace_metrics(trace)]
        return _rows(task, joints, "ok", "", metrics)
    return _rows(task, joints, "diverged", failure.message, _nan_metrics(len(joints)))


def _nan_metrics(n: int) -> list[dict]:
    from gtctlc.output.metrics import METRIC_KEYS

    return [dict.fromkeys(METRIC_KEYS, math.nan) for _ in range(n)]


def _rows(task: SweepTask, joints: list[str], status: str, message: str,
          metrics: list[dict]) -> list[dict]:
    """One table row per joint: the run, the plant's perturbation, the metrics."""
    try:
        pj = task.plant.per_joint(len(joints))
    except ConfigError:  # a plant of the wrong length: the error rows still get written
        pj = {k: [math.nan] * len(joints)
              for k in ("mass_scale", "inertia_scale", "extra_viscous_friction")}
    return [{
        "plant": task.plant_index,
        "label": task.plant.label or f"plant{task.plant_index}",
        "controller": task.controller,
        "joint": joint,
        "status": status,
        "message": message,
        "mass_scale": pj["mass_scale"][j],
        "inertia_scale": pj["inertia_scale"][j],
        "payload_mass": task.plant.payload_mass,
        "extra_viscous_friction": pj["extra_viscous_friction"][j],
        "disturbance_seed": task.plant.disturbance_seed,
        **metrics[j],
    } for j, joint in enumerate(joints)]


def run_sweep(config: Config | str, spec: SweepSpec | None = None, *,
              plants: Sequence[PlantSpec] | None = None,
              controllers: Sequence[str] | None = None,
              executor: Executor | None = None, quiet: bool = True) -> SweepResult:
    """Run every controller on every plant.

    Args:
        config: A Config, or a path / shipped config name.
        spec: The plant distribution (default :class:`SweepSpec()`); ignored when
            ``plants`` is given.
        plants: Explicit plants instead of a random draw.
        controllers: Controller names (default: all in the config, in order).
        executor: Where the runs go (default:
            :class:`~gtctlc.study.executors.SerialExecutor`). The caller keeps ownership
            (it is not closed here).
        quiet: No progress output (tqdm on a terminal, plain lines otherwise).

    Returns:
        The SweepResult; rows in plant × controller × joint order whatever the backend.

    Raises:
        ConfigError: bad config, spec, or an unknown controller name.
        ArgumentError: an empty plant list, or plants that are not PlantSpecs.
    """
    from gtctlc.config import load_config
    from gtctlc.study.executors import SerialExecutor, TaskError
    from gtctlc.study.progress import Progress

    if isinstance(config, str | Path):
        config = load_config(config)
    exp = build_and_cache(config)
    names = _controllers(exp, controllers)
    if plants is None:
        spec = spec or SweepSpec()
        if spec.seed is None:  # the config's: recorded as the seed actually used
            spec = dataclasses.replace(spec, seed=config.seed)
        plants = draw_plants(config, spec, exp.robot.nv)
    else:
        spec, plants = None, _explicit(plants)
    power = (signal_noise_power(exp) if any(p.disturbance_seed is not None for p in plants)
             else None)
    tasks = [SweepTask(config, p, i, name, power)
             for i, p in enumerate(plants) for name in names]
    executor = executor or SerialExecutor()
    progress = Progress(len(tasks), quiet=quiet, desc="sweep")

    def on_result(i: int, r) -> None:
        progress.step(not isinstance(r, TaskError) and all(row["status"] == "ok" for row in r))

    try:
        done = executor.run(run_task, tasks, on_result=on_result)
    finally:
        progress.close()
    return _collect(config, spec, plants, names, tasks, done, exp, executor, power)


def _controllers(exp: Experiment, controllers: Sequence[str] | None) -> list[str]:
    names = list(controllers) if controllers is not None else exp.controller_names
    if not names:
        raise ConfigError("sweep: no controller to run")
    for name in names:
        if name not in exp.controller_names:
            raise ConfigError(f"unknown controller {name!r}"
                              f"{did_you_mean(name, exp.controller_names)}")
    if len(set(names)) != len(names):
        raise ConfigError(f"sweep controllers {names}: each name may appear only once")
    return names


def _explicit(plants: Sequence[PlantSpec]) -> list[PlantSpec]:
    plants = list(plants)
    if not plants:
        raise ArgumentError("sweep: the plant list is empty; expected at least one plant")
    for i, p in enumerate(plants):
        if not isinstance(p, PlantSpec):
            raise ArgumentError(f"plants[{i}] = {p!r}: expected a PlantSpec")
    return plants


def _collect(config, spec, plants, names, tasks, done: Completed, exp, executor,
             power) -> SweepResult:
    from gtctlc.study.executors import TaskError

    rows: list[dict] = []
    joints = exp.robot.joint_names
    for i, r in done.ordered():
        if isinstance(r, TaskError):
            rows += _rows(tasks[i], joints, "error", str(r), _nan_metrics(len(joints)))
        else:
            rows += r
    return SweepResult(config=config, plants=list(plants), controllers=names, rows=rows,
                       spec=spec, backend=f"{executor.name}×{executor.workers}",
                       total_runs=len(tasks), finished_runs=len(done.results),
                       interrupted=done.interrupted, seconds=done.seconds,
                       noise_power=power)
