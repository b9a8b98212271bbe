"""One config under two digital loops: the ideal one and a preset, side by side.

:func:`with_realism` is a config with another ``[realism]`` (a preset's name, a table,
or a :class:`~gtctlc.sim.realism.Realism`); :func:`run_realism_pair` runs the config's
suite under two loops and returns both suites' metric records, ready for a report of
how the controllers' ranking changes between ``ideal`` and a preset.

Both runs use the same loop rate: when the second loop fixes ``control_dt`` or
``plant_dt`` (a preset's rate, e.g. ``cobot-500hz``'s 2 ms), both runs take it, so that
the difference between the two is the loop's imperfections, not its rate
(:func:`at_rates_of`). A scenario with its own loop (``[scenarios.<name>] realism``)
keeps it in both runs.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

from gtctlc.config import load_config
from gtctlc.config.reader import parse_config
from gtctlc.config.schema import Config
from gtctlc.sim.realism import Realism

__all__ = ["RealismPair", "at_rates_of", "run_realism_pair", "with_realism"]

#: The loop's rates a realism may fix.
_RATES = ("control_dt", "plant_dt")


def with_realism(cfg: Config | str, realism: str | dict | Realism,
                 rates: dict[str, float] | None = None) -> Config:
    """The config with ``realism`` as its ``[realism]`` (validated as a file's would be).

    Args:
        cfg: A Config, or a path / shipped config name.
        realism: A preset's name (``"ideal"``, ``"puma-1khz"`` …), a ``[realism]`` table,
            or a Realism.
        rates: ``control_dt`` / ``plant_dt`` [s] to run at instead of the config's (and
            of the loop's own); None: the loop's where it fixes them, else the config's.

    Raises:
        ConfigError: a realism the config cannot run (see :mod:`gtctlc.config.realism`).
    """
    if not isinstance(cfg, Config):
        cfg = load_config(cfg)
    data = copy.deepcopy(cfg.to_dict())
    data["realism"] = realism.table() if isinstance(realism, Realism) else realism
    if rates is None:
        own = parse_config({**data, "simulation": {
            k: v for k, v in data["simulation"].items() if k not in _RATES}})
        fixed = {k: getattr(own.realism, k) for k in _RATES}
        rates = {k: v for k, v in fixed.items() if v is not None}
    if rates:
        data["simulation"] = {**{k: v for k, v in data["simulation"].items()
                                 if k not in _RATES}, **rates}
    # a --duration override keeps the config's own horizon (the noise's signal run)
    return dataclasses.replace(parse_config(data, source=cfg.source),
                               own_duration=cfg.own_duration)


def at_rates_of(cfg: Config, realism: str | dict | Realism = "ideal") -> Config:
    """The config under another loop at its own rates (``control_dt``, ``plant_dt``) and
    horizon: what a loop is compared against (the scenarios' own loops kept).

    Args:
        cfg: A validated Config (e.g. one whose ``[realism]`` is a preset).
        realism: The other loop (default: the ideal one).
    """
    sim = cfg.simulation
    rates = {"control_dt": sim.control_dt, "plant_dt": sim.control_dt / sim.substeps}
    return with_realism(cfg, realism, rates)


@dataclass
class RealismPair:
    """A config's suite under two loops.

    Attributes:
        names: The two loops' names (``("ideal", "puma-1khz")``).
        configs: The two configs run.
        results: The two :class:`~gtctlc.study.suite.SuiteResult`.
    """

    names: tuple[str, str]
    configs: tuple[Config, Config]
    results: tuple

    @property
    def records(self) -> tuple[list[dict], list[dict]]:
        """Both suites' metric records (scenario × controller × joint, each run judged:
        :mod:`gtctlc.study.records`), the first loop's then the second's."""
        return self.results[0].records, self.results[1].records


def run_realism_pair(cfg: Config | str, first: str | dict | Realism = "ideal",
                     second: str | dict | Realism = "puma-1khz", *,
                     scenarios: Sequence[str] | None = None,
                     controllers: Sequence[str] | None = None, quiet: bool = True,
                     workers: int | None = None) -> RealismPair:
    """Run a config's suite under two digital loops (by default ``ideal`` and
    ``puma-1khz``), at the second loop's rate where it fixes one.

    Args:
        cfg: A Config, or a path / shipped config name.
        first, second: The two loops (a preset's name, a table, or a Realism).
        scenarios: Scenarios to run (default: those enabled in the config).
        controllers, quiet, workers: As :func:`~gtctlc.study.suite.run_suite` takes
            them (the controllers' names, no progress output, local processes).

    Returns:
        The :class:`RealismPair`; ``pair.records`` are the two sets of records.
    """
    from gtctlc.study.suite import run_suite

    b = with_realism(cfg, second)
    a = at_rates_of(b, first)
    results = tuple(run_suite(c, scenarios=scenarios, controllers=controllers, quiet=quiet,
                              workers=workers) for c in (a, b))
    return RealismPair((a.realism.name, b.realism.name), (a, b), results)
