"""How a suite's runs are batched: one batch per controller, over its scenarios.

The runs of one controller on the suite's scenarios (its step on the nominal arm, the
disturbed step on the same arm, the model-error plant) are stepped together as one
batch of the engine (:func:`gtctlc.study.experiment.run_batch`): the nominal members
share one Pinocchio pool, and a member equals its run alone, so the suite's numbers do
not depend on the batching. The disturbance's noise is scaled by the signal
controller's undisturbed step run, so that run goes first, alone (it counts as the
suite's own step run when the suite has one); then every controller's batch, the
costliest first so that no worker idles at the end. A suite that runs the disturbance
or the model error without the step also runs each controller's step in its batch, as
the *twin* those runs are measured against (:mod:`gtctlc.analysis.pairs`), uncounted and
apart from the suite's runs. The batches run in this process
(:func:`run_serially`) or on an executor's workers (:func:`run_on`), with identical
traces.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gtctlc.config import Config
from gtctlc.config.scenario_registry import BUILTIN, Scenario, ensure_registered, scenario_row
from gtctlc.controllers.registry import family
from gtctlc.errors import TaskFailed
from gtctlc.progress import Progress
from gtctlc.sim.trace import Trace
from gtctlc.study.cache import experiment_for
from gtctlc.study.experiment import Experiment, RunFailure, run_batch

__all__ = ["Runs", "SuiteBatch", "needs_twins", "noisy", "plan", "run_on", "run_serially",
           "run_suite_batch", "seed_plan", "with_noise"]

#: Each run's (trace, failure or None), by (scenario, controller), or (scenario, controller,
#: seed) for seed k ≥ 1.
Runs = dict[tuple, tuple[Trace, RunFailure | None]]


@dataclass(frozen=True)
class SuiteBatch:
    """One controller's runs on some scenarios, as one batch (picklable for workers).

    Attributes:
        config: The (frozen) config; a worker builds its Experiment once.
        controller: The controller's name in the config.
        scenarios: The scenarios, one member each.
        disturbance: The scenario-2 noise (N+1, n) [N·m], for a ``disturbance`` member.
        counted: The runs are the suite's (False: the signal run the suite did not ask for).
        twins: Scenarios of this batch run only as the undisturbed twin of the others
            (the step, when the suite did not ask for it): not the suite's runs.
        seeds: The seed of each member (``seeds = N``; empty: all seed 0). A member of
            seed k ≥ 1 runs on seed k's plant, or seed k's noise at ``noise_power``
            (drawn where it runs, :mod:`gtctlc.study.seeds`).
        noise_power: The scenario-2 noise power per joint [N²·m²·s], for seeds k ≥ 1.
        rows: The registry rows of its scenarios beyond the paper's three (filled in), so
            that a worker process registers them before it runs them.
    """

    config: Config
    controller: str
    scenarios: tuple[str, ...]
    disturbance: np.ndarray | None = None
    counted: bool = True
    twins: tuple[str, ...] = ()
    seeds: tuple[int, ...] = ()
    noise_power: tuple[float, ...] | None = None
    rows: tuple[Scenario, ...] = ()

    def __post_init__(self) -> None:
        if not self.rows:
            object.__setattr__(self, "rows", tuple(
                scenario_row(s) for s in dict.fromkeys(self.scenarios) if s not in BUILTIN))


def needs_twins(scenarios) -> bool:
    """Whether a suite of these scenarios runs each controller's step as a twin: one of
    them is compared against the step (its registry row's ``twin``), which is not among
    them."""
    return "step" not in scenarios and any(scenario_row(s).twin == "step" for s in scenarios)


def noisy(scenarios) -> list[str]:
    """Those of these scenarios that apply the suite's noise (their rows')."""
    return [s for s in scenarios if scenario_row(s).disturbance == "noise"]


def run_suite_batch(exp: Experiment, batch: SuiteBatch) -> list[tuple[Trace, RunFailure | None]]:
    """Simulate one batch: (trace, failure or None) per scenario, in order."""
    ctrl = exp.controller(batch.controller)
    k = len(batch.scenarios)
    seeds = batch.seeds or (0,) * k
    return list(run_batch(exp, [ctrl] * k, batch.scenarios,
                          [exp.plant(s, seed) for s, seed in zip(batch.scenarios, seeds,
                                                                  strict=True)],
                          [_noise(exp, batch, seed) if noisy([s]) else None
                           for s, seed in zip(batch.scenarios, seeds, strict=True)]))


def _noise(exp: Experiment, batch: SuiteBatch, seed: int) -> np.ndarray | None:
    """A disturbance member's noise: the batch's (seed 0), or seed k's, drawn here."""
    if seed == 0:
        return batch.disturbance
    from gtctlc.study.seeds import noise_seed

    return exp.noise(batch.noise_power, noise_seed(exp.config.seed, seed))


