"""The ``gtctlc`` command line.

    gtctlc run [CONFIG] [--out DIR] [--duration S] [--controllers A,B] [--scenarios …]
               [--workers N] [--force] [--quiet] [--no-figures] [--no-animations]
               [--per-run-animations]
    gtctlc animate RUN_FOLDER --video [--scenarios A,B] [--fps N] [--width PX]
               [--height PX] [--gif | --no-gif] [--force] [-q]
    gtctlc config validate FILE
    gtctlc config show FILE
    gtctlc robots [--all] [--json]
    gtctlc sweep [CONFIG] --n N [--workers W | --dask ADDRESS] …
    gtctlc tune [CONFIG] --controller NAME …
    gtctlc bench [CONFIG] [--out DIR] [--levels N] [--criteria A,B] [--workers N] …

One module per sub-command (:data:`COMMANDS`), each with ``register(subparsers)``; the
options they share are in :mod:`gtctlc.cli.options`. Bad input (config, URDF, gain,
trajectory, an existing run folder …: any :class:`~gtctlc.errors.GtctlcError`) prints
one line ``gtctlc: error: …`` on stderr, with no traceback, and exits with status 2.
SIGTERM is handled like Ctrl-C (:mod:`gtctlc.cli.interrupts`): one line, exit status 143
(SIGTERM) or 130 (SIGINT), no staging folder and no worker process left behind.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from gtctlc.cli.console import console_failure, guarded_console
from gtctlc.cli.interrupts import exit_status, interrupted, signals_as_interrupts
from gtctlc.cli.options import Parser, cap_workers
from gtctlc.errors import GtctlcError, GtctlcWarning, TaskFailed

__all__ = ["COMMANDS", "main"]

#: The sub-commands, in help order: module ``gtctlc.cli.<name>`` registers each.
COMMANDS = ("run", "animate", "config", "robots", "sweep", "tune", "bench")


def parser() -> argparse.ArgumentParser:
    """The ``gtctlc`` argument parser with every sub-command registered."""
    from gtctlc.version import installed_version

    p = Parser(
        prog="gtctlc",
        description="Nonlinear robust control of robot manipulators: CTC, SMC, FSMC, CTLC, "
                    "GTFSMC and GTCTLC on exact Pinocchio dynamics.",
    )
    p.add_argument("--version", action="version", version=f"gtctlc {installed_version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for name in COMMANDS:
        importlib.import_module(f"gtctlc.cli.{name}").register(sub)
    return p


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    return f"gtctlc: warning: {' '.join(str(message).split())}\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``gtctlc`` console script; returns the exit status.

    A console that fails (a closed pipe, a full disk, an encoding without ``—``) never
    changes it (:mod:`gtctlc.cli.console`); one line on stderr says what failed.
    """
    with guarded_console():
        status = _main(argv)
        failed = console_failure()
        if failed is not None:
            print(f"gtctlc: note: the console failed ({failed}); what it shows is "
                  "incomplete, the files written are not", file=sys.stderr)
        return status


def _main(argv: Sequence[str] | None) -> int:
    import warnings

    p = parser()
    args = p.parse_args(argv)
    if args.command is None:
        p.print_help()
        return 2
    cap_workers(args)
    shown = warnings.formatwarning
    warnings.formatwarning = _one_line_warning  # warnings, like errors, on one line
    try:
        with warnings.catch_warnings(), signals_as_interrupts():
            warnings.filterwarnings("once", category=GtctlcWarning)  # each one once
            try:
                from gtctlc.controllers.user import guarded

                with guarded(""):  # a user's controller that raises: the user's error
                    return args.handler(args)
            except KeyboardInterrupt:  # SIGINT or SIGTERM (interrupts.py)
                print(f"gtctlc: {interrupted()}; no partial run folder was left behind",
                      file=sys.stderr)
                return exit_status()
    except GtctlcError as exc:  # a task's traceback (TaskFailed) stays out of the line
        text = (f"task {exc.error.index} failed: {exc.error}" if isinstance(exc, TaskFailed)
                else str(exc))
        message = " ".join(text.split())
        print(f"gtctlc: error: {message}", file=sys.stderr)
        return 2
    finally:
        warnings.formatwarning = shown
