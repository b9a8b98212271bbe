"""Reading a config: TOML → the schema's frozen dataclasses, with clear errors.

A config is read with ``tomllib``; every table is checked against its dataclass
(:mod:`gtctlc.config.schema`): unknown keys are rejected with a did-you-mean, values of
the wrong type name the key and the type expected, controller types and their gain keys
are the registry's (:mod:`gtctlc.controllers.registry`). What needs the arm (joint
counts, limits, frames) is checked when the experiment is built
(:func:`gtctlc.study.experiment.build_experiment`, what ``gtctlc config validate`` runs).
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from pathlib import Path
from typing import Union

from gtctlc.checks import MAX_SEED, integer, number
from gtctlc.config.bench import BenchConfig, check_bench
from gtctlc.config.gain_rules import GainRules
from gtctlc.config.health import HEALTH_FLAGS
from gtctlc.config.realism import realism_table, with_loop_rates
from gtctlc.config.references import REFERENCE_KINDS
from gtctlc.config.scenario_registry import read_scenario_realisms, read_scenario_tables
from gtctlc.config.schema import (
    Config,
    ControllerConfig,
    HealthConfig,
    OutputConfig,
    ReferenceConfig,
    RobotConfig,
    ScenariosConfig,
    config_fields,
)
from gtctlc.config.shipped import shipped_configs
from gtctlc.config.toml_file import read_toml
from gtctlc.controllers.registry import family, registered_types
from gtctlc.errors import ConfigError, UserCodeError, did_you_mean
from gtctlc.names import name_from_stem, resolve_name
from gtctlc.sim.disturbance import POWER_OF
from gtctlc.sim.realism import Realism
from gtctlc.sim.settings import SimulationSettings

__all__ = ["FIGURE_FORMATS", "load_config", "parse_config", "read_toml"]

#: File formats a run folder's figures may be saved in (``[output] figure_formats``).
FIGURE_FORMATS = ("png", "svg", "pdf")


def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        return " or ".join(_type_name(a) for a in typing.get_args(tp))
    if origin is list:
        return f"list of {_type_name(typing.get_args(tp)[0])}"
    if origin is dict:
        return "table"
    if tp is type(None):
        return "nothing"
    return {float: "number", int: "integer", bool: "true/false", str: "string"}.get(
        tp, getattr(tp, "__name__", str(tp)))


def _coerce(value, tp, where: str):
    """Check value against annotation tp; return the (lightly converted) value."""
    origin = typing.get_origin(tp)
    if origin in (Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        others = [a for a in args if a is not type(None)]
        if len(others) == 1:  # X or nothing: X's own message
            return _coerce(value, others[0], where)
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(value, arg, where)
            except ConfigError:
                continue
        raise ConfigError(f"{where} = {value!r}: expected {_type_name(tp)}")
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where} = {value!r}: expected a number")
        if not math.isfinite(value):
            raise ConfigError(f"{where} = {value!r}: expected a finite number")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} = {value!r}: expected an integer")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} = {value!r}: expected true or false")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r}: expected a string")
        return value
    if origin is list:
        if not isinstance(value, list):
            raise ConfigError(f"{where} = {value!r}: expected {_type_name(tp)}")
        (arg,) = typing.get_args(tp)
        return [_coerce(v, arg, f"{where}[{i}]") for i, v in enumerate(value)]
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{where} = {value!r}: expected a table")
        _, val_t = typing.get_args(tp)
        return {k: _coerce(v, val_t, f"{where}.{k}") for k, v in value.items()}
    if dataclasses.is_dataclass(tp):
        return _read(tp, value, where)
    return value


def _read(cls, table, where: str, **extra):
    """Build dataclass cls from a TOML table, rejecting unknown keys."""
    if not isinstance(table, dict):
        raise ConfigError(f"{where} = {table!r}: expected a table")
    hints = typing.get_type_hints(cls)
    names = [n for n in config_fields(cls) if n not in extra]
    for key in table:
        if key not in names:
            raise ConfigError(f"unknown key {where}.{key}{did_you_mean(key, names)}")
    kwargs = {k: _coerce(v, hints[k], f"{where}.{k}") for k, v in table.items()}
    try:
        return cls(**kwargs, **extra)
    except ConfigError as exc:  # the dataclass's own checks (e.g. SimulationSettings)
        raise type(exc)(f"{where}: {exc}") from None


_TOP_KEYS = ("name", "description", "seed", "seeds", "paper_experiment", "robot", "simulation",
             "reference", "controllers", "auto_gains", "fuzzy", "scenarios", "health", "output",
             "realism", "bench")
#: The one value of ``gains`` (per controller, or for all in ``[controllers]``).
AUTO = "auto"


def parse_config(data: dict, *, source: str | Path | None = None) -> Config:
    """Validate a config given as a dict (as tomllib returns it).

    Raises:
        ConfigError: naming the offending key or value and what was expected.
    """
    where = Path(source).name if source else "config"
    for key in data:
        if key not in _TOP_KEYS:
            raise ConfigError(f"unknown key {where}: {key}{did_you_mean(key, _TOP_KEYS)}")
    name = _coerce(data.get("name", name_from_stem(Path(source).stem) if source else "unnamed"),
                   str, "name")
    description = _coerce(data.get("description", ""), str, "description")
    seed = _coerce(data.get("seed", 0), int, "seed")
    integer(seed, "seed", error=ConfigError, maximum=MAX_SEED)
    seeds = _coerce(data.get("seeds", 1), int, "seeds")
    integer(seeds, "seeds", error=ConfigError, minimum=1)
    paper = _coerce(data.get("paper_experiment", False), bool, "paper_experiment")
    robot = _read(RobotConfig, data.get("robot", {}), "robot")
    if robot.max_mesh_mb is not None:
        number(robot.max_mesh_mb, "robot.max_mesh_mb", error=ConfigError, sign="positive",
               unit="MB")
    if (robot.urdf is None) == (robot.example_robot_data is None):
        raise ConfigError(
            "robot: give exactly one of robot.urdf (a URDF path or shipped name) and "
            "robot.example_robot_data (a robot name, see `gtctlc robots`)"
        )
    realism = _read(Realism, realism_table(data.get("realism"), seed), "realism")
    simulation = _read(SimulationSettings, with_loop_rates(data.get("simulation", {}), realism),
                       "simulation")
    realism.check(simulation)
    reference = _read(ReferenceConfig, data.get("reference", {}), "reference")
    if reference.kind not in REFERENCE_KINDS:
        raise ConfigError(f"reference.kind = {reference.kind!r}"
                          f"{did_you_mean(reference.kind, REFERENCE_KINDS)}")
    controllers = _read_controllers(data.get("controllers", {}))
    auto_gains = _read(GainRules, data.get("auto_gains", {}), "auto_gains")
    fuzzy = _coerce(data.get("fuzzy", {}), dict[str, dict], "fuzzy")
    for key in fuzzy:
        if key not in ("tau", "alpha"):
            raise ConfigError(f"unknown key fuzzy.{key}{did_you_mean(key, ['tau', 'alpha'])}")
    scenarios = read_scenario_tables(data.get("scenarios", {}), _read)
    scenarios = _check_scenarios(scenarios, simulation, controllers)
    scenario_realisms = read_scenario_realisms(scenarios, simulation, seed, _read)
    health = _read(HealthConfig, data.get("health", {}), "health")
    output = _read(OutputConfig, data.get("output", {}), "output")
    _check_output(output)
    bench = check_bench(_read(BenchConfig, data.get("bench", {}), "bench"))
    cfg = Config(name=name, description=description, seed=seed, seeds=seeds,
                 paper_experiment=paper, robot=robot,
                 simulation=simulation, reference=reference, controllers=controllers,
                 auto_gains=auto_gains, fuzzy=fuzzy, scenarios=scenarios, health=health,
                 output=output, source=str(source) if source else None, realism=realism,
                 bench=bench, scenario_realisms=scenario_realisms)
    if fuzzy:
        _check_fuzzy(cfg)
    return cfg


def _check_output(output: OutputConfig) -> None:
    """The ``[output]`` values a dataclass cannot check by type."""
    if output.animation_fps <= 0:
        raise ConfigError(f"output.animation_fps = {output.animation_fps}: expected > 0")
    for key in ("video_width", "video_height"):
        value = getattr(output, key)
        if not (64 <= value <= 3840 and value % 2 == 0):
            raise ConfigError(f"output.{key} = {value}: expected an even number of pixels "
                              "from 64 to 3840")
    for fmt in output.figure_formats:
        if fmt not in FIGURE_FORMATS:
            raise ConfigError(f"output.figure_formats: {fmt!r}{did_you_mean(fmt, FIGURE_FORMATS)}"
                              f"; expected some of: {', '.join(FIGURE_FORMATS)}")
    if output.figure_window is not None and output.figure_window <= 0:
        raise ConfigError(f"output.figure_window = {output.figure_window}: expected > 0 s")


def _check_auto(value, where: str) -> None:
    if value != AUTO:
        raise ConfigError(
            f"{where} = {value!r}: expected \"auto\" (every gain not given is derived from "
            "the arm by the rules of gtctlc.gains; numbers given beside it win, gain by gain)")


def _read_controllers(table) -> tuple[ControllerConfig, ...]:
    """The controllers; none given means every registered family with automatic gains
    (or those ``order`` names)."""
    if not isinstance(table, dict):
        raise ConfigError(f"controllers = {table!r}: expected a table of controllers")
    order = table.get("order")
    if order is not None:
        order = _coerce(order, list[str], "controllers.order")
    if "gains" in table:
        _check_auto(table["gains"], "controllers.gains")
    entries = {k: v for k, v in table.items() if k not in ("order", "gains")}
    if not entries:  # a config that names only its arm: every family, gains = "auto"
        entries = {t: {} for t in (registered_types() if order is None else order)}
    out = [_read_controller(name, body) for name, body in entries.items()]
    if order is not None:
        known = [c.name for c in out]
        order = [_named(n, known, "controllers.order") for n in order]
        by_name = {c.name: c for c in out}
        out = [by_name[n] for n in order]
    if not out:
        raise ConfigError("controllers: the config defines no controller")
    return tuple(out)


def _read_controller(name: str, body) -> ControllerConfig:
    if not isinstance(body, dict):
        raise ConfigError(f"controllers.{name} = {body!r}: expected a table of gains")
    try:
        fam = family(body.get("type", name))
    except ConfigError as exc:
        raise ConfigError(f"controllers.{name}: {exc}") from None
    except UserCodeError as exc:  # a user's module that raised on import: theirs
        raise UserCodeError(f"controllers.{name}: {exc}") from exc.__cause__
    ctype, allowed = fam.type, fam.gain_keys
    gains = {}
    expected = _expected_flags(body.get("expected_flags", []),
                               f"controllers.{name}.expected_flags")
    for key, value in body.items():
        if key in ("type", "expected_flags"):
            continue
        if key == "gains":
            _check_auto(value, f"controllers.{name}.gains")
            continue
        if key not in allowed:
            raise ConfigError(
                f"unknown key controllers.{name}.{key} for a {ctype} controller"
                f"{did_you_mean(key, (*allowed, 'gains', 'expected_flags'))}"
            )
        where = f"controllers.{name}.{key}"
        if value == AUTO:
            if not fam.derivable(key):
                raise ConfigError(f"{where} = \"auto\": the {ctype} family has no rule for "
                                  f"{key}; give a number (its unit: {fam.unit(key)})")
            gains[key] = AUTO
            continue
        gains[key] = (_coerce(value, list[str], where) if fam.unit(key) == "names"
                      else _check_gain_value(value, where))
    return ControllerConfig(name=name, type=ctype, gains=gains, expected_flags=expected)


def _expected_flags(value, where: str) -> tuple[str, ...]:
    """A controller's ``expected_flags``: health flag names, each once."""
    if not isinstance(value, list):
        raise ConfigError(f"{where} = {value!r}: expected a list of health flag names, "
                          f"e.g. [{HEALTH_FLAGS[1]!r}]")
    names = _coerce(value, list[str], where)
    for flag in names:
        if flag not in HEALTH_FLAGS:
            raise ConfigError(f"{where}: {flag!r} is not a health flag"
                              f"{did_you_mean(flag, HEALTH_FLAGS)}")
    if len(set(names)) < len(names):
        raise ConfigError(f"{where} = {names!r}: a flag is listed twice")
    return tuple(names)


