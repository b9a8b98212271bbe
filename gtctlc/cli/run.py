"""``gtctlc run``: a config's scenarios for its controllers, written as a run folder."""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from gtctlc.cli.options import (
    add_config,
    add_out,
    add_quiet,
    add_workers,
    csv_list,
    positive_float,
)

__all__ = ["CONSOLE_WIDTH", "EXIT_UNHEALTHY", "print_tables", "register"]

#: The console summary's longest line [characters].
CONSOLE_WIDTH = 100
#: Exit status when every run diverged, or with --strict when any is flagged or diverged.
EXIT_UNHEALTHY = 3


def register(subparsers) -> None:
    """Add ``gtctlc run`` to the sub-command parsers."""
    p = subparsers.add_parser(
        "run", help="run a config's scenarios for its controllers and write a run folder",
        description="Run every enabled scenario (step, disturbance, model_error) of CONFIG "
                    "for its controllers, print a summary per scenario (and, for the paper's "
                    "config, the paper comparison), "
                    "and write the run folder (metrics, figures, one animation per scenario "
                    "comparing the controllers, report.html). Every run gets a status: ok, "
                    "flagged (saturated, chattering, unsettled, over_velocity) or diverged. "
                    "Exit status: 0, or 3 when every run diverged (with --strict: when any "
                    "run is flagged or diverged), 2 for bad input.")
    add_config(p)
    add_out(p, "<config name>", noun="run folder")
    p.add_argument("--duration", metavar="SECONDS", type=positive_float,
                   help="simulated time per run, overriding the config")
    p.add_argument("--controllers", metavar="A,B", type=csv_list,
                   help="comma-separated controller names (default: all in the config)")
    p.add_argument("--scenarios", metavar="A,B", type=csv_list,
                   help="comma-separated scenarios (default: those enabled in the config)")
    add_workers(p, "local processes for the simulations and figures (default: serial for "
                   "suites simulating < 30 s, else 2 or the usable CPUs if fewer; results "
                   "are identical)")
    p.add_argument("--strict", action="store_true",
                   help="exit with status 3 when any run is flagged or diverged (without "
                        "it: only when every run diverged)")
    add_quiet(p)
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--no-animations", action="store_true",
                   help="skip the animations (one HTML page per scenario comparing the "
                        "controllers)")
    p.add_argument("--per-run-animations", action="store_true",
                   help="also write one animation per run (scenario × controller)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run the suite, print the tables, write the run folder."""
    from gtctlc.config import load_config
    from gtctlc.output.health import run_statuses
    from gtctlc.output.runfolder import default_run_folder
    from gtctlc.output.writer import run_and_write

    cfg = load_config(args.config)
    if args.duration is not None:
        cfg = cfg.with_duration(args.duration)
    if args.per_run_animations:
        cfg = replace(cfg, output=replace(cfg.output, per_run_animations=True))
    out = args.out or default_run_folder(cfg.name)
    t0 = time.perf_counter()
    result, folder = run_and_write(
        cfg, out, scenarios=args.scenarios, controllers=args.controllers, quiet=args.quiet,
        workers=args.workers, force=args.force, figures=False if args.no_figures else None,
        animations=False if args.no_animations else None, command="run")
    print_tables(result)  # the folder is complete: the console cannot lose it
    print(f"Results in {folder} (start with report.html)")
    print(timing_line(result, time.perf_counter() - t0))
    statuses = [s for s, _ in run_statuses(result.records).values()]
    if statuses and all(s == "diverged" for s in statuses):
        return EXIT_UNHEALTHY
    if args.strict and any(s != "ok" for s in statuses):
        return EXIT_UNHEALTHY
    return 0


def timing_line(result, total: float) -> str:
    """Where the time went, each figure a wall time [s]: in all, setting up (building the
    arms and plants, the console summary: the rest), simulating, writing, and the parts
    of writing (figures drawn alongside the others on worker processes);
    the parts on a second line if one would be over :data:`CONSOLE_WIDTH` characters."""
    t = result.timings
    parts = [f"tables, traces {t.get('tables', 0.0):.1f} s"]
    if "animations" in t:
        parts.append(f"animations {t['animations']:.1f} s")
    if "figures" in t:
        alongside = f" on {result.workers} workers alongside" if result.workers > 1 else ""
        parts.append(f"figures {t['figures']:.1f} s{alongside}")
    simulation, writing = t.get("simulation", 0.0), t.get("writing", 0.0)
    setup = max(total - simulation - writing, 0.0)
    head = (f"{total:.1f} s in all: setup {setup:.1f} s, simulation {simulation:.1f} s, "
            f"writing {writing:.1f} s")
    tail = f"({', '.join(parts)})"
    fits = len(head) + 1 + len(tail) <= CONSOLE_WIDTH
    return f"{head} {tail}" if fits else f"{head}\n  {tail}"


def print_tables(result) -> None:
    """The console summary of a suite result on stdout, no line over 100 characters: per
    scenario one row per controller (its key metrics on its worst joint, its status), the
    run health (each flagged run with its flags), and for the paper's config the paper's
    claims beside ours. Every metric of every joint is in the run folder
    (metrics.md, .csv, .json, report.html)."""
    import textwrap

    from gtctlc.output.health import health_line
    from gtctlc.output.report import SCENARIO_HEADINGS, is_paper_config, scenario_order
    from gtctlc.output.summary import summary_text

    records = result.records
    for scenario in scenario_order(result.scenarios()):
        print(f"{SCENARIO_HEADINGS.get(scenario, scenario)} ({scenario}), each controller's "
              "worst joint:")
        print(summary_text(records, scenario))
    print(textwrap.fill(health_line(records), CONSOLE_WIDTH, subsequent_indent="  "))
    print("Every metric of every joint: metrics.md (also .csv, .json, report.html).\n")
    if is_paper_config(result.experiment.config):
        print("The paper's claims (step scenario) beside ours, per controller (why: "
              "comparison.md):")
        for row in result.comparison():
            line = (f"{row['verdict']:>14}  {row['claim']}, {row['controller']}: "
                    f"{row['ours']} (rule: {row['rule']})")
            print(textwrap.fill(line, CONSOLE_WIDTH, subsequent_indent=" " * 16))
        print()
    for f in result.failures:
        print(textwrap.fill(f"diverged: {f.message}", CONSOLE_WIDTH, subsequent_indent="  "))
