"""What the sub-commands share: the parser class, option types, and option groups.

Every sub-command module (:mod:`gtctlc.cli.run`, ``config``, ``robots``, ``sweep``,
``tune``) registers itself the same way, ``register(subparsers)``, setting
``handler=<function(args) -> int>`` on its parser; options that several take (the
config, ``--workers``/``--dask``, ``--out``/``--force``, the plant distribution) are
added by the functions here, so they parse one way everywhere.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

__all__ = ["Parser", "add_config", "add_distribution", "add_executor", "add_out", "add_quiet",
           "add_workers", "cap_workers", "csv_list", "nonneg_float", "pair", "pos_int",
           "positive_float", "seed", "spec_from_args"]


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line on stderr (and exit 2), like bad input."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see --help)\n")


# ---------------------------------------------------------------------- option types
def csv_list(text: str) -> list[str]:
    """``"A, B,"`` → ``["A", "B"]``."""
    return [s.strip() for s in text.split(",") if s.strip()]


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def positive_float(text: str) -> float:
    """A number > 0."""
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def nonneg_float(text: str) -> float:
    """A finite number ≥ 0."""
    value = _number(text)
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number ≥ 0")
    return value


def pos_int(text: str) -> int:
    """An integer ≥ 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be ≥ 1")
    return value


def seed(text: str) -> int:
    """A seed: an integer in [0, 2⁶³ − 1] (TOML's range: it is written in config.toml)."""
    from gtctlc.checks import MAX_SEED

    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"{text!r} must be ≥ 0 and ≤ {MAX_SEED}")
    return value


def pair(text: str) -> tuple[float, float]:
    """``"LOW,HIGH"`` → (low, high)."""
    try:
        lo, hi = (float(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected LOW,HIGH") from None
    return lo, hi


# ---------------------------------------------------------------------- option groups
def add_config(p: argparse.ArgumentParser) -> None:
    """The positional CONFIG: a file or a shipped config's name (default: paper)."""
    p.add_argument("config", nargs="?", default="paper",
                   help="config file, or the name of a shipped config (default: paper)")


def add_out(p: argparse.ArgumentParser, default: str, *, noun: str = "output folder",
            replaces: str | None = None) -> None:
    """--out DIR and --force; ``default`` names the default folder in the help.

    The default path and the one guard of every output are
    :func:`gtctlc.output.runfolder.default_run_folder` and
    :func:`gtctlc.output.runfolder.check_free`.
    """
    p.add_argument("--out", metavar="DIR", type=Path,
                   help=f"{noun} (default: runs/<timestamp>-{default}); an existing "
                        "folder is an error unless --force. The folder appears only when "
                        "complete; if another run creates it meanwhile, nothing is "
                        "overwritten and this run's results are kept beside it as "
                        "DIR.conflict-<time>-<pid> (exit 2)")
    p.add_argument("--force", action="store_true",
                   help=f"replace an existing {replaces or noun}, only if gtctlc wrote it "
                        "(its manifest says so and it holds nothing else); never the "
                        "current directory, a parent of it, or a file")


def add_workers(p: argparse.ArgumentParser, help: str) -> None:
    """--workers N (an integer ≥ 1; at most the usable CPUs, :func:`cap_workers`)."""
    p.add_argument("--workers", metavar="N", type=pos_int,
                   help=f"{help}; at most the CPUs this process may use")


def cap_workers(args: argparse.Namespace) -> None:
    """Lower ``--workers`` to the CPUs this process may use (one line on stderr says so):
    more local processes than CPUs only cost memory (each holds Pinocchio and the arm).
    A remote Dask cluster (``--dask ADDRESS``) has CPUs of its own and is left alone."""
    import sys

    from gtctlc.checks import usable_cpus

    workers, dask = getattr(args, "workers", None), getattr(args, "dask", None)
    cpus = usable_cpus()
    if workers is not None and workers > cpus and dask in (None, "local"):
        print(f"gtctlc: note: --workers {workers} is more than the {cpus} CPUs this process "
              f"may use; using {cpus}", file=sys.stderr)
        args.workers = cpus


def add_quiet(p: argparse.ArgumentParser) -> None:
    """-q/--quiet: no progress output."""
    p.add_argument("-q", "--quiet", action="store_true", help="no progress output")


def add_executor(p: argparse.ArgumentParser) -> None:
    """--workers and --dask: where the runs of a sweep or a tuning go."""
    add_workers(p, "local worker processes (default: the usable CPUs); 1 runs serially in "
                   "this process")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="run on a Dask cluster: a scheduler address (tcp://host:8786), or "
                        "'local' for a loopback LocalCluster of --workers processes "
                        "(needs the dask extra)")


def add_distribution(p: argparse.ArgumentParser) -> None:
    """The plant distribution (:class:`gtctlc.study.plants.SweepSpec`) of sweep and tune --mc."""
    from gtctlc.study.plants import SweepSpec

    d = SweepSpec()
    p.add_argument("--mass-spread", metavar="S", type=nonneg_float, default=d.mass_spread,
                   help="link mass scale ~ U[1-S, 1+S] per link (default %(default)s)")
    p.add_argument("--inertia-spread", metavar="S", type=nonneg_float, default=None,
                   help="link inertia scale ~ U[1-S, 1+S], drawn independently (default: "
                        "the inertia scales with the mass)")
    p.add_argument("--payload-max", metavar="KG", type=nonneg_float, default=d.payload_max,
                   help="payload mass ~ U[0, KG] at the config's model_error payload_frame "
                        "(default %(default)s kg; none if the config names no frame)")
    p.add_argument("--friction-max", metavar="B", type=nonneg_float, default=d.friction_max,
                   help="extra viscous friction ~ U[0, B] N·m·s/rad per joint "
                        "(default %(default)s)")
    p.add_argument("--no-disturbance", action="store_true",
                   help="no torque noise (default: as scenarios.disturbance.enabled)")


def spec_from_args(args: argparse.Namespace, n: int):
    """The :class:`~gtctlc.study.plants.SweepSpec` of parsed distribution options and --seed."""
    from gtctlc.study.plants import SweepSpec

    return SweepSpec(n=n, mass_spread=args.mass_spread, inertia_spread=args.inertia_spread,
                     payload_max=args.payload_max, friction_max=args.friction_max,
                     disturbance=False if args.no_disturbance else None, seed=args.seed)
