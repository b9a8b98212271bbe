"""The suite: every enabled scenario of a config for every controller.

The paper's scenarios (section 6):

1. ``step`` — step tracking from the home pose, no disturbance (paper figs. 8-10).
2. ``disturbance`` — the same with band-limited white noise at the torque input,
   one seeded realisation shared by every controller (figs. 11-13), its power set from
   the undisturbed run of the config's signal controller.
3. ``model_error`` — the plant's masses/inertias scaled and a payload added, while
   CTC and SMC keep the nominal model (fig. 14).

:func:`run_suite` runs them serially, or on worker processes when the suite simulates
30 s or more: the signal run first (the noise needs it), then every other run as one
batch of the engine mixing the controllers (one batch per worker, of about equal cost;
:mod:`gtctlc.study.suite_runs`); both give identical traces.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from contextlib import nullcontext

from gtctlc.config import Config, load_config
from gtctlc.config.scenario_registry import enabled_scenarios
from gtctlc.config.selection import controller_names, scenario_names, selected
from gtctlc.progress import Progress
from gtctlc.sim.disturbance import noise_power
from gtctlc.sim.settings import check_trace_memory
from gtctlc.study.experiment import WORKER_MODULES, Experiment, build_experiment
from gtctlc.study.main_guard import serial_if_unguarded
from gtctlc.study.noise import disturbance_for
from gtctlc.study.seeds import seeded_runs
from gtctlc.study.suite_analysis import analyse
from gtctlc.study.suite_result import SuiteResult
from gtctlc.study.suite_runs import (
    Runs,
    needs_twins,
    noisy,
    plan,
    run_on,
    run_serially,
    with_noise,
)
from gtctlc.warning_log import merged, recorded

__all__ = ["PARALLEL_THRESHOLD_S", "SuiteResult", "check_suite_memory", "run_suite",
           "suite_workers"]

#: Suites simulating less than this in total [s] run serially: starting worker
#: processes (about 1 s) would cost more than it saves.
PARALLEL_THRESHOLD_S = 30.0


def suite_workers(cfg: Config, scenarios: Sequence[str] | None = None,
                  controllers: Sequence[str] | None = None) -> int:
    """Default worker processes for a suite: 1 when it simulates < 30 s in total, else
    the usable CPUs (at most 2: the suite has two phases that each need few workers)."""
    from gtctlc.study.executors import default_workers

    n_scenarios = len(scenarios) if scenarios is not None else len(enabled_scenarios(cfg))
    n_controllers = len(controllers) if controllers is not None else len(cfg.controllers)
    simulated = n_scenarios * n_controllers * cfg.simulation.duration
    return 1 if simulated < PARALLEL_THRESHOLD_S else min(2, default_workers())


def run_suite(cfg: Config | Experiment | str, *, scenarios: Sequence[str] | None = None,
              controllers: Sequence[str] | None = None, quiet: bool = True,
              workers: int | None = None, executor=None) -> SuiteResult:
    """Run every enabled scenario for every controller of a config.

    Args:
        cfg: A Config, an Experiment, or a path / shipped config name.
        scenarios: Scenarios to run (default: those enabled in the config).
        controllers: Controller names (default: all in the config, in order).
        quiet: No progress output (a bar on a terminal, plain lines otherwise).
        workers: Local processes running the simulations (1: serially in this process).
            Default: serial when the suite simulates less than 30 s in total, else 2
            (or the usable CPUs, if fewer). Results are identical either way. Worker
            processes start with the forkserver method, which runs the calling script
            again in each of them: called from a script's top level outside
            ``if __name__ == "__main__":``, the suite runs serially instead, with one
            :class:`~gtctlc.errors.GtctlcWarning` (Jupyter needs nothing).
        executor: An open :class:`~gtctlc.study.executors.Executor` to run on instead (it
            is left open, e.g. for :func:`gtctlc.output.writer.write_run` to draw figures
            on; the analysis's simulations run on it too; the result does not keep it).

    Returns:
        The SuiteResult, its records, designs, comparison and evidence computed once
        (:mod:`gtctlc.study.suite_analysis`). Diverged runs are recorded in ``failures``
        with their traces truncated, and do not stop the suite. Its ``warnings`` keep
        every warning of the run in full (they are also issued as usual).
    """
    log: list[str] = []
    with recorded(log):
        result = _suite(cfg, scenarios, controllers, quiet, workers, executor)
    result.warnings = merged(result.experiment.warnings, log)
    return result


def _suite(cfg: Config | Experiment | str, scenarios: Sequence[str] | None,
           controllers: Sequence[str] | None, quiet: bool, workers: int | None,
           executor) -> SuiteResult:
    """run_suite's work, its warnings recorded by the caller."""
    from gtctlc.study.executors import ProcessExecutor

    if not isinstance(cfg, Experiment):  # build and check only what runs
        cfg = build_experiment(selected(cfg if isinstance(cfg, Config) else load_config(cfg),
                                        scenarios, controllers))
    exp = cfg
    scenarios, names = _selection(exp, scenarios, controllers)
    check_suite_memory(exp, scenarios, names)
    if executor is not None:
        workers = executor.workers
    if workers is None:
        workers = suite_workers(exp.config, scenarios, names)
    if executor is None:
        workers = serial_if_unguarded(workers, "run_suite")
    result = SuiteResult(exp, workers=workers)
    progress = Progress((len(scenarios) + len(seeded_runs(exp.config, scenarios)))
                        * len(names), quiet=quiet)
    t_start, cpu_start = time.perf_counter(), time.process_time()
    try:
        if workers == 1:
            _run(exp, scenarios, names, result, progress, run_serially, 1)
        else:
            pool = (nullcontext(executor) if executor is not None
                    else ProcessExecutor(workers, preload=WORKER_MODULES))
            with pool as ex:
                _run(exp, scenarios, names, result, progress, run_on(ex), workers)
    finally:
        progress.close()
    result.timings["simulation"] = time.perf_counter() - t_start
    # this process's CPU time (the simulation itself when serial; not the workers')
    result.timings["simulation_cpu"] = time.process_time() - cpu_start
    t_start = time.perf_counter()
    analyse(result, executor)  # records, designs, evidence, comparison: once, as data
    result.timings["analysis"] = time.perf_counter() - t_start
    return result


def check_suite_memory(exp: Experiment, scenarios: Sequence[str] | None = None,
                       controllers: Sequence[str] | None = None,
                       beside_ideal: bool = False) -> None:
    """Refuse a suite whose traces (one per scenario × controller, the step twins of a
    suite without the step, and per seed of the seeded scenarios, all held until the run
    folder is written; a realistic loop's with its measured state and its loop's arrays)
    would need more than :data:`~gtctlc.sim.settings.MEMORY_BOUND`.

    ``beside_ideal``: the suite is run again under the ideal loop while its traces are
    held (``gtctlc run`` of a config whose ``[realism]`` is not ideal): both count.

    Raises:
        ConfigError: as :func:`~gtctlc.sim.settings.check_trace_memory` says.
    """
    scenarios, names = _selection(exp, scenarios, controllers)
    cfg = exp.config
    ran = [*scenarios, *(["step"] if needs_twins(scenarios) else []),
           *(s for s, _ in seeded_runs(cfg, scenarios))]  # a scenario per controller's run
    runs = len(ran) * len(names)
    measured = sum(not cfg.realism_for(s).is_ideal for s in ran) * len(names)
    what = f"a suite of {runs} runs"
    if beside_ideal and not cfg.realism.is_ideal:  # a scenario's own loop stays in both
        own = cfg.scenario_realisms
        measured += sum(s in own and not own[s].is_ideal for s in ran) * len(names)
        runs *= 2
        what += f" and its {runs // 2} under the ideal loop"
    check_trace_memory(exp.settings, exp.robot.nv, runs, what, measured=measured)


def _selection(exp: Experiment, scenarios: Sequence[str] | None,
               controllers: Sequence[str] | None) -> tuple[list[str], list[str]]:
    """The scenarios and controller names to run, checked against the config."""
    return scenario_names(exp.config, scenarios), controller_names(exp.config, controllers)


def _run(exp: Experiment, scenarios: list[str], names: list[str], result: SuiteResult,
         progress: Progress, run_batches, workers: int) -> None:
    """The signal run, the noise it scales, then the batch of every other run (one per
    worker; suite_runs)."""
    first, second = plan(exp, scenarios, names, workers)
    runs: Runs = {}
    run_batches(exp, first, runs, progress)
    if noisy(scenarios):
        noise, result.signal_power = disturbance_for(exp, runs)
        result.disturbance = noise
        d = exp.config.scenarios.disturbance
        second = with_noise(second, noise,
                            noise_power(result.signal_power, d.power_fraction, d.sample_time))
    run_batches(exp, second, runs, progress)
    for s in scenarios:
        for n in names:
            tr, failure = runs[(s, n)]
            result.traces.append(tr)
            if failure is not None:
                result.failures.append(failure)
    if needs_twins(scenarios):  # the step runs the disturbance and model error pair with
        result.twins = [runs[("step", n)][0] for n in names if ("step", n) in runs]
    for s, k in seeded_runs(exp.config, scenarios):
        for n in names:
            tr, failure = runs[(s, n, k)]
            result.seeded.append((k, tr))
            if failure is not None:
                result.seed_failures.append((k, failure))
