"""Sweep throughput [runs/s] with 1 and 2 local worker processes (target ≥ 1.8× on 2 cores).

A run is one controller on one Monte Carlo plant (paper config, all six controllers,
disturbance on). Each backend first runs a small warm-up sweep so that its workers are
started and have built the Experiment; the timed sweep, repeated, then measures steady
throughput from its best repeat (the machine is shared: the best repeat is the one least
disturbed by other processes; the median is reported too, and the warm-up time with the
pool start). The tables of the timed sweeps must be identical across backends.

    python benchmarks/bench_sweep.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
import warnings

__all__ = ["run"]


def _timed(cfg, spec, executor, repeats: int) -> tuple[float, list[float], object]:
    """(warm-up seconds, timed seconds per repeat, last result) of one backend."""
    from gtctlc import SweepSpec, run_sweep

    t0 = time.perf_counter()
    run_sweep(cfg, SweepSpec(n=max(2, executor.workers)), executor=executor)  # warm-up
    cold = time.perf_counter() - t0
    times = []
    for _ in range(repeats):
        result = run_sweep(cfg, spec, executor=executor)
        times.append(result.seconds)
    return cold, times, result


def run(quick: bool = False) -> dict:
    """Time the same sweep serially and on 1 and 2 local processes.

    Args:
        quick: A short horizon and fewer plants (a smoke test, noisier numbers).

    Returns:
        Runs, seconds and runs/s per backend, the 2-vs-1 speed-up, and whether the
        tables were identical.
    """
    from gtctlc import PhysicalInertiaWarning, SweepSpec, load_config
    from gtctlc.study.executors import ProcessExecutor, SerialExecutor
    from gtctlc.study.experiment import WORKER_MODULES

    warnings.simplefilter("ignore", PhysicalInertiaWarning)
    duration, n, repeats = (0.3, 4, 1) if quick else (1.0, 8, 3)
    cfg = load_config("paper").with_duration(duration)
    spec = SweepSpec(n=n)
    out: dict = {"config": "paper", "duration_s": duration, "plants": n, "repeats": repeats,
                 "cpus": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                 else os.cpu_count()}
    tables = {}
    def pool(n: int) -> ProcessExecutor:
        return ProcessExecutor(n, preload=WORKER_MODULES)

    for label, make in (("serial", SerialExecutor), ("workers_1", lambda: pool(1)),
                        ("workers_2", lambda: pool(2))):
        with make() as ex:
            cold, times, result = _timed(cfg, spec, ex, repeats)
        tables[label] = result.table
        runs = result.finished_runs
        out[label] = {"runs": runs, "best_seconds": round(min(times), 3),
                      "runs_per_s": round(runs / min(times), 3),
                      "median_runs_per_s": round(runs / statistics.median(times), 3),
                      "warm_up_seconds": round(cold, 3)}
    out["runs"] = out["serial"]["runs"]
    out["speedup_2_vs_1"] = round(out["workers_2"]["runs_per_s"]
                                  / out["workers_1"]["runs_per_s"], 3)
    out["target_speedup"] = 1.8
    out["meets_target"] = out["speedup_2_vs_1"] >= 1.8
    out["tables_identical"] = all(t.equals(tables["serial"]) for t in tables.values())
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="short horizon, fewer plants")
    print(json.dumps(run(quick=p.parse_args().quick), indent=1))


if __name__ == "__main__":
    main()
