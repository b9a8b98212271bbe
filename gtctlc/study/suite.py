"""The suite: every enabled scenario of a config for every controller.

The paper's scenarios (section 6):

1. ``step`` — step tracking from the home pose, no disturbance (paper figs. 8-10).
2. ``disturbance`` — the same with band-limited white noise at the torque input,
   one seeded realisation shared by every controller (figs. 11-13), its power set from
   the undisturbed run of the config's signal controller.
3. ``model_error`` — the plant's masses/inertias scaled and a payload added, while
   CTC and SMC keep the nominal model (fig. 14).

:func:`run_suite` runs them serially, or on worker processes when the suite simulates
30 s or more: the signal run first (the noise needs it), then one batch of the engine per
controller over its scenarios (:mod:`gtctlc.study.suite_runs`); both give identical
traces.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from contextlib import nullcontext
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from gtctlc.config import SCENARIOS, Config, load_config
from gtctlc.config.selection import controller_names, scenario_names, selected
from gtctlc.errors import ArgumentError, did_you_mean
from gtctlc.progress import Progress
from gtctlc.sim.disturbance import noise_power
from gtctlc.sim.settings import check_trace_memory
from gtctlc.sim.trace import Trace
from gtctlc.study.experiment import WORKER_MODULES, Experiment, RunFailure, build_experiment
from gtctlc.study.main_guard import serial_if_unguarded
from gtctlc.study.noise import disturbance_for
from gtctlc.study.seeds import seeded_runs
from gtctlc.study.suite_runs import (
    Runs,
    needs_twins,
    plan,
    run_on,
    run_serially,
    seed_plan,
    with_noise,
)
from gtctlc.warning_log import merged, recorded

if TYPE_CHECKING:
    from gtctlc.gains.design import ControllerDesign

__all__ = ["PARALLEL_THRESHOLD_S", "SuiteResult", "check_suite_memory", "run_suite",
           "suite_workers"]

#: Suites simulating less than this in total [s] run serially: starting worker
#: processes (about 1 s) would cost more than it saves.
PARALLEL_THRESHOLD_S = 30.0


@dataclass
class SuiteResult:
    """Everything a suite produced: traces, metric records, failures, the noise.

    Attributes:
        experiment: The Experiment that ran.
        traces: One Trace per (scenario, controller) run, diverged ones truncated.
        twins: The undisturbed step runs made only as the twins of the disturbance and
            model-error runs (:mod:`gtctlc.analysis.pairs`), when the suite did not run the
            step scenario; not among ``traces`` and not written to a run folder.
        failures: Runs that diverged.
        disturbance: The shared noise of scenario 2 [N·m], or None.
        signal_power: The per-joint signal power that scaled it [N²·m²], or None.
        timings: Wall time per phase [s].
        workers: Local processes the simulations ran on (as many draw the figures).
        executor: The caller's executor the suite ran on, if any (figures reuse it).
        warnings: Every warning of the run in full (building the experiment included),
            once each: the run folder's warnings.txt.
        seeded: With ``seeds = N`` > 1, the runs of seeds 1 … N − 1 as (seed, trace), in
            seed, scenario, controller order (``traces`` are seed 0's).
        seed_failures: Those of them that diverged, as (seed, failure).
    """

    experiment: Experiment
    traces: list[Trace] = field(default_factory=list)
    twins: list[Trace] = field(default_factory=list)
    failures: list[RunFailure] = field(default_factory=list)
    disturbance: np.ndarray | None = None
    signal_power: np.ndarray | None = None
    timings: dict[str, float] = field(default_factory=dict)
    workers: int = 1
    executor: Any = field(default=None, repr=False)
    warnings: list[str] = field(default_factory=list)
    seeded: list[tuple[int, Trace]] = field(default_factory=list)
    seed_failures: list[tuple[int, RunFailure]] = field(default_factory=list)
    _evidence: dict | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def records(self) -> list[dict]:
        """Metric records: scenario × controller × joint, with each run's metrics against
        its undisturbed twin, its ``status`` and ``flags``, and with ``seeds = N`` > 1 each
        seed's and their mean and 95 % interval rows (:mod:`gtctlc.study.records`)."""
        from gtctlc.study.records import suite_records

        return suite_records(self)

    @cached_property
    def designs(self) -> dict[str, ControllerDesign]:
        """Each controller's design on the nominal arm (:mod:`gtctlc.gains.design`): the
        yardstick of the ``overshoot``, ``offset`` and ``softened`` flags."""
        from gtctlc.study.designs import controller_designs

        return controller_designs(self.experiment)

    @property
    def table(self):
        """The metric records as a pandas DataFrame indexed by scenario, controller, joint
        (and seed, with ``seeds = N`` > 1)."""
        import pandas as pd

        records = self.records
        index = ["scenario", "controller", "joint"] + (["seed"] if self.seeded else [])
        return pd.DataFrame(records).set_index(index)

    @property
    def families(self) -> dict[str, str]:
        """Each controller's family (its config ``type``), by controller name."""
        return {c.name: c.type for c in self.experiment.config.controllers}

    @property
    def sign_switching(self) -> list[str]:
        """The SMCs with φ = 0 on every joint (K·sgn S): the paper comparison's reference
        for chattering, outside the paper's six."""
        out = []
        for c in self.experiment.config.controllers:
            if c.type == "SMC":
                phi = np.asarray(self.experiment.controller(c.name).gains()["phi"], float)
                if np.all(phi == 0):
                    out.append(c.name)
        return out

    def comparison(self) -> list[dict]:
        """The paper's claims beside this suite's runs, each judged with a ``why``
        computed from them (:func:`gtctlc.analysis.comparison.compare_with_paper`,
        controllers taken by family, the paper's six laws only:
        :func:`~gtctlc.study.paper_laws.paper_families`); [] unless the config declares
        itself the paper's experiment (``paper_experiment = true``). The evidence the
        whys cite is :meth:`evidence`'s. With ``seeds = N`` > 1 the claims are judged on seed 0, the
        configured noise and plant (the paper's experiment)."""
        from gtctlc.analysis.comparison import compare_with_paper
        from gtctlc.analysis.seed_stats import configured_records
        from gtctlc.sim.reference import Step
        from gtctlc.study.paper_laws import paper_families

        cfg = self.experiment.config
        if not cfg.paper_experiment:
            return []
        ref = self.experiment.reference
        return compare_with_paper(configured_records(self.records),
                                  families=paper_families(self.experiment),
                                  reference_kind=cfg.reference.kind,
                                  evidence=self.evidence(), references=self.sign_switching,
                                  step_size=ref.amplitude if isinstance(ref, Step) else 1.0)

    def evidence(self) -> dict[str, dict]:
        """What the comparison's whys cite, per controller
        (:func:`gtctlc.analysis.paper_evidence.paper_evidence`), computed on first use and
        kept (some of it is simulated: a few seconds on the paper's suite)."""
        from gtctlc.analysis.paper_evidence import paper_evidence

        if self._evidence is None:
            self._evidence = paper_evidence(self)
        return self._evidence

    def _repr_html_(self) -> str:
        """Per scenario, one row per controller (its key metrics on its worst joint), as
        Jupyter shows this result; ``result.table`` has every metric and joint."""
        import html

        from gtctlc.output.summary import summary_html
        from gtctlc.robot.units import joint_unit_map

        records = self.records  # with seeds: the seeded scenarios' means and intervals
        units = joint_unit_map(self.experiment.robot)
        parts = [f"<p><b>SuiteResult</b>: {html.escape(self.experiment.config.name)} on "
                 f"{html.escape(self.experiment.robot.name)}, {len(self.traces)} runs, "
                 f"{len(self.failures)} diverged</p>"]
        for scenario in self.scenarios():
            parts.append(f"<p><b>{html.escape(scenario)}</b></p>")
            parts.append(summary_html(records, scenario, scroll=False, units=units))
        return "".join(parts)

    def runs(self) -> Runs:
        """Every run's (trace, failure or None), by (scenario, controller)."""
        failures = {(f.scenario, f.controller): f for f in self.failures}
        return {(t.scenario, t.controller): (t, failures.get((t.scenario, t.controller)))
                for t in self.traces}

    def trace(self, scenario: str, controller: str) -> Trace:
        """The trace of one run."""
        for t in self.traces:
            if t.scenario == scenario and t.controller == controller:
                return t
        labels = [t.label for t in self.traces]
        raise ArgumentError(f"no run {scenario}/{controller}"
                            f"{did_you_mean(f'{scenario}/{controller}', labels)}")

    def scenarios(self) -> list[str]:
        """Scenarios that ran, in order."""
        return list(dict.fromkeys(t.scenario for t in self.traces))

    def controllers(self) -> list[str]:
        """Controllers that ran, in order."""
        return list(dict.fromkeys(t.controller for t in self.traces))

    def plot(self, scenario: str = "step", **kwargs):
        """Per-joint tracking figure of a scenario (see :func:`gtctlc.plots.plot_tracking`),
        each joint in its unit (rad or m)."""
        from gtctlc.plots import plot_tracking
        from gtctlc.robot.units import joint_units

        units = kwargs.pop("units", None)
        if units is None and self.experiment is not None:
            units = joint_units(self.experiment.robot.model)
        return plot_tracking([t for t in self.traces if t.scenario == scenario], units=units,
                             **kwargs)

    def animate(self, scenario: str = "step", controller: str | Sequence[str] | None = None,
                path=None, fps: float | None = None, height: int = 520):
        """An animation comparing the controllers of a scenario, shown inline in Jupyter.

        The page is standalone (one file: viewer, player and meshes inlined) and goes
        into the notebook itself, so it plays offline and after the folder is gone.

        Args:
            scenario: Which scenario.
            controller: One controller's name, a list of names, or None for all.
            path: Also save the page there (default: not saved; nothing is left behind).
            fps: Frames per second (default: the config's).
            height: Height of the inline view [px].

        Returns:
            An ``IPython.display.HTML`` (the last expression of a cell displays it).
        """
        import tempfile
        from pathlib import Path

        from gtctlc.output.animations import SCENARIO_TITLES, scenario_arms
        from gtctlc.viz import export_comparison, html_iframe

        names = [controller] if isinstance(controller, str) else controller
        robot, arms, ref = scenario_arms(self, scenario, names)
        title = f"{robot.name}: {scenario}" if len(arms) > 1 else f"{robot.name}: " \
            f"{scenario}/{arms[0].label}"
        with tempfile.TemporaryDirectory(prefix="gtctlc-anim-") as tmp:
            page = export_comparison(
                robot.model, robot.visual_model, arms,
                Path(path) if path is not None else Path(tmp) / f"{scenario}.html",
                reference=(ref.t, ref.q), title=title,
                subtitle=SCENARIO_TITLES.get(scenario, ""), standalone=True,
                fps=fps or self.experiment.config.output.animation_fps)
            return html_iframe(page, height=height)


def suite_workers(cfg: Config, scenarios: Sequence[str] | None = None,
                  controllers: Sequence[str] | None = None) -> int:
    """Default worker processes for a suite: 1 when it simulates < 30 s in total, else
    the usable CPUs (at most 2: the suite has two phases that each need few workers)."""
    from gtctlc.study.executors import default_workers

    n_scenarios = len(scenarios) if scenarios is not None else sum(
        getattr(cfg.scenarios, s).enabled for s in SCENARIOS)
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
            is left open, e.g. for :func:`gtctlc.output.writer.write_run` to draw figures on).

    Returns:
        The SuiteResult. Diverged runs are recorded in ``failures`` with their traces
        truncated, and do not stop the suite. Its ``warnings`` keep every warning of the
        run in full (they are also issued as usual).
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
    result = SuiteResult(exp, workers=workers, executor=executor)
    progress = Progress((len(scenarios) + len(seeded_runs(exp.config, scenarios)))
                        * len(names), quiet=quiet)
    t_start = time.perf_counter()
    try:
        if workers == 1:
            _run(exp, scenarios, names, result, progress, run_serially)
        else:
            pool = (nullcontext(executor) if executor is not None
                    else ProcessExecutor(workers, preload=WORKER_MODULES))
            with pool as ex:
                _run(exp, scenarios, names, result, progress, run_on(ex))
    finally:
        progress.close()
    result.timings["simulation"] = time.perf_counter() - t_start
    return result


