"""The paper's scenarios, built from a config, and the suite that runs them.

A :class:`Config` becomes an :class:`Experiment`: the nominal Robot, the reference, the
simulation settings and a factory of controllers. :func:`run_suite` runs every enabled
scenario for every controller:

1. ``step`` — step tracking from the home pose, no disturbance (paper figs. 8-10).
2. ``disturbance`` — the same with band-limited white noise at the torque input,
   one seeded realisation shared by every controller (figs. 11-13).
3. ``model_error`` — the plant's masses/inertias scaled and a payload added, while
   CTC and SMC keep the nominal model (fig. 14).

Model-based controllers (CTC, SMC) are handed the nominal Robot; the fuzzy ones get only
the joint count (and CTLC/GTCTLC a constant M̂ computed once here), never a Robot.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from gtctlc.config import Config, ControllerConfig, load_config
from gtctlc.controllers.base import Controller
from gtctlc.controllers.registry import family
from gtctlc.errors import ConfigError, RobotError, SimulationDiverged, did_you_mean
from gtctlc.robot import Robot, scaled_plant, shipped_urdf
from gtctlc.sim.disturbance import band_limited_white_noise, noise_power, signal_power
from gtctlc.sim.engine import simulate
from gtctlc.sim.reference import Quintic, Reference, Sine, Step
from gtctlc.sim.settings import SimulationSettings
from gtctlc.sim.trace import Trace

if TYPE_CHECKING:
    from gtctlc.fuzzy import MamdaniSystem

__all__ = [
    "SCENARIOS",
    "Experiment",
    "RunFailure",
    "SuiteResult",
    "build_experiment",
    "run_suite",
]

SCENARIOS = ("step", "disturbance", "model_error")


# ---------------------------------------------------------------------- building
def build_robot(cfg: Config) -> Robot:
    """The nominal Robot of a config."""
    rc = cfg.robot
    kwargs: dict[str, Any] = dict(
        joints=rc.joints, locked=rc.locked, armature=rc.armature,
        viscous_friction=rc.viscous_friction, coulomb_friction=rc.coulomb_friction,
    )
    if rc.example_robot_data is not None:
        robot = Robot.from_example_robot_data(rc.example_robot_data, **kwargs)
    else:
        assert rc.urdf is not None
        path = cfg.resolve_path(rc.urdf)
        if not path.is_file() and "/" not in rc.urdf:
            try:
                path = shipped_urdf(rc.urdf)
            except RobotError:
                raise RobotError(f"URDF file not found: {str(path)!r} (robot.urdf)") from None
        robot = Robot.from_urdf(path, **kwargs)
    if any(x is not None for x in (rc.effort_limits, rc.lower_limits, rc.upper_limits)):
        robot.set_limits(effort=rc.effort_limits, lower=rc.lower_limits, upper=rc.upper_limits)
    return robot


def build_reference(cfg: Config, robot: Robot, home: np.ndarray) -> Reference:
    """The config's reference, from the home pose, checked against the joint limits."""
    r = cfg.reference
    if r.kind == "step":
        ref: Reference = Step(home, r.amplitude, r.t0)
    elif r.kind == "quintic":
        amp = robot.check_vector(r.amplitude, "reference.amplitude")
        ref = Quintic(home, home + amp, r.duration, r.t0)
    else:
        ref = Sine(home, r.amplitude, r.frequency, r.phase)
    ref.check_limits(robot.lower_limits, robot.upper_limits, robot.joint_names)
    return ref


def _fuzzy_systems(cfg: Config):
    from gtctlc.fuzzy import MamdaniSystem, default_alpha_supervisor, paper_tau_fuzzy

    tau = (MamdaniSystem.from_dict(cfg.fuzzy["tau"]) if "tau" in cfg.fuzzy
           else paper_tau_fuzzy())
    alpha = (MamdaniSystem.from_dict(cfg.fuzzy["alpha"]) if "alpha" in cfg.fuzzy
             else default_alpha_supervisor())
    return tau, alpha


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
    """

    config: Config
    robot: Robot
    home: np.ndarray
    reference: Reference
    settings: SimulationSettings
    m_hat: np.ndarray
    tau_fuzzy: MamdaniSystem | None = field(repr=False, default=None)
    alpha: MamdaniSystem | None = field(repr=False, default=None)

    @property
    def controller_names(self) -> list[str]:
        """Names of the config's controllers, in run order."""
        return [c.name for c in self.config.controllers]

    def controller(self, name: str, model: Robot | None = None) -> Controller:
        """A fresh controller by config name; model-based ones get ``model`` (nominal)."""
        cc = self.config.controller(name)
        return make_controller(cc, self.robot if model is None else model, self)

    def plant(self, scenario: str) -> Robot:
        """The plant of a scenario: the nominal robot, or its perturbed copy."""
        if scenario != "model_error":
            return self.robot
        me = self.config.scenarios.model_error
        return scaled_plant(self.robot, name=f"{self.robot.name}-model-error",
                            mass_scale=me.mass_scale, inertia_scale=me.inertia_scale,
                            payload_mass=me.payload_mass, payload_frame=me.payload_frame,
                            payload_offset=me.payload_offset)


