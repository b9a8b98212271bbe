"""A config narrowed to the scenarios and controllers a command runs, before anything is built.

``gtctlc run --controllers CTC,SMC --scenarios step`` builds, derives gains for and
checks only what it runs: :func:`selected` keeps the named controllers (names as typed,
case-insensitive), plus the disturbance's signal controller when the disturbance
scenario runs and its noise power must be measured, and enables only the named
scenarios (the model-error plant is then built only when that scenario runs). A
controller left out is never built, so its gains (automatic or given) cannot fail the
command. Everything kept is unchanged, so the runs' numbers are those of the whole
config.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

from gtctlc.config.scenario_registry import enabled_scenarios, scenario_table
from gtctlc.config.scenario_registry import scenario_names as registered_names
from gtctlc.config.schema import Config
from gtctlc.errors import ConfigError
from gtctlc.names import check_unique, resolve_name

__all__ = ["controller_names", "scenario_names", "selected"]


def scenario_names(cfg: Config, scenarios: Sequence[str] | None = None) -> list[str]:
    """The scenarios meant: these (names as typed, any case), or those the config enables.

    Raises:
        ConfigError: an unknown scenario (did-you-mean), one given twice, or none.
    """
    if scenarios is None:
        chosen = enabled_scenarios(cfg)
    else:
        chosen = [resolve_name(s, registered_names(), "scenario") for s in scenarios]
        check_unique(chosen, "scenarios")
    if not chosen:
        raise ConfigError("no scenario to run; expected some of: "
                          f"{', '.join(registered_names())}")
    return chosen


def controller_names(cfg: Config, controllers: Sequence[str] | None = None) -> list[str]:
    """The controllers meant, as the config spells them: these (any case), or all.

    Raises:
        ConfigError: an unknown controller (did-you-mean), one given twice, or none.
    """
    names = ([c.name for c in cfg.controllers] if controllers is None
             else [cfg.controller(n).name for n in controllers])
    if not names:
        raise ConfigError("no controller to run; expected some of: "
                          + ", ".join(c.name for c in cfg.controllers))
    check_unique(names, "controllers")
    return names


def selected(cfg: Config, scenarios: Sequence[str] | None = None,
             controllers: Sequence[str] | None = None) -> Config:
    """The config with only these scenarios enabled and these controllers (None: as
    the config has them).

    Raises:
        ConfigError: an unknown scenario or controller (did-you-mean), a name given
            twice, or nothing left to run.
    """
    sc = cfg.scenarios
    if scenarios is not None:
        chosen = scenario_names(cfg, scenarios)
        for s in dict.fromkeys([*sc.written(), *chosen]):
            sc = sc.replaced(s, dataclasses.replace(scenario_table(sc, s), enabled=s in chosen))
    if controllers is None:
        return dataclasses.replace(cfg, scenarios=sc)
    names = controller_names(cfg, controllers)
    d = sc.disturbance
    if d.enabled and d.signal_power is None and d.signal_controller not in names:
        names.append(d.signal_controller)  # its undisturbed run scales the noise
    kept = tuple(c for c in cfg.controllers if c.name in names)
    return dataclasses.replace(cfg, scenarios=sc, controllers=kept)
