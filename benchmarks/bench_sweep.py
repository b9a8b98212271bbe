"""Sweep throughput [run-steps/s] on 1 and 2 worker processes, at n = 12 and n = 100 plants.

A run is one controller on one Monte Carlo plant (paper config, all six controllers,
disturbance on); a run-step is one control period of one run. Each backend first runs a
small warm-up sweep (workers started, Experiment built); the timed sweep, repeated,
gives the wall time (best and median; the machine is shared, the best repeat is the one
least disturbed). The 1- and 2-worker sweeps run in back-to-back pairs, and the speed-up
is the median of the pairs' ratios: on this shared machine a single sweep's time drifts by
±10 % from one repeat to the next, and a pair sees the same drift on both sides. Beside
it:

* a CPU-time account of the same blocks (each task reports its process CPU time): the
  1-worker CPU time over the busiest 2-worker process's, a speed-up that other jobs on
  the machine do not change;
* the machine's own ceiling: two copies of a pure-Python CPU-bound task on 2 processes
  against one after the other (two busy cores share the clock's boost and the caches, so
  this ratio can stay below 2);
* per core, against the loop before the batched engine: the same 72 runs (n = 12, 1 s)
  through ``benchmarks/legacy.py`` one by one, and as the sweep's blocks serially.

The wall time is the executor's (``SweepResult.seconds``: the tasks, from the first sent
to the last back); before it a sweep makes the signal controller's step run over the
config's own 10 s horizon, which sets the noise power (one run, in the calling process).

The tables must be identical on every backend. Target (issue 14): the 100-plant sweep at
least 1.8× faster on 2 cores than on 1.

The whole command as a user runs it (issue 26; fresh interpreters,
:mod:`benchmarks.sweep_command`):

* ``gtctlc sweep --n 2 --duration 2`` (2 workers): its wall time against its runs' own
  (``sweep.json``'s ``seconds``) plus the interpreter's start-up (``python -c pass``),
  target ≤ 1.5;
* ``gtctlc sweep --n 200 --duration 2`` on 2 workers against 1, by wall time of the whole
  command (back-to-back pairs, the median ratio), target ≥ 1.8; beside it the CPU-time
  account of the main process: on 1 worker (the serial backend, everything in it) its CPU
  time outside the runs over its CPU time in all is the command's serial fraction f, and
  1 / (f + (1 − f) / c), with c the runs' own 2-worker CPU-time speed-up (the n = 100
  case), is the speed-up that serial part leaves on an otherwise idle machine.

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
#: ``sweep --n 2``: the command's wall time over its runs' time + the interpreter's start-up.
TARGET_COMMAND = 1.5


def _timed_block(block):
    """A sweep task that also reports its worker and CPU time (the benchmark's account)."""
    from gtctlc.study.sweep import run_block

    t0 = time.process_time()
    run_block(block)
    return os.getpid(), time.process_time() - t0


def _cpu_account(cfg, n: int, executor) -> float:
    """CPU seconds of the busiest worker over the sweep's blocks."""
    from gtctlc import SweepSpec
    from gtctlc.study.cache import build_and_cache
    from gtctlc.study.plants import draw_plants
    from gtctlc.study.sweep import SweepBlock, plant_blocks, signal_noise_power

    exp = build_and_cache(cfg)
    plants = draw_plants(cfg, SweepSpec(n=n), exp.robot.nv)
    power = signal_noise_power(exp)
    names = tuple(exp.controller_names)
    tasks = [SweepBlock(cfg, tuple((i, plants[i]) for i in b), names, power)
             for b in plant_blocks(exp, n, len(names), executor.workers)]
    per_worker: dict[int, float] = {}
    for pid, cpu in executor.map(_timed_block, tasks):
        per_worker[pid] = per_worker.get(pid, 0.0) + cpu
    return max(per_worker.values())


def _sweeps(cfg, n: int, repeats: int) -> tuple[dict, dict, list[float], list]:
    """The n-plant sweep on 1 and on 2 workers, repeated in pairs (1 then 2 workers, back
    to back), so that a change in the machine's load or clock falls on both sides of a
    pair; the ratio of each pair is the speed-up it measured."""
    from gtctlc import SweepSpec, run_sweep
    from gtctlc.study.executors import ProcessExecutor
    from gtctlc.study.experiment import WORKER_MODULES

    with ProcessExecutor(1, preload=WORKER_MODULES) as ex1, \
            ProcessExecutor(2, preload=WORKER_MODULES) as ex2:
        pools = {1: ex1, 2: ex2}
        cold, times, results = {}, {1: [], 2: []}, {}
        for workers, ex in pools.items():
            t0 = time.perf_counter()
            run_sweep(cfg, SweepSpec(n=2 * workers), executor=ex)  # warm-up
            cold[workers] = time.perf_counter() - t0
        for _ in range(repeats):
            for workers, ex in pools.items():
                results[workers] = run_sweep(cfg, SweepSpec(n=n), executor=ex)
                times[workers].append(results[workers].seconds)
        cpu = {w: _cpu_account(cfg, n, ex) for w, ex in pools.items()}
    ratios = [a / b for a, b in zip(times[1], times[2], strict=True)]
    out = {}
    for workers in pools:
        r = results[workers]
        steps = r.finished_runs * (cfg.simulation.n_steps + 1)
        out[workers] = {"runs": r.finished_runs, "run_steps": steps,
                        "best_seconds": round(min(times[workers]), 3),
                        "run_steps_per_s": round(steps / min(times[workers])),
                        "median_run_steps_per_s": round(steps / statistics.median(
                            times[workers])),
                        "busiest_worker_cpu_s": round(cpu[workers], 3),
                        "warm_up_seconds": round(cold[workers], 3)}
    return out[1], out[2], ratios, [results[1].table, results[2].table]


def _spin(_: int) -> float:
    """A fixed CPU-bound task that touches little memory (a pure-Python loop) [s]."""
    t0 = time.perf_counter()
    s = 0
    for i in range(6_000_000):
        s += i * i
    return time.perf_counter() - t0


def _machine_scaling(repeats: int) -> dict:
    """How much faster two copies of a CPU-bound task run on two processes than one after
    the other, on this machine now: the ceiling for any 2-worker speed-up here (two busy
    cores share the clock's boost and the caches)."""
    from gtctlc.study.executors import ProcessExecutor

    ratios = []
    with ProcessExecutor(2) as ex:
        list(ex.map(_spin, [0, 1]))  # workers started
        for _ in range(repeats):
            t0 = time.perf_counter()
            list(ex.map(_spin, [0]))
            list(ex.map(_spin, [1]))
            serial = time.perf_counter() - t0
            t0 = time.perf_counter()
            list(ex.map(_spin, [0, 1]))
            ratios.append(serial / (time.perf_counter() - t0))
    return {"pure_python_speedup_median": round(statistics.median(ratios), 3),
            "pure_python_speedup_best": round(max(ratios), 3)}


def _per_core(cfg, n: int) -> dict:
    """The same runs one by one through the legacy loop, and as the sweep's blocks serially
    (the signal run that sets the noise power, common to both, made beforehand)."""
    from benchmarks.legacy import legacy_controller, legacy_simulate
    from gtctlc import SweepSpec
    from gtctlc.study.cache import build_and_cache
    from gtctlc.study.plants import draw_plants
    from gtctlc.study.sweep import (
        SweepBlock,
        plant_blocks,
        plant_noise,
        run_block,
        signal_noise_power,
    )

    exp = build_and_cache(cfg)
    plants = draw_plants(cfg, SweepSpec(n=n), exp.robot.nv)
    power = signal_noise_power(exp)
    names = tuple(exp.controller_names)
    tasks = [SweepBlock(cfg, tuple((i, plants[i]) for i in b), names, power)
             for b in plant_blocks(exp, n, len(names), 1)]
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


def _startup(repeats: int) -> float:
    """The interpreter's start-up, ``python -c pass`` [s] (best of repeats)."""
    import subprocess
    import sys

    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], check=True)
        times.append(time.perf_counter() - t0)
    return min(times)


