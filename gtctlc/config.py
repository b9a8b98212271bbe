"""TOML configs → validated, frozen dataclasses, with clear errors.

A config names the arm, the simulation settings, the reference, the controllers and
their gains, the fuzzy systems, the scenarios and the outputs. It is read with
``tomllib``; every table is checked against its dataclass: unknown keys are rejected
with a did-you-mean, values of the wrong type name the key and the type expected, and
per-joint vectors of the wrong length name the joint count. Per-joint values may be
given as a scalar (broadcast to every joint) or a list of one value per joint.

See ``gtctlc/configs/paper.toml`` for a complete, commented example, and
``gtctlc config show FILE`` for the fully resolved form of any config.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Union

from gtctlc.checks import integer
from gtctlc.errors import ConfigError, did_you_mean
from gtctlc.sim.settings import SimulationSettings

__all__ = [
    "CONTROLLER_TYPES",
    "Config",
    "ControllerConfig",
    "DisturbanceScenario",
    "ModelErrorScenario",
    "OutputConfig",
    "ReferenceConfig",
    "RobotConfig",
    "ScenariosConfig",
    "StepScenario",
    "load_config",
    "parse_config",
    "shipped_config",
    "shipped_configs",
]

#: Scalar or one value per joint.
PerJoint = Union[float, list[float]]  # noqa: UP007 (runtime introspection below)

#: The controller families, by config ``type``.
CONTROLLER_TYPES = ("CTC", "SMC", "FSMC", "CTLC", "GTFSMC", "GTCTLC")

#: Keys each controller type accepts (besides ``type``).
CONTROLLER_KEYS: dict[str, tuple[str, ...]] = {
    "CTC": ("kp", "kv"),
    "SMC": ("lam", "k", "phi"),
    "FSMC": ("lam", "k", "phi", "input_scale", "output_scale"),
    "CTLC": ("kp", "kv", "input_scale", "output_scale", "m_hat"),
    "GTFSMC": ("lam", "k", "phi", "input_scale", "output_scale", "alpha_input_scale"),
    "GTCTLC": ("kp", "kv", "input_scale", "output_scale", "m_hat", "alpha_input_scale"),
}


# ---------------------------------------------------------------------- schema
@dataclass(frozen=True)
class RobotConfig:
    """Which arm, which joints, and any overrides.

    Attributes:
        urdf: A URDF path (relative to the config file) or the name of a URDF shipped
            with gtctlc (``"puma560_3dof.urdf"``). Exactly one of urdf and
            example_robot_data.
        example_robot_data: The name of an example-robot-data robot (``gtctlc robots``).
        joints: Joints to keep, in model order; the others are locked. None keeps all.
        locked: Positions of locked joints [rad], by name (default 0).
        home: The home pose the scenarios start from [rad], one per kept joint.
        armature: Reflected rotor inertia per joint [kg·m²], scalar broadcast.
        viscous_friction: Plant viscous friction [N·m·s/rad] (not in the paper).
        coulomb_friction: Plant Coulomb friction [N·m] (not in the paper).
        effort_limits: Override of the URDF effort limits [N·m].
        lower_limits: Override of the lower position limits [rad].
        upper_limits: Override of the upper position limits [rad].
    """

    urdf: str | None = None
    example_robot_data: str | None = None
    joints: list[str] | None = None
    locked: dict[str, float] = field(default_factory=dict)
    home: PerJoint = 0.0
    armature: PerJoint | None = None
    viscous_friction: PerJoint | None = None
    coulomb_friction: PerJoint | None = None
    effort_limits: PerJoint | None = None
    lower_limits: PerJoint | None = None
    upper_limits: PerJoint | None = None


@dataclass(frozen=True)
class ReferenceConfig:
    """The desired trajectory, relative to the home pose.

    Attributes:
        kind: ``"step"``, ``"quintic"`` or ``"sine"``.
        amplitude: Step size / quintic travel / sine amplitude [rad], per joint.
        t0: Step or quintic start time [s].
        duration: Quintic transfer time [s].
        frequency: Sine frequency [Hz].
        phase: Sine phase [rad].
    """

    kind: str = "step"
    amplitude: PerJoint = 1.0
    t0: float = 0.0
    duration: float = 1.0
    frequency: PerJoint = 0.5
    phase: PerJoint = 0.0


@dataclass(frozen=True)
class ControllerConfig:
    """One controller: its family and gains (unset gains take the family's defaults).

    Attributes:
        name: Label in tables and plots (the config table's key).
        type: Family, one of :data:`CONTROLLER_TYPES` (defaults to the name).
        gains: The gains given, by key (see :data:`CONTROLLER_KEYS`).
    """

    name: str
    type: str
    gains: dict[str, Any]


@dataclass(frozen=True)
class StepScenario:
    """Scenario 1: step tracking, no disturbance."""

    enabled: bool = True


@dataclass(frozen=True)
class DisturbanceScenario:
    """Scenario 2: band-limited white noise at the torque input.

    Like Simulink's Band-Limited White Noise block: a new Gaussian sample every
    ``sample_time`` T_s, held in between, with variance = noise power / T_s. The noise
    power is chosen so that the noise's variance is ``power_fraction`` times "the
    signal's power", defined here as the mean-square applied torque of each joint in the
    undisturbed step run of ``signal_controller`` (a per-joint value [N²·m²]); i.e. the
    Simulink power parameter is power_fraction · P_signal · T_s.

    Attributes:
        enabled: Run it.
        power_fraction: Noise variance / signal power (0.4 in the paper).
        sample_time: T_s [s], a whole multiple of control_dt.
        signal_controller: Controller whose undisturbed torque defines the signal.
    """

    enabled: bool = True
    power_fraction: float = 0.4
    sample_time: float = 0.01
    signal_controller: str = "CTC"


@dataclass(frozen=True)
class ModelErrorScenario:
    """Scenario 3: the plant differs from the nominal model CTC and SMC use.

    Attributes:
        enabled: Run it.
        mass_scale: Plant link mass factor per joint body.
        inertia_scale: Plant link inertia factor (default: mass_scale).
        payload_mass: Payload mass [kg] (0: none).
        payload_frame: Frame the payload is attached to.
        payload_offset: Payload COM in that frame [m].
    """

    enabled: bool = True
    mass_scale: PerJoint = 1.2
    inertia_scale: PerJoint | None = None
    payload_mass: float = 0.0
    payload_frame: str | None = None
    payload_offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclass(frozen=True)
class ScenariosConfig:
    """The paper's three scenarios."""

    step: StepScenario = field(default_factory=StepScenario)
    disturbance: DisturbanceScenario = field(default_factory=DisturbanceScenario)
    model_error: ModelErrorScenario = field(default_factory=ModelErrorScenario)


@dataclass(frozen=True)
class OutputConfig:
    """What a run writes besides traces and metrics.

    Attributes:
        figures: Write matplotlib figures (PNG and SVG).
        animations: Write Meshcat HTML animations.
        animation_fps: Frames per second of the animations.
        figure_window: Time span of the tracking and error figures [s] (the transient);
            None shows the whole run. Torque figures always show the whole run.
        traces: Save every trace as .npz.
        trace_csv: Also save every trace as .csv (one row per sample; slower, larger).
    """

    figures: bool = True
    animations: bool = True
    animation_fps: float = 30.0
    figure_window: float | None = 2.0
    traces: bool = True
    trace_csv: bool = False


@dataclass(frozen=True)
class Config:
    """A whole experiment.

    Attributes:
        name: Short name (used in run folder names).
        description: Free text.
        seed: Seed of every random draw (disturbance noise, Monte Carlo).
        robot: The arm.
        simulation: Time steps and integrator.
        reference: The desired trajectory.
        controllers: The controllers, in run order.
        fuzzy: Fuzzy systems by name (``tau``, ``alpha``), as dicts for
            :meth:`gtctlc.fuzzy.MamdaniSystem.from_dict`; absent ones take the paper's
            Table 1 (tau) and the default supervisor (alpha).
        scenarios: The paper's scenarios.
        output: What to write.
        source: The file it was read from (None for dicts).
    """

    name: str = "unnamed"
    description: str = ""
    seed: int = 0
    robot: RobotConfig = field(default_factory=RobotConfig)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    reference: ReferenceConfig = field(default_factory=ReferenceConfig)
    controllers: tuple[ControllerConfig, ...] = ()
    fuzzy: dict[str, dict] = field(default_factory=dict)
    scenarios: ScenariosConfig = field(default_factory=ScenariosConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    source: str | None = None

    def controller(self, name: str) -> ControllerConfig:
        """The controller config called name."""
        for c in self.controllers:
            if c.name == name:
                return c
        raise ConfigError(
            f"no controller named {name!r} in config {self.name!r}"
            f"{did_you_mean(name, [c.name for c in self.controllers])}"
        )

    def with_controllers(self, names: list[str]) -> Config:
        """A copy keeping only the named controllers, in the given order.

        The disturbance scenario's ``signal_controller`` must stay among them while that
        scenario is enabled (to run a subset and keep the config whole, pass
        ``controllers=`` to :func:`gtctlc.experiments.run_suite` instead).
        """
        kept = tuple(self.controller(n) for n in names)
        signal = self.scenarios.disturbance.signal_controller
        if self.scenarios.disturbance.enabled and signal not in names:
            raise ConfigError(
                f"controllers {names} leave out {signal!r}, whose torque defines the "
                "disturbance power (scenarios.disturbance.signal_controller)"
            )
        return dataclasses.replace(self, controllers=kept)

    def with_duration(self, duration: float) -> Config:
        """A copy with another simulated duration [s]."""
        sim = dataclasses.replace(self.simulation, duration=float(duration))
        return dataclasses.replace(self, simulation=sim)

    def resolve_path(self, path: str) -> Path:
        """A path given in the config, relative to the config file's folder."""
        p = Path(path).expanduser()
        if not p.is_absolute() and self.source is not None:
            p = Path(self.source).parent / p
        return p

    def to_dict(self) -> dict:
        """The fully resolved config as plain TOML-able data (None values dropped)."""
        out: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "seed": self.seed,
            "robot": _plain(self.robot),
            "simulation": _plain(self.simulation),
            "reference": _plain(self.reference),
            "controllers": {"order": [c.name for c in self.controllers]},
            "scenarios": {k: _plain(getattr(self.scenarios, k))
                          for k in ("step", "disturbance", "model_error")},
            "output": _plain(self.output),
        }
        for c in self.controllers:
            out["controllers"][c.name] = {"type": c.type, **c.gains}
        if self.fuzzy:
            out["fuzzy"] = dict(self.fuzzy)
        return out

    def to_toml(self) -> str:
        """The fully resolved config as TOML text (round-trips through load_config)."""
        import tomli_w

        return tomli_w.dumps(self.to_dict())


def _config_fields(cls) -> list[str]:
    """The fields of a schema dataclass that are config keys (not marked config=False)."""
    return [f.name for f in dataclasses.fields(cls) if f.metadata.get("config", True)]


def _plain(obj) -> dict:
    keys = _config_fields(type(obj))
    return {k: v for k, v in dataclasses.asdict(obj).items() if v is not None and k in keys}


# ---------------------------------------------------------------------- reading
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
    names = [n for n in _config_fields(cls) if n not in extra]
    for key in table:
        if key not in names:
            raise ConfigError(f"unknown key {where}.{key}{did_you_mean(key, names)}")
    kwargs = {k: _coerce(v, hints[k], f"{where}.{k}") for k, v in table.items()}
    try:
        return cls(**kwargs, **extra)
    except ConfigError as exc:  # the dataclass's own checks (e.g. SimulationSettings)
        raise type(exc)(f"{where}: {exc}") from None


_TOP_KEYS = ("name", "description", "seed", "robot", "simulation", "reference",
             "controllers", "fuzzy", "scenarios", "output")


def parse_config(data: dict, *, source: str | Path | None = None) -> Config:
    """Validate a config given as a dict (as tomllib returns it).

    Raises:
        ConfigError: naming the offending key or value and what was expected.
    """
    where = Path(source).name if source else "config"
    for key in data:
        if key not in _TOP_KEYS:
            raise ConfigError(f"unknown key {where}: {key}{did_you_mean(key, _TOP_KEYS)}")
    name = _coerce(data.get("name", Path(source).stem if source else "unnamed"), str, "name")
    description = _coerce(data.get("description", ""), str, "description")
    seed = _coerce(data.get("seed", 0), int, "seed")
    integer(seed, "seed", error=ConfigError)
    robot = _read(RobotConfig, data.get("robot", {}), "robot")
    if (robot.urdf is None) == (robot.example_robot_data is None):
        raise ConfigError(
            "robot: give exactly one of robot.urdf (a URDF path or shipped name) and "
            "robot.example_robot_data (a robot name, see `gtctlc robots`)"
        )
    simulation = _read(SimulationSettings, data.get("simulation", {}), "simulation")
    reference = _read(ReferenceConfig, data.get("reference", {}), "reference")
    kinds = ("step", "quintic", "sine")
    if reference.kind not in kinds:
        raise ConfigError(
            f"reference.kind = {reference.kind!r}{did_you_mean(reference.kind, kinds)}"
        )
    controllers = _read_controllers(data.get("controllers", {}))
    fuzzy = _coerce(data.get("fuzzy", {}), dict[str, dict], "fuzzy")
    for key in fuzzy:
        if key not in ("tau", "alpha"):
            raise ConfigError(f"unknown key fuzzy.{key}{did_you_mean(key, ['tau', 'alpha'])}")
    scenarios = _read(ScenariosConfig, data.get("scenarios", {}), "scenarios")
    _check_scenarios(scenarios, simulation, controllers)
    output = _read(OutputConfig, data.get("output", {}), "output")
    if output.animation_fps <= 0:
        raise ConfigError(f"output.animation_fps = {output.animation_fps}: expected > 0")
    if output.figure_window is not None and output.figure_window <= 0:
        raise ConfigError(f"output.figure_window = {output.figure_window}: expected > 0 s")
    cfg = Config(name=name, description=description, seed=seed, robot=robot,
                 simulation=simulation, reference=reference, controllers=controllers,
                 fuzzy=fuzzy, scenarios=scenarios, output=output,
                 source=str(source) if source else None)
    if fuzzy:
        _check_fuzzy(cfg)
    return cfg


def _read_controllers(table) -> tuple[ControllerConfig, ...]:
    if not isinstance(table, dict):
        raise ConfigError(f"controllers = {table!r}: expected a table of controllers")
    order = table.get("order")
    entries = {k: v for k, v in table.items() if k != "order"}
    out = []
    for name, body in entries.items():
        if not isinstance(body, dict):
            raise ConfigError(f"controllers.{name} = {body!r}: expected a table of gains")
        ctype = body.get("type", name)
        if ctype not in CONTROLLER_TYPES:
            raise ConfigError(
                f"controllers.{name}: unknown controller type {ctype!r}"
                f"{did_you_mean(str(ctype), CONTROLLER_TYPES)}"
            )
        allowed = CONTROLLER_KEYS[ctype]
        gains = {}
        for key, value in body.items():
            if key == "type":
                continue
            if key not in allowed:
                raise ConfigError(
                    f"unknown key controllers.{name}.{key} for a {ctype} controller"
                    f"{did_you_mean(key, allowed)}"
                )
            gains[key] = _check_gain_value(value, f"controllers.{name}.{key}")
        out.append(ControllerConfig(name=name, type=ctype, gains=gains))
    if order is not None:
        order = _coerce(order, list[str], "controllers.order")
        known = [c.name for c in out]
        for n in order:
            if n not in known:
                raise ConfigError(f"controllers.order names {n!r}{did_you_mean(n, known)}")
        by_name = {c.name: c for c in out}
        out = [by_name[n] for n in order]
    if not out:
        raise ConfigError("controllers: the config defines no controller")
    return tuple(out)


def _check_gain_value(value, where: str):
    """A gain is a number, a list of numbers, or (m_hat) a list of lists."""
    if isinstance(value, bool) or not isinstance(value, int | float | list):
        raise ConfigError(f"{where} = {value!r}: expected a number or a list of numbers")
    if isinstance(value, list):
        return [_check_gain_value(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if not math.isfinite(value):
        raise ConfigError(f"{where} = {value!r}: expected a finite number")
    return float(value)


def _check_scenarios(sc: ScenariosConfig, sim: SimulationSettings,
                     controllers: tuple[ControllerConfig, ...]) -> None:
    d = sc.disturbance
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
        names = [c.name for c in controllers]
        if d.signal_controller not in names:
            raise ConfigError(
                f"scenarios.disturbance.signal_controller = {d.signal_controller!r}"
                f"{did_you_mean(d.signal_controller, names)}"
            )
    m = sc.model_error
    if m.payload_mass < 0:
        raise ConfigError(f"scenarios.model_error.payload_mass = {m.payload_mass}: expected ≥ 0 kg")
    if m.payload_mass > 0 and not m.payload_frame:
        raise ConfigError("scenarios.model_error.payload_mass > 0 needs a payload_frame")
    if len(m.payload_offset) != 3:
        raise ConfigError(
            f"scenarios.model_error.payload_offset = {m.payload_offset}: expected 3 numbers [m]")


def _check_fuzzy(cfg: Config) -> None:
    from gtctlc.fuzzy import MamdaniSystem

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
    if not p.is_file():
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
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p.name} is not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{p.name} is not UTF-8 text: {exc}") from None
    return parse_config(data, source=p)


def shipped_configs() -> dict[str, Path]:
    """The configs shipped with gtctlc, by name (file stem)."""
    import importlib.resources

    root = Path(str(importlib.resources.files("gtctlc.configs")))
    return {p.stem: p for p in sorted(root.glob("*.toml"))}


def shipped_config(name: str = "paper") -> Path:
    """Path of a shipped config (``paper`` is the default experiment)."""
    configs = shipped_configs()
    if name not in configs:
        raise ConfigError(f"no shipped config named {name!r}{did_you_mean(name, configs)}")
    return configs[name]
