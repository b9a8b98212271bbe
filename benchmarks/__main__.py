"""Run every benchmark, print one table, write benchmarks/results/latest.json and (a full
run, or with --page) the docs' performance page's table (benchmarks/docs_page.py).

    python -m benchmarks [--quick] [--only NAME[,NAME]] [--page]

Every figure is a ratio or a wall time measured side by side in this one run; absolute
times drift on shared machines, so compare ratios.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import platform
import sys
import time
from pathlib import Path

MODULES = ("bench_control_step", "bench_mixed", "bench_fuzzy", "bench_suite", "bench_import",
           "bench_sweep", "bench_tune", "bench_run_folder", "bench_realism",
           "bench_robustness", "bench_analysis")


def _cpu_model() -> str:
    """The CPU's model name (Linux's /proc/cpuinfo), else what platform knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _utc() -> str:
    return time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime())


def main() -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    parser.add_argument("--only", help="comma-separated benchmark names, e.g. fuzzy,suite")
    parser.add_argument("--page", action="store_true",
                        help="write docs/performance.md's table even for a --quick or "
                             "--only run (a full run always does)")
    args = parser.parse_args()
    wanted = None if not args.only else {f"bench_{n.strip()}" for n in args.only.split(",")}
    results = {"machine": platform.machine(), "python": platform.python_version(),
               "time": time.strftime("%Y-%m-%dT%H:%M:%S"), "started": _utc(),
               "cpu": _cpu_model(), "cpus": os.cpu_count(),
               "system": f"{platform.system()} {platform.machine()}",
               "args": sys.argv[1:], "load_start": os.getloadavg()[0], "benchmarks": []}
    for name in MODULES:
        if wanted is not None and name not in wanted:
            continue
        try:
            mod = importlib.import_module(f"benchmarks.{name}")
        except ModuleNotFoundError as exc:
            print(f"{name}: not available ({exc})")
            continue
        res = mod.run(quick=args.quick)
        text = mod.report(res) if hasattr(mod, "report") else json.dumps(res, indent=1)
        res["report"] = text
        results["benchmarks"].append(res)
        print(text, flush=True)
        print()
    results.update(finished=_utc(), load_end=os.getloadavg()[0])
    out = Path(__file__).parent / "results"
    out.mkdir(exist_ok=True)
    (out / "latest.json").write_text(json.dumps(results, indent=1, default=str) + "\n")
    print(f"wrote {out / 'latest.json'}")
    if args.page or not (args.quick or args.only):
        from benchmarks.docs_page import write_page

        print(f"wrote the table of {write_page(results)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