def make_controller(cc: ControllerConfig, nominal: Robot, exp: Experiment) -> Controller:
    """Build one controller from its config entry, as its registry family says.

    Model-based families get ``nominal`` (the Robot they believe in), the others only the
    joint count; each family gets the inputs it lists (the fuzzy systems, the default M̂)
    unless the config's gains set them.
    """
    fam = family(cc.type)
    kwargs: dict[str, Any] = dict(cc.gains)
    inputs = {"tau_fuzzy": exp.tau_fuzzy, "alpha": exp.alpha, "m_hat": exp.m_hat}
    for key in fam.inputs:
        kwargs.setdefault(key, inputs[key])
    first = nominal if fam.uses_model else nominal.nv
    return fam.cls(first, name=cc.name, **kwargs)  # type: ignore[arg-type]


def resolved_config(exp: Experiment, scenarios: Sequence[str] | None = None,
                    controllers: Sequence[str] | None = None) -> Config:
    """The config as it runs: every gain as the controllers use it (defaults, M̂), the
    fuzzy tables, and, when given, only those scenarios and controllers enabled.

    The disturbance's signal controller stays in when the disturbance scenario runs.
    """
    import dataclasses

    cfg = exp.config
    sc = cfg.scenarios
    if scenarios is not None:
        sc = dataclasses.replace(sc, **{
            s: dataclasses.replace(getattr(sc, s), enabled=s in scenarios) for s in SCENARIOS})
    names = list(controllers) if controllers is not None else exp.controller_names
    signal = sc.disturbance.signal_controller
    if sc.disturbance.enabled and signal not in names:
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
    out = {}
    for key, value in gains.items():
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 2 and np.array_equal(arr, np.diag(np.diag(arr))):
            arr = np.diag(arr)
        if arr.ndim == 1 and arr.size and np.all(arr == arr[0]) and key != "m_hat":
            out[key] = float(arr[0])
        else:
            out[key] = arr.tolist()
    return out


def build_experiment(cfg: Config | str) -> Experiment:
    """Build the robot, reference, settings and fuzzy systems of a config.

    Args:
        cfg: A Config, or a path / shipped config name.

    Raises:
        GtctlcError: any invalid part (robot, joints, home pose, reference, gains).
    """
    if not isinstance(cfg, Config):
        cfg = load_config(cfg)
    robot = build_robot(cfg)
    home = robot.check_vector(cfg.robot.home, "robot.home")
    lo, hi = robot.lower_limits, robot.upper_limits
    for i, name in enumerate(robot.joint_names):
        if not lo[i] <= home[i] <= hi[i]:
            raise ConfigError(
                f"robot.home on joint {name!r} = {home[i]:.4g} rad is outside the joint "
                f"limits [{lo[i]:.4g}, {hi[i]:.4g}] rad"
            )
    reference = build_reference(cfg, robot, home)
    settings = cfg.simulation
    m_hat = np.diag(robot.mass_matrix(home)).copy()
    tau, alpha = _fuzzy_systems(cfg)
    exp = Experiment(cfg, robot, home, reference, settings, m_hat, tau, alpha)
    for cc in cfg.controllers:  # validate every gain now, not mid-suite
        make_controller(cc, robot, exp)
    if cfg.scenarios.model_error.enabled:
        exp.plant("model_error")  # validates the payload frame and scales
    return exp


# ---------------------------------------------------------------------- disturbance
def disturbance_for(exp: Experiment, signal: Trace) -> tuple[np.ndarray, np.ndarray]:
    """The scenario-2 noise: variance = power_fraction × mean-square torque of ``signal``.

    Returns:
        (noise (N+1, n) [N·m], the signal power per joint [N²·m²]).
    """
    d = exp.config.scenarios.disturbance
    p_signal = signal_power(signal.tau)
    power = noise_power(p_signal, d.power_fraction, d.sample_time)
    rng = np.random.default_rng(exp.config.seed)
    noise = band_limited_white_noise(exp.settings.n_steps + 1, exp.settings.control_dt,
                                     d.sample_time, power, rng)
    return noise, p_signal


