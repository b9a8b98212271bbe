"""The paper suite (6 controllers × 3 scenarios × 10 s at 1 kHz) wall time, by phase.

Runs what ``gtctlc run`` runs (:func:`gtctlc.study.run.run_and_write`) on the shipped paper
config into a temporary folder and reports the wall time, split into simulation, analysis and
writing, and writing into tables and traces, the comparison animations and figures (drawn on the
worker processes at the same time as the other two, so those parts overlap).
Beside it, the suite's 18 runs simulated serially in this process (process CPU time, best
of ``repeats``, interleaved): through ``run_suite`` (the engine: one batch per controller)
and one by one through the loop before the batched engine (``benchmarks/legacy.py``), and
what they would cost at the engine's batched rate: 18 runs × the suite's steps × each
family's cost per run-step in a batch of 64 on the nominal arm (measured here, 1000 steps).
Targets: the whole suite ≤ 10 s on this machine (issue 6); its simulation no slower than
today's loop (issue 14); its simulation ≤ 1.5 × the batched rate, and its writing no
longer than its simulation (wall times of ``gtctlc run``; issue 26).
"""

from __future__ import annotations

import math
import tempfile
import time
import warnings
from pathlib import Path

from benchmarks import verdict

TARGET_S = 10.0
TARGET_BATCHED = 1.5  # the suite's simulation × 18 runs at the batched cost (B = 64)


def _simulation_side_by_side(cfg, repeats: int) -> dict:
    """CPU seconds of the suite's runs: the engine (serially) and today's loop, one by one."""
    from benchmarks.legacy import legacy_controller, legacy_simulate
    from gtctlc import run_suite
    from gtctlc.study.experiment import build_experiment

    exp = build_experiment(cfg)
    suite = run_suite(exp, workers=1)
    noise = {name: suite.trace("disturbance", name).tau_dist for name in suite.controllers()}

    def today() -> None:
        for scenario in suite.scenarios():
            for name in suite.controllers():
                legacy_simulate(exp.plant(scenario), legacy_controller(exp.controller(name)),
                                exp.reference, exp.settings, exp.home,
                                noise[name] if scenario == "disturbance" else None, scenario)

    best = {"engine": math.inf, "today": math.inf}
    for _ in range(repeats):
        for key, fn in (("engine", lambda: run_suite(exp, workers=1)), ("today", today)):
            t0 = time.process_time()
            fn()
            best[key] = min(best[key], time.process_time() - t0)
    batched = _batched_cost(exp, repeats)
    runs = len(suite.traces)
    at_batched = sum(batched[tr.controller] for tr in suite.traces) * (exp.settings.n_steps + 1)
    return {"engine_cpu_s": best["engine"], "today_cpu_s": best["today"],
            "ratio": best["engine"] / best["today"], "runs": runs,
            "batched_us_per_run_step": {k: v * 1e6 for k, v in batched.items()},
            "at_batched_cpu_s": at_batched, "batched_ratio": best["engine"] / at_batched}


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
    return (f"Paper suite (6 × 3 runs of {result['duration_s']:g} s), target ≤ {TARGET_S:g} "
            f"s:\n  total {result['total_s']:.2f} s ({phases})  {total}\n"
            f"  writing {writing:.2f} s × its simulation {sim:.2f} s = {writing / sim:.2f} "
            f"(target ≤ 1)  {verdict(writing / sim, 1.0)}\n"
            f"  its runs serially, CPU time: the engine {side['engine_cpu_s']:.2f} s, today's "
            f"loop {side['today_cpu_s']:.2f} s ({side['ratio']:.2f}× today's)  "
            f"{verdict(side['ratio'], 1.0)}\n"
            f"  the same {side['runs']} runs at the batched rate (B = 64, µs per run-step: "
            f"{rates}): {side['at_batched_cpu_s']:.2f} s; the suite {side['batched_ratio']:.2f}× "
            f"that (target ≤ {TARGET_BATCHED:g}; the suite's plan is still a batch per "
            f"controller)  {verdict(side['batched_ratio'], TARGET_BATCHED)}")


if __name__ == "__main__":
    print(report(run()))