def check_suite_memory(exp: Experiment, scenarios: Sequence[str] | None = None,
                       controllers: Sequence[str] | None = None) -> None:
    """Refuse a suite whose traces (one per scenario × controller, the step twins of a
    suite without the step, and per seed of the seeded scenarios, all held until the run
    folder is written) would need more than
    :data:`~gtctlc.sim.settings.MEMORY_BOUND`.

    Raises:
        ConfigError: as :func:`~gtctlc.sim.settings.check_trace_memory` says.
    """
    scenarios, names = _selection(exp, scenarios, controllers)
    runs = (len(scenarios) + needs_twins(scenarios)
            + len(seeded_runs(exp.config, scenarios))) * len(names)
    check_trace_memory(exp.settings, exp.robot.nv, runs, f"a suite of {runs} runs")


def _selection(exp: Experiment, scenarios: Sequence[str] | None,
               controllers: Sequence[str] | None) -> tuple[list[str], list[str]]:
    """The scenarios and controller names to run, checked against the config."""
    return scenario_names(exp.config, scenarios), controller_names(exp.config, controllers)


def _run(exp: Experiment, scenarios: list[str], names: list[str], result: SuiteResult,
         progress: Progress, run_batches) -> None:
    """The signal run, the noise it scales, then every controller's batch (suite_runs)."""
    first, second = plan(exp.config, scenarios, names)
    runs: Runs = {}
    run_batches(exp, first, runs, progress)
    power = None
    if "disturbance" in scenarios:
        noise, result.signal_power = disturbance_for(exp, runs)
        result.disturbance = noise
        second = with_noise(second, noise)
        d = exp.config.scenarios.disturbance
        power = noise_power(result.signal_power, d.power_fraction, d.sample_time)
    run_batches(exp, second + seed_plan(exp.config, scenarios, names, power), runs, progress)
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