# ---------------------------------------------------------------------- running
@dataclass(frozen=True)
class RunFailure:
    """A run that did not finish: which, when, and why."""

    scenario: str
    controller: str
    time: float
    joint: str
    message: str


@dataclass
class SuiteResult:
    """Everything a suite produced: traces, metric records, failures, the noise.

    Attributes:
        experiment: The Experiment that ran.
        traces: One Trace per (scenario, controller) run, diverged ones truncated.
        failures: Runs that diverged.
        disturbance: The shared noise of scenario 2 [N·m], or None.
        signal_power: The per-joint signal power that scaled it [N²·m²], or None.
        timings: Wall time per phase [s].
        workers: Local processes the simulations ran on (as many draw the figures).
        executor: The caller's executor the suite ran on, if any (figures reuse it).
    """

    experiment: Experiment
    traces: list[Trace] = field(default_factory=list)
    failures: list[RunFailure] = field(default_factory=list)
    disturbance: np.ndarray | None = None
    signal_power: np.ndarray | None = None
    timings: dict[str, float] = field(default_factory=dict)
    workers: int = 1
    executor: Any = field(default=None, repr=False)

    @property
    def records(self) -> list[dict]:
        """Metric records: scenario × controller × joint (see :mod:`gtctlc.metrics`)."""
        from gtctlc.metrics import metrics_table

        failed = {(f.scenario, f.controller) for f in self.failures}
        recs = metrics_table(self.traces)
        for r in recs:
            r["status"] = "diverged" if (r["scenario"], r["controller"]) in failed else "ok"
        return recs

    @property
    def table(self):
        """The metric records as a pandas DataFrame indexed by scenario, controller, joint."""
        import pandas as pd

        return pd.DataFrame(self.records).set_index(["scenario", "controller", "joint"])

    @property
    def families(self) -> dict[str, str]:
        """Each controller's family (its config ``type``), by controller name."""
        return {c.name: c.type for c in self.experiment.config.controllers}

    def trace(self, scenario: str, controller: str) -> Trace:
        """The trace of one run."""
        for t in self.traces:
            if t.scenario == scenario and t.controller == controller:
                return t
        labels = [t.label for t in self.traces]
        raise ConfigError(f"no run {scenario}/{controller}"
                          f"{did_you_mean(f'{scenario}/{controller}', labels)}")

    def scenarios(self) -> list[str]:
        """Scenarios that ran, in order."""
        return list(dict.fromkeys(t.scenario for t in self.traces))

    def controllers(self) -> list[str]:
        """Controllers that ran, in order."""
        return list(dict.fromkeys(t.controller for t in self.traces))

    def plot(self, scenario: str = "step", **kwargs):
        """Per-joint tracking figure of a scenario (see :func:`gtctlc.plots.plot_tracking`)."""
        from gtctlc.plots import plot_tracking

        return plot_tracking([t for t in self.traces if t.scenario == scenario], **kwargs)

    def animate(self, scenario: str = "step", controller: str | None = None,
                path=None, fps: float | None = None):
        """A Meshcat animation of one run, shown inline in Jupyter (returns IPython HTML).

        Args:
            scenario: Which scenario.
            controller: Which controller (default: the first).
            path: Where to save the HTML (default: a temporary file).
            fps: Frames per second (default: the config's).
        """
        import tempfile
        from pathlib import Path

        from gtctlc.viz import export_animation_html, html_iframe

        name = controller or self.experiment.controller_names[0]
        tr = self.trace(scenario, name)
        if path is None:
            path = Path(tempfile.mkdtemp(prefix="gtctlc-anim-")) / f"{scenario}-{name}.html"
        robot = self.experiment.plant(scenario)
        export_animation_html(robot.model, robot.visual_model, tr.t, tr.q, path,
                              q_ghost=tr.q_d,
                              fps=fps or self.experiment.config.output.animation_fps,
                              title=f"{robot.name}: {tr.label}")
        return html_iframe(path)


