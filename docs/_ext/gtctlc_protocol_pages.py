"""Generated pages of what a run is made of: the scenarios (the scenario registry), the
realism presets (the TOML files shipped in ``gtctlc/config/presets``) and the bench's
protocol (its criteria rows and the ``[bench]`` spec's defaults). Called by
:func:`gtctlc_pages.generate`; each reads the code's own tables, so a row added there
appears here."""

from __future__ import annotations

import dataclasses
import tomllib


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def scenarios_page() -> str:
    """One row per registered scenario: plant, disturbance, realism, twin, metrics."""
    from gtctlc.config.scenario_registry import registered_scenarios

    lines = ["# Scenarios (generated)", "",
             "Generated from the scenario registry ({py:mod}`gtctlc.config.scenario_registry`) "
             "when the docs are built. A scenario of your own is one `register_scenario` "
             "row and a `[scenarios.<name>]` table (DESIGN.md's recipe; "
             "[Scenarios](../scenarios.md) for the paper's three).", "",
             "| scenario | heading | plant | disturbance | realism | twin | summary metrics |",
             "|---|---|---|---|---|---|---|"]
    for row in registered_scenarios():
        lines.append(f"| `{row.name}` | {_cell(row.heading)} | {row.plant} | {row.disturbance} "
                     f"| {row.realism} | {row.twin or '—'} | "
                     f"{', '.join(f'`{m}`' for m in row.metrics)} |")
    for row in registered_scenarios():
        lines += ["", f"## {row.name}", "", _cell(row.title) + "."]
        if row.note:
            lines += ["", row.note]
    return "\n".join(lines) + "\n"


def presets_page() -> str:
    """Each shipped realism preset: its numbers, and the assumptions it states."""
    from gtctlc.config.realism import realism_presets

    lines = ["# Realism presets (generated)", "",
             "The digital loops shipped with gtctlc (`realism = \"<name>\"` in a config, or "
             "`[realism] preset = \"<name>\"` with parts overridden), read from their TOML "
             "files when the docs are built. `realism = \"ideal\"` (the default) is the "
             "paper's loop: exact state, no delay, torque applied as computed. Every number "
             "is an assumption the file states; `gtctlc config show` prints them."]
    for name, path in realism_presets().items():
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        lines += ["", f"## {name}", "", f"Control period: {data.get('control_dt', '—')} s.",
                  "", "| part | key | value |", "|---|---|---|"]
        for part in ("sensing", "actuation", "friction"):
            for key, value in data.get(part, {}).items():
                lines.append(f"| `{part}` | `{key}` | {_cell(value)} |")
        lines += ["", "Assumptions:", ""]
        lines += [f"- {_cell(a)}" for a in data.get("assumptions", [])]
    return "\n".join(lines) + "\n"


def bench_page() -> str:
    """The bench's criteria (its rows, with their levels at the defaults), those still
    pending, and the success spec's defaults."""
    from gtctlc.bench import criteria as crit
    from gtctlc.config.bench import BenchConfig

    b = BenchConfig()
    n = b.levels
    lines = ["# The bench protocol (generated)", "",
             "`gtctlc bench [CONFIG]` varies each criterion alone from the nominal run, in "
             f"`levels` = {n} levels by default, on every task of its task set, for every "
             "controller of the config. Score per criterion = % of its runs that succeeded; "
             "overall = the mean of the criteria. Read from "
             "{py:mod}`gtctlc.bench.criteria` and {py:class}`gtctlc.config.bench.BenchConfig` "
             "when the docs are built ([the guide](../guide/studies-cli.md) shows a "
             "leaderboard).", "",
             "| criterion | what it varies | unit | levels at the defaults |", "|---|---|---|---|"]
    for c in crit.CRITERIA:
        levels = c.levels(b, n)
        lines.append(f"| `{c.name}` | {_cell(c.title)} | {_cell(c.unit)} | "
                     f"{levels[0]:.4g} … {levels[-1]:.4g} |")
    pending = getattr(crit, "PENDING", {})
    if pending:
        lines += ["", "Not yet available (listed in a bench's report as such):", ""]
        lines += [f"- `{k}`: {_cell(v)}" for k, v in pending.items()]
    lines += ["", "## The `[bench]` table and its defaults", "",
              "| key | default |", "|---|---|"]
    for f in dataclasses.fields(b):
        lines.append(f"| `{f.name}` | {_cell(getattr(b, f.name))} |")
    return "\n".join(lines) + "\n"
