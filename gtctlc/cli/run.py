"""``gtctlc run``: a config's scenarios for its controllers, written as a run folder."""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace

from gtctlc.cli.options import (
    add_config,
    add_out,
    add_quiet,
    add_workers,
    csv_list,
    pos_int,
    positive_float,
)

__all__ = ["CONSOLE_WIDTH", "EXIT_UNHEALTHY", "claim_lines", "print_tables", "register",
           "short_warning"]

#: The console summary's longest line [characters].
CONSOLE_WIDTH = 100
#: Exit status when every run diverged, or with --strict when any is flagged or diverged.
EXIT_UNHEALTHY = 3


def register(subparsers) -> None:
    """Add ``gtctlc run`` to the sub-command parsers."""
    p = subparsers.add_parser(
        "run", help="run a config's scenarios for its controllers and write a run folder",
        description="Run every enabled scenario (step, disturbance, model_error, and any "
                    "other registered scenario the config enables) of CONFIG "
                    "for its controllers, print a summary per scenario (and, for the paper's "
                    "config, the paper comparison), "
                    "and write the run folder (metrics, figures, one animation per scenario "
                    "comparing the controllers, report.html). Every run gets a status: ok, "
                    "flagged (saturated, chattering, unsettled, over_velocity, overshoot, "
                    "offset, softened) or diverged. Exit status: 0, or 3 when every run "
                    "diverged (with --strict: when any run is flagged or diverged; a run "
                    "flagged only with its controller's expected_flags, marked *, is not "
                    "counted), 2 for bad input.")
    add_config(p)
    add_out(p, "<config name>", noun="run folder")
    p.add_argument("--duration", metavar="SECONDS", type=positive_float,
                   help="simulated time per run, overriding the config")
    p.add_argument("--controllers", metavar="A,B", type=csv_list,
                   help="comma-separated controller names (default: all in the config)")
    p.add_argument("--scenarios", metavar="A,B", type=csv_list,
                   help="comma-separated scenarios (default: those enabled in the config)")
    p.add_argument("--seeds", metavar="N", type=pos_int,
                   help="N noise realisations and N model-error plants (seed 0 the "
                        "configured ones), each metric with its mean and 95 %% interval "
                        "(default: the config's seeds, 1)")
    add_workers(p, "local processes for the simulations and figures (default: serial for "
                   "suites simulating < 30 s, else 2 or the usable CPUs if fewer; results "
                   "are identical)")
    p.add_argument("--strict", action="store_true",
                   help="exit with status 3 when any run is flagged or diverged (without "
                        "it: only when every run diverged); a run whose flags are all its "
                        "controller's expected_flags does not count")
    add_quiet(p)
    p.add_argument("--no-figures", action="store_true", help="skip the figures")
    p.add_argument("--no-animations", action="store_true",
                   help="skip the animations (one HTML page per scenario comparing the "
                        "controllers)")
    p.add_argument("--per-run-animations", action="store_true",
                   help="also write one animation per run (scenario × controller)")
    p.set_defaults(handler=run)


def short_warning(message, category, filename, lineno, line=None) -> str:
    """A warning on the console of ``gtctlc run``: one line of at most
    :data:`CONSOLE_WIDTH` characters, pointing to the run folder's warnings.txt, which
    keeps it in full; in full when it is shown because the run is failing (no run folder
    will keep it)."""
    text = " ".join(str(message).split())
    head, tail = "gtctlc: warning: ", " (see warnings.txt)"
    if sys.exc_info()[0] is not None:
        return f"{head}{text}\n"
    text = getattr(message, "short", None) or text  # the warning's own summary, if any
    room = CONSOLE_WIDTH - len(head) - len(tail)
    if len(text) > room:
        text = text[:room - 1].rsplit(" ", 1)[0].rstrip(" ,;:(") + "…"
    return f"{head}{text}{tail}\n"


def run(args: argparse.Namespace) -> int:
    """Run the suite, print the tables, write the run folder (each warning on one short
    line, in full in the folder's warnings.txt)."""
    import warnings

    shown = warnings.formatwarning
    warnings.formatwarning = short_warning
    try:
        return _run(args)
    finally:
        warnings.formatwarning = shown


def _run(args: argparse.Namespace) -> int:
    from gtctlc.analysis.health import run_statuses
    from gtctlc.config import load_config
    from gtctlc.output.runfolder import default_run_folder
    from gtctlc.study.run import run_and_write

    cfg = load_config(args.config)
    if args.duration is not None:
        cfg = cfg.with_duration(args.duration)
    if args.per_run_animations:
        cfg = replace(cfg, output=replace(cfg.output, per_run_animations=True))
    if args.seeds is not None:
        cfg = replace(cfg, seeds=args.seeds)
    out = args.out or default_run_folder(cfg.name)
    t0 = time.perf_counter()
    result, folder = run_and_write(
        cfg, out, scenarios=args.scenarios, controllers=args.controllers, quiet=args.quiet,
        workers=args.workers, force=args.force, figures=False if args.no_figures else None,
        animations=False if args.no_animations else None, command="run")
    print_tables(result)  # the folder is complete: the console cannot lose it
    print(f"Results in {folder} (start with report.html)")
    print(timing_line(result, time.perf_counter() - t0))
    runs = list(run_statuses(result.records).values())
    if runs and all(h.status == "diverged" for h in runs):
        return EXIT_UNHEALTHY
    if args.strict and any(h.unhealthy for h in runs):  # all flags expected: not counted
        return EXIT_UNHEALTHY
    return 0