class _Progress:
    """A progress bar on a terminal, plain lines otherwise, nothing when quiet."""

    def __init__(self, total: int, quiet: bool) -> None:
        self.total, self.done, self.quiet = total, 0, quiet
        self.bar = None
        if not quiet and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="run", file=sys.stderr, leave=False)

    def step(self, label: str, seconds: float, status: str = "ok") -> None:
        self.done += 1
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.set_description(label)
            self.bar.update(1)
        else:
            print(f"[{self.done}/{self.total}] {label}: {status} ({seconds:.2f} s)",
                  file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_one(exp: Experiment, scenario: str, name: str, plant: Robot,
            disturbance: np.ndarray | None = None) -> tuple[Trace, RunFailure | None]:
    """Run one controller on one scenario; a divergence is returned, not raised."""
    ctrl = exp.controller(name)
    try:
        tr = simulate(plant, ctrl, exp.reference, exp.settings, q0=exp.home,
                      disturbance=disturbance, scenario=scenario)
        return tr, None
    except SimulationDiverged as exc:
        tr = exc.trace
        return tr, RunFailure(scenario, name, exc.time, exc.joint, str(exc))


#: Suites simulating less than this in total [s] run serially: starting worker
#: processes (about 1 s) would cost more than it saves.
PARALLEL_THRESHOLD_S = 30.0

_WORKER_EXPERIMENTS: dict[str, Experiment] = {}  # per-process cache, by config text


@dataclass(frozen=True)
class _RunTask:
    """One (scenario, controller) run, small and picklable for worker processes."""

    config: Config
    scenario: str
    controller: str
    disturbance: np.ndarray | None = None


def _run_task(task: _RunTask) -> tuple[Trace, RunFailure | None]:
    """Run one task in a worker, building the Experiment once per process and config."""
    key = f"{task.config.source}\n{task.config.to_toml()}"
    exp = _WORKER_EXPERIMENTS.get(key)
    if exp is None:
        import warnings

        from gtctlc.errors import PhysicalInertiaWarning

        with warnings.catch_warnings():  # the parent process already warned
            warnings.simplefilter("ignore", PhysicalInertiaWarning)
            exp = _WORKER_EXPERIMENTS.setdefault(key, build_experiment(task.config))
    return run_one(exp, task.scenario, task.controller, exp.plant(task.scenario),
                   task.disturbance)


def suite_workers(cfg: Config, scenarios: Sequence[str] | None = None,
                  controllers: Sequence[str] | None = None) -> int:
    """Default worker processes for a suite: 1 when it simulates < 30 s in total, else
    the usable CPUs (at most 2: the suite has two phases that each need few workers)."""
    from gtctlc.executors import default_workers

    n_scenarios = len(scenarios) if scenarios is not None else sum(
        getattr(cfg.scenarios, s).enabled for s in SCENARIOS)
    n_controllers = len(controllers) if controllers is not None else len(cfg.controllers)
    simulated = n_scenarios * n_controllers * cfg.simulation.duration
    return 1 if simulated < PARALLEL_THRESHOLD_S else min(2, default_workers())


def run_suite(cfg: Config | Experiment | str, *, scenarios: Sequence[str] | None = None,
              controllers: Sequence[str] | None = None, quiet: bool = True,
              workers: int | None = None, executor=None) -> SuiteResult:
    """Run every enabled scenario for every controller of a config.

    Args:
        cfg: A Config, an Experiment, or a path / shipped config name.
        scenarios: Scenarios to run (default: those enabled in the config).
        controllers: Controller names (default: all in the config, in order).
        quiet: No progress output (a bar on a terminal, plain lines otherwise).
        workers: Local processes running the simulations (1: serially in this process).
            Default: serial when the suite simulates less than 30 s in total, else 2
            (or the usable CPUs, if fewer). Results are identical either way. Worker
            processes start with the forkserver method: a script calling this must guard
            it with ``if __name__ == "__main__":`` (Jupyter needs nothing).
        executor: An open :class:`gtctlc.executors.Executor` to run on instead (it is
            left open, e.g. for :func:`gtctlc.report.write_run` to draw figures on).

    Returns:
        The SuiteResult. Diverged runs are recorded in ``failures`` with their traces
        truncated, and do not stop the suite.
    """
    exp = cfg if isinstance(cfg, Experiment) else build_experiment(cfg)
    sc = exp.config.scenarios
    if scenarios is None:
        scenarios = [s for s in SCENARIOS if getattr(sc, s).enabled]
    scenarios = list(scenarios)
    if not scenarios:
        raise ConfigError(f"no scenario to run; expected some of: {', '.join(SCENARIOS)}")
    for s in scenarios:
        if s not in SCENARIOS:
            raise ConfigError(f"unknown scenario {s!r}{did_you_mean(s, SCENARIOS)}")
    names = list(controllers) if controllers is not None else exp.controller_names
    if not names:
        raise ConfigError("no controller to run; expected some of: "
                          + ", ".join(exp.controller_names))
    for n in names:
        exp.config.controller(n)  # raises with the valid names
    if executor is not None:
        workers = executor.workers
    if workers is None:
        workers = suite_workers(exp.config, scenarios, names)
    result = SuiteResult(exp, workers=workers, executor=executor)
    progress = _Progress(len(scenarios) * len(names), quiet)
    t_start = time.perf_counter()
    try:
        if workers == 1:
            _run_serial(exp, scenarios, names, result, progress)
        else:
            _run_parallel(exp, scenarios, names, result, progress, workers, executor)
    finally:
        progress.close()
    result.timings["simulation"] = time.perf_counter() - t_start
    return result


def _run_serial(exp: Experiment, scenarios: list[str], names: list[str],
                result: SuiteResult, progress: _Progress) -> None:
    signal: Trace | None = None
    for scenario in scenarios:
        plant = exp.plant(scenario)
        noise = None
        if scenario == "disturbance":
            signal = _signal_trace(exp, result, signal)
            noise, result.signal_power = disturbance_for(exp, signal)
            result.disturbance = noise
        for name in names:
            t0 = time.perf_counter()
            tr, failure = run_one(exp, scenario, name, plant, noise)
            result.traces.append(tr)
            if failure is not None:
                result.failures.append(failure)
            progress.step(f"{scenario}/{name}", time.perf_counter() - t0,
                          "diverged" if failure else "ok")


def _run_parallel(exp: Experiment, scenarios: list[str], names: list[str],
                  result: SuiteResult, progress: _Progress, workers: int,
                  executor=None) -> None:
    """Undisturbed runs first, then the disturbance runs (their noise needs the signal)."""
    from gtctlc.errors import TaskFailed
    from gtctlc.executors import ProcessExecutor

    cfg = exp.config
    # Longest first (model-free fuzzy laws cost most per step), so no worker idles long
    # at the end of a batch; results are filed by name, so the order changes nothing.
    names_by_cost = sorted(names, key=lambda n: -family(cfg.controller(n).type).cost)
    first = [_RunTask(cfg, s, n) for s in scenarios if s != "disturbance"
             for n in names_by_cost]
    signal_name = cfg.scenarios.disturbance.signal_controller
    need_signal = "disturbance" in scenarios and not (
        "step" in scenarios and signal_name in names)
    if need_signal:
        first.append(_RunTask(cfg, "step", signal_name))
    runs: dict[tuple[str, str], tuple[Trace, RunFailure | None]] = {}
    t0 = time.perf_counter()

    def batch(ex, tasks: list[_RunTask], counted: int) -> None:
        def on_result(i: int, r) -> None:
            if i < counted:
                status = "error" if not isinstance(r, tuple) else (
                    "diverged" if r[1] else "ok")
                progress.step(f"{tasks[i].scenario}/{tasks[i].controller}",
                              time.perf_counter() - t0, status)

        done = ex.run(_run_task, tasks, on_result=on_result)
        if done.interrupted:
            raise KeyboardInterrupt
        for i, r in done.ordered():
            if not isinstance(r, tuple):
                raise TaskFailed(r)
            runs[(tasks[i].scenario, tasks[i].controller)] = r

    from contextlib import nullcontext

    with nullcontext(executor) if executor is not None else ProcessExecutor(workers) as ex:
        batch(ex, first, len(first) - int(need_signal))
        if "disturbance" in scenarios:
            signal, failure = runs[("step", signal_name)]
            if failure is not None:
                raise _signal_diverged(signal_name, failure)
            noise, result.signal_power = disturbance_for(exp, signal)
            result.disturbance = noise
            batch(ex, [_RunTask(cfg, "disturbance", n, noise) for n in names_by_cost],
                  len(names))
    for s in scenarios:
        for n in names:
            tr, failure = runs[(s, n)]
            result.traces.append(tr)
            if failure is not None:
                result.failures.append(failure)


def _signal_trace(exp: Experiment, result: SuiteResult, cached: Trace | None) -> Trace:
    """The undisturbed step run of the signal controller (reused if it already ran)."""
    if cached is not None:
        return cached
    name = exp.config.scenarios.disturbance.signal_controller
    for tr in result.traces:
        if tr.scenario == "step" and tr.controller == name:
            failure = next((f for f in result.failures
                            if (f.scenario, f.controller) == ("step", name)), None)
            break
    else:
        tr, failure = run_one(exp, "step", name, exp.robot)
    if failure is not None:
        raise _signal_diverged(name, failure)
    return tr


def _signal_diverged(name: str, failure: RunFailure) -> ConfigError:
    return ConfigError(f"the disturbance's signal controller {name!r} diverged on the "
                       f"undisturbed step, so the noise power is undefined: {failure.message}")
