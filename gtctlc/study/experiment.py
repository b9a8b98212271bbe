"""An experiment: a config made concrete, and one run of it.

A :class:`~gtctlc.config.Config` becomes an :class:`Experiment`: the nominal Robot, the
reference, the simulation settings, the fuzzy systems, the automatic gains of every
controller whose config leaves gains to the rules (:mod:`gtctlc.gains`, derived once
here) and a factory of controllers (:func:`make_controller`, driven by the registry of
families; given gains win over derived ones, gain by gain). Model-based controllers
(CTC, SMC) are handed the nominal Robot; the fuzzy ones get only the joint count (and
CTLC/GTCTLC a constant M̂ computed once here), never a Robot.

:func:`run_one` simulates one controller on one plant, :func:`run_batch` many runs (of
any controller families) as one batch of the engine; both return a divergence as data.
The disturbance of scenario 2 is scaled by "the signal": the undisturbed step run of the
config's ``signal_controller`` on the nominal robot, measured once per config, over the
config's own horizon (a ``--duration`` override runs on the first samples of the same
noise), unless the config gives its power (:mod:`gtctlc.study.noise`).
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from gtctlc.config import Config, ControllerConfig, load_config
from gtctlc.config.scenario_registry import enabled_scenarios, scenario_row
from gtctlc.controllers.base import Controller
from gtctlc.controllers.registry import family
from gtctlc.controllers.sanity import check_torque_demand
from gtctlc.errors import ConfigError
from gtctlc.gains.auto import auto_gains, check_torque_room, merged
from gtctlc.robot import Robot, scaled_plant
from gtctlc.robot.configured import build_robot
from gtctlc.robot.physical import check_mass_matrix
from gtctlc.robot.units import joint_units
from gtctlc.sim.disturbance import band_limited_white_noise
from gtctlc.sim.engine import simulate_batch
from gtctlc.sim.plant import BatchPlant
from gtctlc.sim.reference import Reference
from gtctlc.sim.settings import SimulationSettings, check_trace_memory
from gtctlc.sim.trace import Trace
from gtctlc.study.preload import WORKER_MODULES  # re-exported: its home before
from gtctlc.warning_log import recorded

if TYPE_CHECKING:
    from gtctlc.fuzzy import MamdaniSystem
    from gtctlc.gains.derive import AutoGains
    from gtctlc.sim.realism import Realism

__all__ = ["WORKER_MODULES", "Experiment", "RunFailure", "build_experiment", "build_reference",
           "build_robot", "make_controller", "resolved_config", "run_batch", "run_controller",
           "run_one"]


@dataclass
class Experiment:
    """A config made concrete: nominal robot, reference, settings and controllers.

    Attributes:
        config: The validated config.
        robot: The nominal Robot (what CTC and SMC believe in).
        home: The home pose [rad].
        reference: The desired trajectory.
        settings: Simulation settings.
        m_hat: The constant inertia estimate for CTLC/GTCTLC: diag of M(home) [kg·m²].
        tau_fuzzy: The τ_fuzzy system (the config's, or the paper's Table 1).
        alpha: The gain supervisor A (the config's, or the default).
        auto_gains: The derived gains (and their rules) of every controller that leaves
            some to the rules, by controller name.
        references: The scenarios' own references (``[scenarios.<name>.reference]``), by
            scenario name; the others follow ``reference``.
        warnings: Every warning issued while it was built (the rules' softening, link
            inertias …), in full (:mod:`gtctlc.warning_log`).
    """

    config: Config
    robot: Robot
    home: np.ndarray
    reference: Reference
    settings: SimulationSettings
    m_hat: np.ndarray
    tau_fuzzy: MamdaniSystem | None = field(repr=False, default=None)
    alpha: MamdaniSystem | None = field(repr=False, default=None)
    auto_gains: dict[str, AutoGains] = field(repr=False, default_factory=dict)
    references: dict[str, Reference] = field(repr=False, default_factory=dict)
    warnings: list[str] = field(repr=False, default_factory=list)

    @property
    def controller_names(self) -> list[str]:
        """Names of the config's controllers, in run order."""
        return [c.name for c in self.config.controllers]

    def controller(self, name: str, model: Robot | None = None) -> Controller:
        """A fresh controller by config name; model-based ones get ``model`` (nominal)."""
        cc = self.config.controller(name)
        return make_controller(cc, self.robot if model is None else model, self)

    def reference_for(self, name: str) -> Reference:
        """A scenario's reference: its own, or the config's."""
        return self.references.get(name, self.reference)

    def plant(self, name: str, seed: int = 0) -> Robot:
        """The plant of a scenario: the nominal robot, or its perturbed copy (for seed k ≥
        1 of ``seeds = N``, the perturbation :func:`gtctlc.study.seeds.plant_scales`
        draws)."""
        if scenario_row(name).plant == "nominal":
            return self.robot
        me = self.config.scenarios.model_error
        if seed == 0:
            return scaled_plant(self.robot, name=f"{self.robot.name}-model-error",
                                mass_scale=me.mass_scale, inertia_scale=me.inertia_scale,
                                payload_mass=me.payload_mass, payload_frame=me.payload_frame,
                                payload_offset=me.payload_offset)
        from gtctlc.study.seeds import plant_scales

        k = plant_scales(self.config, self.robot.nv, seed)
        return scaled_plant(self.robot, name=f"{self.robot.name}-model-error-seed{seed}",
                            mass_scale=k.mass_scale, inertia_scale=k.inertia_scale,
                            payload_mass=k.payload_mass, payload_frame=me.payload_frame,
                            payload_offset=me.payload_offset)

    def noise(self, power, seed) -> np.ndarray:
        """Band-limited white noise of the given power on this experiment's control grid.

        Args:
            power: Simulink noise power per joint [N²·m²·s].
            seed: Seed of the draws (an int, or a ``numpy.random.SeedSequence``).

        Returns:
            (N+1, n) torques [N·m], at the disturbance scenario's sample time.
        """
        d = self.config.scenarios.disturbance
        return band_limited_white_noise(self.settings.n_steps + 1, self.settings.control_dt,
                                        d.sample_time, np.asarray(power, dtype=float),
                                        np.random.default_rng(seed))


# ---------------------------------------------------------------------- building
def build_experiment(cfg: Config | str) -> Experiment:
    """Build the robot, reference, settings and fuzzy systems of a config.

    Args:
        cfg: A Config, or a path / shipped config name.

    Raises:
        GtctlcError: any invalid part (robot, joints, home pose, reference, gains).
    """
    if not isinstance(cfg, Config):
        cfg = load_config(cfg)
    log: list[str] = []
    with recorded(log):
        exp = _build(cfg)
    exp.warnings = log
    return exp


def _build(cfg: Config) -> Experiment:
    """build_experiment's work, its warnings recorded by the caller."""
    robot = build_robot(cfg)
    check_trace_memory(cfg.simulation, robot.nv, measured=int(cfg.realistic))
    home = _home(cfg, robot)
    reference = build_reference(cfg, robot, home)
    check_torque_room(cfg, robot, home, reference)
    M_home = robot.mass_matrix(home)
    m_hat = np.diag(M_home).copy()
    tau, alpha = _fuzzy_systems(cfg)
    for realism in (cfg.realism, *cfg.scenario_realisms.values()):
        if not realism.is_ideal:  # its per-joint values on this arm, before any run
            from gtctlc.sim.digital_loop import check_on_arm

            check_on_arm(realism, robot, cfg.simulation)
    exp = Experiment(cfg, robot, home, reference, cfg.simulation, m_hat, tau, alpha)
    exp.auto_gains = auto_gains(cfg, robot, home, reference, m_hat, tau, alpha)
    exp.references = _own_references(cfg, robot, home)
    # automatic gains name a joint without inertia first (gains/facts.py); this catches
    # every other singular or indefinite M, with or without automatic gains
    check_mass_matrix(M_home, robot.joint_names, robot.name,
                      f"the home pose {np.round(home, 6).tolist()} rad")
    probes = [reference.sample(0.0), reference.sample(cfg.simulation.duration)]
    for cc in cfg.controllers:  # validate every gain now, not mid-suite
        check_torque_demand(make_controller(cc, robot, exp), home, probes,
                            robot.effort_limits, robot.joint_names)
    perturbed = [s for s in enabled_scenarios(cfg) if scenario_row(s).plant == "perturbed"]
    if perturbed:
        exp.plant(perturbed[0])  # validates the payload frame and scales
    return exp


def _home(cfg: Config, robot: Robot) -> np.ndarray:
    """The config's home pose, inside the joint limits."""
    home = robot.check_vector(cfg.robot.home, "robot.home")
    lo, hi = robot.lower_limits, robot.upper_limits
    for i, (name, u) in enumerate(zip(robot.joint_names, joint_units(robot.model), strict=True)):
        if not lo[i] <= home[i] <= hi[i]:
            raise ConfigError(
                f"robot.home on joint {name!r} = {home[i]:.4g} {u.position} is outside the "
                f"joint limits [{lo[i]:.4g}, {hi[i]:.4g}] {u.position}: give robot.home = "
                "[...] inside them, one position per kept joint [rad or m] (the default is "
                "0 on every joint)")
    return home


def _own_references(cfg: Config, robot: Robot, home: np.ndarray) -> dict[str, Reference]:
    """The enabled scenarios' own references, built and checked on the arm."""
    from gtctlc.study.references import reference_from_config

    out = {}
    for name in cfg.scenarios.written():
        table = cfg.scenarios.get(name)
        if table.enabled and getattr(table, "reference", None) is not None:
            out[name] = reference_from_config(table.reference, robot, home, cfg.simulation)
    return out


def build_reference(cfg: Config, robot: Robot, home: np.ndarray) -> Reference:
    """The config's reference, from the home pose, checked on the arm
    (:func:`gtctlc.study.references.reference_from_config`)."""
    from gtctlc.study.references import reference_from_config

    return reference_from_config(cfg.reference, robot, home, cfg.simulation)


def _fuzzy_systems(cfg: Config):
    from gtctlc.fuzzy import MamdaniSystem, default_alpha_supervisor, paper_tau_fuzzy

    tau = (MamdaniSystem.from_dict(cfg.fuzzy["tau"]) if "tau" in cfg.fuzzy
           else paper_tau_fuzzy())
    alpha = (MamdaniSystem.from_dict(cfg.fuzzy["alpha"]) if "alpha" in cfg.fuzzy
             else default_alpha_supervisor())
    return tau, alpha


def make_controller(cc: ControllerConfig, nominal: Robot, exp: Experiment) -> Controller:
    """Build one controller from its config entry, as its registry family says.

    Model-based families get ``nominal`` (the Robot they believe in), the others only the
    joint count; each family gets the inputs it lists (the fuzzy systems, the default M̂,
    control_dt, the nominal effort limits) unless the config's gains set them, and the
    experiment's automatic gains under the given ones. A user's class that raises is
    reported as the user's (:func:`gtctlc.controllers.user.building`).
    """
    fam = family(cc.type)
    kwargs: dict[str, Any] = merged(cc, exp.auto_gains)
    inputs = {"tau_fuzzy": lambda: exp.tau_fuzzy, "alpha": lambda: exp.alpha,
              "m_hat": lambda: exp.m_hat,
              "control_dt": lambda: exp.config.simulation.control_dt,
              "effort_limits": lambda: (nominal.effort_limits.tolist()
                                        if exp.config.simulation.saturate else None)}
    for key in fam.inputs:
        kwargs.setdefault(key, inputs[key]())
    first = nominal if fam.uses_model else nominal.nv
    from gtctlc.controllers.user import building

    with building(fam, cc.name):
        return fam.cls(first, name=cc.name, **kwargs)  # type: ignore[arg-type]


def resolved_config(exp: Experiment, scenarios: Sequence[str] | None = None,
                    controllers: Sequence[str] | None = None,
                    signal_power: np.ndarray | None = None) -> Config:
    """The config as it runs: every gain as the controllers use it (defaults, M̂), the
    fuzzy tables, and, when given, only those scenarios and controllers enabled and the
    disturbance's signal power [N²·m²] that was used (so that the config reproduces the
    same noise on any horizon).

    The disturbance's signal controller stays in when the disturbance scenario runs and
    the experiment has it (a config given the signal power and narrowed to other
    controllers has not).
    """
    cfg = exp.config
    sc = cfg.scenarios
    if signal_power is not None:
        sc = dataclasses.replace(sc, disturbance=dataclasses.replace(
            sc.disturbance, signal_power=[float(x) for x in signal_power]))
    if scenarios is not None:
        for s in sc.written():
            sc = sc.replaced(s, dataclasses.replace(sc.get(s), enabled=s in scenarios))
    names = list(controllers) if controllers is not None else exp.controller_names
    signal = sc.disturbance.signal_controller
    if sc.disturbance.enabled and signal not in names and signal in exp.controller_names:
        names.append(signal)
    kept = tuple(dataclasses.replace(cc, gains=_compact(exp.controller(cc.name).gains()))
                 for cc in (cfg.controller(n) for n in names))
    from gtctlc.fuzzy import MamdaniSystem

    assert isinstance(exp.tau_fuzzy, MamdaniSystem) and isinstance(exp.alpha, MamdaniSystem)
    fuzzy = {"tau": exp.tau_fuzzy.to_dict(), "alpha": exp.alpha.to_dict()}
    return dataclasses.replace(cfg, controllers=kept, scenarios=sc, fuzzy=fuzzy)


def _compact(gains: dict) -> dict:
    """Gains as a person writes them: a uniform vector as a scalar, a diagonal M̂ as its
    diagonal."""
    out: dict[str, Any] = {}
    for key, value in gains.items():
        if isinstance(value, list) and value and isinstance(value[0], str):
            out[key] = list(value)  # names (alpha_scales)
            continue
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 2 and np.array_equal(arr, np.diag(np.diag(arr))):
            arr = np.diag(arr)
        if arr.ndim == 1 and arr.size and np.all(arr == arr[0]) and key != "m_hat":
            out[key] = float(arr[0])
        else:
            out[key] = arr.tolist()
    return out


# ---------------------------------------------------------------------- running
@dataclass(frozen=True)
class RunFailure:
    """A run that did not finish: which, when and on which joint. Why is said once, by
    its trace (:attr:`Trace.message <gtctlc.sim.trace.Trace>`), which it keeps.

    Attributes:
        scenario: The run's scenario.
        controller: Its controller's name.
        time: When it diverged [s].
        joint: The joint that left the sane state bound first.
        trace: The run up to its divergence.
    """

    scenario: str
    controller: str
    time: float
    joint: str
    trace: Trace = field(repr=False, compare=False)

    @property
    def message(self) -> str:
        """Why the run stopped (its trace's message)."""
        return self.trace.message

    def to_dict(self) -> dict:
        """As failures.json lists it: scenario, controller, time, joint, message."""
        return {"scenario": self.scenario, "controller": self.controller, "time": self.time,
                "joint": self.joint, "message": self.message}


def run_one(exp: Experiment, scenario: str, name: str, plant: Robot,
            disturbance: np.ndarray | None = None) -> tuple[Trace, RunFailure | None]:
    """Run the config's controller ``name`` on one scenario's plant (see
    :func:`run_controller`)."""
    return run_controller(exp, exp.controller(name), scenario, plant, disturbance)


def run_controller(exp: Experiment, ctrl: Controller, scenario: str, plant: Robot,
                   disturbance: np.ndarray | None = None) -> tuple[Trace, RunFailure | None]:
    """Simulate a controller on a plant with the experiment's reference, settings and home
    pose; a divergence is returned (with the trace up to it), not raised."""
    return next(run_batch(exp, [ctrl], [scenario], [plant], [disturbance]))


def run_batch(exp: Experiment, controllers: Sequence[Controller], scenarios: Sequence[str],
              plants: Sequence[Robot] | BatchPlant,
              disturbances: Sequence[np.ndarray | None],
              realism: Sequence[Realism] | None = None
              ) -> Iterator[tuple[Trace, RunFailure | None]]:
    """Simulate B runs as one batch (:func:`~gtctlc.sim.engine.simulate_batch`) with the
    experiment's reference, settings and home pose.

    Args:
        exp: The experiment.
        controllers: One per member, of any families (CTC/SMC on the nominal model;
            put a family's members next to each other: :mod:`gtctlc.sim.batch_laws`).
        scenarios: The scenario name of each member.
        plants: One Robot per member (the same object where members share a plant), or a
            :class:`~gtctlc.sim.plant.BatchPlant` built once for several batches.
        disturbances: Each member's torque noise (N+1, n) [N·m], or None.
        realism: Each member's digital loop; None: its scenario's (:meth:`Config.realism_for
            <gtctlc.config.schema.Config.realism_for>`: the scenario's own, else the config's).

    Yields:
        Each member's (trace, failure or None), in order; a divergence is data.
    """
    from gtctlc.controllers.user import guarded

    own = [exp.references[s] for s in scenarios if s in exp.references]
    reference = [exp.reference_for(s) for s in scenarios] if own else exp.reference
    users = {type(c).__module__ for c in controllers
             if not type(c).__module__.startswith("gtctlc.")}
    with guarded("", users) if users else contextlib.nullcontext():  # the user's raise
        result = simulate_batch(plants, list(controllers), reference, exp.settings,
                                q0=exp.home, disturbance=list(disturbances),
                                scenario=list(scenarios),
                                realism=(exp.config.members_realism(scenarios)
                                         if realism is None else list(realism)))
    for b, m in enumerate(result.members):
        tr, found = result.trace(b), result.diverged.get(b)
        yield tr, (None if found is None else RunFailure(
            m.scenario, m.controller.name, found.time, m.plant.joint_names[found.joint], tr))
