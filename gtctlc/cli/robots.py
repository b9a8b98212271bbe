"""``gtctlc robots``: the arms example-robot-data offers on this install."""

from __future__ import annotations

import argparse

from gtctlc.errors import GtctlcError

__all__ = ["register"]


def register(subparsers) -> None:
    """Add ``gtctlc robots`` to the sub-command parsers."""
    p = subparsers.add_parser("robots",
                              help="list the arms example-robot-data offers on this install",
                              description="List the URDFs example-robot-data installed, by "
                                          "the name to give as robot.example_robot_data in a "
                                          "config.")
    p.set_defaults(handler=robots)


def robots(args: argparse.Namespace) -> int:
    """Print name and path of every example-robot-data URDF."""
    from gtctlc.robot import example_robot_urdfs

    urdfs = example_robot_urdfs()
    if not urdfs:
        raise GtctlcError("example-robot-data is not installed")
    width = max(len(k) for k in urdfs)
    for name, path in urdfs.items():
        print(f"{name:<{width}}  {path}")
    return 0
