"""The paper suite's analysis phase (:func:`gtctlc.study.suite_analysis.analyse`) beside
its simulation, in process CPU time (best of ``repeats``, interleaved).

The analysis computes what the runs mean once they are in: metrics, designs, the
paper's evidence and the comparison. Its cost is the evidence's simulations: the
decoupled large-signal models of GTFSMC and GTCTLC (10 s at 1 kHz each) and GTCTLC's
K_v search (a grid batch of 13 runs, then regula-falsi runs, then one run over the
suite's horizon). Reported:

* the suite's simulation, serially (``run_suite`` on 1 worker, less its analysis);
* the analysis serially, and as it was before the decoupled models were one batch
  (each law's model alone: :func:`~gtctlc.analysis.decoupled_step.decoupled_step`, the
  same operations per law as the loop before it, bit for bit) and before the nominal
  rest offset was shared with the robustness evidence;
* on 2 workers (what ``gtctlc run paper`` does): the CPU time of this process and of the
  longest simulation task on a worker, whose maximum bounds the analysis's wall time on
  an idle machine (the tasks overlap this process's part).

Target (issue 26): the analysis on 2 workers ≤ half the suite's simulation on 2 workers
(its serial CPU time / 2, the best the simulation can do there).
"""

from __future__ import annotations

import math
import time
import warnings

from benchmarks import paper_config, verdict

TARGET = 0.5  # the analysis's bound on 2 workers / (the simulation's CPU time / 2)


def _timed_task(task):
    """An evidence task on a worker, with its CPU time there [s]."""
    from gtctlc.study.cache import experiment_for
    from gtctlc.study.evidence import run_evidence_task

    exp = experiment_for(task.config)
    t0 = time.process_time()
    run_evidence_task(exp, task)
    return task.kind, time.process_time() - t0


def _before(result) -> float:
    """CPU seconds of the analysis's parts as they ran before: each law's decoupled model
    alone, the nominal rest offsets computed twice (the rest as today)."""
    from gtctlc.analysis.decoupled_step import decoupled_step
    from gtctlc.analysis.static_offset import static_offset
    from gtctlc.errors import ArgumentError
    from gtctlc.study.evidence import evidence_tasks, run_evidence_task
    from gtctlc.study.suite_analysis import analyse

    exp = result.experiment
    steps = [t for t in (*result.twins, *result.traces) if t.scenario == "step"]
    t0 = time.process_time()
    analyse(result)
    today = time.process_time() - t0
    t0 = time.process_time()
    for task in evidence_tasks(exp, steps):
        if task.kind == "decoupled":
            run_evidence_task(exp, task)
    batched = time.process_time() - t0
    t0 = time.process_time()
    for name in evidence_tasks(exp, steps)[-1].controllers:
        decoupled_step(exp.controller(name), exp.robot, exp.reference, exp.settings, exp.home)
    if "disturbance" in result.scenarios():
        for tr in steps:  # the nominal rest offset, again
            try:
                static_offset(exp.controller(tr.controller), tr.q_d[-1], exp.robot.gravity)
            except ArgumentError:
                pass
    alone = time.process_time() - t0
    return today - batched + alone


def run(quick: bool = False, repeats: int = 2) -> dict:
    from gtctlc.study.evidence import evidence_tasks
    from gtctlc.study.executors import ProcessExecutor
    from gtctlc.study.experiment import WORKER_MODULES, build_experiment
    from gtctlc.study.suite import run_suite
    from gtctlc.study.suite_analysis import analyse

    cfg = paper_config(quick)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exp = build_experiment(cfg)
        best = dict.fromkeys(("suite", "analysis", "before", "main_on_2", "task_on_2"),
                             math.inf)
        with ProcessExecutor(2, preload=WORKER_MODULES) as pool:
            pool.start()
            for _ in range(1 if quick else repeats):
                t0 = time.process_time()
                result = run_suite(exp, workers=1)
                best["suite"] = min(best["suite"], time.process_time() - t0)
                t0 = time.process_time()
                analyse(result)
                best["analysis"] = min(best["analysis"], time.process_time() - t0)
                best["before"] = min(best["before"], _before(result))
                t0 = time.process_time()
                analyse(result, pool)
                best["main_on_2"] = min(best["main_on_2"], time.process_time() - t0)
                steps = [t for t in (*result.twins, *result.traces) if t.scenario == "step"]
                tasks = pool.map(_timed_task, evidence_tasks(exp, steps))
                best["task_on_2"] = min(best["task_on_2"], max(s for _, s in tasks))
    simulation = best["suite"] - best["analysis"]
    on_2 = max(best["main_on_2"], best["task_on_2"])
    return {"name": "analysis", "duration_s": cfg.simulation.duration,
            "simulation_cpu_s": simulation, "analysis_cpu_s": best["analysis"],
            "before_cpu_s": best["before"], "main_on_2_cpu_s": best["main_on_2"],
            "longest_task_cpu_s": best["task_on_2"], "on_2_bound_s": on_2,
            "ratio": on_2 / (simulation / 2), "target": TARGET,
            "met": on_2 / (simulation / 2) <= TARGET}


def report(result: dict) -> str:
    sim, on_2 = result["simulation_cpu_s"], result["on_2_bound_s"]
    return (f"Paper suite's analysis (runs of {result['duration_s']:g} s), CPU time:\n"
            f"  the simulation serially {sim:.2f} s; the analysis serially "
            f"{result['analysis_cpu_s']:.2f} s ({result['analysis_cpu_s'] / sim:.2f}× the "
            f"simulation),\n  before its decoupled models were one batch "
            f"{result['before_cpu_s']:.2f} s\n"
            f"  on 2 workers: this process {result['main_on_2_cpu_s']:.2f} s, the longest "
            f"task {result['longest_task_cpu_s']:.2f} s (the K_v search, a chain of runs)\n"
            f"  the analysis on 2 workers ≥ {on_2:.2f} s: {result['ratio']:.2f}× the "
            f"simulation's {sim / 2:.2f} s there (target ≤ {TARGET:g})  "
            f"{verdict(result['ratio'], TARGET)}")


if __name__ == "__main__":
    print(report(run()))
