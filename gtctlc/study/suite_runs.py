"""How a suite's runs are batched: one mixed batch of every controller's runs.

A member of a batch is one run, (controller, scenario, seed). The engine steps a batch
that mixes controller families (:mod:`gtctlc.sim.batch_laws`) and a member equals its
run alone, bit for bit, so the suite's numbers do not depend on the batching. The
disturbance's noise is scaled by the signal controller's undisturbed step run, so that
run goes first, alone (it counts as the suite's own step run when the suite has one);
then every other run, the seeded ones (``seeds = N``) included, as one batch in this
process, or as ``workers`` batches balanced by cost on an executor's workers. Splitting
the others in two (those that do not need the noise beside the signal run, then the
noisy ones) measured slower: each family's law is called once per sample per batch
(``benchmarks/bench_suite.py``). A batch larger than the memory left beside the suite's
traces allows is cut in chunks (:func:`batch_bytes_per_sample`).

Inside a batch the members are stepped by plant (one Pinocchio pool per plant), each
plant's members by law (:func:`gtctlc.sim.batch_laws.law_key`), the order of the laws
reversed on every other plant so that a family at the boundary stays contiguous; the
outcomes come back in the plan's order. A suite that runs the disturbance or the model
error without the step also runs each controller's step, as the *twin* those runs are
measured against (:mod:`gtctlc.analysis.pairs`), uncounted and apart from the suite's
runs. The batches run in this process (:func:`run_serially`) or on an executor's workers
(:func:`run_on`), with identical traces.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from gtctlc.config import Config
from gtctlc.config.scenario_registry import BUILTIN, Scenario, ensure_registered, scenario_row
from gtctlc.controllers.registry import family
from gtctlc.errors import TaskFailed
from gtctlc.progress import Progress
from gtctlc.robot import Robot
from gtctlc.sim import settings as sim_settings
from gtctlc.sim.batch_laws import law_key
from gtctlc.sim.realism import Realism
from gtctlc.sim.trace import Trace
from gtctlc.study.cache import experiment_for
from gtctlc.study.experiment import Experiment, RunFailure, run_batch

__all__ = ["Member", "Runs", "SuiteBatch", "batch_bytes_per_sample", "needs_twins", "noisy",
           "engine_order", "plan", "run_on", "run_serially", "run_suite_batch",
           "with_noise"]

#: Each run's (trace, failure or None), by (scenario, controller), or (scenario, controller,
#: seed) for seed k ≥ 1.
Runs = dict[tuple, tuple[Trace, RunFailure | None]]


class Member(NamedTuple):
    """One run of a suite batch.

    Attributes:
        controller: The controller's name in the config.
        scenario: The scenario's name.
        seed: 0, or seed k ≥ 1 of ``seeds = N``: the member runs on seed k's plant, or
            seed k's noise at the batch's ``noise_power``, and a realistic loop's sensor
            noises and jitter from seed k's own streams (:mod:`gtctlc.study.seeds`).
        counted: One of the suite's runs (a progress line); False for the signal run the
            suite did not ask for and the step run only as the twin of the others.
    """

    controller: str
    scenario: str
    seed: int = 0
    counted: bool = True

    @property
    def key(self) -> tuple:
        """Its key in :data:`Runs`."""
        return (self.scenario, self.controller) + ((self.seed,) if self.seed else ())


@dataclass(frozen=True)
class SuiteBatch:
    """Runs of several controllers, scenarios and seeds, as one batch (picklable).

    Attributes:
        config: The (frozen) config; a worker builds its Experiment once.
        members: The runs, in the plan's order (the order their outcomes are filed in).
        disturbance: The scenario-2 noise (N+1, n) [N·m] of the seed-0 noisy members.
        noise_power: The scenario-2 noise power per joint [N²·m²·s], for seeds k ≥ 1.
        rows: The registry rows of its scenarios beyond the paper's three (filled in), so
            that a worker process registers them before it runs them.
    """

    config: Config
    members: tuple[Member, ...]
    disturbance: np.ndarray | None = None
    noise_power: tuple[float, ...] | None = None
    rows: tuple[Scenario, ...] = ()

    def __post_init__(self) -> None:
        if not self.rows:
            object.__setattr__(self, "rows", tuple(
                scenario_row(s) for s in dict.fromkeys(m.scenario for m in self.members)
                if s not in BUILTIN))


def needs_twins(scenarios) -> bool:
    """Whether a suite of these scenarios runs each controller's step as a twin: one of
    them is compared against the step (its registry row's ``twin``), which is not among
    them."""
    return "step" not in scenarios and any(scenario_row(s).twin == "step" for s in scenarios)


def noisy(scenarios) -> list[str]:
    """Those of these scenarios that apply the suite's noise (their rows')."""
    return [s for s in scenarios if scenario_row(s).disturbance == "noise"]


def batch_bytes_per_sample(joints: int, measured: bool = False) -> int:
    """Memory one member of a batch needs while the engine runs it, per control sample
    [bytes], beside its Trace: the state (2n float64), the commanded and applied torques
    (2n), its noise (n), and in a realistic loop (``measured``) the loop's arrays
    (:func:`~gtctlc.sim.settings.loop_bytes_per_sample`: the sensed state, the sensor
    noise, the jitter and the clipping flags)."""
    return 8 * 5 * joints + (sim_settings.loop_bytes_per_sample(joints) if measured else 0)


def plan(exp: Experiment, scenarios: list[str], names: list[str], workers: int = 1
         ) -> tuple[list[SuiteBatch], list[SuiteBatch]]:
    """The batches before the noise is known, and those that need it (without it yet).

    The signal controller's undisturbed step run goes first, alone, when the noise needs
    it: when the config gives no ``signal_power`` and the suite runs over its own horizon.
    Every other run (the seeded ones included) follows in one batch, or in ``workers``
    batches of about equal cost (a member costs its family's rank + 1: every member runs
    the same steps). Without ``step`` among the scenarios, each controller also runs its
    step as the twin of its disturbance and model-error runs (the signal run is the
    signal controller's).
    """
    cfg = exp.config
    d = cfg.scenarios.disturbance
    signal = None
    if noisy(scenarios) and d.signal_power is None and cfg.simulation.duration == cfg.horizon:
        signal = Member(d.signal_controller, "step",
                        counted="step" in scenarios and d.signal_controller in names)
    rest = _members(cfg, scenarios, names, signal)
    first = [] if signal is None else [SuiteBatch(cfg, (signal,))]
    limit = _batch_limit(exp, len(rest) + len(first), -(-len(rest) // max(1, len(names))))
    return first, [SuiteBatch(cfg, tuple(chunk)) for part in _balanced(cfg, rest, workers)
                   for chunk in _chunks(part, limit)]


def _members(cfg: Config, scenarios: list[str], names: list[str],
             signal: Member | None) -> list[Member]:
    """Every run but the signal run: controller by controller (the costliest first), its
    step twin, its scenarios, then the seeded runs of every controller."""
    from gtctlc.study.seeds import seeded_runs

    by_cost = sorted(names, key=lambda n: -family(cfg.controller(n).type).cost)
    twin = needs_twins(scenarios)
    out = []
    for n in by_cost:
        if twin and not (signal is not None and n == signal.controller):
            out.append(Member(n, "step", counted=False))
        out += [Member(n, s) for s in scenarios
                if not (signal is not None and signal.counted and (n, s) == (
                    signal.controller, signal.scenario))]
    seeded = seeded_runs(cfg, scenarios)
    return out + [Member(n, s, k) for n in by_cost for s, k in seeded]


def _balanced(cfg: Config, members: list[Member], workers: int) -> list[list[Member]]:
    """The members in ``workers`` parts of about equal cost (each kept in plan order),
    the costliest part first; one part when serial."""
    if workers <= 1 or len(members) <= 1:
        return [members] if members else []
    cost = [family(cfg.controller(m.controller).type).cost + 1 for m in members]
    parts: list[list[int]] = [[] for _ in range(min(workers, len(members)))]
    load = [0] * len(parts)
    for b in sorted(range(len(members)), key=lambda b: -cost[b]):  # longest first
        p = load.index(min(load))
        parts[p].append(b)
        load[p] += cost[b]
    order = sorted(range(len(parts)), key=lambda p: -load[p])
    return [[members[b] for b in sorted(parts[p])] for p in order]


def _batch_limit(exp: Experiment, runs: int, least: int) -> int:
    """Most members per batch: what the memory bound leaves beside the suite's ``runs``
    traces, and never fewer than ``least`` (a controller's runs: the batch of the plan
    before the mixed batch, so that no suite needs more memory than it did then)."""
    n, measured = exp.robot.nv, exp.config.realistic
    samples = exp.settings.n_steps + 1
    held = runs * samples * sim_settings.trace_bytes_per_sample(n, measured)
    spare = sim_settings.MEMORY_BOUND - held
    return max(least, int(spare // (samples * batch_bytes_per_sample(n, measured))))


def _chunks(members: list[Member], size: int) -> list[list[Member]]:
    return [members[i:i + size] for i in range(0, len(members), size)]


def run_suite_batch(exp: Experiment, batch: SuiteBatch) -> list[tuple[Trace, RunFailure | None]]:
    """Simulate one batch: (trace, failure or None) per member, in the batch's order.

    The members sharing a plant (scenario and seed) share one Robot (one Pinocchio pool)
    and run next to each other, each law's members contiguous (:func:`engine_order`).
    """
    members = batch.members
    built: dict[tuple[str, int], Robot] = {}
    robots = []
    for m in members:
        if (m.scenario, m.seed) not in built:
            built[m.scenario, m.seed] = exp.plant(m.scenario, m.seed)
        robots.append(built[m.scenario, m.seed])
    ctrls = [exp.controller(m.controller) for m in members]
    order = engine_order([law_key(c) for c in ctrls], [id(r) for r in robots])
    outcomes = run_batch(exp, [ctrls[b] for b in order], [members[b].scenario for b in order],
                         [robots[b] for b in order],
                         [_noise(exp, batch, members[b].seed)
                          if noisy([members[b].scenario]) else None for b in order],
                         _loops(exp, [members[b] for b in order]))
    filed: list = [None] * len(members)
    for b, outcome in zip(order, outcomes, strict=True):
        filed[b] = outcome
    return filed


def engine_order(laws: Sequence[Hashable], plants: Sequence[Hashable]) -> list[int]:
    """The order members are stepped in: by plant (first met first), each plant's members
    by law (first met first; reversed on every other plant, so that the law at the
    boundary runs its members of both plants contiguously), then as given.

    Args:
        laws: Each member's law key (:func:`gtctlc.sim.batch_laws.law_key`).
        plants: Each member's plant (any key: members with equal keys share a plant).

    Returns:
        The members' indices in stepping order.
    """
    plant_rank: dict[Hashable, int] = {}
    law_rank: dict[Hashable, int] = {}
    keys = []
    for b, (law, plant) in enumerate(zip(laws, plants, strict=True)):
        p = plant_rank.setdefault(plant, len(plant_rank))
        g = law_rank.setdefault(law, len(law_rank))
        keys.append((p, -g if p % 2 else g, b))
    return [b for *_, b in sorted(keys)]


def _noise(exp: Experiment, batch: SuiteBatch, seed: int) -> np.ndarray | None:
    """A disturbance member's noise: the batch's (seed 0), or seed k's, drawn here."""
    if seed == 0:
        return batch.disturbance
    from gtctlc.study.seeds import noise_seed

    return exp.noise(batch.noise_power, noise_seed(exp.config.seed, seed))


def _loops(exp: Experiment, members: list[Member]) -> list[Realism] | None:
    """Each member's digital loop, seed k's own streams for seed k ≥ 1
    (:func:`gtctlc.study.seeds.seeded_loop`); None (each scenario's) without seeds."""
    if not any(m.seed for m in members):
        return None
    from gtctlc.study.seeds import seeded_loop

    return [seeded_loop(exp.config.realism_for(m.scenario), m.seed) for m in members]


def _run_task(batch: SuiteBatch) -> list[tuple[Trace, RunFailure | None]]:
    """A batch in a worker (the Experiment built once per process and config)."""
    ensure_registered(batch.rows)
    return run_suite_batch(experiment_for(batch.config), batch)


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


def with_noise(batches: list[SuiteBatch], noise: np.ndarray,
               power: np.ndarray | None = None) -> list[SuiteBatch]:
    """The batches with the scenario-2 noise (seed 0) and its power per joint
    [N²·m²·s] (for the seeded members' own noise) filled in."""
    p = None if power is None else tuple(float(x) for x in power)
    return [dataclasses.replace(b, disturbance=noise, noise_power=p) for b in batches]


def _file(batch: SuiteBatch, outcomes: list[tuple[Trace, RunFailure | None]], runs: Runs,
          progress: Progress) -> None:
    for m, outcome in zip(batch.members, outcomes, strict=True):
        runs[m.key] = outcome
        if m.counted:
            label = f"{m.scenario}/{m.controller}" + (f"/seed {m.seed}" if m.seed else "")
            progress.step(outcome[1] is None, label=label,
                          note="diverged" if outcome[1] else "ok")
