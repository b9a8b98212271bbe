"""What the comparison with the paper cites as ``why``: computed from the run itself.

Pure functions of a controller (as it ran), its step trace and the arm; the study
assembles them per controller (:func:`gtctlc.study.evidence.suite_evidence`), adding
what must be simulated (the K_v of a claimed overshoot). From the step run
(:func:`step_evidence`):

* ``rest_offset_rad``: the static offset its law leaves under gravity at the step's
  final reference, solving τ_law(e) = g(q_d − e) for every joint at once
  (:func:`gtctlc.analysis.static_offset.static_offset`; 0 for the model-based CTC
  and SMC, ±inf where the law cannot hold the arm);
* ``zeta``: the damping ratio of the closed loop linearised at that rest point
  (:func:`gtctlc.analysis.static_offset.rest_damping_ratio`): a *small-signal*
  figure, which says how a step ends near the rest point;
* ``kp``: its K_p per joint [1/s²], for laws that have one, so that the comparison can
  give the K_v = 2ζ√K_p a claimed overshoot needs (exact for CTC, which linearises the
  arm with its model);
* ``surface_min``: for SMC (by family), min over the run of S_j·sgn S_j(0) [rad/s] with
  S = ė + λe: ≥ 0 (to rounding) when S kept its sign, and with it e, the output of the
  first-order filter ė + λe = S started at e(0) with the sign of S(0);
* ``sign_switching``: an SMC with φ = 0 on every joint, K·sgn(S): the chattering
  reference, not the paper's SMC;
* for the gain-tuned laws of the paper's overshoot claim (model-free): ``alpha_min`` and
  ``alpha_rest``, the supervisor's α over the run and at its end, and
  ``decoupled_overshoot_pct``, the large-signal model of the law through the step, each
  joint alone (:mod:`gtctlc.analysis.decoupled_step`) (:func:`large_signal_evidence`);
  for those with a K_v, ``kv_for_claim``: the K_v per joint that gives the claimed
  overshoot, found by the study simulating the step on the arm
  (:func:`gtctlc.study.gain_search.gain_for_overshoot`, over :func:`search_horizon`),
  with the overshoots that run gave.

From the disturbance run (:func:`robustness_evidence`), ``dist_rms_predicted_rad``: the
stationary RMS response of the loop linearised at the rest point to white noise of the
applied noise's intensity
(:func:`gtctlc.analysis.noise_response.stationary_rms`), a small-signal prediction
of ``dist_rms_rad``. From the model-error scenario, ``rest_offset_on_plant_rad``: the
same static offset with the perturbed plant's gravity (the model-based laws keep their
nominal model), so that Δ e_ss has a prediction.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.analysis.static_offset import rest_damping_ratio, rest_linearisation, static_offset
from gtctlc.controllers.registry import BASELINE, GAIN_TUNED
from gtctlc.errors import ArgumentError

if TYPE_CHECKING:
    from gtctlc.controllers.base import Controller
    from gtctlc.robot import Robot
    from gtctlc.sim.reference import Reference
    from gtctlc.sim.settings import SimulationSettings
    from gtctlc.sim.trace import Trace

__all__ = ["CLAIMED_OVERSHOOT", "alpha_evidence", "applied_intensity", "large_signal_evidence",
           "robustness_evidence", "search_horizon", "step_evidence"]

#: The overshoot [%] the paper claims for each role (figs. 8-10).
CLAIMED_OVERSHOOT = {BASELINE: 6.44, GAIN_TUNED: 1.32}


def _per_joint(value, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()


def _offset(ctrl: Controller, q_d: np.ndarray, gravity) -> np.ndarray:
    try:
        return static_offset(ctrl, q_d, gravity)
    except ArgumentError:  # no converged rest point: nothing to cite
        return np.full(q_d.size, np.nan)


def step_evidence(ctrl: Controller, family: str, trace: Trace, robot: Robot) -> dict:
    """The evidence of one controller's step run on the nominal ``robot``: its rest offset
    and the damping ratio there, its K_p, and for an SMC (by ``family``) whether S kept
    its sign (module docstring)."""
    q_d = trace.q_d[-1]
    n = q_d.size
    offset = _offset(ctrl, q_d, robot.gravity)
    at = np.where(np.isfinite(offset), offset, 0.0)
    out: dict = {"rest_offset_rad": offset.tolist(),
                 "zeta": rest_damping_ratio(ctrl, q_d, at, robot).tolist()}
    gains = ctrl.gains()
    if "kp" in gains:
        out["kp"] = _per_joint(gains["kp"], n).tolist()
    if family == "SMC":
        lam = _per_joint(gains["lam"], n)
        s = trace.v_d - trace.v + lam * (trace.q_d - trace.q)
        out["surface_min"] = np.min(s * np.sign(s[0]), axis=0).tolist()
        out["surface_start"] = np.abs(s[0]).tolist()
        out["sign_switching"] = bool(np.all(_per_joint(gains["phi"], n) == 0))
    return out


def alpha_evidence(ctrl: Controller, trace: Trace, reference: Reference) -> dict:
    """A law with a supervisor: its α over the step run (``alpha_min``) and at its end
    (``alpha_rest``); nothing for another law."""
    from gtctlc.sim.reference import RefSample

    if not hasattr(ctrl, "gain_factor"):
        return {}
    ref = RefSample(*reference.evaluate(trace.t))
    alpha = ctrl.gain_factor(0.0, trace.q, trace.v, ref)
    return {"alpha_min": np.min(alpha, axis=0).tolist(), "alpha_rest": alpha[-1].tolist()}


def large_signal_evidence(ctrl: Controller, trace: Trace, reference: Reference, robot: Robot,
                          settings: SimulationSettings, home: np.ndarray) -> dict:
    """α over the step run and at its end (a law with a supervisor, :func:`alpha_evidence`),
    and for a step the decoupled model's overshoot (module docstring; the study runs the
    models of several laws as one batch, :func:`gtctlc.study.evidence.suite_evidence`)."""
    from gtctlc.analysis.decoupled_step import decoupled_overshoot
    from gtctlc.sim.reference import Step

    out = alpha_evidence(ctrl, trace, reference)
    if isinstance(reference, Step):  # an overshoot is a step's
        out["decoupled_overshoot_pct"] = decoupled_overshoot(
            ctrl, robot, reference, settings, home).tolist()
    return out


def search_horizon(trace: Trace) -> float | None:
    """How long the K_v search's runs last [s]: three times the step run's largest
    settling time, at least 2 s (None: it never settled, the run's own horizon)."""
    from gtctlc.analysis.metrics import trace_metrics

    finite = [s for s in (r["settling_time_s"] for r in trace_metrics(trace))
              if math.isfinite(s)]
    return max(2.0, 3.0 * max(finite)) if finite else None


def applied_intensity(noise: np.ndarray | None, sample_time: float,
                      control_dt: float) -> np.ndarray | None:
    """The applied noise's intensity per joint [N²·m²·s]: the mean square of its held
    samples times the sample time (what this realisation carried)."""
    if noise is None:
        return None
    hold = max(1, int(round(sample_time / control_dt)))
    return np.mean(noise[::hold] ** 2, axis=0) * sample_time


def robustness_evidence(ctrl: Controller, q_d: np.ndarray, robot: Robot,
                        intensity: np.ndarray | None = None,
                        perturbed: Robot | None = None,
                        offset: np.ndarray | None = None) -> dict:
    """The disturbance's predicted effect (given the applied noise's ``intensity``) and
    the rest offset on the ``perturbed`` plant (given the model-error plant) at the step's
    final reference ``q_d`` (module docstring); ``offset``: the law's rest offset on
    ``robot`` [rad] when already known (``step_evidence``'s ``rest_offset_rad``)."""
    from gtctlc.analysis.noise_response import stationary_rms

    out: dict = {}
    if intensity is not None:
        offset = _offset(ctrl, q_d, robot.gravity) if offset is None else offset
        m, p, d = rest_linearisation(ctrl, q_d, np.where(np.isfinite(offset), offset, 0.0),
                                     robot)
        out["dist_rms_predicted_rad"] = stationary_rms(m, p, d, intensity).tolist()
    if perturbed is not None:
        out["rest_offset_on_plant_rad"] = _offset(ctrl, q_d, perturbed.gravity).tolist()
    return out
