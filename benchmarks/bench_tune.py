"""Tuning: the throughput of a generation's cost evaluations, and a tune's wall time.

* Throughput: J of G gain sets of FSMC on P = 9 plants (the nominal one and 8 Monte Carlo
  plants with their disturbances, 1 s each), as the tuner evaluates one generation of
  differential evolution: through :meth:`GainCost.batch` (one batch of the engine, G × P
  members) and, one run at a time, through the loop before the batched engine
  (``benchmarks/legacy.py``), side by side in this process (best of ``repeats``, process
  CPU time). Target (issue 14): at least 5× today's.
* Wall time of ``tune`` on a fixed small budget (FSMC, 8 Monte Carlo plants, popsize 2,
  2 generations: 30 gain sets × 9 plants of 1 s) on 1 and 2 worker processes, beside the
  same budget measured before the batched engine (``benchmarks/results/before.json``,
  recorded on this machine at commit 8c5ca1f; other jobs loaded it then as now).
"""

from __future__ import annotations

import json
import math
import os
import time
import warnings
from pathlib import Path

TARGET_THROUGHPUT = 5.0
BUDGET = dict(controller="FSMC", mc=8, popsize=2, maxiter=2, duration=1.0)


def _legacy_J(cost, exp, gains) -> float:
    """J of one gain set, run by run through the legacy loop (the documented formula)."""
    from benchmarks.legacy import legacy_controller, legacy_simulate
    from gtctlc.analysis.metrics import trace_metrics
    from gtctlc.config import ControllerConfig
    from gtctlc.study.experiment import make_controller
    from gtctlc.study.sweep import plant_noise

    cc = ControllerConfig(cost.controller, cost.ctype, {**cost.fixed, **gains})
    w, total = cost.weights, 0.0
    for p in cost.plants:
        ctrl = legacy_controller(make_controller(cc, exp.robot, exp))
        tr = legacy_simulate(p.build(exp), ctrl, exp.reference, exp.settings, exp.home,
                             plant_noise(exp, p, cost.noise_power))
        for m in trace_metrics(tr):
            os_, ch = (0.0 if not math.isfinite(x) else x
                       for x in (m["overshoot_pct"], m["chattering"]))
            total += w.itae * m["itae"] + w.overshoot * os_ / 100 + w.chattering * ch
    return total / len(cost.plants)


def _throughput(quick: bool, repeats: int) -> dict:
    import numpy as np

    from gtctlc import load_config
    from gtctlc.study.cache import experiment_for
    from gtctlc.study.tune import TuneSpec
    from gtctlc.study.tune import cost_of as cost_of_spec

    cfg = load_config("paper")
    cost, bounds = cost_of_spec(cfg, TuneSpec(**{**BUDGET, "mc": 2 if quick else 8}))
    exp = experiment_for(cost.config)
    rng = np.random.default_rng(14)
    G = 4 if quick else 10
    xs = [rng.uniform([np.log(lo) for lo, _ in bounds], [np.log(hi) for _, hi in bounds])
          for _ in range(G)]
    best = {"engine": math.inf, "today": math.inf}
    for _ in range(repeats):
        t0 = time.process_time()
        after = cost.batch(xs)
        best["engine"] = min(best["engine"], time.process_time() - t0)
        t0 = time.process_time()
        before = [_legacy_J(cost, exp, cost.gains(x)) for x in xs]
        best["today"] = min(best["today"], time.process_time() - t0)
    runs = G * len(cost.plants)
    return {"gain_sets": G, "plants": len(cost.plants), "runs": runs,
            "engine_runs_per_cpu_s": round(runs / best["engine"], 2),
            "today_runs_per_cpu_s": round(runs / best["today"], 2),
            "ratio": round(best["today"] / best["engine"], 2),
            "max_J_difference": float(np.max(np.abs(np.subtract(after, before))))}


def _wall_times(quick: bool) -> dict:
    from gtctlc import load_config
    from gtctlc.study.executors import make_executor
    from gtctlc.study.experiment import WORKER_MODULES
    from gtctlc.study.tune import TuneSpec, tune

    budget = {**BUDGET, **({"mc": 2, "maxiter": 1} if quick else {})}
    spec = TuneSpec(**budget)
    out: dict = {"budget": budget}
    for workers in (1, 2):
        with make_executor(workers, preload=WORKER_MODULES) as ex:
            t0 = time.perf_counter()
            res = tune(load_config("paper"), spec, executor=ex)
            out[f"workers_{workers}"] = {"seconds": round(time.perf_counter() - t0, 2),
                                         "nfev": res.nfev, "J_after": res.after.J}
    return out


def run(quick: bool = False, repeats: int = 2) -> dict:
    """The throughput comparison and the tune wall times (1 and 2 workers)."""
    warnings.simplefilter("ignore")
    load = os.getloadavg()[0]
    after = _wall_times(quick)
    out = {"name": "tune", "load_before": load, "budget": after.pop("budget"),
           "throughput": _throughput(quick, 1 if quick else repeats),
           "after": after, "target_throughput": TARGET_THROUGHPUT}
    before = Path(__file__).parent / "results" / "before.json"
    if before.is_file() and not quick:  # recorded on BUDGET
        out["before"] = json.loads(before.read_text()).get("tune")
    out["load_after"] = os.getloadavg()[0]
    return out


def report(result: dict) -> str:
    t = result["throughput"]
    verdict = ("ok" if t["ratio"] >= TARGET_THROUGHPUT
               else f"MISSED by {TARGET_THROUGHPUT / t['ratio']:.2f}×")
    lines = [f"Tuning (load {result['load_before']:.1f} → {result['load_after']:.1f}), target "
             f"≥ {TARGET_THROUGHPUT}× today's throughput:",
             f"  {t['gain_sets']} gain sets × {t['plants']} plants: the engine "
             f"{t['engine_runs_per_cpu_s']} runs per CPU-s, today's loop "
             f"{t['today_runs_per_cpu_s']} ({t['ratio']:.2f}×; the costs agree to "
             f"{t['max_J_difference']:.1e})  {verdict}"]
    a, b = result["after"], result.get("before") or {}
    for w in (1, 2):
        before = b.get(f"workers_{w}", {}).get("seconds")
        then = f", before {before:.1f} s ({before / a[f'workers_{w}']['seconds']:.1f}×)" \
            if before else ""
        lines.append(f"  tune {result['budget']['controller']} (mc {result['budget']['mc']}, "
                     f"popsize {result['budget']['popsize']}, {result['budget']['maxiter']} "
                     f"generations) on {w} worker(s): {a[f'workers_{w}']['seconds']:.1f} s"
                     f"{then}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
