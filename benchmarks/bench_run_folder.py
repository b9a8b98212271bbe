"""Run folders: their size, and the output phase against the simulation, side by side.

Runs what ``gtctlc run`` runs (:func:`gtctlc.study.run.run_and_write`) on the paper
config (10 s) and on the UR5 config (2 s, Collada meshes) into a temporary folder, and
reports the folder's size by part (traces, animations, figures, the rest) and two wall
times of the same run: the simulation (``timings["simulation"]``) and the output phase
(everything after it: tables, traces, animations, figures, report, manifest, rename).
Targets (issue 15): the paper folder ≤ 15 MB; the UR5 folder ≤ 30 MB and its output
phase ≤ 2 × its simulation.
"""

from __future__ import annotations

import tempfile
import time
import warnings
from pathlib import Path

MB = 1e6
CASES = (("paper", 10.0, 15 * MB, None), ("ur5", 2.0, 30 * MB, 2.0))


def _sizes(folder: Path) -> dict[str, int]:
    parts = {"traces": 0, "animations": 0, "figures": 0, "rest": 0}
    for p in folder.rglob("*"):
        if p.is_file():
            top = p.relative_to(folder).parts[0]
            parts[top if top in parts else "rest"] += p.stat().st_size
    return {**parts, "total": sum(parts.values())}


def _case(config: str, duration: float) -> dict:
    from gtctlc import load_config, run_and_write

    cfg = load_config(config).with_duration(duration)
    marks: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        result, folder = run_and_write(
            cfg, Path(tmp) / "run",
            before_writing=lambda _: marks.setdefault("written_from", time.perf_counter()))
        end = time.perf_counter()
        sizes = _sizes(folder)
    return {"config": config, "duration_s": duration, "total_s": end - t0,
            "simulation_s": result.timings["simulation"],
            "output_s": end - marks["written_from"], "bytes": sizes}


def run(quick: bool = False) -> dict:
    cases = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for config, duration, max_bytes, max_ratio in CASES:
            case = _case(config, min(duration, 2.0) if quick else duration)
            ratio = case["output_s"] / case["simulation_s"]
            case.update(output_over_simulation=ratio, max_bytes=max_bytes, max_ratio=max_ratio,
                        met=case["bytes"]["total"] <= max_bytes and (
                            max_ratio is None or ratio <= max_ratio))
            cases.append(case)
    return {"name": "run_folder", "cases": cases, "met": all(c["met"] for c in cases)}


def report(result: dict) -> str:
    lines = ["Run folders (size; output phase vs simulation, same run):"]
    for c in result["cases"]:
        b = c["bytes"]
        ratio = f" ≤ {c['max_ratio']:g}" if c["max_ratio"] else ""
        lines.append(
            f"  {c['config']} {c['duration_s']:g} s: {b['total'] / MB:.1f} MB (≤ "
            f"{c['max_bytes'] / MB:g}; traces {b['traces'] / MB:.1f}, animations "
            f"{b['animations'] / MB:.1f}, figures {b['figures'] / MB:.1f}, rest "
            f"{b['rest'] / MB:.2f}); simulation {c['simulation_s']:.2f} s, output "
            f"{c['output_s']:.2f} s = {c['output_over_simulation']:.2f}×{ratio}  "
            f"{'ok' if c['met'] else 'MISSED'}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
