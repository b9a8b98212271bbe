"""The ``[realism]`` table: which digital loop the runs see, by preset or by its parts.

A config chooses the loop (:class:`gtctlc.sim.realism.Realism`, whose fields are the
table's keys) in one of three ways:

* ``realism = "ideal"`` (the default when there is no ``[realism]``): the paper's loop,
  today's numbers bit for bit;
* ``realism = "puma-1khz"``: a preset by name, one TOML file each, shipped with gtctlc
  (:data:`PRESETS`: ``puma-1khz``, ``cobot-500hz``), each stating its numbers as
  assumptions;
* a table: ``[realism] preset = "puma-1khz"`` (optional) and the parts, ``[realism.sensing]``,
  ``[realism.actuation]``, ``[realism.friction]``, plus ``jitter``, ``seed`` (default: the
  config's ``seed``), ``control_dt``, ``plant_dt``, ``name``, ``assumptions``. Keys given
  replace the preset's, key by key inside each part.

A preset's ``control_dt`` and ``plant_dt`` become the run's when ``[simulation]`` gives
none; when it gives others, the config is refused (:meth:`Realism.check`). What needs
the arm (per-joint lengths, effort limits, the URDF's friction) is checked when the
experiment is built. The result is the Realism of every run of the config whose scenario
has none of its own (``[scenarios.<name>] realism``, or its registry row's:
:func:`gtctlc.config.scenario_registry.read_scenario_realisms`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from gtctlc.errors import ConfigError, did_you_mean
from gtctlc.sim.realism import Realism

__all__ = ["IDEAL_NAME", "PARTS", "PRESETS", "preset_path", "preset_table", "realism_presets",
           "realism_table", "with_loop_rates"]

#: The ideal loop's name.
IDEAL_NAME = "ideal"
#: The parts of a loop, each a sub-table.
PARTS = ("sensing", "actuation", "friction")


def realism_presets() -> dict[str, Path]:
    """The shipped presets by name (file stem), ``ideal`` not among them."""
    import importlib.resources

    root = Path(str(importlib.resources.files("gtctlc.config.presets")))
    return {p.stem: p for p in sorted(root.glob("*.toml"))}


#: The shipped presets' names.
PRESETS = tuple(realism_presets())


def preset_path(name: str) -> Path:
    """The file of a shipped preset.

    Raises:
        ConfigError: no preset of that name (with the names, and a did-you-mean).
    """
    presets = realism_presets()
    if name not in presets:
        names = (IDEAL_NAME, *presets)
        raise ConfigError(f"realism preset {name!r} is not one of {', '.join(names)}"
                          f"{did_you_mean(name, names)}")
    return presets[name]


def preset_table(name: str) -> dict:
    """A preset's table, as its file gives it (``ideal``: empty)."""
    if name == IDEAL_NAME:
        return {}
    with preset_path(name).open("rb") as f:
        return tomllib.load(f)


def realism_table(value, seed: int) -> dict:
    """The ``[realism]`` table a config means, its preset's keys merged under its own:
    what :class:`gtctlc.sim.realism.Realism` is then read from.

    Args:
        value: The config's ``realism``: None (absent: ideal), a preset's name, or a
            table (with an optional ``preset``).
        seed: The config's seed, the loop's unless the table gives one.

    Raises:
        ConfigError: a value that is neither a name nor a table, an unknown preset, a
            part that is not a table.
    """
    if value is None:
        return {"name": IDEAL_NAME, "seed": seed}
    if isinstance(value, str):
        value = {"preset": value}
    if not isinstance(value, dict):
        raise ConfigError(f"realism = {value!r}: expected a preset's name ("
                          f"{', '.join((IDEAL_NAME, *PRESETS))}) or a table")
    own = dict(value)
    preset = own.pop("preset", None)
    if preset is not None and not isinstance(preset, str):
        raise ConfigError(f"realism.preset = {preset!r}: expected a preset's name")
    merged = preset_table(preset) if preset is not None else {}
    for key, given in own.items():
        if key in PARTS and isinstance(merged.get(key), dict):
            if not isinstance(given, dict):
                raise ConfigError(f"realism.{key} = {given!r}: expected a table")
            merged[key] = {**merged[key], **given}
        else:
            merged[key] = given
    merged.setdefault("name", preset if preset is not None else
                      "custom" if own else IDEAL_NAME)
    merged.setdefault("seed", seed)
    return merged


def with_loop_rates(simulation, realism: Realism):
    """The ``[simulation]`` table with the loop's ``control_dt`` and ``plant_dt`` where it
    gives none (a table that gives others is refused later, by :meth:`Realism.check`)."""
    if not isinstance(simulation, dict):
        return simulation  # the reader's own message
    rates = {k: getattr(realism, k) for k in ("control_dt", "plant_dt")
             if getattr(realism, k) is not None}
    return {**rates, **simulation}
