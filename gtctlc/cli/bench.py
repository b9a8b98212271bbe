"""``gtctlc bench``: a robustness score, every controller of a config under the protocol."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gtctlc.cli import options

__all__ = ["register"]


def register(subparsers) -> None:
    """Add ``gtctlc bench`` to the sub-command parsers."""
    p = subparsers.add_parser(
        "bench", help="robustness score: criteria varied one at a time, every controller",
        description="Vary each criterion (link masses, payload, torque noise, pushes, and the "
                    "digital loop's friction, measurement noise, actuator lag and delay) alone "
                    "from the nominal plant in N levels, run every controller of the config "
                    "on each level of each task (step, quintic, sum of sines), judge each run "
                    "by the config's [bench] spec, and write DIR/bench.csv (a row per run, "
                    "with why it failed), DIR/score.csv (% of runs passed per criterion, "
                    "and their mean), DIR/report.html and DIR/config.toml. The same config "
                    "gives the same tables on every backend. Ctrl-C keeps the criteria "
                    "that finished.")
    p.add_argument("config", nargs="?", default="puma_bench",
                   help="config file, or the name of a shipped config (default: puma_bench, "
                        "every controller family on the PUMA 560; ur5_bench on the UR5)")
    options.add_out(p, "<config name>-bench")
    p.add_argument("--levels", metavar="N", type=options.pos_int,
                   help="levels per criterion (default: [bench] levels, 11)")
    p.add_argument("--criteria", metavar="A,B", type=options.csv_list,
                   help="comma-separated criteria (default: [bench] criteria, or all)")
    p.add_argument("--duration", metavar="SECONDS", type=options.positive_float,
                   help="simulated time per run, overriding [bench] duration")
    options.add_executor(p)
    p.add_argument("--no-figures", action="store_true", help="skip the report's figures")
    options.add_quiet(p)
    p.set_defaults(handler=bench)


def bench(args: argparse.Namespace) -> int:
    """Run the bench, write its folder, print the leaderboard."""
    import dataclasses

    from gtctlc.bench.run import bench_config, run_bench
    from gtctlc.cli.interrupts import exit_status, interrupted
    from gtctlc.output.runfolder import default_run_folder, staged_run_folder
    from gtctlc.study.executors import make_executor
    from gtctlc.study.experiment import WORKER_MODULES

    cfg = bench_config(args.config, args.levels, args.criteria)
    if args.duration is not None:
        cfg = bench_config(dataclasses.replace(
            cfg, bench=dataclasses.replace(cfg.bench, duration=args.duration)))
    out = args.out or default_run_folder(cfg.name, "-bench")
    extra: dict = {"config": cfg.name}
    with staged_run_folder(out, force=args.force, command="bench", what="output folder",
                           manifest_extra=extra) as stage:
        with make_executor(args.workers, args.dask, preload=WORKER_MODULES) as ex:
            ex.start()
            result = run_bench(cfg, executor=ex, quiet=args.quiet)
        if not result.criteria:  # nothing finished: nothing to keep
            raise KeyboardInterrupt
        if result.interrupted:
            extra.update(interrupted=True, criteria_not_run=result.not_run)
        result.write(stage, figures=not args.no_figures)
    _print_leaderboard(result, out)
    if result.interrupted:
        print(f"gtctlc: bench {interrupted()}; the criteria that finished "
              f"({', '.join(result.criteria)}) were written to {str(out)!r}, not run: "
              f"{', '.join(result.not_run)}", file=sys.stderr)
        return exit_status()
    return 0


def _print_leaderboard(result, out: Path) -> None:
    from gtctlc.output.tables import records_to_markdown

    board = [{k: (f"{v:.1f}" if isinstance(v, float) else v) for k, v in r.items()}
             for r in result.leaderboard()]
    print(records_to_markdown(board, ["controller", *result.criteria, "overall"]))
    print(f"{len(result.rows)} runs on {result.backend} in {result.seconds:.1f} s; scores "
          f"[% of runs passed]; results in {Path(out).expanduser().resolve()}")
