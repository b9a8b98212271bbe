"""``gtctlc tune``: one controller's gains by differential evolution."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gtctlc.cli import options

__all__ = ["register"]


def register(subparsers) -> None:
    """Add ``gtctlc tune`` to the sub-command parsers."""
    p = subparsers.add_parser(
        "tune", help="optimise a controller's gains (differential evolution)",
        description="Tune one controller's gains with SciPy's differential evolution against "
                    "J = Σ_joints [w_itae·ITAE + w_os·overshoot%/100 + w_ch·chattering] "
                    "(a diverged run costs w_div), averaged over the nominal plant and "
                    "--mc Monte Carlo plants. Writes the tuned [controllers.NAME] TOML "
                    "snippet, the full config with it merged, and a before/after table.")
    options.add_config(p)
    p.add_argument("--controller", required=True, metavar="NAME",
                   help="the controller to tune (its name in the config)")
    _add_search(p)
    _add_cost(p)
    options.add_executor(p)
    options.add_out(p, "<config>-tune-<NAME>", replaces="output folder / --write-config file")
    p.add_argument("--write-config", metavar="OUT.toml", type=Path,
                   help="also write the full config with the tuned gains here "
                        "(`gtctlc run OUT.toml` runs it)")
    options.add_quiet(p)
    p.set_defaults(handler=tune)


def _add_search(p: argparse.ArgumentParser) -> None:
    """What is tuned, over which bounds, horizon and Monte Carlo set, with which DE."""
    from gtctlc.study.tune import TuneSpec

    d = TuneSpec("x")
    p.add_argument("--gains", metavar="A,B", type=options.csv_list,
                   help="gain keys to tune (default: all of the family's, except those at 0)")
    p.add_argument("--per-joint", action="store_true",
                   help="one factor per joint (default: one per gain, joints' ratios kept)")
    p.add_argument("--scale-range", metavar="LOW,HIGH", type=options.pair, default=d.scale_range,
                   help="default bounds as factors on the starting gains (default 0.25,4)")
    p.add_argument("--bounds", metavar="FILE", type=Path,
                   help="TOML file of absolute bounds: [NAME] gain = [low, high]")
    p.add_argument("--duration", metavar="SECONDS", type=options.positive_float, default=d.duration,
                   help="simulated horizon per evaluation (default %(default)s s)")
    p.add_argument("--mc", metavar="M", type=int, default=0,
                   help="Monte Carlo plants besides the nominal one (default 0); their "
                        "distribution as for gtctlc sweep")
    options.add_distribution(p)
    p.add_argument("--seed", type=options.seed, default=None,
                   help="seed of DE and of the Monte Carlo draws (default: the config's)")
    p.add_argument("--popsize", type=options.pos_int, default=d.popsize,
                   help="DE population per dimension (default %(default)s)")
    p.add_argument("--maxiter", type=options.pos_int, default=d.maxiter,
                   help="DE generations (default %(default)s)")


def _add_cost(p: argparse.ArgumentParser) -> None:
    """The cost weights."""
    from gtctlc.study.tune import CostWeights

    w = CostWeights()
    p.add_argument("--w-itae", type=options.nonneg_float, default=w.itae, metavar="W",
                   help="ITAE weight [1/(rad·s²)] (default %(default)s)")
    p.add_argument("--w-overshoot", type=options.nonneg_float, default=w.overshoot, metavar="W",
                   help="overshoot weight per 100 %% (default %(default)s)")
    p.add_argument("--w-chattering", type=options.nonneg_float, default=w.chattering, metavar="W",
                   help="chattering weight [1/(N·m)] (default %(default)s)")
    p.add_argument("--w-diverged", type=options.nonneg_float, default=w.diverged, metavar="J",
                   help="cost of a diverged run (default %(default)s)")


def tune(args: argparse.Namespace) -> int:
    """Tune, write the folder (and --write-config), print the tables and the snippet."""
    from gtctlc.cli.interrupts import exit_status, interrupted
    from gtctlc.config import load_config
    from gtctlc.output.runfolder import check_free, default_run_folder, staged_run_folder
    from gtctlc.study.executors import make_executor
    from gtctlc.study.experiment import WORKER_MODULES
    from gtctlc.study.tune import tune as tune_gains
    from gtctlc.study.tune_result import tuned_config_problem

    cfg = load_config(args.config)
    cc = cfg.controller(args.controller)
    spec = _spec(args, cfg, cc)
    out = args.out or default_run_folder(cfg.name, f"-tune-{cc.name}")
    if args.write_config is not None:
        check_free(args.write_config, force=args.force, what="config file",
                   proof=tuned_config_problem)
    with staged_run_folder(out, force=args.force, command="tune", what="output folder",
                           manifest_extra={"config": cfg.name,
                                           "controller": cc.name}) as stage:
        with make_executor(args.workers, args.dask, preload=WORKER_MODULES) as ex:
            ex.start()  # the workers' start-up overlaps building the experiment
            result = tune_gains(cfg, spec, executor=ex, quiet=args.quiet)
        result.write(stage)
    print(result.markdown())
    print(result.snippet())
    if args.write_config is not None:
        result.write_config(args.write_config, replace=args.force)
        print(f"Full config with the tuned gains: {args.write_config} "
              f"(gtctlc run {args.write_config})")
    note = "" if result.improved else " (no improvement: the starting gains are kept)"
    where = Path(out).expanduser().resolve()
    if result.interrupted:
        print(f"gtctlc: tune {interrupted()} after {result.nfev} evaluations; the best gains "
              f"so far{note} are in {str(where)!r}", file=sys.stderr)
        return exit_status()
    print(f"Tuned {cc.name} in {result.seconds:.1f} s, {result.nfev} evaluations on "
          f"{result.backend}{note}; results in {where}")
    return 0


def _spec(args: argparse.Namespace, cfg, cc):
    """The TuneSpec of the parsed options (bounds read from --bounds)."""
    from gtctlc.study.tune import CostWeights, TuneSpec, read_bounds

    bounds = ({} if args.bounds is None else
              read_bounds(args.bounds, cc.name, cc.type, [c.name for c in cfg.controllers]))
    return TuneSpec(
        controller=cc.name, gains=tuple(args.gains) if args.gains else None,
        per_joint=args.per_joint, scale_range=args.scale_range, bounds=bounds,
        duration=args.duration,
        weights=CostWeights(args.w_itae, args.w_overshoot, args.w_chattering, args.w_diverged),
        mc=args.mc, mc_spec=options.spec_from_args(args, 1), popsize=args.popsize,
        maxiter=args.maxiter, seed=args.seed)
