"""The paper suite (6 controllers × 3 scenarios × 10 s at 1 kHz) wall time, by phase.

Runs what ``gtctlc run`` runs (:func:`gtctlc.study.run.run_and_write`) on the shipped paper
config into a temporary folder and reports the wall time, split into simulation, analysis and
writing, and writing into tables and traces, the comparison animations and figures (drawn on the
worker processes at the same time as the other two, so those parts overlap).
Beside it, the suite's runs simulated serially in this process (process CPU time, best
of ``repeats``, interleaved): the simulation phase of ``run_suite(exp, workers=1)`` (its
``timings["simulation_cpu"]``, not the analysis; the plan of
:mod:`gtctlc.study.suite_runs`: the signal run alone, then one batch of every other run),
of which the lone signal run (the same run, timed apart), and one by one through the loop
before the batched engine (``benchmarks/legacy.py``), and what they would cost at the
engine's batched rate: the runs × the suite's steps × each family's cost per run-step in
a batch of 64 on the nominal arm (measured here, 1000 steps). Targets: the whole suite
≤ 10 s on this machine (issue 6); its simulation no slower than today's loop (issue 14);
its simulation ≤ 1.5 × the batched rate, and its writing no longer than its simulation
(wall times of ``gtctlc run``; issue 26).
"""

from __future__ import annotations

import math
import tempfile
import time
import warnings
from pathlib import Path

from benchmarks import verdict

TARGET_S = 10.0
TARGET_BATCHED = 1.5  # the suite's simulation × its runs at the batched cost (B = 64)


def _simulation_side_by_side(cfg, repeats: int) -> dict:
    """CPU seconds of the suite's runs: the engine's simulation phase (serially), the lone
    signal run in it, and today's loop, one by one."""
    from benchmarks.legacy import legacy_controller, legacy_simulate
    from gtctlc import run_suite
    from gtctlc.study.experiment import build_experiment, run_one

    exp = build_experiment(cfg)
    signal = exp.config.scenarios.disturbance.signal_controller
    alone = cfg.simulation.duration == cfg.horizon  # the signal run is in the suite's plan
    cpu: dict[str, float] = {}
    suite = run_suite(exp, workers=1)
    noise = {name: suite.trace("disturbance", name).tau_dist for name in suite.controllers()}

    def today() -> None:
        for scenario in suite.scenarios():
            for name in suite.controllers():
                legacy_simulate(exp.plant(scenario), legacy_controller(exp.controller(name)),
                                exp.reference, exp.settings, exp.home,
                                noise[name] if scenario == "disturbance" else None, scenario)

    def engine() -> None:  # the simulation phase only (the analysis is timed apart)
        cpu["engine"] = run_suite(exp, workers=1).timings["simulation_cpu"]

    def signal_run() -> None:  # in the suite's plan at its own horizon (else apart, once)
        t0 = time.process_time()
        if alone:
            run_one(exp, "step", signal, exp.robot)
        cpu["signal"] = time.process_time() - t0

    def loop() -> None:
        t0 = time.process_time()
        today()
        cpu["today"] = time.process_time() - t0

    best = {"engine": math.inf, "signal": math.inf, "today": math.inf}
    for _ in range(repeats):
        for key, fn in (("engine", engine), ("signal", signal_run), ("today", loop)):
            fn()
            best[key] = min(best[key], cpu[key])
    batched = _batched_cost(exp, repeats)
    runs = len(suite.traces)
    at_batched = sum(batched[tr.controller] for tr in suite.traces) * (exp.settings.n_steps + 1)
    return {"engine_cpu_s": best["engine"], "today_cpu_s": best["today"],
            "signal_cpu_s": best["signal"], "ratio": best["engine"] / best["today"],
            "runs": runs, "batched_us_per_run_step": {k: v * 1e6 for k, v in batched.items()},
            "at_batched_cpu_s": at_batched, "batched_ratio": best["engine"] / at_batched,
            "signal_in_plan": alone, "rest_batched_ratio": (best["engine"] - best["signal"]) / (
                at_batched - alone * batched[signal] * (exp.settings.n_steps + 1))}


def _batched_cost(exp, repeats: int, B: int = 64, steps: int = 1000) -> dict[str, float]:
    """Each controller's CPU time per run-step [s] in a batch of B on the nominal arm."""
    import dataclasses

    from gtctlc.sim import simulate_batch

    s = dataclasses.replace(exp.settings, duration=steps * exp.settings.control_dt)
    best = {}
    for name in exp.controller_names:
        ctrl, best[name] = exp.controller(name), math.inf
        for _ in range(repeats):
            t0 = time.process_time()
            simulate_batch(exp.robot, [ctrl] * B, exp.reference, s, q0=exp.home)
            best[name] = min(best[name], (time.process_time() - t0) / (B * (s.n_steps + 1)))
    return best


def run(quick: bool = False, repeats: int = 2) -> dict:
    from gtctlc import load_config, run_and_write

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cfg = load_config("paper")
        if quick:
            cfg = cfg.with_duration(2.0)
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            result, _ = run_and_write(cfg, Path(tmp) / "run")  # what `gtctlc run` does
            total = time.perf_counter() - t0
        side = _simulation_side_by_side(cfg, 1 if quick else repeats)
    phases = {k: result.timings.get(k, 0.0) for k in ("simulation", "analysis", "writing",
                                                        "tables", "animations", "figures")}
    return {"name": "suite", "duration_s": cfg.simulation.duration, "total_s": total,
            "phases": phases, "target": TARGET_S, "met": total <= TARGET_S,
            "simulation_serial": side}


def report(result: dict) -> str:
    total = verdict(result["total_s"], TARGET_S)
    phases = ", ".join(f"{k} {v:.2f} s" for k, v in result["phases"].items())
    side = result["simulation_serial"]
    rates = ", ".join(f"{k} {v:.2f}" for k, v in side["batched_us_per_run_step"].items())
    sim, writing = result["phases"]["simulation"], result["phases"]["writing"]
    first, batch = ((f"the signal run alone {side['signal_cpu_s']:.2f} s, then ",
                     f"the other {side['runs'] - 1}") if side["signal_in_plan"] else
                    ("", f"all {side['runs']}; the signal run at the config's horizon apart"))
    return (f"Paper suite ({side['runs']} runs of {result['duration_s']:g} s), target ≤ "
            f"{TARGET_S:g} "
            f"s:\n  total {result['total_s']:.2f} s ({phases})  {total}\n"
            f"  writing {writing:.2f} s × its simulation {sim:.2f} s = {writing / sim:.2f} "
            f"(target ≤ 1)  {verdict(writing / sim, 1.0)}\n"
            f"  its runs serially, CPU time of the simulation phase: the engine "
            f"{side['engine_cpu_s']:.2f} s ({first}one batch of {batch}), today's loop "
            f"{side['today_cpu_s']:.2f} s ({side['ratio']:.2f}× today's; target ≤ 1)  "
            f"{verdict(side['ratio'], 1.0)}\n"
            f"  the same {side['runs']} runs at the batched rate (B = 64, µs per run-step: "
            f"{rates}): {side['at_batched_cpu_s']:.2f} s; the suite {side['batched_ratio']:.2f}× "
            f"that (target ≤ {TARGET_BATCHED:g}; its mixed batch alone "
            f"{side['rest_batched_ratio']:.2f}×: each family's law on a few members per "
            f"sample)  {verdict(side['batched_ratio'], TARGET_BATCHED)}")


if __name__ == "__main__":
    print(report(run()))
