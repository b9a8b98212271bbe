"""The cost of ``gtctlc bench``: the PUMA bench against its run-steps at the batched floor,
and on 2 worker processes against 1.

* **Floor.** The engine's cost of one run-step in a large batch of the same controllers:
  the bench's own block shape (every controller × ``levels`` members) on the nominal
  plant of the step task, no disturbance, nothing judged; CPU time per member-step, the
  best of 3. The bench's cost is its serial CPU time (building the tasks, the signal
  run, every block, the verdicts) over its run-steps (runs × (N + 1)); the ratio to the
  floor is what the bench adds to bare simulation: the mass and payload criteria's
  per-level plants (each level a model of its own, stepped apart), the noise and pushes,
  the metrics and health of every run. Target (issue 29): ≤ 1.5.
* **Workers.** The same bench on 1 and on 2 warm local processes, back to back (the
  executor's wall time), repeated in pairs; the speed-up is the median of the pairs'
  ratios. Target (issue 29): ≥ 1.8 (the machine's own 2-process ceiling is in
  ``bench_sweep``).

The rows must be identical on every backend.

    python -m benchmarks.bench_robustness [--quick]    (from the repository root)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
import warnings

__all__ = ["report", "run"]

TARGET_FLOOR_RATIO = 1.5
TARGET_SPEEDUP = 1.8


def _config(quick: bool):
    import dataclasses

    from gtctlc import load_config

    cfg = load_config("puma_bench")
    if quick:
        cfg = dataclasses.replace(cfg, bench=dataclasses.replace(cfg.bench, duration=2.5,
                                                                 levels=3))
    return cfg


def _floor(cfg, repeats: int = 3) -> float:
    """CPU seconds per member-step of the bench's block shape on the nominal plant."""
    from gtctlc.bench.tasks import task_config
    from gtctlc.study.experiment import build_experiment, resolved_config, run_batch

    exp = build_experiment(task_config(resolved_config(build_experiment(cfg)), "step"))
    ctrls = [exp.controller(n) for n in exp.controller_names]
    members = [c for c in ctrls for _ in range(cfg.bench.levels)]
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        for _outcome in run_batch(exp, members, ["floor"] * len(members),
                                  [exp.robot] * len(members), [None] * len(members)):
            pass
        best = min(best, time.process_time() - t0)
    return best / (len(members) * (exp.settings.n_steps + 1))


def _serial(cfg) -> tuple[float, int, list]:
    from gtctlc.bench import run_bench
    from gtctlc.bench.tasks import run_duration

    t0 = time.process_time()
    result = run_bench(cfg)
    cpu = time.process_time() - t0
    steps = len(result.rows) * (run_duration(cfg) / cfg.simulation.control_dt + 1)
    return cpu, int(round(steps)), result.rows


def _workers(cfg, repeats: int) -> tuple[list[float], dict[int, list[float]], bool]:
    from gtctlc.bench import run_bench
    from gtctlc.study.executors import ProcessExecutor
    from gtctlc.study.experiment import WORKER_MODULES

    times: dict[int, list[float]] = {1: [], 2: []}
    rows = {}
    with ProcessExecutor(1, preload=WORKER_MODULES) as ex1, \
            ProcessExecutor(2, preload=WORKER_MODULES) as ex2:
        pools = {1: ex1, 2: ex2}
        for _ in range(repeats):
            for w, ex in pools.items():
                r = run_bench(cfg, executor=ex)
                times[w].append(r.seconds)
                rows[w] = repr(r.rows)
    ratios = [a / b for a, b in zip(times[1], times[2], strict=True)]
    return ratios, times, rows[1] == rows[2]


def run(quick: bool = False) -> dict:
    """Time the PUMA bench serially against its floor, and on 1 and 2 processes.

    Args:
        quick: 3 levels of 2.5 s runs instead of 11 of 4 s (a smoke test).
    """
    from gtctlc import PhysicalInertiaWarning
    from gtctlc.bench.tasks import run_duration
    from gtctlc.errors import GainSofteningWarning

    warnings.simplefilter("ignore", PhysicalInertiaWarning)
    warnings.simplefilter("ignore", GainSofteningWarning)
    cfg = _config(quick)
    out: dict = {"name": "robustness", "load_before": os.getloadavg()[0],
                 "levels": cfg.bench.levels, "duration_s": run_duration(cfg),
                 "controllers": len(cfg.controllers)}
    floor = _floor(cfg)
    cpu, steps, rows = _serial(cfg)
    ratios, times, same = _workers(cfg, 1 if quick else 3)
    out.update(runs=len(rows), run_steps=steps, floor_us_per_run_step=round(floor * 1e6, 3),
               bench_cpu_s=round(cpu, 3),
               bench_us_per_run_step=round(cpu / steps * 1e6, 3),
               floor_ratio=round(cpu / (steps * floor), 3),
               target_floor_ratio=TARGET_FLOOR_RATIO,
               wall_1_worker_s=[round(t, 3) for t in times[1]],
               wall_2_workers_s=[round(t, 3) for t in times[2]],
               speedup=round(statistics.median(ratios), 3), target_speedup=TARGET_SPEEDUP,
               rows_identical=same, load_after=os.getloadavg()[0])
    return out


def report(result: dict) -> str:
    r = result
    floor_ok = "ok" if r["floor_ratio"] <= TARGET_FLOOR_RATIO else "MISSED"
    speed_ok = "ok" if r["speedup"] >= TARGET_SPEEDUP else "MISSED"
    return "\n".join([
        f"Robustness bench (puma_bench: {r['controllers']} controllers, {r['levels']} levels, "
        f"{r['duration_s']:g} s runs, {r['runs']} runs; load {r['load_before']:.1f} → "
        f"{r['load_after']:.1f}):",
        f"  serial CPU {r['bench_cpu_s']:.1f} s = {r['bench_us_per_run_step']:.2f} µs per "
        f"run-step; the batched floor {r['floor_us_per_run_step']:.2f} µs: "
        f"{r['floor_ratio']:.2f}× (target ≤ {TARGET_FLOOR_RATIO}) {floor_ok}",
        f"  1 worker {min(r['wall_1_worker_s']):.1f} s, 2 workers "
        f"{min(r['wall_2_workers_s']):.1f} s (best): {r['speedup']:.2f}× (median of pairs; "
        f"target ≥ {TARGET_SPEEDUP}) {speed_ok}; rows identical: {r['rows_identical']}"])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="3 levels of 2.5 s runs")
    res = run(quick=p.parse_args().quick)
    print(report(res))
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
