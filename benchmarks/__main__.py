"""Run every benchmark, print one table, write benchmarks/results/latest.json.

    python -m benchmarks [--quick] [--only NAME[,NAME]]

Every figure is a ratio or a wall time measured side by side in this one run; absolute
times drift on shared machines, so compare ratios.
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import time
from pathlib import Path

MODULES = ("bench_control_step", "bench_mixed", "bench_fuzzy", "bench_suite", "bench_import",
           "bench_sweep", "bench_tune", "bench_run_folder", "bench_realism",
           "bench_robustness", "bench_analysis")


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    parser.add_argument("--only", help="comma-separated benchmark names, e.g. fuzzy,suite")
    args = parser.parse_args()
    wanted = None if not args.only else {f"bench_{n.strip()}" for n in args.only.split(",")}
    results = {"machine": platform.machine(), "python": platform.python_version(),
               "time": time.strftime("%Y-%m-%dT%H:%M:%S"), "benchmarks": []}
    for name in MODULES:
        if wanted is not None and name not in wanted:
            continue
        try:
            mod = importlib.import_module(f"benchmarks.{name}")
        except ModuleNotFoundError as exc:
            print(f"{name}: not available ({exc})")
            continue
        res = mod.run(quick=args.quick)
        results["benchmarks"].append(res)
        text = mod.report(res) if hasattr(mod, "report") else json.dumps(res, indent=1)
        print(text, flush=True)
        print()
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "latest.json").write_text(json.dumps(results, indent=1, default=str) + "\n")
    print(f"wrote {out / 'latest.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
