"""``run_bench``: every criterion × level × task × controller of a config, batched.

The protocol (issue 29, after RealAIGym's robustness leaderboard): each criterion of
:mod:`gtctlc.bench.criteria` is varied alone from the nominal plant, in ``[bench]
levels`` levels; every controller of the config runs on every level of every task of
the task set (:mod:`gtctlc.bench.tasks`), and each run is judged by the success spec
(:mod:`gtctlc.bench.spec`).

The controllers' gains are those of the config as it runs (every automatic gain derived
once, for the config's own reference, by :func:`~gtctlc.study.experiment.resolved_config`)
and the same on every task, level and criterion: the bench tests one design. The noise's
P_signal is measured once, on the first task's nominal run of the disturbance's signal
controller.

The runs go to an :class:`~gtctlc.study.executors.Executor` in blocks
(:class:`~gtctlc.bench.runs.BenchBlock`: one criterion's levels on one task, those at
one RK4 step (:func:`~gtctlc.bench.loop_levels.step_groups`), every controller, one batch
of the engine within its batch limit), and the rows are sorted
(criterion, level, task, controller), so that the tables are the same serially, on
processes or on Dask, with any worker count. The blocks go out largest first
(:attr:`~gtctlc.bench.runs.BenchBlock.plant_steps`; ties in protocol order), so that on
several workers the small ones (a lag level at a finer step) fill the end rather than
leave a worker idle. Progress is one line per finished block (``criterion/task``).
Ctrl-C keeps the criteria whose every block finished and drops the rest (listed as not
run).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from gtctlc.errors import ConfigError, GtctlcError

if TYPE_CHECKING:
    from gtctlc.bench.result import BenchResult
    from gtctlc.bench.runs import BenchBlock
    from gtctlc.config import Config
    from gtctlc.study.executors import Completed, Executor

__all__ = ["BenchPlan", "bench_config", "plan_bench", "run_bench"]


def bench_config(config: Config | str, levels: int | None = None,
                 criteria: Sequence[str] | None = None) -> Config:
    """The config with ``--levels`` and a criteria list applied, its ``[bench]`` checked
    against the criteria the bench knows.

    Raises:
        ConfigError: a bad level count or an unknown criterion (one line, did-you-mean).
    """
    from gtctlc.bench.criteria import CRITERION_NAMES
    from gtctlc.bench.tasks import run_duration
    from gtctlc.config import load_config
    from gtctlc.config.bench import check_bench

    cfg = load_config(config) if isinstance(config, str | Path) else config
    changes: dict = {}
    if levels is not None:
        changes["levels"] = levels
    if criteria is not None:
        changes["criteria"] = list(criteria)
    bench = dataclasses.replace(cfg.bench, **changes)
    check_bench(bench, run_duration(cfg), CRITERION_NAMES)
    return dataclasses.replace(cfg, bench=bench)


def _task_configs(cfg: Config) -> tuple[Config, dict[str, Config]]:
    """The config as it runs (every gain explicit) and each task's config, built and
    checked here (and cached for the serial backend)."""
    from gtctlc.bench.tasks import task_config
    from gtctlc.study.cache import build_and_cache
    from gtctlc.study.experiment import resolved_config

    resolved = resolved_config(build_and_cache(cfg))  # the gains, once, for every task
    out = {}
    for task in cfg.bench.tasks:
        tc = task_config(resolved, task)
        try:
            build_and_cache(tc)
        except GtctlcError as exc:
            raise type(exc)(f"bench task {task!r}: {exc}") from None
        out[task] = tc
    return resolved, out


def _signal_power(configs: dict[str, Config]) -> tuple[float, ...]:
    """P_signal [N²·m²] on the first task's nominal run of the signal controller."""
    from gtctlc.study.cache import experiment_for
    from gtctlc.study.noise import signal_power_of

    exp = experiment_for(next(iter(configs.values())))
    name = exp.config.scenarios.disturbance.signal_controller
    if name not in exp.controller_names:
        raise ConfigError(f"bench: the noise criterion's signal controller {name!r} "
                          "(scenarios.disturbance.signal_controller) is not among the "
                          f"controllers {', '.join(exp.controller_names)}")
    return tuple(float(x) for x in signal_power_of(exp))


