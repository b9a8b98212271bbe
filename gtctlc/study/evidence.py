"""The evidence the comparison with the paper cites, per controller, for a suite.

Each controller's evidence is computed from its step run (or step twin) by the pure
functions of :mod:`gtctlc.analysis.paper_evidence`, on the controller as it ran (built
here, once, from the experiment), plus what only a simulation can say: for the
gain-tuned model-free laws with a K_v, the K_v that gives the paper's claimed overshoot
on this arm (``kv_for_claim``, :func:`gtctlc.study.gain_search.gain_for_overshoot`). The
result is data (:attr:`SuiteResult.paper_evidence
<gtctlc.study.suite_result.SuiteResult>`), which the comparison reads.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.analysis.paper_evidence import (
    CLAIMED_OVERSHOOT,
    applied_intensity,
    large_signal_evidence,
    robustness_evidence,
    search_horizon,
    step_evidence,
)
from gtctlc.controllers.registry import GAIN_TUNED, family

if TYPE_CHECKING:
    from gtctlc.robot import Robot
    from gtctlc.sim.trace import Trace
    from gtctlc.study.experiment import Experiment

__all__ = ["suite_evidence"]


def _step(exp: Experiment, trace: Trace) -> dict:
    """The evidence of one controller's step run, the K_v search included."""
    from gtctlc.sim.reference import Step
    from gtctlc.study.gain_search import gain_for_overshoot

    ctrl = exp.controller(trace.controller)
    fam = family(exp.config.controller(trace.controller).type)
    out = step_evidence(ctrl, fam.type, trace, exp.robot)
    if fam.role == GAIN_TUNED and not fam.uses_model and trace.success:
        out.update(large_signal_evidence(ctrl, trace, exp.reference, exp.robot, exp.settings,
                                         exp.home))
        if isinstance(exp.reference, Step) and "kv" in ctrl.gains():
            target = CLAIMED_OVERSHOOT[GAIN_TUNED]
            kv, got = gain_for_overshoot(exp, ctrl, target, horizon=search_horizon(trace))
            out["kv_for_claim"] = {"target": target, "kv": kv.tolist(),
                                   "overshoot_pct": got.tolist()}
    return out


def suite_evidence(exp: Experiment, steps: Sequence[Trace], ran: Sequence[str],
                   disturbance: np.ndarray | None,
                   plants: Mapping[str, Robot]) -> dict[str, dict]:
    """Controller name → its evidence, for every controller with a step run in ``steps``.

    Args:
        exp: The experiment that ran.
        steps: Each controller's undisturbed step on the nominal arm.
        ran: The scenarios the suite ran (the disturbance's and model error's evidence
            only where they ran).
        disturbance: The shared noise of the disturbance scenario [N·m], or None.
        plants: The plant of each scenario that ran.
    """
    d = exp.config.scenarios.disturbance
    intensity = (applied_intensity(disturbance, d.sample_time, exp.settings.control_dt)
                 if "disturbance" in ran else None)
    perturbed = plants.get("model_error") if "model_error" in ran else None
    return {tr.controller: {**_step(exp, tr), **robustness_evidence(
        exp.controller(tr.controller), tr.q_d[-1], exp.robot, intensity, perturbed)}
        for tr in steps}