def _command(args: list[str], folder) -> dict:
    """``gtctlc sweep ARGS`` in a fresh interpreter: its wall and main-process CPU times,
    and its runs' wall time (``sweep.json``) [s]."""
    import subprocess
    import sys
    from pathlib import Path

    out = Path(folder) / f"sweep{len(list(Path(folder).iterdir()))}"
    account = out.with_suffix(".json")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "benchmarks.sweep_command", str(account), "sweep",
                    *args, "-q", "--out", str(out)], check=True, stdout=subprocess.DEVNULL,
                   cwd=Path(__file__).resolve().parent.parent)
    wall = time.perf_counter() - t0  # as the user waits: start-up and exit included
    meta = json.loads((out / "sweep.json").read_text())
    inner = json.loads(account.read_text())
    return {"wall_s": wall, "runs_s": meta["seconds"], "runs": meta["finished_runs"],
            "main_cpu_s": inner["main_cpu_s"], "executor_cpu_s": inner["executor_cpu_s"]}


def _whole_command(quick: bool, repeats: int, runs_cpu_speedup: float) -> dict:
    """``sweep --n 2`` against its runs + start-up; ``--n 200`` on 2 workers against 1."""
    import tempfile

    small = ["--n", "2", "--duration", "0.5" if quick else "2", "--workers", "2"]
    n, duration = (24, 0.3) if quick else (200, 2.0)
    big = ["--n", str(n), "--duration", str(duration)]
    with tempfile.TemporaryDirectory() as folder:
        startup = _startup(5)
        tries = [_command(small, folder) for _ in range(repeats)]
        pairs = [(_command([*big, "--workers", "1"], folder),
                  _command([*big, "--workers", "2"], folder)) for _ in range(repeats)]
    best = min(tries, key=lambda t: t["wall_s"])
    ratios = [one["wall_s"] / two["wall_s"] for one, two in pairs]
    one = min((p[0] for p in pairs), key=lambda t: t["wall_s"])
    two = min((p[1] for p in pairs), key=lambda t: t["wall_s"])
    serial = one["main_cpu_s"] - one["executor_cpu_s"]  # the serial backend: runs in it
    f = serial / one["main_cpu_s"]
    return {
        "startup_s": round(startup, 3),
        "small": {"args": small, "wall_s": round(best["wall_s"], 3),
                  "runs_s": round(best["runs_s"], 3),
                  "main_cpu_s": round(best["main_cpu_s"], 3),
                  "ratio": round(best["wall_s"] / (best["runs_s"] + startup), 3),
                  "ratios": [round(t["wall_s"] / (t["runs_s"] + startup), 3) for t in tries],
                  "target": TARGET_COMMAND},
        "big": {"plants": n, "duration_s": duration,
                "wall_1_s": round(one["wall_s"], 3), "wall_2_s": round(two["wall_s"], 3),
                "speedup_wall": round(statistics.median(ratios), 3),
                "speedup_wall_pairs": [round(r, 3) for r in ratios],
                "runs_1_s": round(one["runs_s"], 3), "runs_2_s": round(two["runs_s"], 3),
                "main_cpu_1_s": round(one["main_cpu_s"], 3),
                "serial_cpu_1_s": round(serial, 3), "serial_fraction_cpu": round(f, 4),
                "main_cpu_2_s": round(two["main_cpu_s"], 3),
                "runs_cpu_speedup": runs_cpu_speedup,
                "amdahl_speedup": round(1.0 / (f + (1.0 - f) / runs_cpu_speedup), 3),
                "target": TARGET_SPEEDUP}}