def _blocks(cfg: Config, configs: dict[str, Config], names: list[str],
            power: tuple[float, ...] | None):
    from gtctlc.bench.criteria import CRITERION_NAMES, criterion
    from gtctlc.bench.loop_levels import step_groups
    from gtctlc.bench.runs import BenchBlock
    from gtctlc.study.batching import batch_limit, blocks
    from gtctlc.study.cache import experiment_for

    out = []
    for cname in cfg.bench.criteria or CRITERION_NAMES:
        crit = criterion(cname)
        values = crit.levels(cfg.bench, cfg.bench.levels)
        for task, task_cfg in configs.items():
            for tc, levels in step_groups(task_cfg, crit.name, values):  # a lag's RK4 step
                exp = experiment_for(tc)
                limit = max(1, batch_limit(exp.settings, exp.robot.nv) // len(names))
                for chunk in blocks(len(levels), 1, limit):
                    out.append(BenchBlock(tc, task, crit.name,
                                          tuple((levels[i], float(values[levels[i]]))
                                                for i in chunk), tuple(names),
                                          power if crit.name == "noise" else None))
    return out


@dataclass(frozen=True)
class BenchPlan:
    """What a bench runs, built and checked before any block runs.

    Attributes:
        config: The config as it runs (every gain explicit, its ``[bench]``).
        blocks: The executor's tasks, in the order they go out (largest first).
    """

    config: Config
    blocks: tuple[BenchBlock, ...]

    def collect(self, done: Completed, backend: str) -> BenchResult:
        """The BenchResult of the blocks that finished (``done``), run on ``backend``."""
        from gtctlc.bench.result import BenchResult

        return BenchResult.collect(self.config, self.blocks, done, backend)


def plan_bench(config: Config | str, levels: int | None = None,
               criteria: Sequence[str] | None = None) -> BenchPlan:
    """The bench's plan: the config checked (:func:`bench_config`), the gains derived
    once, each task built and checked on the arm, the noise's P_signal measured, the
    criteria's references checked (:mod:`gtctlc.bench.guards`), and the blocks.

    Raises:
        ConfigError: see :func:`run_bench`.
    """
    from gtctlc.bench.criteria import CRITERION_NAMES
    from gtctlc.bench.guards import check_references
    from gtctlc.study.cache import experiment_for

    cfg = bench_config(config, levels, criteria)
    resolved, configs = _task_configs(cfg)
    names = [c.name for c in cfg.controllers]
    wanted = cfg.bench.criteria or None
    power = _signal_power(configs) if wanted is None or "noise" in wanted else None
    check_references(experiment_for(next(iter(configs.values()))), wanted or CRITERION_NAMES,
                     power)
    # largest first (ties in protocol order), so that the small blocks fill the end
    blocks = sorted(_blocks(cfg, configs, names, power), key=lambda b: -b.plant_steps)
    return BenchPlan(dataclasses.replace(resolved, bench=cfg.bench), tuple(blocks))


def run_bench(config: Config | str, *, executor: Executor | None = None,
              levels: int | None = None, criteria: Sequence[str] | None = None,
              quiet: bool = True) -> BenchResult:
    """Run the bench of a config: its plan (:func:`plan_bench`), the blocks on the
    executor.

    Args:
        config: A Config, or a path / shipped config name.
        executor: Where the blocks go (default: a SerialExecutor); the caller's to close.
        levels: Levels per criterion, overriding ``[bench] levels``.
        criteria: The criteria to run, overriding ``[bench] criteria``.
        quiet: No progress lines.

    Returns:
        The BenchResult (its rows sorted, whatever the backend).

    Raises:
        ConfigError: a bad ``[bench]``, a task the arm cannot follow, no signal
            controller for the noise, a criterion scaling a reference that is zero on
            the arm (:mod:`gtctlc.bench.guards`).
    """
    from gtctlc.bench.runs import run_bench_block
    from gtctlc.progress import Progress
    from gtctlc.study.executors import SerialExecutor, TaskError

    plan = plan_bench(config, levels, criteria)
    tasks = plan.blocks
    executor = executor or SerialExecutor()
    progress = Progress(len(tasks), quiet=quiet, desc="bench", unit="block")

    def on_result(i: int, r) -> None:
        t = tasks[i]
        ok = 0 if isinstance(r, TaskError) else sum(row["success"] for row in r)
        progress.step(True, f"{ok}/{t.runs} runs passed" if not isinstance(r, TaskError)
                      else f"error: {r}", label=f"{t.criterion}/{t.task}")

    try:
        done = executor.run(run_bench_block, tasks, on_result=on_result)
    finally:
        progress.close()
    return plan.collect(done, f"{executor.name}×{executor.workers}")
