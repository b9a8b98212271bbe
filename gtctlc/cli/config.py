"""``gtctlc config validate FILE`` and ``gtctlc config show FILE``."""

from __future__ import annotations

import argparse

from gtctlc.cli.options import Parser
from gtctlc.errors import GtctlcError

__all__ = ["register"]


def register(subparsers) -> None:
    """Add ``gtctlc config`` and its two actions to the sub-command parsers."""
    p = subparsers.add_parser("config", help="validate or show a config",
                              description="Validate a config, or print it fully resolved.")
    actions = p.add_subparsers(dest="config_command", metavar="ACTION", parser_class=Parser)
    v = actions.add_parser("validate", help="check a config file; exit 2 with the error if bad")
    v.add_argument("file")
    s = actions.add_parser("show", help="print the fully resolved config as TOML (every "
                                        "gain as used, the fuzzy tables; a comment under "
                                        "each controller gives the rule of every automatic "
                                        "gain and the predicted static offsets)")
    s.add_argument("file")
    p.set_defaults(handler=config)


def config(args: argparse.Namespace) -> int:
    """Validate (build the robot, joints, home pose, reference, gains) or show a config."""
    from gtctlc.config import load_config
    from gtctlc.study.experiment import build_experiment, resolved_config
    from gtctlc.study.suite import check_suite_memory

    if args.config_command is None:
        raise GtctlcError("config needs an action: validate FILE or show FILE")
    cfg = load_config(args.file)
    if args.config_command == "validate":
        from gtctlc.output.animations import animatable

        exp = build_experiment(cfg)  # robot, joints, home pose, reference, gains
        # the meshes the animations and videos would read; none at all: they would be
        # skipped
        out = cfg.output
        skipped = (out.animations or out.video) and not animatable(exp.robot, warn=False)
        check_suite_memory(exp, beside_ideal=True)  # what `gtctlc run` would hold
        what = "animations and videos" if out.video else "animations"
        note = f"; no visual geometry: {what} would be skipped" if skipped else ""
        print(f"{args.file}: ok ({exp.robot.name}, {exp.robot.nv} joints, "
              f"{len(cfg.controllers)} controllers{note})")
        users = _user_modules(cfg)
        if users:
            print(f"{args.file}: imports user code (importing runs it, as a conftest): "
                  + "; ".join(users))
    else:
        from gtctlc.gains.notes import annotate_toml

        exp = build_experiment(cfg)
        lines = {name: auto.lines() for name, auto in exp.auto_gains.items()}
        print(annotate_toml(resolved_config(exp).to_toml(), lines), end="")
    return 0


def _user_modules(cfg) -> list[str]:
    """``module (controllers …)`` for each user family the config's controllers import."""
    from gtctlc.controllers.registry import family

    by_module: dict[str, list[str]] = {}
    for cc in cfg.controllers:
        fam = family(cc.type)
        if fam.loaded is not None:
            by_module.setdefault(fam.module, []).append(cc.name)
    return [f"{m} (controllers {', '.join(names)})" for m, names in by_module.items()]
