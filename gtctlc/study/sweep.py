"""Monte Carlo robustness: every controller on N randomly perturbed plants.

A sweep draws N plants from a seeded distribution of model errors
(:mod:`gtctlc.study.plants`), runs every controller of a config on each (the config's
reference, from its home pose), and tabulates the metrics of :mod:`gtctlc.analysis.metrics` per
plant × controller × joint (:class:`~gtctlc.study.sweep_result.SweepResult`). Only the
plant changes: CTC and SMC keep the NOMINAL model (``Experiment.controller`` hands it to
them), so their errors grow with the perturbation while a model-free law's may not.
Explicit plants (``run_sweep(cfg, plants=[PlantSpec(...)])``) skip the distribution.

The plants are cut into blocks (:mod:`gtctlc.study.batching`: equal blocks, a multiple
of the worker count, each block's batch of plants × controllers within the engine's batch
limit), and each block is one task of
an :class:`~gtctlc.study.executors.Executor`: the payload is the config and the block's
:class:`~gtctlc.study.plants.PlantSpec` s; the worker builds the Experiment once
(:mod:`gtctlc.study.cache`) and the block's plants once, and runs every controller on all
of them as one batch of the engine (families mixed: each controller's law on its own
members, the plant stepped once per RK4 stage for all). A member of a batch equals its
run alone, so the table does not depend on the blocks, the backend or the worker count. A run that
diverges gives rows with status ``"diverged"`` and NaN metrics; a plant that cannot be
built (or a block whose task raises) gives rows with status ``"error"`` and the message;
neither stops the sweep. Ctrl-C keeps the finished blocks (none, if it comes before the
first: the folder then holds the plants drawn and says the sweep was interrupted).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gtctlc.checks import integer
from gtctlc.errors import ArgumentError, ConfigError
from gtctlc.names import resolve_name
from gtctlc.study.cache import build_and_cache, experiment_for
from gtctlc.study.plants import PlantSpec, SweepSpec, draw_plants
from gtctlc.study.sweep_result import STATUSES, SUMMARY_METRICS, SweepResult

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.study.executors import Completed, Executor
    from gtctlc.study.experiment import Experiment

__all__ = ["ROW_BYTES", "STATUSES", "SUMMARY_METRICS", "SweepBlock", "check_table_memory",
           "plant_blocks", "plant_noise", "run_block", "run_sweep", "signal_noise_power"]


#: Memory of one row of a sweep's table, a dict of about 25 numbers and labels [bytes]
#: (an estimate with headroom: ``sys.getsizeof`` gives about 1.5 kB).
ROW_BYTES = 2048


@dataclass(frozen=True)
class SweepBlock:
    """The picklable payload of one task: a block of plants, every controller on each.

    Attributes:
        config: The (frozen) config; the worker builds its Experiment once.
        plants: (row key, perturbation) of each plant of the block.
        controllers: Controller names in the config.
        noise_power: Simulink noise power per joint [N²·m²·s], or None (no noise).
    """

    config: Config
    plants: tuple[tuple[int, PlantSpec], ...]
    controllers: tuple[str, ...]
    noise_power: tuple[float, ...] | None = None

    @property
    def runs(self) -> int:
        """Plant × controller runs in the block."""
        return len(self.plants) * len(self.controllers)


def plant_noise(exp: Experiment, plant: PlantSpec, power) -> Any:
    """This plant's torque noise on the control grid (N+1, n) [N·m], or None."""
    if plant.disturbance_seed is None or power is None:
        return None
    return exp.noise(power, plant.disturbance_seed)


def signal_noise_power(exp: Experiment) -> tuple[float, ...]:
    """Noise power per joint [N²·m²·s] as scenario 2 sets it, from the nominal run.

    power = power_fraction · P_signal · T_s with P_signal the variance or mean square
    (``power_of``) of the torque of the signal controller's undisturbed step run on the
    nominal robot.

    Raises:
        ConfigError: the signal controller is missing or diverged.
    """
    from gtctlc.sim.disturbance import noise_power
    from gtctlc.study.noise import signal_power_of

    d = exp.config.scenarios.disturbance
    power = noise_power(signal_power_of(exp), d.power_fraction, d.sample_time)
    return tuple(float(x) for x in power)


