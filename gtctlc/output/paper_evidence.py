"""What the comparison with the paper cites as ``why``: computed from the run itself.

Per controller of the step scenario (:func:`paper_evidence`):

* ``rest_offset_rad``: the static offset its law leaves under gravity at the step's
  final reference, solving τ_law(e) = g(q_d − e) for every joint at once
  (:func:`gtctlc.controllers.static_offset.static_offset`; 0 for the model-based CTC
  and SMC, ±inf where the law cannot hold the arm);
* ``zeta``: the damping ratio of the closed loop linearised at that rest point
  (:func:`gtctlc.controllers.static_offset.rest_damping_ratio`);
* ``kp``: its K_p per joint [1/s²], for laws that have one (CTC, CTLC, GTCTLC), so that
  the comparison can give the K_v = 2ζ√K_p a claimed overshoot needs;
* ``surface_min``: for SMC (by family), min over the run of S_j·sgn S_j(0) [rad/s] with
  S = ė + λe: when it is ≥ 0 (to rounding) S keeps its sign, and so does e, the output
  of the first-order filter ė + λe = S started at e(0) with the sign of S(0).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from gtctlc.controllers.static_offset import rest_damping_ratio, static_offset
from gtctlc.errors import ArgumentError

if TYPE_CHECKING:
    from gtctlc.sim.trace import Trace
    from gtctlc.study.experiment import Experiment
    from gtctlc.study.suite import SuiteResult

__all__ = ["paper_evidence"]


def _per_joint(value, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()


def _evidence(exp: Experiment, trace: Trace) -> dict:
    """The evidence for one controller's step run."""
    name = trace.controller
    ctrl = exp.controller(name)
    cc = exp.config.controller(name)
    q_d = trace.q_d[-1]
    n = q_d.size
    try:
        offset = static_offset(ctrl, q_d, exp.robot.gravity)
    except ArgumentError:  # no converged rest point: nothing to cite
        offset = np.full(n, np.nan)
    at = np.where(np.isfinite(offset), offset, 0.0)
    out: dict = {"rest_offset_rad": offset.tolist(),
                 "zeta": rest_damping_ratio(ctrl, q_d, at, exp.robot).tolist()}
    gains = ctrl.gains()
    if "kp" in gains:
        out["kp"] = _per_joint(gains["kp"], n).tolist()
    if cc.type == "SMC":
        lam = _per_joint(gains["lam"], n)
        s = trace.v_d - trace.v + lam * (trace.q_d - trace.q)
        out["surface_min"] = np.min(s * np.sign(s[0]), axis=0).tolist()
    return out


def paper_evidence(result: SuiteResult, scenario: str = "step") -> dict[str, dict]:
    """Controller name → its evidence (module docstring) for the scenario's runs."""
    exp = result.experiment
    return {tr.controller: _evidence(exp, tr) for tr in result.traces
            if tr.scenario == scenario}
