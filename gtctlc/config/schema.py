"""The config schema: frozen dataclasses, one per TOML table.

A config names the arm, the simulation settings, the reference, the controllers and
their gains, the fuzzy systems, the scenarios and the outputs. The reader
(:mod:`gtctlc.config.reader`) checks every table against its dataclass here; the
dataclasses' type hints are what it checks values against. Per-joint values may be given
as a scalar (broadcast to every joint) or a list of one value per joint.

The ``[simulation]`` table is :class:`gtctlc.sim.settings.SimulationSettings` itself and
the ``[auto_gains]`` table :class:`gtctlc.config.gain_rules.GainRules`; ``[scenarios]`` is in
:mod:`gtctlc.config.scenarios` and ``[health]`` in :mod:`gtctlc.config.health` (both
re-exported here). The schema imports nothing of the simulator or the gain rules beyond
them (no Pinocchio).

See ``gtctlc/config/shipped/paper.toml`` for a complete, commented example, and
``gtctlc config show FILE`` for the fully resolved form of any config.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from gtctlc.checks import integer
from gtctlc.config.bench import BenchConfig
from gtctlc.config.gain_rules import GainRules
from gtctlc.config.health import HealthConfig
from gtctlc.config.references import ReferenceConfig
from gtctlc.config.scenarios import (  # PerJoint: scalar or one value per joint
    SCENARIOS,
    DisturbanceScenario,
    ModelErrorScenario,
    PerJoint,
    ScenariosConfig,
    StepScenario,
)
from gtctlc.errors import ConfigError
from gtctlc.names import check_name, check_unique, resolve_name
from gtctlc.sim.realism import Realism
from gtctlc.sim.settings import SimulationSettings

__all__ = [
    "SCENARIOS",
    "Config",
    "ControllerConfig",
    "DisturbanceScenario",
    "HealthConfig",
    "ModelErrorScenario",
    "OutputConfig",
    "ReferenceConfig",
    "RobotConfig",
    "ScenariosConfig",
    "StepScenario",
    "config_fields",
]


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
        known_nonphysical_inertias: Links whose inertia is known to break the triangle
            inequality and kept on purpose: they do not warn (a listed link that does
            not exist, or whose inertia is physical, is an error).
        allow_external_meshes: Load mesh files outside the URDF's folder or package
            (absolute paths, ``file://``, ``..``); default false.
        max_mesh_mb: The visual meshes' total size at most [MB] (only animations read
            them); None: 64 MB (``gtctlc.robot.loading.MAX_MESH_MB``).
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
    known_nonphysical_inertias: list[str] = field(default_factory=list)
    allow_external_meshes: bool = False
    max_mesh_mb: float | None = None


@dataclass(frozen=True)
class ControllerConfig:
    """One controller: its family and the gains its config gives.

    Every gain not given is automatic (``gains = "auto"``, the default): derived from the
    arm by the rules of :mod:`gtctlc.gains` when the experiment is built.

    Attributes:
        name: Label in tables and plots (the config table's key).
        type: Family: one of :data:`gtctlc.controllers.registry.TYPES`, a user's
            ``"module:Class"`` or an installed package's entry-point name (defaults to
            the name; :func:`gtctlc.controllers.registry.family`).
        gains: The gains given, by key (see :attr:`Family.gain_keys
            <gtctlc.controllers.registry.Family.gain_keys>`): numbers, or ``"auto"``
            (left to the family's rule; for ``ki``, asking for it).
        expected_flags: Health flags this controller is expected to raise (a reference
            such as the sign-switching SMC: chattering and saturated). They are still
            computed and shown, marked expected, and the run stays ``flagged``; ``gtctlc
            run --strict`` does not count a run whose flags are all expected
            (:mod:`gtctlc.analysis.health`). Default: none.
    """

    name: str
    type: str
    gains: dict[str, Any]
    expected_flags: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        check_name(self.name, "controller name")  # it names trace files and table rows


@dataclass(frozen=True)
class OutputConfig:
    """What a run writes besides traces and metrics.

    Attributes:
        figures: Write one figure per scenario (position, error, torque per joint).
        animations: Write the animations: one HTML page per scenario comparing the
            controllers (Meshcat's viewer, offline).
        per_run_animations: Also one page per run (scenario × controller).
        animation_fps: Frames per second of the animations.
        figure_formats: The figures' file formats: any of ``"png"``, ``"svg"``, ``"pdf"``
            (each one more rendering of every figure).
        figure_window: Time span of the position and error panels [s] (the transient);
            None shows the whole run. Torque panels always show the whole run.
        traces: Save every trace as .npz.
        trace_csv: Also save every trace as .csv (one row per sample; slower, larger).
        video: Also videos/<scenario>.mp4 (video_width × video_height [px]), .gif if video_gif.
    """

    figures: bool = True
    animations: bool = True
    per_run_animations: bool = False
    animation_fps: float = 30.0
    figure_formats: list[str] = field(default_factory=lambda: ["png"])
    figure_window: float | None = 2.0
    traces: bool = True
    trace_csv: bool = False
    video: bool = False
    video_width: int = 1280
    video_height: int = 720
    video_gif: bool = True


@dataclass(frozen=True)
class Config:
    """A whole experiment.

    Attributes:
        name: Short name (used in run folder names).
        description: Free text.
        seed: Seed of every random draw (disturbance noise, Monte Carlo).
        seeds: Realisations of a suite's random scenarios (default 1): N noise
            realisations of ``disturbance`` and N model-error plants (and, under a
            realistic loop, N realisations of its sensor noises and jitter), seed 0 the
            configured ones (:mod:`gtctlc.study.seeds`), every metric then with its mean
            and 95 % interval over them (:mod:`gtctlc.analysis.seed_stats`).
        paper_experiment: The config declares itself the paper's experiment (paper.toml
            does): only then are its step runs judged against the paper's claims
            (:mod:`gtctlc.analysis.comparison`).
        robot: The arm.
        simulation: Time steps and integrator.
        reference: The desired trajectory.
        controllers: The controllers, in run order (default: every registered family,
            :func:`gtctlc.controllers.registry.registered_types`, every gain automatic).
        auto_gains: The constants of the automatic gain rules.
        fuzzy: Fuzzy systems by name (``tau``, ``alpha``), as dicts for
            :meth:`gtctlc.fuzzy.MamdaniSystem.from_dict`; absent ones take the paper's
            Table 1 (tau) and the default supervisor (alpha).
        scenarios: The paper's scenarios.
        health: The thresholds of the run-health flags.
        output: What to write.
        bench: The robustness bench's levels, tasks and success spec (``gtctlc bench``,
            :mod:`gtctlc.config.bench`).
        source: The file it was read from (None for dicts).
        own_duration: The config's own simulated duration [s] when
            :meth:`with_duration` overrode it (not a config key), else None.
        realism: The digital loop every run sees (``[realism]``,
            :mod:`gtctlc.config.realism`); the ideal one by default.
        scenario_realisms: The loops of the scenarios that have their own (their
            ``[scenarios.<name>] realism`` or their registry row's), by scenario; read
            from those, not a config key (:meth:`realism_for`).
    """

    name: str = "unnamed"
    description: str = ""
    seed: int = 0
    seeds: int = 1
    paper_experiment: bool = False
    robot: RobotConfig = field(default_factory=RobotConfig)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    reference: ReferenceConfig = field(default_factory=ReferenceConfig)
    controllers: tuple[ControllerConfig, ...] = ()
    auto_gains: GainRules = field(default_factory=GainRules)
    fuzzy: dict[str, dict] = field(default_factory=dict)
    scenarios: ScenariosConfig = field(default_factory=ScenariosConfig)
    health: HealthConfig = field(default_factory=HealthConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    bench: BenchConfig = field(default_factory=BenchConfig)
    source: str | None = None
    own_duration: float | None = None
    realism: Realism = field(default_factory=Realism)
    scenario_realisms: dict[str, Realism] = field(default_factory=dict,
                                                  metadata={"config": False})

    def realism_for(self, scenario: str) -> Realism:
        """The digital loop a scenario's runs see: its own, else the config's."""
        return self.scenario_realisms.get(scenario, self.realism)

    def members_realism(self, scenarios) -> Realism | list[Realism]:
        """The loops of a batch's members of these scenarios, as
        :func:`~gtctlc.sim.engine.simulate_batch` takes them: the config's for all, or
        one per member where a scenario has its own."""
        if not any(s in self.scenario_realisms for s in scenarios):
            return self.realism
        return [self.realism_for(s) for s in scenarios]

    @property
    def realistic(self) -> bool:
        """Whether a run of the config may close a realistic loop: its ``[realism]`` or a
        scenario's is not ideal."""
        return not all(r.is_ideal for r in (self.realism, *self.scenario_realisms.values()))

    def __post_init__(self) -> None:
        integer(self.seeds, "seeds", error=ConfigError, minimum=1)
        check_name(self.name, "name")  # it names the run folder
        check_unique((c.name for c in self.controllers), "controllers")

    @property
    def horizon(self) -> float:
        """The config's own simulated duration [s], whatever a run overrides: the horizon
        over which the disturbance's signal is measured."""
        return self.simulation.duration if self.own_duration is None else self.own_duration

    def controller(self, name: str) -> ControllerConfig:
        """The controller config called name (exactly, or up to case)."""
        names = [c.name for c in self.controllers]
        return self.controllers[names.index(resolve_name(
            name, names, "controller"))]

    def with_controllers(self, names: list[str]) -> Config:
        """A copy keeping only the named controllers, in the given order.

        The disturbance scenario's ``signal_controller`` must stay among them while that
        scenario is enabled (to run a subset and keep the config whole, pass
        ``controllers=`` to :func:`gtctlc.study.suite.run_suite` instead).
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
        """A copy with another simulated duration [s]; it keeps the config's own horizon
        (:attr:`horizon`) for the disturbance's signal."""
        sim = dataclasses.replace(self.simulation, duration=float(duration))
        return dataclasses.replace(self, simulation=sim, own_duration=self.horizon)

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
            "seeds": self.seeds,
            "paper_experiment": self.paper_experiment,
            "robot": _plain(self.robot),
            "simulation": _plain(self.simulation),
            "reference": self.reference.table(),
            "controllers": {"order": [c.name for c in self.controllers]},
            "scenarios": {k: _scenario_plain(self.scenarios.get(k))
                          for k in self.scenarios.written()},
            "health": _plain(self.health),
            "output": _plain(self.output),
        }
        for c in self.controllers:
            out["controllers"][c.name] = {"type": c.type, **c.gains}
            if c.expected_flags:
                out["controllers"][c.name]["expected_flags"] = list(c.expected_flags)
        if self.auto_gains != GainRules():
            out["auto_gains"] = _plain(self.auto_gains)
        if self.fuzzy:
            out["fuzzy"] = dict(self.fuzzy)
        if not self.realism.is_ideal:
            out["realism"] = self.realism.table()
        if self.bench != BenchConfig():
            out["bench"] = _plain(self.bench)
        return out

    def to_toml(self) -> str:
        """The fully resolved config as TOML text (round-trips through load_config)."""
        import tomli_w

        return tomli_w.dumps(self.to_dict())


def config_fields(cls) -> list[str]:
    """The fields of a schema dataclass that are config keys (not marked config=False)."""
    return [f.name for f in dataclasses.fields(cls) if f.metadata.get("config", True)]


def _plain(obj) -> dict:
    keys = config_fields(type(obj))
    return {k: v for k, v in dataclasses.asdict(obj).items() if v is not None and k in keys}


def _scenario_plain(table) -> dict:
    """A scenario's table as a config writes it (its own reference as ``[reference]``)."""
    out = _plain(table)
    if getattr(table, "reference", None) is not None:
        out["reference"] = table.reference.table()
    return out
