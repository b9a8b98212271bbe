"""Running a config and writing its run folder: what ``gtctlc run`` does.

:func:`run_and_write` makes the staging folder first (an output location that cannot be
written is an error before anything is simulated), builds the experiment, runs the suite
(:func:`gtctlc.study.suite.run_suite`, which also computes what the runs mean; with a
``[realism]`` that is not ideal, the same suite under the ideal loop too, for the
report's ranking) and hands
the result to :func:`gtctlc.output.writer.write_contents`, which only writes. One pool of
worker processes serves the simulations and then the figures.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from gtctlc.output.animations import animatable
from gtctlc.output.runfolder import staged_run_folder
from gtctlc.output.writer import write_contents
from gtctlc.warning_log import merged, recorded

if TYPE_CHECKING:
    from gtctlc.study.suite_result import SuiteResult

__all__ = ["run_and_write"]


def _check_drawable(exp, animations: bool | None, quiet: bool) -> tuple[bool, bool]:
    """What the animations and videos need, before the runs: imageio-ffmpeg and the
    meshes (read on first use: one that cannot be is an error now, not after the runs);
    (animations, videos) to write: neither for an arm without visual geometry (one
    warning, :func:`~gtctlc.output.animations.animatable`)."""
    out = exp.config.output
    animations = out.animations if animations is None else animations
    if out.video:
        from gtctlc.viz.video import video_modules

        video_modules()
    if not (out.video or animations):
        return False, False
    drawable = animatable(exp.robot, quiet=quiet, videos=out.video)
    return animations and drawable, out.video and drawable


def _prepared(cfg, animations: bool | None, quiet: bool):
    """The experiment built and what its animations and videos need checked
    (:func:`_check_drawable`), with the warnings of both, kept for warnings.txt now (the
    caller's log fills only when its block ends, after the folder is written):
    (experiment, animations, videos, warnings)."""
    from gtctlc.study.experiment import build_experiment

    checks: list[str] = []
    with recorded(checks):
        exp = build_experiment(cfg)
        animations, videos = _check_drawable(exp, animations, quiet)
    return exp, animations, videos, checks


def _beside_ideal(cfg, result: SuiteResult, scenarios, controllers, workers: int,
                  pool) -> dict[str, list[dict]]:
    """With a ``[realism]`` that is not ideal: the same suite under the ideal loop too, at
    the same rates (:func:`gtctlc.study.realism_pair.at_rates_of`), and both sets of
    records by loop name (the report's ranking, realism.csv); else nothing. The ideal
    suite's simulation and analysis are added to ``result.timings`` (the run's phases)."""
    if cfg.realism.is_ideal:
        return {}
    from gtctlc.study.realism_pair import at_rates_of
    from gtctlc.study.suite import run_suite

    ideal = run_suite(at_rates_of(cfg, "ideal"), scenarios=scenarios,
                      controllers=controllers, quiet=True, workers=workers, executor=pool)
    for phase in ("simulation", "analysis"):
        result.timings[phase] = result.timings.get(phase, 0.0) + ideal.timings.get(phase, 0.0)
    first = ideal.experiment.config.realism.name
    second = cfg.realism.name if cfg.realism.name != first else f"{first} (config)"
    return {first: ideal.records, second: result.records}


def run_and_write(cfg, dest: str | Path, *, scenarios: Sequence[str] | None = None,
                  controllers: Sequence[str] | None = None, quiet: bool = True,
                  workers: int | None = None, force: bool = False,
                  figures: bool | None = None, animations: bool | None = None,
                  before_writing=None, command: str = "python") -> tuple[SuiteResult, Path]:
    """Run a config's suite and write its run folder: what ``gtctlc run`` does.

    The staging folder is made first, so that an output location that cannot be
    written is an error before anything is simulated. One pool of worker processes
    serves the simulations and then the figures; it starts (its forkserver importing
    Pinocchio) while this process builds the arm.

    Args:
        cfg: A validated Config.
        dest: The run folder.
        scenarios, controllers, quiet, workers: As for
            :func:`gtctlc.study.suite.run_suite` (workers default: serial for short
            suites); ``quiet`` also for the writing.
        force, figures, animations: As for :func:`gtctlc.output.writer.write_run`.
        before_writing: Called with the SuiteResult before the folder is written.
        command: What runs it, for the manifest (``"run"`` from the command line).

    Returns:
        (the SuiteResult, the run folder's path).
    """
    from contextlib import nullcontext

    from gtctlc.config.selection import selected
    from gtctlc.study.executors import ProcessExecutor
    from gtctlc.study.experiment import WORKER_MODULES
    from gtctlc.study.main_guard import serial_if_unguarded
    from gtctlc.study.suite import check_suite_memory, run_suite, suite_workers

    log: list[str] = []
    with recorded(log):
        cfg = selected(cfg, scenarios, controllers)  # only what runs is built and checked
        workers = serial_if_unguarded(workers or suite_workers(cfg, scenarios, controllers),
                                      "run_and_write")
    manifest: dict = {}
    with staged_run_folder(dest, force=force, command=command,
                           manifest_extra=manifest) as folder, recorded(log):
        pool_cm = ProcessExecutor(workers, preload=WORKER_MODULES) if workers > 1 else nullcontext()
        with pool_cm as pool:
            if pool is not None:
                pool.start()
            exp, animations, videos, checks = _prepared(cfg, animations, quiet)
            check_suite_memory(exp, scenarios, controllers, beside_ideal=True)
            result = run_suite(exp, scenarios=scenarios, controllers=controllers,
                               quiet=quiet, workers=workers, executor=pool)
            result.realism_records = _beside_ideal(exp.config, result, scenarios,
                                                   controllers, workers, pool)
            result.warnings = merged(log, checks, result.warnings)
            if before_writing is not None:
                before_writing(result)
            t_start = time.perf_counter()
            manifest.update(write_contents(result, folder, figures=figures,
                                           animations=animations, quiet=quiet,
                                           videos=videos, executor=pool))
    result.timings["writing"] = time.perf_counter() - t_start
    return result, Path(dest).expanduser().resolve()