def _check_gain_value(value, where: str):
    """A gain is a number, a list of numbers, or (m_hat) a list of lists."""
    if isinstance(value, bool) or not isinstance(value, int | float | list):
        raise ConfigError(f"{where} = {value!r}: expected a number or a list of numbers")
    if isinstance(value, list):
        return [_check_gain_value(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if not math.isfinite(value):
        raise ConfigError(f"{where} = {value!r}: expected a finite number")
    return float(value)


def _named(name: str, names: list[str], where: str) -> str:
    """The controller name meant (exactly or up to case), or an error naming the key."""
    try:
        return resolve_name(name, names, "controller")
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _check_scenarios(sc: ScenariosConfig, sim: SimulationSettings,
                     controllers: tuple[ControllerConfig, ...]) -> ScenariosConfig:
    """The scenarios checked, with the signal controller's name as the config spells it."""
    d = sc.disturbance
    if d.power_of not in POWER_OF:
        raise ConfigError(f"scenarios.disturbance.power_of = {d.power_of!r}"
                          f"{did_you_mean(d.power_of, POWER_OF)}")
    if d.power_fraction < 0:
        raise ConfigError(
            f"scenarios.disturbance.power_fraction = {d.power_fraction}: expected ≥ 0")
    ratio = d.sample_time / sim.control_dt
    if d.sample_time <= 0 or abs(ratio - round(ratio)) > 1e-9 * max(ratio, 1) or ratio < 0.5:
        raise ConfigError(
            f"scenarios.disturbance.sample_time = {d.sample_time}: expected a whole multiple "
            f"of simulation.control_dt = {sim.control_dt} s"
        )
    if d.enabled:
        signal = _named(d.signal_controller, [c.name for c in controllers],
                        "scenarios.disturbance.signal_controller")
        sc = dataclasses.replace(sc, disturbance=dataclasses.replace(d, signal_controller=signal))
    m = sc.model_error
    if m.payload_mass < 0:
        raise ConfigError(f"scenarios.model_error.payload_mass = {m.payload_mass}: expected ≥ 0 kg")
    if m.payload_mass > 0 and not m.payload_frame:
        raise ConfigError("scenarios.model_error.payload_mass > 0 needs a payload_frame")
    if not 0 <= m.seed_spread <= 1:
        raise ConfigError(f"scenarios.model_error.seed_spread = {m.seed_spread}: expected a "
                          "share in [0, 1] (each seed's factor on the deviation keeps its sign)")
    if len(m.payload_offset) != 3:
        raise ConfigError(
            f"scenarios.model_error.payload_offset = {m.payload_offset}: expected 3 numbers [m]")
    return sc


def _check_fuzzy(cfg: Config) -> None:
    from gtctlc.fuzzy.mamdani import MamdaniSystem

    for key, table in cfg.fuzzy.items():
        try:
            system = MamdaniSystem.from_dict(table)
        except ConfigError as exc:
            raise type(exc)(f"fuzzy.{key}: {exc}") from None
        lo, hi = system.output.universe
        if key == "alpha" and not (0.0 <= lo and hi <= 1.0):
            raise ConfigError(
                f"fuzzy.alpha: output universe [{lo:g}, {hi:g}] must lie within [0, 1]: "
                "α ∈ (0, 1] scales the gains"
            )


def load_config(path: str | Path) -> Config:
    """Read and validate a TOML config file (a path, or the name of a shipped config).

    Raises:
        ConfigError: file missing, not TOML, or any invalid key or value.
    """
    p = Path(path).expanduser()
    if not p.exists():
        shipped = shipped_configs()
        if str(path) in shipped:
            p = shipped[str(path)]
        elif str(path).removesuffix(".toml") in shipped:
            p = shipped[str(path).removesuffix(".toml")]
        else:
            raise ConfigError(
                f"config file not found: {str(path)!r} (shipped configs: "
                f"{', '.join(shipped)})"
            )
    return parse_config(read_toml(p, "config file"), source=p)