def timing_line(result, total: float) -> str:
    """Where the time went, each figure a wall time [s]: in all, setting up (the imports,
    building the arms, plants and controllers, the console summary: the rest), simulating,
    analysing (what the runs mean: metrics, designs, the paper's evidence and comparison,
    :mod:`gtctlc.study.suite_analysis`), writing, and the parts of writing (figures drawn
    alongside the others on worker processes); the parts on a second line if one would be
    over :data:`CONSOLE_WIDTH` characters."""
    t = result.timings
    parts = [f"tables, traces {t.get('tables', 0.0):.1f} s"]
    if "animations" in t:
        parts.append(f"animations {t['animations']:.1f} s")
    if "videos" in t:
        parts.append(f"videos {t['videos']:.1f} s")
    if "figures" in t:
        alongside = f" on {result.workers} workers alongside" if result.workers > 1 else ""
        parts.append(f"figures {t['figures']:.1f} s{alongside}")
    simulation, analysis = t.get("simulation", 0.0), t.get("analysis", 0.0)
    writing = t.get("writing", 0.0)
    setup = max(total - simulation - analysis - writing, 0.0)
    head = (f"{total:.1f} s in all: setup {setup:.1f} s, simulation {simulation:.1f} s, "
            f"analysis {analysis:.1f} s, writing {writing:.1f} s")
    tail = f"({', '.join(parts)})"
    fits = len(head) + 1 + len(tail) <= CONSOLE_WIDTH
    return f"{head} {tail}" if fits else f"{head}\n  {tail}"


def claim_lines(rows: list[dict]) -> list[str]:
    """One line per claim of the comparison: the claim, where the paper makes it, and
    each controller's (pair's, set's) verdict."""
    claims: dict[tuple[str, str], list[str]] = {}
    for row in rows:
        who = "" if row["controller"] == "—" else f"{row['controller']} "
        claims.setdefault((row["claim"], row["source"]), []).append(who + row["verdict"])
    return [f"{claim} [{source}]: {'; '.join(v)}" for (claim, source), v in claims.items()]


def print_tables(result) -> None:
    """The console summary of a suite result on stdout, no line over 100 characters: per
    scenario one row per controller (its key metrics on its worst joint, its status), the
    run health (each flagged run with its flags), and for the paper's config the paper's
    claims beside ours. Every metric of every joint is in the run folder
    (metrics.md, .csv, .json, report.html)."""
    import textwrap

    from gtctlc.analysis.health import health_line
    from gtctlc.analysis.seed_stats import seeds_note
    from gtctlc.config.scenario_registry import known
    from gtctlc.output.noise import noise_line
    from gtctlc.output.report import heading, is_paper_config, scenario_order
    from gtctlc.output.summary import summary_text
    from gtctlc.robot.units import joint_unit_map

    records = result.records
    units = joint_unit_map(result.experiment.robot)  # a prismatic joint's in m and N
    for scenario in scenario_order(result.scenarios()):
        print(f"{heading(scenario)} ({scenario}), each metric on the "
              "controller's worst joint (jk):")
        print(summary_text(records, scenario, CONSOLE_WIDTH, units))
        if seeds_note(records, scenario):
            print(textwrap.fill(seeds_note(records, scenario), CONSOLE_WIDTH) + "\n")
        row = known(scenario)
        if row is not None and row.disturbance == "noise" and noise_line(result):
            print(textwrap.fill(noise_line(result), CONSOLE_WIDTH, subsequent_indent="  ")
                  + "\n")
    print(textwrap.fill(health_line(records), CONSOLE_WIDTH, subsequent_indent="  "))
    print("Every metric of every joint: metrics.md (also .csv, .json, report.html).\n")
    if is_paper_config(result.experiment.config):
        print("The paper's claims beside ours, one line per claim (numbers, rules and why: "
              "comparison.md):")
        for line in claim_lines(result.comparison()):
            print(textwrap.fill(line, CONSOLE_WIDTH, subsequent_indent=" " * 4))
        print()
    for f in result.failures:
        print(textwrap.fill(f"diverged: {f.message}", CONSOLE_WIDTH, subsequent_indent="  "))
    for k, f in result.seed_failures:
        print(textwrap.fill(f"diverged (seed {k}): {f.message}", CONSOLE_WIDTH,
                            subsequent_indent="  "))
