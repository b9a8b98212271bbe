"""``gtctlc run``: a config's scenarios for its controllers, written as a run folder."""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

from gtctlc.cli.options import add_config, add_out, add_workers, csv_list, positive_float

__all__ = ["EXIT_UNHEALTHY", "register"]

#: Exit status when every run diverged, or with --strict when any is flagged or diverged.
EXIT_UNHEALTHY = 3


def register(subparsers) -> None:
    """Add ``gtctlc run`` to the sub-command parsers."""
    p = subparsers.add_parser(
        "run", help="run a config's scenarios for its controllers and write a run folder",
        description="Run every enabled scenario (step, disturbance, model_error) of CONFIG "
                    "for its controllers, print the metrics table and the paper comparison, "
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
    p.add_argument("--quiet", action="store_true", help="no progress output")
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
    from gtctlc.output.runfolder import check_free, default_run_folder
    from gtctlc.output.writer import run_and_write

    cfg = load_config(args.config)
    if args.duration is not None:
        cfg = cfg.with_duration(args.duration)
    if args.per_run_animations:
        cfg = replace(cfg, output=replace(cfg.output, per_run_animations=True))
    out = args.out or default_run_folder(cfg.name)
    check_free(out, force=args.force)
    t0 = time.perf_counter()
    result, folder = run_and_write(
        cfg, out, scenarios=args.scenarios, controllers=args.controllers, quiet=args.quiet,
        workers=args.workers, force=args.force, figures=False if args.no_figures else None,
        animations=False if args.no_animations else None, before_writing=print_tables)
    print(f"Results in {folder} (report: {folder / 'report.html'})")
    print(timing_line(result, time.perf_counter() - t0))
    statuses = [s for s, _ in run_statuses(result.records).values()]
    if statuses and all(s == "diverged" for s in statuses):
        return EXIT_UNHEALTHY
    if args.strict and any(s != "ok" for s in statuses):
        return EXIT_UNHEALTHY
    return 0


def timing_line(result, total: float) -> str:
    """Where the time went, each figure a wall time [s]: in all, simulating, writing,
    and the parts of writing (figures drawn alongside the others on worker processes)."""
    t = result.timings
    parts = [f"tables and traces {t.get('tables', 0.0):.1f} s"]
    if "animations" in t:
        parts.append(f"animations {t['animations']:.1f} s")
    if "figures" in t:
        alongside = (f" on {result.workers} worker processes, alongside"
                     if result.workers > 1 else "")
        parts.append(f"figures {t['figures']:.1f} s{alongside}")
    return (f"{total:.1f} s in all: simulation {t.get('simulation', 0.0):.1f} s, writing "
            f"{t.get('writing', 0.0):.1f} s ({', '.join(parts)})")


def print_tables(result) -> None:
    """The metrics table and the paper comparison of a suite result, on stdout."""
    from gtctlc.output.comparison import compare_with_paper, comparison_markdown
    from gtctlc.output.health import health_line
    from gtctlc.output.metrics import records_to_markdown

    records = result.records
    keys = ["scenario", "controller", "joint", "overshoot_pct", "rise_time_s",
            "settling_time_s", "steady_state_error_rad", "rms_error_rad", "peak_torque_nm",
            "chattering", "saturation_pct", "velocity_limit_pct", "status", "flags"]
    print(records_to_markdown(records, keys))
    print(health_line(records) + "\n")
    print("The paper's claims (step scenario) beside ours:\n")
    kind = result.experiment.config.reference.kind
    print(comparison_markdown(compare_with_paper(records, reference_kind=kind,
                                                 families=result.families)))
    for f in result.failures:
        print(f"diverged: {f.message}")
