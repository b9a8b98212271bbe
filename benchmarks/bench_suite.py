"""The paper suite (6 controllers × 3 scenarios × 10 s at 1 kHz) wall time, by phase.

Runs what ``gtctlc run`` runs (:func:`gtctlc.output.writer.run_and_write`) on the shipped paper
config into a temporary folder and reports the wall time, split into simulation and writing,
and writing into tables and traces, the comparison animations and figures (drawn on the
worker processes at the same time as the other two, so those parts overlap).
Target (issue 6): the whole suite ≤ 10 s on this machine.
"""

from __future__ import annotations

import tempfile
import time
import warnings
from pathlib import Path

TARGET_S = 10.0


def run(quick: bool = False) -> dict:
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
    phases = {k: result.timings.get(k, 0.0) for k in ("simulation", "writing", "tables",
                                                        "animations", "figures")}
    return {"name": "suite", "duration_s": cfg.simulation.duration, "total_s": total,
            "phases": phases, "target": TARGET_S, "met": total <= TARGET_S}


def report(result: dict) -> str:
    verdict = "ok" if result["met"] else f"MISSED by {result['total_s'] / TARGET_S:.2f}×"
    phases = ", ".join(f"{k} {v:.2f} s" for k, v in result["phases"].items())
    return (f"Paper suite (6 × 3 runs of {result['duration_s']:g} s), target ≤ {TARGET_S:g} "
            f"s:\n  total {result['total_s']:.2f} s ({phases})  {verdict}")


if __name__ == "__main__":
    print(report(run()))