def run(quick: bool = False) -> dict:
    """Time the sweeps on 1 and 2 local processes, and the per-core comparison.

    Args:
        quick: Short horizons and fewer plants (a smoke test, noisier numbers).
    """
    from gtctlc import PhysicalInertiaWarning, load_config

    warnings.simplefilter("ignore", PhysicalInertiaWarning)
    cases = ((6, 0.3), (12, 0.3)) if quick else ((12, 3.0), (100, 1.0))
    repeats = 1 if quick else 5
    out: dict = {"name": "sweep", "load_before": os.getloadavg()[0], "cases": [],
                 "target_speedup": TARGET_SPEEDUP}
    for n, duration in cases:
        cfg = load_config("paper").with_duration(duration)
        w1, w2, ratios, tables = _sweeps(cfg, n, repeats)
        out["cases"].append({
            "plants": n, "duration_s": duration, "workers_1": w1, "workers_2": w2,
            "speedup_wall": round(statistics.median(ratios), 3),
            "speedup_wall_pairs": [round(r, 3) for r in ratios],
            "speedup_wall_best_over_best": round(w1["best_seconds"] / w2["best_seconds"], 3),
            "speedup_cpu": round(w1["busiest_worker_cpu_s"] / w2["busiest_worker_cpu_s"], 3),
            "tables_identical": tables[0].equals(tables[1])})
    out["machine"] = _machine_scaling(repeats)
    out["command"] = _whole_command(quick, 1 if quick else 3,
                                    out["cases"][-1]["speedup_cpu"])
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
            f"{c['speedup_wall']:.2f}× wall (median of {len(c['speedup_wall_pairs'])} "
            f"back-to-back pairs; best over best {c['speedup_wall_best_over_best']:.2f}×), "
            f"{c['speedup_cpu']:.2f}× by CPU time; tables identical: "
            f"{c['tables_identical']}{verdict}")
    lines += _command_report(result["command"])
    m = result["machine"]
    lines.append(f"  this machine's own 2-process ceiling, a pure-Python CPU-bound task: "
                 f"{m['pure_python_speedup_median']:.2f}× (median; best "
                 f"{m['pure_python_speedup_best']:.2f}×)")
    p = result["per_core"]
    lines.append(f"  per core, n = {p['plants']}, {p['duration_s']:g} s: today's loop "
                 f"{p['today_run_steps_per_cpu_s']:,} run-steps per CPU-s, the engine "
                 f"{p['engine_run_steps_per_cpu_s']:,} ({p['ratio']:.2f}×)")
    return "\n".join(lines)