def run_block(block: SweepBlock) -> list[list[dict]]:
    """Every controller on every plant of a block, as one batch of the engine.

    The batch holds each controller's members next to each other (controller × plant:
    one law per controller, the block's plants stacked once per controller). This is the
    function the executor ships to the workers.

    Returns:
        The rows (one per joint, status ok, diverged or error) of each run, in plant ×
        controller order.
    """
    from gtctlc.study.experiment import run_batch

    exp = experiment_for(block.config)
    joints = exp.robot.joint_names
    built, broken = [], {}
    for key, spec in block.plants:
        try:
            built.append((key, spec, spec.build(exp)))
        except Exception as exc:  # noqa: BLE001 - a plant that cannot be built is data
            broken[key] = f"{type(exc).__name__}: {exc}"
    rows: dict[tuple[int, str], list[dict]] = {}
    if built:
        names = block.controllers
        ctrls = [exp.controller(name) for name in names]  # one object per law
        noises = [plant_noise(exp, spec, block.noise_power) for _, spec, _ in built]
        outcomes = run_batch(exp, [c for c in ctrls for _ in built],
                             ["sweep"] * (len(names) * len(built)),
                             [robot for _ in names for _, _, robot in built],
                             noises * len(names))
        for name in names:  # the members in batch order, each trace made as it is read
            for key, spec, _ in built:
                rows[key, name] = _run_rows(key, spec, name, joints, next(outcomes))
    for key, spec in block.plants:
        for name in block.controllers:
            if key in broken:
                rows[key, name] = _rows(key, spec, name, joints, "error", broken[key],
                                        _nan_metrics(len(joints)))
    return [rows[key, name] for key, _ in block.plants for name in block.controllers]


def _run_rows(key: int, spec: PlantSpec, name: str, joints: list[str], outcome) -> list[dict]:
    """The rows of one finished run: its metrics, or NaN and the divergence."""
    from gtctlc.analysis.metrics import METRIC_KEYS, trace_metrics

    trace, failure = outcome
    if failure is None:
        metrics = [{k: m[k] for k in METRIC_KEYS} for m in trace_metrics(trace)]
        return _rows(key, spec, name, joints, "ok", "", metrics)
    return _rows(key, spec, name, joints, "diverged", failure.message,
                 _nan_metrics(len(joints)))


def _nan_metrics(n: int) -> list[dict]:
    from gtctlc.analysis.metrics import METRIC_KEYS

    return [dict.fromkeys(METRIC_KEYS, math.nan) for _ in range(n)]


def _rows(key: int, plant: PlantSpec, controller: str, joints: list[str], status: str,
          message: str, metrics: list[dict]) -> list[dict]:
    """One table row per joint: the run, the plant's perturbation, the metrics."""
    try:
        pj = plant.per_joint(len(joints))
    except ConfigError:  # a plant of the wrong length: the error rows still get written
        pj = {k: [math.nan] * len(joints)
              for k in ("mass_scale", "inertia_scale", "extra_viscous_friction")}
    return [{
        "plant": key,
        "label": plant.label or f"plant{key}",
        "controller": controller,
        "joint": joint,
        "status": status,
        "message": message,
        "mass_scale": pj["mass_scale"][j],
        "inertia_scale": pj["inertia_scale"][j],
        "payload_mass": plant.payload_mass,
        "extra_viscous_friction": pj["extra_viscous_friction"][j],
        "disturbance_seed": plant.disturbance_seed,
        **metrics[j],
    } for j, joint in enumerate(joints)]


def run_sweep(config: Config | str, spec: SweepSpec | None = None, *,
              plants: Sequence[PlantSpec] | None = None,
              controllers: Sequence[str] | None = None,
              executor: Executor | None = None, quiet: bool = True,
              batch_size: int | None = None) -> SweepResult:
    """Run every controller on every plant.

    Args:
        config: A Config, or a path / shipped config name.
        spec: The plant distribution (default :class:`SweepSpec()`); ignored when
            ``plants`` is given.
        plants: Explicit plants instead of a random draw.
        controllers: Controller names (default: all in the config, in order).
        executor: Where the runs go (default: a SerialExecutor); the caller's to close.
        quiet: No progress output (tqdm on a terminal, plain lines otherwise).
        batch_size: Plants per task at most (default: as many as keep the task's batch,
            every controller on each of its plants, within the engine's batch limit for
            the horizon, :func:`gtctlc.study.batching.batch_limit`); the plants are split
            into equal blocks, a multiple of the executor's workers. The table is the same
            for every value.

    Returns:
        The SweepResult; rows in plant × controller × joint order whatever the backend.

    Raises:
        ConfigError: bad config, spec, or an unknown controller name.
        ArgumentError: an empty plant list, plants that are not PlantSpecs, or a
            batch_size < 1.
    """
    from gtctlc.config import load_config
    from gtctlc.config.selection import selected
    from gtctlc.progress import Progress
    from gtctlc.study.executors import Completed, SerialExecutor, TaskError

    config = selected(load_config(config) if isinstance(config, str | Path) else config,
                      None, controllers)  # build and check only what runs
    exp = build_and_cache(config)
    names = _controllers(exp, controllers)
    check_table_memory(len(plants) if plants is not None else (spec or SweepSpec()).n,
                       len(names), exp.robot.nv)
    spec, plants = _plants(config, exp, spec, plants)
    executor = executor or SerialExecutor()
    try:
        power = signal_noise_power(exp) if _noisy(plants) else None
    except KeyboardInterrupt:  # before the first block: the plants drawn, no run finished
        return _collect(config, spec, plants, names, [], Completed(0, interrupted=True), exp,
                        executor, None)
    tasks = _blocks(config, exp, plants, names, power, executor.workers, batch_size)
    progress = Progress(len(plants) * len(names), quiet=quiet, desc="sweep")

    def on_result(i: int, r) -> None:
        for run in range(tasks[i].runs):
            progress.step(not isinstance(r, TaskError)
                          and all(row["status"] == "ok" for row in r[run]))

    try:
        done = executor.run(run_block, tasks, on_result=on_result)
    finally:
        progress.close()
    return _collect(config, spec, plants, names, tasks, done, exp, executor, power)


