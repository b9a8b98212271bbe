"""Write mutation/REPORT.md from mutmut's last run and print the score.

Run by ``make mutate`` after ``mutmut run``. The score is killed / (killed + survived +
timeout + suspicious) over the mutants that were checked; mutants with no covering test
count as survivors. Every survivor is listed with its diff and, if it is listed in
mutation/equivalent.toml, the sentence saying why it is equivalent (cannot change any
observable result); the others are marked "not yet killed".
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
MUTMUT = [sys.executable, "-m", "mutmut"]
KILLED = ("killed", "caught by type check")
UNKILLED = ("survived", "no tests", "timeout", "suspicious", "segfault")


def _mutmut(*args: str) -> str:
    return subprocess.run([*MUTMUT, *args], check=True, capture_output=True,
                          text=True).stdout


def statuses() -> dict[str, str]:
    """Every mutant of the last run → its status, from ``mutmut results --all``."""
    out = {}
    for line in _mutmut("results", "--all", "true").splitlines():
        m = re.match(r"\s*(\S+): (.+)$", line)
        if m:
            out[m.group(1)] = m.group(2).strip()
    return out


def module_of(mutant: str) -> str:
    """gtctlc.sim.engine.x__mutmut_3 → gtctlc.sim.engine."""
    return mutant.split(".x")[0].split(".x_")[0] if ".x" in mutant else mutant


def main() -> int:
    status = statuses()
    checked = {k: v for k, v in status.items() if v in KILLED + UNKILLED}
    killed = [k for k, v in checked.items() if v in KILLED]
    equivalent = tomllib.loads((HERE / "equivalent.toml").read_text()).get("equivalent", {})
    survivors = sorted(k for k, v in checked.items() if v in UNKILLED)
    explained = [k for k in survivors if k in equivalent]
    score = 100.0 * len(killed) / len(checked) if checked else float("nan")
    adjusted = (100.0 * (len(killed) + len(explained)) / len(checked) if checked
                else float("nan"))
    per_module: dict[str, list[int]] = {}
    for k, v in checked.items():
        row = per_module.setdefault(module_of(k), [0, 0])
        row[0 if v in KILLED else 1] += 1
    lines = ["# Mutation testing: the last run", "",
             "Written by `make mutate` (mutation/report.py); see mutation/README.md.", "",
             f"- mutants checked: {len(checked)} (not checked: {len(status) - len(checked)})",
             f"- killed: {len(killed)} — score {score:.1f} %",
             f"- survivors listed as equivalent: {len(explained)} — killed or equivalent "
             f"{adjusted:.1f} %",
             f"- survivors not yet killed: {len(survivors) - len(explained)}", "",
             "| module | killed | not killed | score |", "|---|---|---|---|"]
    for mod, (k, s) in sorted(per_module.items()):
        lines.append(f"| {mod} | {k} | {s} | {100 * k / (k + s):.1f} % |")
    lines += ["", "## Survivors", ""]
    for k in survivors:
        why = equivalent.get(k)
        lines += [f"### {k} ({status[k]})", "",
                  f"Equivalent: {why}" if why else "Not yet killed.", "", "```diff",
                  _mutmut("show", k).split("\n", 1)[-1].strip(), "```", ""]
    (HERE / "REPORT.md").write_text("\n".join(lines) + "\n")
    print(f"mutation score: {score:.1f} % killed ({len(killed)}/{len(checked)}); "
          f"{adjusted:.1f} % killed or equivalent; report: mutation/REPORT.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