def _command_report(c: dict) -> list[str]:
    s, b = c["small"], c["big"]
    small = "ok" if s["ratio"] <= s["target"] else f"MISSED by {s['ratio'] / s['target']:.2f}×"
    big = ("ok" if b["speedup_wall"] >= b["target"]
           else f"MISSED by {b['target'] / b['speedup_wall']:.2f}× (wall)")
    return [
        f"  the whole command, `gtctlc sweep {' '.join(s['args'])}`: {s['wall_s']:.2f} s "
        f"against its runs {s['runs_s']:.2f} s + start-up {c['startup_s']:.3f} s = "
        f"{s['ratio']:.2f}× (target ≤ {s['target']:g}; main process {s['main_cpu_s']:.2f} "
        f"CPU-s)  {small}",
        f"  the whole command, n = {b['plants']}, {b['duration_s']:g} s: 1 worker "
        f"{b['wall_1_s']:.2f} s (runs {b['runs_1_s']:.2f}), 2 workers {b['wall_2_s']:.2f} s "
        f"(runs {b['runs_2_s']:.2f}); 2 vs 1: {b['speedup_wall']:.2f}× wall (median of "
        f"{len(b['speedup_wall_pairs'])} pairs; target ≥ {b['target']:g})  {big}",
        f"  its serial part by CPU time (1 worker): {b['serial_cpu_1_s']:.2f} of "
        f"{b['main_cpu_1_s']:.2f} CPU-s outside the runs, f = {b['serial_fraction_cpu']:.3f}; "
        f"with the runs' own {b['runs_cpu_speedup']:.2f}× by CPU time, 1 / (f + (1 − f) / "
        f"{b['runs_cpu_speedup']:.2f}) = {b['amdahl_speedup']:.2f}× on an idle machine; the "
        f"main process on 2 workers {b['main_cpu_2_s']:.2f} CPU-s"]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="short horizon, fewer plants")
    res = run(quick=p.parse_args().quick)
    print(report(res))
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
