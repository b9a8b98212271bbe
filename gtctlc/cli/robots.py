"""``gtctlc robots``: the arms example-robot-data offers, ready to paste into a config."""

from __future__ import annotations

import argparse
import json

from gtctlc.errors import GtctlcError

__all__ = ["register"]


def register(subparsers) -> None:
    """Add ``gtctlc robots`` to the sub-command parsers."""
    p = subparsers.add_parser(
        "robots", help="list the fixed-base arms example-robot-data offers",
        description="List the robots example-robot-data installed that are fixed-base "
                    "serial arms (decided from each model: one chain of joints from the "
                    "base, maybe ending in a gripper), with their joint count and the name "
                    "to give as robot.example_robot_data in a config. Arms with a "
                    "continuous joint are listed too, marked: gtctlc refuses them; mimic "
                    "joints (which gtctlc does not simulate) are named: leave them out "
                    "of robot.joints.")
    p.add_argument("--all", action="store_true",
                   help="list every robot (legged, humanoid, hands, drones …) with its kind")
    p.add_argument("--json", action="store_true", help="print JSON (one object per robot)")
    p.set_defaults(handler=robots)


def robots(args: argparse.Namespace) -> int:
    """Print the arms (or every robot) as a table or as JSON."""
    from gtctlc.robot.catalog import ARM, CONTINUOUS, robot_catalog

    catalog = robot_catalog()
    if not catalog:
        raise GtctlcError("example-robot-data is not installed")
    shown = [e for e in catalog
             if args.all or (e.name is not None and e.kind in (ARM, CONTINUOUS))]
    if args.json:
        print(json.dumps([e.as_dict() for e in shown], indent=1, ensure_ascii=False))
        return 0
    rows = [(e.name or "-", _joints(e), _note(e, args.all),
             e.urdf + (f"  (also: {', '.join(e.aliases)})" if e.aliases else ""))
            for e in shown]
    head = ("name", "joints", "note" if not args.all else "kind", "urdf (under "
            "example-robot-data/robots)")
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(3)]
    for row in [head, *rows]:
        print("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=False)) + "  " + row[3])
    if not args.all:
        print("\nIn a config: [robot] example_robot_data = \"NAME\" (every joint kept; "
              "robot.joints = [...] keeps some). --all lists every robot.")
    return 0


def _note(entry, all_: bool) -> str:
    """The kind (with --all, or when not a plain arm), and the mimic joints to lock."""
    from gtctlc.robot.catalog import ARM

    kind = entry.kind if all_ or entry.kind != ARM else ""
    mimic = f"mimic {', '.join(entry.mimic)}: lock" if entry.mimic else ""
    return "; ".join(p for p in (kind, mimic) if p)


def _joints(entry) -> str:
    n = f"{len(entry.joints)}"
    return n + (f" +{len(entry.gripper)} gripper" if entry.gripper else "")
