"""gtctlc: nonlinear robust control of robot manipulators.

Computed-torque, sliding-mode and fuzzy controllers (FSMC, CTLC and the gain-tuned
GTFSMC, GTCTLC) on exact Pinocchio dynamics, with a sampled-data simulator, honest
metrics, figures and offline Meshcat animations::

    from gtctlc import run_suite
    result = run_suite("paper", controllers=["CTC", "GTFSMC"])
    result.table                       # scenario × controller × joint

    from gtctlc import CTC, Robot, SimulationSettings, Step, simulate
    robot = Robot.puma560()
    trace = simulate(robot, CTC(robot), Step([-0.5, -0.5, -1.0], 1.0),
                     SimulationSettings(duration=2.0))

The names below are re-exported lazily (PEP 562): ``import gtctlc`` imports neither
Pinocchio nor matplotlib nor meshcat; each name's module is imported on first use. The
error classes (:mod:`gtctlc.errors`) are imported at once. The layout is described in the
repository's DESIGN.md.
"""

from __future__ import annotations

from gtctlc._lazy import lazy_exports
from gtctlc.controllers.registry import FAMILIES
from gtctlc.errors import (
    ArgumentError,
    ConfigError,
    ExecutorError,
    FuzzyError,
    GainError,
    GainSofteningWarning,
    GtctlcError,
    GtctlcWarning,
    PhysicalInertiaWarning,
    RobotError,
    RunFolderError,
    ShapeError,
    SimulationDiverged,
    TaskFailed,
    TraceFileError,
    TrajectoryError,
    UserCodeError,
    VizError,
)

_WHERE = {
    # the arm
    "Robot": "gtctlc.robot", "Payload": "gtctlc.robot", "example_robot_urdfs": "gtctlc.robot",
    "arms": "gtctlc.robot", "robot_catalog": "gtctlc.robot",
    # configs
    "Config": "gtctlc.config", "load_config": "gtctlc.config", "parse_config": "gtctlc.config",
    "shipped_config": "gtctlc.config", "shipped_configs": "gtctlc.config",
    # controllers (each family, from the registry) and the fuzzy layer
    "Controller": "gtctlc.controllers.base", **{f.type: f.module for f in FAMILIES},
    "MamdaniSystem": "gtctlc.fuzzy",
    "paper_tau_fuzzy": "gtctlc.fuzzy", "default_alpha_supervisor": "gtctlc.fuzzy",
    # simulation
    "simulate": "gtctlc.sim.engine", "simulate_batch": "gtctlc.sim.engine",
    "BatchResult": "gtctlc.sim.batch", "SimulationSettings": "gtctlc.sim.settings",
    "Trace": "gtctlc.sim.trace", "Step": "gtctlc.sim.reference",
    "Quintic": "gtctlc.sim.reference", "Sine": "gtctlc.sim.reference",
    # studies
    "Experiment": "gtctlc.study.experiment", "build_experiment": "gtctlc.study.experiment",
    "run_suite": "gtctlc.study.suite", "SuiteResult": "gtctlc.study.suite_result",
    "run_sweep": "gtctlc.study.sweep", "SweepSpec": "gtctlc.study.plants",
    "PlantSpec": "gtctlc.study.plants", "SweepResult": "gtctlc.study.sweep_result",
    "tune": "gtctlc.study.tune", "TuneSpec": "gtctlc.study.tune",
    "CostWeights": "gtctlc.study.tune_cost", "TuneResult": "gtctlc.study.tune_result",
    "make_executor": "gtctlc.study.executors",
    # outputs
    "trace_metrics": "gtctlc.analysis.metrics", "metrics_table": "gtctlc.analysis.metrics",
    "compare_with_paper": "gtctlc.analysis.comparison", "write_run": "gtctlc.output.writer",
    "run_and_write": "gtctlc.study.run",
    "plot_tracking": "gtctlc.plots", "plot_error": "gtctlc.plots",
    "plot_torque": "gtctlc.plots", "plot_sweep": "gtctlc.plots",
    "export_comparison": "gtctlc.viz", "export_animation_html": "gtctlc.viz",
    "html_iframe": "gtctlc.viz",
}
_ERRORS = ["ArgumentError", "ConfigError", "ExecutorError", "FuzzyError", "GainError",
           "GainSofteningWarning", "GtctlcError", "GtctlcWarning", "PhysicalInertiaWarning",
           "RobotError", "RunFolderError", "ShapeError", "SimulationDiverged", "TaskFailed",
           "TraceFileError", "TrajectoryError", "UserCodeError", "VizError"]
__all__ = sorted([*_WHERE, *_ERRORS, "__version__"])

_getattr, _dir = lazy_exports(__name__, _WHERE)


def __getattr__(name: str):
    if name == "__version__":  # the installed metadata, read on first use
        from gtctlc.version import installed_version

        found = installed_version()
        globals()["__version__"] = found
        return found
    return _getattr(name)


def __dir__() -> list[str]:
    return sorted([*_dir(), *_ERRORS, "__version__"])
