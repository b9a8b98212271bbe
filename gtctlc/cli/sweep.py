"""``gtctlc sweep``: Monte Carlo robustness, every controller on N perturbed plants."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gtctlc.cli import options

__all__ = ["register"]


def register(subparsers) -> None:
    """Add ``gtctlc sweep`` to the sub-command parsers."""
    from gtctlc.study.plants import SweepSpec

    p = subparsers.add_parser(
        "sweep", help="Monte Carlo robustness: every controller on N perturbed plants",
        description="Draw N plants from a seeded distribution of model errors (link mass "
                    "and inertia scales, payload, friction) and disturbance seeds, run every "
                    "controller on each (CTC and SMC keep the nominal model), and write "
                    "DIR/sweep.csv (plant × controller × joint), DIR/summary.csv and a box "
                    "plot. The same seed gives the same tables on every backend.")
    options.add_config(p)
    p.add_argument("--n", metavar="N", type=options.pos_int, default=SweepSpec.n,
                   help="number of plants (default %(default)s)")
    options.add_out(p, "<config name>-sweep")
    p.add_argument("--controllers", metavar="A,B", type=options.csv_list,
                   help="comma-separated controller names (default: all in the config)")
    p.add_argument("--duration", metavar="SECONDS", type=options.positive_float,
                   help="simulated time per run, overriding the config")
    options.add_distribution(p)
    p.add_argument("--seed", type=options.seed, default=None,
                   help="seed of the draws (default: the config's seed)")
    options.add_executor(p)
    p.add_argument("--no-figures", action="store_true", help="skip the box plot")
    options.add_quiet(p)
    p.set_defaults(handler=sweep)


def sweep(args: argparse.Namespace) -> int:
    """Run the sweep, write its folder, print the summary."""
    from gtctlc.cli.interrupts import exit_status, interrupted
    from gtctlc.output.runfolder import check_free, default_run_folder, staged_run_folder
    from gtctlc.study.executors import make_executor
    from gtctlc.study.preload import WORKER_MODULES
    from gtctlc.study.sweep_figure import FIGURE_MODULES

    if args.out is not None:  # refused at once, before workers start that would be waited for
        check_free(args.out, force=args.force, what="output folder")
    preload = WORKER_MODULES + (() if args.no_figures else FIGURE_MODULES)
    with make_executor(args.workers, args.dask, preload=preload) as ex:
        # the workers' start-up (the forkserver imports Pinocchio, the laws and
        # matplotlib, ~1 s) overlaps everything else this process does before the first
        # block (reading the config, which imports NumPy; importing Pinocchio, building
        # the experiment, the signal run): started before any of them
        ex.start()
        from gtctlc.config import load_config  # NumPy: after the start
        from gtctlc.study.sweep import run_sweep  # Pinocchio comes with the experiment

        cfg = load_config(args.config)
        if args.duration is not None:
            cfg = cfg.with_duration(args.duration)
        spec = options.spec_from_args(args, args.n)
        out = args.out or default_run_folder(cfg.name, "-sweep")
        with staged_run_folder(out, force=args.force, command="sweep", what="output folder",
                               manifest_extra={"config": cfg.name}) as stage:
            result = run_sweep(cfg, spec, controllers=args.controllers, executor=ex,
                               quiet=args.quiet)
            # the box plot on the workers while this process writes the tables
            result.write(stage, figures=not args.no_figures,
                         executor=None if result.interrupted else ex)
    _print_summary(result, out)
    if result.interrupted:
        print(f"gtctlc: sweep {interrupted()}; its {result.finished_runs} finished runs "
              f"were written to {str(out)!r}", file=sys.stderr)
        return exit_status()
    return 0


def _print_summary(result, out: Path) -> None:
    from gtctlc.output.tables import records_to_markdown
    from gtctlc.study.sweep_result import SUMMARY_METRICS

    rows = [r for r in result.summary() if r["joint"] == "all"
            and r["metric"] in SUMMARY_METRICS]
    print(records_to_markdown(rows, ["controller", "metric", "n_runs", "failure_rate",
                                     "mean", "std", "p5", "p50", "p95"]))
    state = "complete" if not result.interrupted else "INTERRUPTED (finished runs kept)"
    print(f"{result.finished_runs}/{result.total_runs} runs {state} on {result.backend} in "
          f"{result.seconds:.1f} s ({result.runs_per_second:.2f} runs/s); results in "
          f"{Path(out).expanduser().resolve()}")
