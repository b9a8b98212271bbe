"""The realistic digital loop's cost: a run-step under ``puma-1khz`` against the ideal one.

On the paper's PUMA (RK4, 1 kHz, one OpenMP thread), the same B members (the paper's
controllers, each family's members next to each other, on the nominal arm) run under the
ideal loop and under the ``puma-1khz`` preset (4000-count motor encoders, an estimated
and low-passed velocity, a sample of computation delay, asymmetric Coulomb and viscous
friction in every RK4 stage); process CPU time, best of ``repeats``, interleaved.
Target: ≤ 1.3× the ideal run-step at B = 64 (B = 1 shown for what a single run pays).
"""

from __future__ import annotations

import os
import time
import warnings

from benchmarks import verdict

TARGET = 1.3


def _time(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def _case(exp, realism, B: int, s, repeats: int) -> dict:
    from gtctlc.sim import simulate_batch

    names = exp.controller_names
    per = -(-B // len(names))
    ctrls = [exp.controller(n) for n in names for _ in range(per)][:B]

    def run(r):
        return lambda: simulate_batch([exp.robot] * B, ctrls, exp.reference, s, q0=exp.home,
                                      realism=r)

    fns = {"ideal": run(None), "puma-1khz": run(realism)}
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(repeats):  # interleaved: both see the same load
        for key, fn in fns.items():
            best[key] = min(best[key], _time(fn, 1))
    steps = B * (s.n_steps + 1)
    return {"B": B, "us_per_run_step": {k: v / steps * 1e6 for k, v in best.items()},
            "ratio": best["puma-1khz"] / best["ideal"]}


def run(quick: bool = False, repeats: int = 3) -> dict:
    """B = 1 and B = 64, ideal against ``puma-1khz``.

    Args:
        quick: Short runs, one repeat (a smoke test).
        repeats: Best of this many interleaved timings.
    """
    from gtctlc import build_experiment
    from gtctlc.config import load_config
    from gtctlc.config.reader import parse_config
    from gtctlc.sim import SimulationSettings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data = load_config("paper").to_dict()
        data["realism"] = "puma-1khz"
        realism = parse_config(data).realism
        exp = build_experiment("paper")
        repeats = 1 if quick else repeats
        load = os.getloadavg()[0]
        cases = [_case(exp, realism, B, SimulationSettings(duration=d), repeats)
                 for B, d in ((1, 0.2 if quick else 2.0), (64, 0.05 if quick else 0.5))]
    return {"name": "realism", "cases": cases, "target": TARGET, "load_before": load,
            "load_after": os.getloadavg()[0]}


def report(result: dict) -> str:
    lines = [f"Realistic loop (PUMA, 1 kHz RK4; load {result['load_before']:.1f} → "
             f"{result['load_after']:.1f}): CPU time of a run-step under puma-1khz × the "
             f"ideal loop's, target ≤ {result['target']:g} at B = 64:"]
    for c in result["cases"]:
        us = c["us_per_run_step"]
        mark = verdict(c["ratio"], result["target"]) if c["B"] == 64 else "for reference"
        lines.append(f"  B = {c['B']:>2}: ideal {us['ideal']:.2f} µs/run-step, puma-1khz "
                     f"{us['puma-1khz']:.2f} µs/run-step = {c['ratio']:.2f}× ({mark})")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