def _noisy(plants: Sequence[PlantSpec]) -> bool:
    """Whether some plant has a disturbance (the noise's power must then be measured)."""
    return any(p.disturbance_seed is not None for p in plants)


def _plants(config: Config, exp: Experiment, spec: SweepSpec | None,
            plants: Sequence[PlantSpec] | None) -> tuple[SweepSpec | None, list[PlantSpec]]:
    """The spec (with the seed it uses) and its draws, or the explicit plants (no spec)."""
    if plants is not None:
        return None, _explicit(plants)
    spec = spec or SweepSpec()
    if spec.seed is None:  # the config's: recorded as the seed actually used
        spec = dataclasses.replace(spec, seed=config.seed)
    return spec, draw_plants(config, spec, exp.robot.nv)


def _blocks(config: Config, exp: Experiment, plants: list[PlantSpec], names: list[str],
            power, workers: int, batch_size: int | None) -> list[SweepBlock]:
    """The tasks: :func:`plant_blocks` of the plants, every controller on each."""
    return [SweepBlock(config, tuple((i, plants[i]) for i in block), tuple(names), power)
            for block in plant_blocks(exp, len(plants), len(names), workers, batch_size)]


def plant_blocks(exp: Experiment, plants: int, controllers: int, workers: int,
                 batch_size: int | None = None) -> list[range]:
    """How a sweep cuts its plants into tasks: equal blocks, a multiple of the workers,
    each block's batch (every controller on each of its plants) within the engine's
    batch limit for the horizon (or ``batch_size`` plants per block).

    Raises:
        ArgumentError: a batch_size < 1.
    """
    from gtctlc.study.batching import batch_limit, blocks

    limit = max(1, batch_limit(exp.settings, exp.robot.nv) // controllers) \
        if batch_size is None else int(
            integer(batch_size, "sweep batch_size", minimum=1))  # type: ignore[arg-type]
    return blocks(plants, workers, limit)


def check_table_memory(plants: int, controllers: int, joints: int) -> None:
    """Refuse a sweep whose table (one row of about :data:`ROW_BYTES` per plant ×
    controller × joint, held in memory) would need more than
    :data:`~gtctlc.sim.settings.MEMORY_BOUND`.

    Raises:
        ConfigError: naming the rows, their size and the bound.
    """
    from gtctlc.sim.settings import MEMORY_BOUND, format_bytes

    rows = plants * controllers * joints
    if rows * ROW_BYTES > MEMORY_BOUND:
        raise ConfigError(
            f"sweep: {plants} plants × {controllers} controllers × {joints} joints is "
            f"{rows:.4g} table rows, about {format_bytes(rows * ROW_BYTES)} at {ROW_BYTES} B "
            f"per row, over the bound of {format_bytes(MEMORY_BOUND)} "
            "(gtctlc.sim.settings.MEMORY_BOUND); use fewer plants")


def _controllers(exp: Experiment, controllers: Sequence[str] | None) -> list[str]:
    names = list(controllers) if controllers is not None else exp.controller_names
    if not names:
        raise ConfigError("sweep: no controller to run")
    return [resolve_name(n, exp.controller_names, "controller") for n in names]


def _explicit(plants: Sequence[PlantSpec]) -> list[PlantSpec]:
    plants = list(plants)
    if not plants:
        raise ArgumentError("sweep: the plant list is empty; expected at least one plant")
    for i, p in enumerate(plants):
        if not isinstance(p, PlantSpec):
            raise ArgumentError(f"plants[{i}] = {p!r}: expected a PlantSpec")
    return plants


def _collect(config, spec, plants, names, tasks: list[SweepBlock], done: Completed, exp,
             executor, power) -> SweepResult:
    from gtctlc.study.executors import TaskError

    rows: list[dict] = []
    joints = exp.robot.joint_names
    for i, r in done.ordered():
        if isinstance(r, TaskError):  # the whole block: every run of it is an error
            for key, plant in tasks[i].plants:
                for name in tasks[i].controllers:
                    rows += _rows(key, plant, name, joints, "error", str(r),
                                  _nan_metrics(len(joints)))
        else:
            rows += [row for run in r for row in run]
    return SweepResult(config=config, plants=list(plants), controllers=names, rows=rows,
                       spec=spec, backend=f"{executor.name}×{executor.workers}",
                       total_runs=len(plants) * len(names),
                       finished_runs=sum(tasks[i].runs for i in done.results),
                       interrupted=done.interrupted, seconds=done.seconds,
                       noise_power=power)
