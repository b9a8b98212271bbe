"""Write mutation/REPORT.md from mutmut's last run and print the score.

Run by ``make mutate`` after ``mutmut run``. The score is killed / (killed + survived +
suspicious) over the mutants that were checked; mutants with no covering test count as
survivors. A timeout counts as killed, as PIT and Stryker count it: the tests do not
finish on that mutant (a loop that no longer ends, or one that runs far longer), so a
test run would not pass with it; REPORT.md lists each with its diff. Every survivor is
listed with its diff and, if it is listed in mutation/equivalent.toml, the sentence
saying why it is equivalent (cannot change any observable result); the others are
marked "not yet killed".
"""

from __future__ import annotations

import json
import os
import sys
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
KILLED = ("killed", "caught by type check", "timeout")
UNKILLED = ("survived", "no tests", "suspicious", "segfault")


ROOT = HERE.parent


def _diff(mutant: str, module: str) -> str:
    """The mutant's diff against the source, by mutmut (run from the repository root)."""
    from mutmut.mutation.diff_apply import get_diff_for_mutant

    return get_diff_for_mutant(mutant, path=Path(module.replace(".", "/") + ".py")).strip()


def statuses() -> dict[str, dict[str, str]]:
    """Module → {mutant: status} for every mutated file of the last run (mutants/*.meta)."""
    from mutmut.stats import status_by_exit_code

    out = {}
    for meta in sorted((ROOT / "mutants").rglob("*.py.meta")):
        module = meta.relative_to(ROOT / "mutants").as_posix()[:-len(".py.meta")]
        codes = json.loads(meta.read_text()).get("exit_code_by_key", {})
        out[module.replace("/", ".")] = {k: status_by_exit_code[v] for k, v in codes.items()}
    return out


def main() -> int:
    os.chdir(ROOT)
    by_module = statuses()
    status = {k: v for mutants in by_module.values() for k, v in mutants.items()}
    checked = {k: v for k, v in status.items() if v in KILLED + UNKILLED}
    killed = [k for k, v in checked.items() if v in KILLED]
    equivalent = tomllib.loads((HERE / "equivalent.toml").read_text()).get("equivalent", {})
    survivors = sorted(k for k, v in checked.items() if v in UNKILLED)
    explained = [k for k in survivors if k in equivalent]
    timeouts = sorted(k for k, v in checked.items() if v == "timeout")
    score = 100.0 * len(killed) / len(checked) if checked else float("nan")
    adjusted = (100.0 * (len(killed) + len(explained)) / len(checked) if checked
                else float("nan"))
    lines = ["# Mutation testing: the last run", "",
             "Written by `make mutate` (mutation/report.py); see mutation/README.md.", "",
             f"- mutants checked: {len(checked)} of {len(status)} generated",
             f"- killed: {len(killed)}: score {score:.1f} % (of them {len(timeouts)} by a "
             "timeout, each listed below with its diff)",
             f"- survivors listed as equivalent: {len(explained)}: killed or equivalent "
             f"{adjusted:.1f} %",
             f"- survivors not yet killed: {len(survivors) - len(explained)}", "",
             "| module | mutants | not run | checked | killed | not killed | equivalent | score |",
             "|---|---|---|---|---|---|---|---|"]
    for mod, mutants in by_module.items():
        k = sum(v in KILLED for v in mutants.values())
        n = sum(v in KILLED + UNKILLED for v in mutants.values())
        e = sum(v in UNKILLED and m in equivalent for m, v in mutants.items())
        score_mod = f"{100 * k / n:.1f} %" if n else "not run"
        lines.append(f"| {mod} | {len(mutants)} | {len(mutants) - n} | {n} | {k} | {n - k} | "
                     f"{e} | {score_mod} |")
    module_of = {k: mod for mod, mutants in by_module.items() for k in mutants}
    lines += ["", "## Killed by a timeout", "",
              "The tests did not finish within mutmut's time limit on these mutants (a "
              "loop that no longer ends, or one that runs far longer).", ""]
    for k in timeouts:
        lines += [f"### {k}", "", "```diff", _diff(k, module_of[k]), "```", ""]
    lines += ["## Survivors", ""]
    for k in survivors:
        why = equivalent.get(k)
        lines += [f"### {k} ({status[k]})", "",
                  f"Equivalent: {why}" if why else "Not yet killed.", "", "```diff",
                  _diff(k, module_of[k]), "```", ""]
    (HERE / "REPORT.md").write_text("\n".join(lines) + "\n")
    print(f"mutation score: {score:.1f} % killed ({len(killed)}/{len(checked)}); "
          f"{adjusted:.1f} % killed or equivalent; report: mutation/REPORT.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
