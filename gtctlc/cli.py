"""The ``gtctlc`` command line.

    gtctlc run [CONFIG] [--out DIR] [--duration S] [--controllers A,B] [--scenarios …]
               [--workers N] [--force] [--quiet] [--no-figures] [--no-animations]
    gtctlc config validate FILE
    gtctlc config show FILE
    gtctlc robots

Bad input (config, URDF, gain, trajectory) prints one line ``gtctlc: error: …`` on
stderr, with no traceback, and exits with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from gtctlc.errors import GtctlcError

__all__ = ["main"]

DEFAULT_CONFIG = "paper"

#: Modules that add sub-commands: each defines ``add_cli(subparsers)``, which adds its
#: parsers and sets ``handler=<function(args) -> int>`` on them with ``set_defaults``.
COMMAND_MODULES: tuple[str, ...] = ("gtctlc.sweep", "gtctlc.tune")


def _csv_list(text: str) -> list[str]:
    return [s.strip() for s in text.split(",") if s.strip()]


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (and exit 2), like bad input."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see --help)\n")


def _parser() -> argparse.ArgumentParser:
    from gtctlc import __version__

    p = _Parser(
        prog="gtctlc",
        description="Nonlinear robust control of robot manipulators: CTC, SMC, FSMC, CTLC, "
                    "GTFSMC and GTCTLC on exact Pinocchio dynamics.",
    )
    p.add_argument("--version", action="version", version=f"gtctlc {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    run = sub.add_parser(
        "run", help="run a config's scenarios for its controllers and write a run folder",
        description="Run every enabled scenario (step, disturbance, model_error) of CONFIG "
                    "for its controllers, print the metrics table and the paper comparison, "
                    "and write the run folder (metrics, figures, Meshcat animations, "
                    "report.html).")
    run.add_argument("config", nargs="?", default=DEFAULT_CONFIG,
                     help="config file, or the name of a shipped config (default: paper)")
    run.add_argument("--out", metavar="DIR", type=Path,
                     help="run folder (default: runs/<timestamp>-<config name>); an existing "
                          "folder is an error unless --force")
    run.add_argument("--duration", metavar="SECONDS", type=_positive_float,
                     help="simulated time per run, overriding the config")
    run.add_argument("--controllers", metavar="A,B", type=_csv_list,
                     help="comma-separated controller names (default: all in the config)")
    run.add_argument("--scenarios", metavar="A,B", type=_csv_list,
                     help="comma-separated scenarios (default: those enabled in the config)")
    run.add_argument("--workers", metavar="N", type=int,
                     help="local processes for the simulations and figures (default: serial "
                          "for suites simulating < 30 s, else 2 or the usable CPUs if "
                          "fewer; results are identical)")
    run.add_argument("--force", action="store_true", help="replace an existing run folder")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--no-figures", action="store_true", help="skip the figures")
    run.add_argument("--no-animations", action="store_true",
                     help="skip the Meshcat HTML animations")

    cfg = sub.add_parser("config", help="validate or show a config",
                         description="Validate a config, or print it fully resolved.")
    csub = cfg.add_subparsers(dest="config_command", metavar="ACTION", parser_class=_Parser)
    v = csub.add_parser("validate", help="check a config file; exit 2 with the error if bad")
    v.add_argument("file")
    s = csub.add_parser("show", help="print the fully resolved config as TOML (every "
                                     "gain as used, the fuzzy tables)")
    s.add_argument("file")

    sub.add_parser("robots", help="list the arms example-robot-data offers on this install",
                   description="List the URDFs example-robot-data installed, by the name "
                               "to give as robot.example_robot_data in a config.")
    for module in COMMAND_MODULES:  # each registers its sub-command(s) with a handler
        importlib.import_module(module).add_cli(sub)
    return p


def _print_tables(result) -> None:
    """The metrics table and the paper comparison, on stdout."""
    from gtctlc.metrics import records_to_markdown
    from gtctlc.report import compare_with_paper, comparison_markdown

    records = result.records
    keys = ["scenario", "controller", "joint", "overshoot_pct", "rise_time_s",
            "settling_time_s", "steady_state_error_rad", "rms_error_rad", "peak_torque_nm",
            "chattering", "saturation_pct", "status"]
    print(records_to_markdown(records, keys))
    print("The paper's claims (step scenario) beside ours:\n")
    kind = result.experiment.config.reference.kind
    print(comparison_markdown(compare_with_paper(records, reference_kind=kind,
                                                 families=result.families)))
    for f in result.failures:
        print(f"diverged: {f.message}")


def _cmd_run(args) -> int:
    from gtctlc.config import load_config
    from gtctlc.report import run_and_write

    cfg = load_config(args.config)
    if args.duration is not None:
        cfg = cfg.with_duration(args.duration)
    if args.workers is not None and args.workers < 1:
        raise GtctlcError(f"--workers {args.workers}: expected an integer ≥ 1")
    out = args.out or Path("runs") / f"{time.strftime('%Y%m%d-%H%M%S')}-{cfg.name}"
    if Path(out).exists() and not args.force:
        raise GtctlcError(f"run folder {str(out)!r} already exists; pass --force to replace it")
    t0 = time.perf_counter()
    result, folder = run_and_write(
        cfg, out, scenarios=args.scenarios, controllers=args.controllers, quiet=args.quiet,
        workers=args.workers, force=args.force, figures=False if args.no_figures else None,
        animations=False if args.no_animations else None, before_writing=_print_tables)
    timing = ", ".join(f"{k} {v:.1f} s" for k, v in result.timings.items())
    print(f"Results in {folder} (report: {folder / 'report.html'}); "
          f"{time.perf_counter() - t0:.1f} s ({timing})")
    return 0


def _cmd_config(args) -> int:
    from gtctlc.config import load_config
    from gtctlc.experiments import build_experiment, resolved_config

    if args.config_command is None:
        raise GtctlcError("config needs an action: validate FILE or show FILE")
    cfg = load_config(args.file)
    if args.config_command == "validate":
        exp = build_experiment(cfg)  # robot, joints, home pose, reference, gains
        print(f"{args.file}: ok ({exp.robot.name}, {exp.robot.nv} joints, "
              f"{len(cfg.controllers)} controllers)")
    else:
        print(resolved_config(build_experiment(cfg)).to_toml(), end="")
    return 0


def _cmd_robots(args) -> int:
    from gtctlc.robot import example_robot_urdfs

    urdfs = example_robot_urdfs()
    if not urdfs:
        raise GtctlcError("example-robot-data is not installed")
    width = max(len(k) for k in urdfs)
    for name, path in urdfs.items():
        print(f"{name:<{width}}  {path}")
    return 0


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    return f"gtctlc: warning: {' '.join(str(message).split())}\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gtctlc`` console script; returns the exit status."""
    import warnings

    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    handlers = {"run": _cmd_run, "config": _cmd_config, "robots": _cmd_robots}
    handler = getattr(args, "handler", None) or handlers[args.command]
    shown = warnings.formatwarning
    warnings.formatwarning = _one_line_warning  # warnings, like errors, on one line
    try:
        return handler(args)
    except GtctlcError as exc:
        message = " ".join(str(exc).split())
        print(f"gtctlc: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("gtctlc: interrupted; no run folder was left behind", file=sys.stderr)
        return 130
    finally:
        warnings.formatwarning = shown


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