def _run_task(batch: SuiteBatch) -> list[tuple[Trace, RunFailure | None]]:
    """A batch in a worker (the Experiment built once per process and config)."""
    ensure_registered(batch.rows)
    return run_suite_batch(experiment_for(batch.config), batch)


def plan(cfg: Config, scenarios: list[str], names: list[str]
         ) -> tuple[list[SuiteBatch], list[SuiteBatch]]:
    """The batches before the noise is known, and those that need it (without it yet).

    The signal controller's undisturbed step run goes first, alone, when the noise needs
    it: when the config gives no ``signal_power`` and the suite runs over its own horizon.
    Without ``step`` among the scenarios, each controller's batch also runs its step as
    the twin of its disturbance and model-error runs (the signal run is the signal
    controller's).
    """
    by_cost = sorted(names, key=lambda n: -family(cfg.controller(n).type).cost)
    d = cfg.scenarios.disturbance
    twin = needs_twins(scenarios)

    def batch(n: str, kept: list[str], has_twin: bool = False) -> SuiteBatch:
        if twin and not has_twin:
            return SuiteBatch(cfg, n, ("step", *kept), twins=("step",))
        return SuiteBatch(cfg, n, tuple(kept))

    if not noisy(scenarios):
        return [batch(n, scenarios) for n in by_cost], []
    if d.signal_power is not None or cfg.simulation.duration != cfg.horizon:
        # the noise does not need a run of this suite (given, or measured apart, once)
        return [], [batch(n, scenarios) for n in by_cost]
    signal = d.signal_controller
    counted = "step" in scenarios and signal in names
    first = [SuiteBatch(cfg, signal, ("step",), counted=counted)]
    rest = [batch(n, [s for s in scenarios if not (counted and n == signal and s == "step")],
                  has_twin=n == signal)
            for n in by_cost]
    return first, [b for b in rest if b.scenarios]


def run_serially(exp: Experiment, batches: list[SuiteBatch], runs: Runs,
                 progress: Progress) -> None:
    """Run batches in this process, on the caller's Experiment, into ``runs``."""
    for batch in batches:
        _file(batch, run_suite_batch(exp, batch), runs, progress)


def run_on(executor) -> Callable[[Experiment, list[SuiteBatch], Runs, Progress], None]:
    """Run batches on an executor's workers into ``runs`` (a task error stops the suite)."""
    def run(exp: Experiment, batches: list[SuiteBatch], runs: Runs,
            progress: Progress) -> None:
        done = executor.run(_run_task, batches, on_result=lambda i, r: _file(
            batches[i], r, runs, progress) if isinstance(r, list) else None)
        if done.interrupted:
            raise KeyboardInterrupt
        for _, r in done.ordered():
            if not isinstance(r, list):
                raise TaskFailed(r)

    return run


def with_noise(batches: list[SuiteBatch], noise: np.ndarray) -> list[SuiteBatch]:
    """The batches with the scenario-2 noise filled in."""
    return [dataclasses.replace(b, disturbance=noise) for b in batches]


def seed_plan(cfg: Config, scenarios: list[str], names: list[str],
              noise_power: np.ndarray | None) -> list[SuiteBatch]:
    """With ``seeds = N`` > 1: one batch per controller (the costliest first) of its runs
    on seeds 1 … N − 1 (:func:`gtctlc.study.seeds.seeded_runs`)."""
    from gtctlc.study.seeds import seeded_runs

    runs = seeded_runs(cfg, scenarios)
    if not runs:
        return []
    power = None if noise_power is None else tuple(float(x) for x in noise_power)
    by_cost = sorted(names, key=lambda n: -family(cfg.controller(n).type).cost)
    return [SuiteBatch(cfg, n, tuple(s for s, _ in runs), seeds=tuple(k for _, k in runs),
                       noise_power=power) for n in by_cost]


def _file(batch: SuiteBatch, outcomes: list[tuple[Trace, RunFailure | None]], runs: Runs,
          progress: Progress) -> None:
    seeds = batch.seeds or (0,) * len(batch.scenarios)
    for scenario, seed, outcome in zip(batch.scenarios, seeds, outcomes, strict=True):
        runs[(scenario, batch.controller) + ((seed,) if seed else ())] = outcome
        if batch.counted and scenario not in batch.twins:
            label = f"{scenario}/{batch.controller}" + (f"/seed {seed}" if seed else "")
            progress.step(outcome[1] is None, label=label,
                          note="diverged" if outcome[1] else "ok")
