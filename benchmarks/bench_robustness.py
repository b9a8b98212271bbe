"""The cost of ``gtctlc bench``: the PUMA bench (all eight criteria) against its run-steps
at the batched floor, and on 2 worker processes against 1.

* **Floor.** The engine's cost of one run-step in a large batch of the same controllers:
  the bench's own block shape (every controller × ``levels`` members) on the nominal
  plant of the step task, no disturbance, nothing judged; CPU time per member-step, the
  best of 3. The bench's cost is its serial CPU time (its plan: the gains, the tasks, the
  signal run, the blocks; every block; the verdicts) over its run-steps (runs × (N + 1)
  control periods); the ratio to the floor is what the bench adds to bare simulation:
  the mass and payload criteria's per-level plants (each level a model of its own), the
  noise and pushes, the realistic loop of friction, measurement noise, lag and delay (the
  1 ms lag level stepped at 0.5 ms), the metrics and health of every run. Per criterion
  too. Target (issue 29): ≤ 1.5, with every criterion.
* **Workers.** The same blocks on 1 and on 2 warm local processes, back to back (the
  executor's wall time), repeated in pairs; the speed-up is the median of the pairs'
  ratios. Beside it, what other jobs on the machine do not change: each block's CPU time
  in its worker (the 1-worker CPU over the busiest 2-worker process's), the ceiling that
  the block schedule allows (the serial blocks' CPU times dealt in their order to 2
  workers, each to the first free: the sum over the longer worker's), and the main
  process's CPU over the 2-worker run (its serial part). Target (issue 29): ≥ 1.8 (the
  machine's own 2-process ceiling is in ``bench_sweep``).

The rows must be identical on every backend. ``--quick``: 3 levels of 2.5 s runs.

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


def _timed_block(block):
    """A bench block that also reports its worker and CPU time (the benchmark's account)."""
    from gtctlc.bench.runs import run_bench_block

    t0 = time.process_time()
    rows = run_bench_block(block)
    return rows, os.getpid(), time.process_time() - t0


def _run_plan(plan, executor):
    """The plan's blocks on an executor: (result, CPU per block, CPU per worker process)."""
    from gtctlc.study.executors import Completed, TaskError

    done = executor.run(_timed_block, plan.blocks)
    block_cpu, per_worker, rows = {}, {}, {}
    for i, r in done.results.items():
        if isinstance(r, TaskError):
            raise RuntimeError(f"block {i}: {r}")
        rows[i], pid, block_cpu[i] = r
        per_worker[pid] = per_worker.get(pid, 0.0) + block_cpu[i]
    result = plan.collect(Completed(done.total, rows, done.interrupted, done.seconds),
                          f"{executor.name}×{executor.workers}")
    return result, block_cpu, per_worker


def _serial(cfg) -> dict:
    """The bench serially: its plan, its blocks (each timed), the verdicts collected."""
    from gtctlc.bench.run import plan_bench
    from gtctlc.bench.tasks import run_duration
    from gtctlc.study.executors import SerialExecutor

    t0 = time.process_time()
    plan = plan_bench(cfg)
    setup = time.process_time() - t0
    result, block_cpu, _ = _run_plan(plan, SerialExecutor())
    cpu = time.process_time() - t0
    samples = run_duration(cfg) / cfg.simulation.control_dt + 1
    by_criterion: dict[str, list[float]] = {}
    for i, b in enumerate(plan.blocks):
        acc = by_criterion.setdefault(b.criterion, [0.0, 0.0])
        acc[0] += block_cpu[i]
        acc[1] += b.runs * samples
    return {"plan": plan, "cpu": cpu, "setup": setup, "steps": int(round(
        len(result.rows) * samples)), "rows": result.rows, "by_criterion": by_criterion,
            "block_cpu": [block_cpu[i] for i in range(len(plan.blocks))]}


def _schedule(costs: list[float], workers: int) -> float:
    """The longest worker's total when the blocks go out in order, each to the worker
    that frees first (the executor's dynamic dispatch)."""
    busy = [0.0] * workers
    for c in costs:
        busy[busy.index(min(busy))] += c
    return max(busy)


def _workers(plan, repeats: int) -> dict:
    from gtctlc.study.executors import ProcessExecutor
    from gtctlc.study.experiment import WORKER_MODULES

    times: dict[int, list[float]] = {1: [], 2: []}
    cpu: dict[int, list[dict]] = {1: [], 2: []}
    main_cpu: list[float] = []
    rows = {}
    with ProcessExecutor(1, preload=WORKER_MODULES) as ex1, \
            ProcessExecutor(2, preload=WORKER_MODULES) as ex2:
        pools = {1: ex1, 2: ex2}
        for _ in range(repeats):
            for w, ex in pools.items():
                t0 = time.process_time()
                r, _, per_worker = _run_plan(plan, ex)
                if w == 2:
                    main_cpu.append(time.process_time() - t0)
                times[w].append(r.seconds)
                cpu[w].append(per_worker)
                rows[w] = repr(r.rows)
    ratios = [a / b for a, b in zip(times[1], times[2], strict=True)]
    cpu_ratios = [sum(a.values()) / max(b.values()) for a, b in
                  zip(cpu[1], cpu[2], strict=True)]
    inflation = [sum(b.values()) / sum(a.values()) for a, b in zip(cpu[1], cpu[2],
                                                                    strict=True)]
    return {"ratios": ratios, "times": times, "rows": rows, "cpu_ratios": cpu_ratios,
            "inflation": inflation, "main_cpu": main_cpu,
            "busiest": [max(b.values()) for b in cpu[2]]}


def run(quick: bool = False, repeats: int | None = None) -> dict:
    """Time the PUMA bench serially against its floor, and on 1 and 2 processes.

    Args:
        quick: 3 levels of 2.5 s runs instead of 11 of 4 s (a smoke test).
        repeats: Pairs of 1- and 2-worker runs (default 1 quick, else 3).
    """
    from gtctlc import PhysicalInertiaWarning
    from gtctlc.bench.criteria import CRITERION_NAMES
    from gtctlc.bench.tasks import run_duration
    from gtctlc.errors import GainSofteningWarning

    warnings.simplefilter("ignore", PhysicalInertiaWarning)
    warnings.simplefilter("ignore", GainSofteningWarning)
    cfg = _config(quick)
    out: dict = {"name": "robustness", "load_before": os.getloadavg()[0],
                 "levels": cfg.bench.levels, "duration_s": run_duration(cfg),
                 "controllers": len(cfg.controllers),
                 "criteria": list(cfg.bench.criteria or CRITERION_NAMES)}
    floor = _floor(cfg)
    serial = _serial(cfg)
    cpu, steps = serial["cpu"], serial["steps"]
    w = _workers(serial["plan"], repeats or (1 if quick else 3))
    blocks = serial["block_cpu"]
    out.update(runs=len(serial["rows"]), run_steps=steps, blocks=len(blocks),
               floor_us_per_run_step=round(floor * 1e6, 3), bench_cpu_s=round(cpu, 3),
               plan_cpu_s=round(serial["setup"], 3),
               bench_us_per_run_step=round(cpu / steps * 1e6, 3),
               floor_ratio=round(cpu / (steps * floor), 3),
               floor_ratio_by_criterion={k: round(c / (n * floor), 3)
                                         for k, (c, n) in serial["by_criterion"].items()},
               target_floor_ratio=TARGET_FLOOR_RATIO,
               block_cpu_s=[round(b, 3) for b in blocks],
               schedule_ceiling=round(sum(blocks) / _schedule(blocks, 2), 3),
               wall_1_worker_s=[round(t, 3) for t in w["times"][1]],
               wall_2_workers_s=[round(t, 3) for t in w["times"][2]],
               speedup=round(statistics.median(w["ratios"]), 3),
               cpu_speedup=round(statistics.median(w["cpu_ratios"]), 3),
               cpu_inflation_2_workers=round(statistics.median(w["inflation"]), 3),
               busiest_worker_cpu_s=[round(x, 3) for x in w["busiest"]],
               main_cpu_2_workers_s=[round(x, 3) for x in w["main_cpu"]],
               target_speedup=TARGET_SPEEDUP,
               rows_identical=(w["rows"][1] == w["rows"][2] == repr(serial["rows"])),
               load_after=os.getloadavg()[0])
    return out


def report(result: dict) -> str:
    r = result
    floor_ok = "ok" if r["floor_ratio"] <= TARGET_FLOOR_RATIO else "MISSED"
    speed_ok = "ok" if r["speedup"] >= TARGET_SPEEDUP else "MISSED"
    per = ", ".join(f"{k} {v:.2f}" for k, v in r["floor_ratio_by_criterion"].items())
    return "\n".join([
        f"Robustness bench (puma_bench: {r['controllers']} controllers, "
        f"{len(r['criteria'])} criteria, {r['levels']} levels, {r['duration_s']:g} s runs, "
        f"{r['runs']} runs in {r['blocks']} blocks; load {r['load_before']:.1f} → "
        f"{r['load_after']:.1f}):",
        f"  serial CPU {r['bench_cpu_s']:.1f} s (plan {r['plan_cpu_s']:.2f} s) = "
        f"{r['bench_us_per_run_step']:.2f} µs per run-step; the batched floor "
        f"{r['floor_us_per_run_step']:.2f} µs: {r['floor_ratio']:.2f}× (target ≤ "
        f"{TARGET_FLOOR_RATIO}) {floor_ok}",
        f"  × the floor by criterion: {per}",
        f"  1 worker {min(r['wall_1_worker_s']):.1f} s, 2 workers "
        f"{min(r['wall_2_workers_s']):.1f} s (best): {r['speedup']:.2f}× (median of pairs; "
        f"target ≥ {TARGET_SPEEDUP}) {speed_ok}; rows identical: {r['rows_identical']}",
        f"  by CPU time: {r['cpu_speedup']:.2f}× (1 worker's over the busiest of 2); the "
        f"block schedule's ceiling {r['schedule_ceiling']:.3f}×; 2 workers' CPU "
        f"{r['cpu_inflation_2_workers']:.3f}× one's; the main process "
        f"{min(r['main_cpu_2_workers_s']):.2f} s CPU over the 2-worker run"])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="3 levels of 2.5 s runs")
    p.add_argument("--repeats", type=int, help="pairs of 1- and 2-worker runs (3; quick 1)")
    args = p.parse_args()
    res = run(quick=args.quick, repeats=args.repeats)
    print(report(res))
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
