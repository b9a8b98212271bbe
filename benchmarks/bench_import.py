"""`import gtctlc` time, in a fresh interpreter (target ≤ 0.1 s: the API is lazy).

Also reported: the import of the simulation stack (`gtctlc.study.suite`, which brings
Pinocchio) and of plotting, Meshcat and the CLI, for context.
"""

from __future__ import annotations

import subprocess
import sys

TARGET_S = 0.1

SNIPPET = ("import time; t = time.perf_counter(); import {mod}; "
           "print(time.perf_counter() - t)")


def _time_import(module: str, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", SNIPPET.format(mod=module)],
                             capture_output=True, text=True, check=True).stdout
        best = min(best, float(out.strip().splitlines()[-1]))
    return best


def run(quick: bool = False, repeats: int = 5) -> dict:
    repeats = 2 if quick else repeats
    rows = [{"module": m, "seconds": _time_import(m, repeats)}
            for m in ("gtctlc", "gtctlc.study.suite", "gtctlc.plots, gtctlc.viz, gtctlc.cli")]
    rows[0]["target"] = TARGET_S
    rows[0]["met"] = rows[0]["seconds"] <= TARGET_S
    return {"name": "import", "rows": rows}


def report(result: dict) -> str:
    lines = [f"Import time (fresh interpreter, best of runs), target: import gtctlc ≤ "
             f"{TARGET_S} s:"]
    for r in result["rows"]:
        verdict = ""
        if "met" in r:
            verdict = "ok" if r["met"] else f"MISSED by {r['seconds'] / TARGET_S:.2f}×"
        lines.append(f"  import {r['module']:<40} {r['seconds']:6.3f} s  {verdict}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
