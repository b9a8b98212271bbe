"""The evidence the comparison with the paper cites, per controller, for a suite.

Each controller's evidence is computed from its step run (or step twin) by the pure
functions of :mod:`gtctlc.analysis.paper_evidence`, on the controller as it ran (built
here, once, from the experiment), plus what only a simulation can say, for the
gain-tuned model-free laws whose step run succeeded: their decoupled large-signal models
(:func:`gtctlc.analysis.decoupled_step.decoupled_overshoots`, every such law one batch),
and for those with a K_v the K_v that gives the paper's claimed overshoot on this arm
(``kv_for_claim``, :func:`gtctlc.study.gain_search.gain_for_overshoot`). Those
simulations are :class:`EvidenceTask` s: :func:`simulated_evidence` starts them on an
executor's workers (each builds the Experiment once per process from the config, as the
suite's runs do: the same numbers) while this process computes the rest, or runs them
here. The result is data (:attr:`SuiteResult.paper_evidence
<gtctlc.study.suite_result.SuiteResult>`), which the comparison reads.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from gtctlc.analysis.paper_evidence import (
    CLAIMED_OVERSHOOT,
    alpha_evidence,
    applied_intensity,
    robustness_evidence,
    search_horizon,
    step_evidence,
)
from gtctlc.controllers.registry import GAIN_TUNED, family

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.robot import Robot
    from gtctlc.sim.trace import Trace
    from gtctlc.study.experiment import Experiment

__all__ = ["EvidenceTask", "evidence_tasks", "simulated_evidence", "suite_evidence"]

#: Simulated evidence by controller name: the entries to add to its evidence.
Simulated = dict[str, dict]

#: The simulated entries, in the order the evidence keeps them (after α).
SIMULATED_KEYS = ("decoupled_overshoot_pct", "kv_for_claim")


class Simulations(NamedTuple):
    """The simulated evidence and the warnings its simulations issued on workers, as
    (message, category), to be issued again where the suite runs."""

    evidence: Simulated
    warnings: list[tuple[str, type[Warning]]]


@dataclass(frozen=True)
class EvidenceTask:
    """One simulation of the evidence (picklable for workers).

    Attributes:
        config: The (frozen) config; a worker builds its Experiment once.
        kind: ``"decoupled"`` (the decoupled models of ``controllers``, one batch) or
            ``"kv"`` (the K_v search of its one controller).
        controllers: The controllers' names in the config.
        horizon: The K_v search's horizon [s] (:func:`search_horizon`; None: the run's).
    """

    config: Config
    kind: str
    controllers: tuple[str, ...]
    horizon: float | None = None


def _simulates(exp: Experiment, trace: Trace) -> bool:
    """Whether a step run's controller gets simulated evidence: a gain-tuned model-free
    law whose run succeeded."""
    fam = family(exp.config.controller(trace.controller).type)
    return fam.role == GAIN_TUNED and not fam.uses_model and trace.success


def evidence_tasks(exp: Experiment, steps: Sequence[Trace]) -> list[EvidenceTask]:
    """The simulations the evidence of these step runs needs, the longest first: a K_v
    search per such law with a K_v (for a step reference), one batch of the decoupled
    models of all of them."""
    from gtctlc.sim.reference import Step

    laws = [tr for tr in steps if _simulates(exp, tr)]
    if not laws or not isinstance(exp.reference, Step):
        return []
    searches = [EvidenceTask(exp.config, "kv", (tr.controller,), search_horizon(tr))
                for tr in laws if "kv" in exp.controller(tr.controller).gains()]
    return [*searches, EvidenceTask(exp.config, "decoupled",
                                    tuple(tr.controller for tr in laws))]


def run_evidence_task(exp: Experiment, task: EvidenceTask) -> Simulated:
    """One task's evidence, by controller name, on ``exp`` (the task's config built)."""
    from gtctlc.analysis.decoupled_step import decoupled_overshoots
    from gtctlc.sim.reference import Step
    from gtctlc.study.gain_search import gain_for_overshoot

    if task.kind == "decoupled":
        assert isinstance(exp.reference, Step)  # evidence_tasks makes none otherwise
        ctrls = [exp.controller(n) for n in task.controllers]
        overshoots = decoupled_overshoots(ctrls, exp.robot, exp.reference, exp.settings,
                                          exp.home)
        return {n: {"decoupled_overshoot_pct": os_.tolist()}
                for n, os_ in zip(task.controllers, overshoots, strict=True)}
    (name,) = task.controllers
    target = CLAIMED_OVERSHOOT[GAIN_TUNED]
    kv, got = gain_for_overshoot(exp, exp.controller(name), target, horizon=task.horizon)
    return {name: {"kv_for_claim": {"target": target, "kv": kv.tolist(),
                                    "overshoot_pct": got.tolist()}}}


def _worker_task(task: EvidenceTask) -> tuple[Simulated, list[tuple[str, type[Warning]]]]:
    """A task in a worker (the Experiment built once per process and config), with the
    warnings it issued, to be issued again where the suite runs."""
    from gtctlc.study.cache import experiment_for

    exp = experiment_for(task.config)  # what building it says, the suite said already
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = run_evidence_task(exp, task)
    return out, [(str(w.message), w.category) for w in caught]


def _merged(parts: Sequence[Simulated]) -> Simulated:
    out: Simulated = {}
    for part in parts:
        for name, entries in part.items():
            out.setdefault(name, {}).update(entries)
    return out


def simulated_evidence(exp: Experiment, steps: Sequence[Trace],
                       executor=None) -> Future[Simulations]:
    """The simulated evidence of these step runs (:func:`evidence_tasks`), by controller.

    Args:
        exp: The experiment that ran.
        steps: Each controller's undisturbed step on the nominal arm.
        executor: An open executor with 2 or more workers: the tasks run there, started
            now, and the future is done when they are (a task's error is raised by its
            ``result()`` as :class:`~gtctlc.errors.TaskFailed`); otherwise they run here,
            before this returns.
    """
    tasks = evidence_tasks(exp, steps)
    if executor is None or executor.workers < 2 or not tasks:
        done: Future[Simulations] = Future()
        done.set_result(Simulations(_merged([run_evidence_task(exp, t) for t in tasks]), []))
        return done
    background = ThreadPoolExecutor(1)  # it waits for the workers; this process goes on
    try:
        return background.submit(_on_workers, executor, tasks)
    finally:
        background.shutdown(wait=False)


def _on_workers(executor, tasks: list[EvidenceTask]) -> Simulations:
    results = executor.map(_worker_task, tasks)
    return Simulations(_merged([part for part, _ in results]),
                       [w for _, caught in results for w in caught])


def suite_evidence(exp: Experiment, steps: Sequence[Trace], ran: Sequence[str],
                   disturbance: np.ndarray | None, plants: Mapping[str, Robot],
                   simulated: Future[Simulations] | None = None) -> dict[str, dict]:
    """Controller name → its evidence, for every controller with a step run in ``steps``.

    Args:
        exp: The experiment that ran.
        steps: Each controller's undisturbed step on the nominal arm.
        ran: The scenarios the suite ran (the disturbance's and model error's evidence
            only where they ran).
        disturbance: The shared noise of the disturbance scenario [N·m], or None.
        plants: The plant of each scenario that ran.
        simulated: :func:`simulated_evidence` of ``steps``, if started already (default:
            run here); what is not simulated is computed before waiting for it.
    """
    d = exp.config.scenarios.disturbance
    intensity = (applied_intensity(disturbance, d.sample_time, exp.settings.control_dt)
                 if "disturbance" in ran else None)
    perturbed = plants.get("model_error") if "model_error" in ran else None
    own, robust = {}, {}
    for tr in steps:
        ctrl = exp.controller(tr.controller)
        own[tr.controller] = step_evidence(
            ctrl, family(exp.config.controller(tr.controller).type).type, tr, exp.robot)
        if _simulates(exp, tr):
            own[tr.controller].update(alpha_evidence(ctrl, tr, exp.reference))
        robust[tr.controller] = robustness_evidence(
            ctrl, tr.q_d[-1], exp.robot, intensity, perturbed,
            offset=np.asarray(own[tr.controller]["rest_offset_rad"], dtype=float))
    sims = (simulated if simulated is not None else simulated_evidence(exp, steps)).result()
    for message, category in sims.warnings:
        warnings.warn(message, category, stacklevel=2)
    out = {}
    for name, evidence in own.items():
        entries = sims.evidence.get(name, {})
        out[name] = {**evidence, **{k: entries[k] for k in SIMULATED_KEYS if k in entries},
                     **robust[name]}
    return out
