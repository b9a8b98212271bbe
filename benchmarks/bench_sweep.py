"""Sweep throughput [run-steps/s] on 1 and 2 worker processes, at n = 12 and n = 100 plants.

A run is one controller on one Monte Carlo plant (paper config, all six controllers,
disturbance on); a run-step is one control period of one run. Each backend first runs a
small warm-up sweep (workers started, Experiment built); the timed sweep, repeated,
gives the wall time (best and median; the machine is shared, the best repeat is the one
least disturbed). Beside it:

* a CPU-time account of the same blocks (each task reports its process CPU time): the
  1-worker CPU time over the busiest 2-worker process's, a speed-up that other jobs on
  the machine do not change;
* per core, against the loop before the batched engine: the same 72 runs (n = 12, 1 s)
  through ``benchmarks/legacy.py`` one by one, and as the sweep's blocks serially.

The wall time is the executor's (``SweepResult.seconds``: the tasks, from the first sent
to the last back); before it a sweep makes the signal controller's step run over the
config's own 10 s horizon, which sets the noise power (one run, in the calling process).

The tables must be identical on every backend. Target (issue 14): the 100-plant sweep at
least 1.8× faster on 2 cores than on 1.

    python -m benchmarks.bench_sweep [--quick]    (from the repository root)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
import warnings

__all__ = ["report", "run"]

TARGET_SPEEDUP = 1.8


def _timed_block(block):
    """A sweep task that also reports its worker and CPU time (the benchmark's account)."""
    from gtctlc.study.sweep import run_block

    t0 = time.process_time()
    run_block(block)
    return os.getpid(), time.process_time() - t0


def _cpu_account(cfg, n: int, executor) -> float:
    """CPU seconds of the busiest worker over the sweep's blocks."""
    from gtctlc import SweepSpec
    from gtctlc.study.batching import batch_limit, blocks
    from gtctlc.study.cache import build_and_cache
    from gtctlc.study.plants import draw_plants
    from gtctlc.study.sweep import SweepBlock, signal_noise_power

    exp = build_and_cache(cfg)
    plants = draw_plants(cfg, SweepSpec(n=n), exp.robot.nv)
    power = signal_noise_power(exp)
    tasks = [SweepBlock(cfg, tuple((i, plants[i]) for i in b), tuple(exp.controller_names),
                        power)
             for b in blocks(n, executor.workers, batch_limit(exp.settings, exp.robot.nv))]
    per_worker: dict[int, float] = {}
    for pid, cpu in executor.map(_timed_block, tasks):
        per_worker[pid] = per_worker.get(pid, 0.0) + cpu
    return max(per_worker.values())


def _backend(cfg, n: int, workers: int, repeats: int) -> tuple[dict, object]:
    from gtctlc import SweepSpec, run_sweep
    from gtctlc.study.executors import ProcessExecutor
    from gtctlc.study.experiment import WORKER_MODULES

    with ProcessExecutor(workers, preload=WORKER_MODULES) as ex:
        t0 = time.perf_counter()
        run_sweep(cfg, SweepSpec(n=2 * workers), executor=ex)  # warm-up
        cold = time.perf_counter() - t0
        times = []
        for _ in range(repeats):
            result = run_sweep(cfg, SweepSpec(n=n), executor=ex)
            times.append(result.seconds)
        cpu = _cpu_account(cfg, n, ex)
    steps = result.finished_runs * (cfg.simulation.n_steps + 1)
    return {"runs": result.finished_runs, "run_steps": steps,
            "best_seconds": round(min(times), 3),
            "run_steps_per_s": round(steps / min(times)),
            "median_run_steps_per_s": round(steps / statistics.median(times)),
            "busiest_worker_cpu_s": round(cpu, 3), "warm_up_seconds": round(cold, 3)}, result


def _per_core(cfg, n: int) -> dict:
    """The same runs one by one through the legacy loop, and as the sweep's blocks serially
    (the signal run that sets the noise power, common to both, made beforehand)."""
    from benchmarks.legacy import legacy_controller, legacy_simulate
    from gtctlc import SweepSpec
    from gtctlc.study.batching import batch_limit, blocks
    from gtctlc.study.cache import build_and_cache
    from gtctlc.study.plants import draw_plants
    from gtctlc.study.sweep import SweepBlock, plant_noise, run_block, signal_noise_power

    exp = build_and_cache(cfg)
    plants = draw_plants(cfg, SweepSpec(n=n), exp.robot.nv)
    power = signal_noise_power(exp)
    tasks = [SweepBlock(cfg, tuple((i, plants[i]) for i in b), tuple(exp.controller_names),
                        power) for b in blocks(n, 1, batch_limit(exp.settings, exp.robot.nv))]
    t0 = time.process_time()
    for task in tasks:
        run_block(task)
    after = time.process_time() - t0
    t0 = time.process_time()
    for p in plants:
        robot, noise = p.build(exp), plant_noise(exp, p, power)
        for name in exp.controller_names:
            legacy_simulate(robot, legacy_controller(exp.controller(name)), exp.reference,
                            exp.settings, exp.home, noise)
    before = time.process_time() - t0
    steps = n * len(exp.controller_names) * (exp.settings.n_steps + 1)
    return {"plants": n, "duration_s": cfg.simulation.duration,
            "today_run_steps_per_cpu_s": round(steps / before),
            "engine_run_steps_per_cpu_s": round(steps / after),
            "ratio": round(before / after, 2)}


def run(quick: bool = False) -> dict:
    """Time the sweeps on 1 and 2 local processes, and the per-core comparison.

    Args:
        quick: Short horizons and fewer plants (a smoke test, noisier numbers).
    """
    from gtctlc import PhysicalInertiaWarning, load_config

    warnings.simplefilter("ignore", PhysicalInertiaWarning)
    cases = ((6, 0.3), (12, 0.3)) if quick else ((12, 3.0), (100, 1.0))
    repeats = 1 if quick else 3
    out: dict = {"name": "sweep", "load_before": os.getloadavg()[0], "cases": [],
                 "target_speedup": TARGET_SPEEDUP}
    for n, duration in cases:
        cfg = load_config("paper").with_duration(duration)
        case: dict = {"plants": n, "duration_s": duration}
        tables = []
        for workers in (1, 2):
            case[f"workers_{workers}"], result = _backend(cfg, n, workers, repeats)
            tables.append(result.table)  # type: ignore[attr-defined]
        w1, w2 = case["workers_1"], case["workers_2"]
        case["speedup_wall"] = round(w1["best_seconds"] / w2["best_seconds"], 3)
        case["speedup_cpu"] = round(w1["busiest_worker_cpu_s"] / w2["busiest_worker_cpu_s"], 3)
        case["tables_identical"] = tables[0].equals(tables[1])
        out["cases"].append(case)
    quick_cfg = load_config("paper").with_duration(0.3 if quick else 1.0)
    out["per_core"] = _per_core(quick_cfg, 6 if quick else 12)
    out["load_after"] = os.getloadavg()[0]
    return out


def report(result: dict) -> str:
    lines = [f"Sweep throughput (paper config, 6 controllers, disturbance on; load "
             f"{result['load_before']:.1f} → {result['load_after']:.1f}), target ≥ "
             f"{result['target_speedup']}× on 2 workers at n = 100:"]
    for c in result["cases"]:
        w1, w2 = c["workers_1"], c["workers_2"]
        verdict = ("" if c["plants"] < 100 else "  ok" if c["speedup_wall"] >= TARGET_SPEEDUP
                   else f"  MISSED by {TARGET_SPEEDUP / c['speedup_wall']:.2f}× (wall)")
        lines.append(
            f"  n = {c['plants']:3d}, {c['duration_s']:g} s: 1 worker {w1['run_steps_per_s']:,} "
            f"run-steps/s, 2 workers {w2['run_steps_per_s']:,} (medians "
            f"{w1['median_run_steps_per_s']:,} / {w2['median_run_steps_per_s']:,}); 2 vs 1: "
            f"{c['speedup_wall']:.2f}× wall, {c['speedup_cpu']:.2f}× by CPU time; tables "
            f"identical: {c['tables_identical']}{verdict}")
    p = result["per_core"]
    lines.append(f"  per core, n = {p['plants']}, {p['duration_s']:g} s: today's loop "
                 f"{p['today_run_steps_per_cpu_s']:,} run-steps per CPU-s, the engine "
                 f"{p['engine_run_steps_per_cpu_s']:,} ({p['ratio']:.2f}×)")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="short horizon, fewer plants")
    res = run(quick=p.parse_args().quick)
    print(report(res))
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
