"""Each run's yardstick for run health: its controller's design, where the design holds.

:func:`controller_designs` asks :func:`gtctlc.gains.design.controller_design` for every
controller of an experiment (the design overshoot, the predicted static offset and the
rules' target, the softened joints); :func:`run_designs` pairs each run with its
controller's design and says whether the run is at the design's operating point, where
its overshoot and offset apply: a scenario on the nominal plant with the config's
reference (by its registry row; not ``model_error``, whose plant is the perturbed copy:
:meth:`Experiment.plant <gtctlc.study.experiment.Experiment.plant>`, nor a scenario with
its own reference).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from gtctlc.analysis.health import RunDesign
from gtctlc.errors import ConfigError
from gtctlc.gains.auto import step_goal
from gtctlc.gains.design import ControllerDesign, controller_design
from gtctlc.sim.trace import Trace
from gtctlc.study.experiment import Experiment

__all__ = ["controller_designs", "run_designs"]


def controller_designs(exp: Experiment) -> dict[str, ControllerDesign]:
    """Controller name → its design on the experiment's nominal arm and reference."""
    try:
        goal: np.ndarray | None = step_goal(exp.reference, "")
    except ConfigError:
        goal = None  # a sine: no rest point to predict
    inertia = np.diag(exp.robot.mass_matrix(exp.home))
    out = {}
    for cc in exp.config.controllers:
        out[cc.name] = controller_design(
            cc.type, exp.controller(cc.name), exp.auto_gains.get(cc.name),
            exp.config.auto_gains, exp.tau_fuzzy, exp.home, goal, exp.robot.gravity, inertia)
    return out


def run_designs(exp: Experiment, traces: Iterable[Trace],
                designs: dict[str, ControllerDesign] | None = None
                ) -> dict[tuple[str, str], RunDesign]:
    """(scenario, controller) → the run's :class:`~gtctlc.analysis.health.RunDesign`: at
    the design's operating point when its scenario runs on the nominal plant and follows
    the config's reference (the scenario registry's row)."""
    from gtctlc.config.scenario_registry import scenario_row

    designs = controller_designs(exp) if designs is None else designs
    return {(t.scenario, t.controller): RunDesign(
        designs[t.controller],
        scenario_row(t.scenario).plant == "nominal" and t.scenario not in exp.references)
        for t in traces if t.controller in designs}
