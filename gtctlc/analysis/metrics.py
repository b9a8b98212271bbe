"""Performance metrics of a run, per joint, as records (written by :mod:`gtctlc.output.tables`).

Every metric reads a :class:`~gtctlc.sim.trace.Trace`; nothing re-simulates. With
e = q_d − q [rad], y₀ = q(0), r = q_d(T) the final reference, y_f the settled value (the
mean of q over the last 5 % of the samples), T the run length [s] and τ the applied
(saturated) torque:

* ``overshoot_pct`` [%]: peak past y_f in the step's direction over y_f − y₀, as
  ``stepinfo`` defines it (:mod:`gtctlc.analysis.stepinfo`): a steady offset is not
  overshoot.
* ``overshoot_vs_reference_pct`` [%]: peak past r over r − y₀ (what papers sometimes
  call overshoot; an offset beyond r counts).
* ``rise_time_s`` [s]: 10 % → 90 % of y_f − y₀ (first crossings, interpolated); NaN if
  it never reaches 90 %.
* ``settling_time_s`` [s]: the first time after which |q − y_f| stays within 2 % of
  |y_f − y₀|; NaN if it is outside the band at the end of the run.
* ``steady_state_error_rad`` [rad]: the mean of e over the last 5 % of the samples
  (= r − y_f for a constant final reference).
* ``rms_error_rad`` [rad]: √(mean e²) over the run.
* ``iae`` [rad·s]: ∫|e| dt; ``itae`` [rad·s²]: ∫ t|e| dt; ``ise`` [rad²·s]: ∫ e² dt
  (trapezoidal rule); ``max_abs_error_rad`` [rad]: max |e|. With the RMS error and the
  effort, the tracking metrics of a reference that is not a step.
* ``peak_torque_nm`` [N·m]: max |τ|.
* ``effort`` [N²·m²·s]: ∫ τ² dt.
* ``chattering`` [N·m]: RMS of the control-step torque increment Δτ_k = τ_{k+1} − τ_k
  over the post-transient window (:func:`post_transient_start`: from the settling time
  on, or the second half of the run if the joint never settles), so that a long quiet
  tail does not dilute a chattering transient nor a transient inflate a quiet steady
  state. A smooth torque gives ≈ 0; a sign-switching one about the switching amplitude.
* ``torque_tv_per_s`` [N·m/s]: total variation Σ|Δτ_k| per second, same window.
* ``transient_torque_tv_per_s`` [N·m/s] and ``transient_torque_d2_rms`` [N·m]: over the
  transient window (the samples before the post-transient window), Σ|Δτ_k| per second
  and the RMS of the second difference Δ²τ_k = τ_{k+2} − 2τ_{k+1} + τ_k; with
  ``torque_d2_rms`` [N·m], the RMS of Δ²τ over the post-transient window. A fast but
  smooth torque has a large total variation and a Δ²τ of order τ''·dt² (≈ 0); a torque
  switching between ±A at the sampling rate has |Δ²τ| = 4A, so Δ²τ tells chattering
  from a quick transient where Δτ cannot.
* ``saturation_pct`` [%]: share of samples where the commanded torque exceeded the limit.
* ``velocity_limit_pct`` [%]: share of samples with |q̇| over the URDF velocity limit
  (NaN where the URDF gives none).

Overshoot, rise and settling time are NaN for a joint with no step (r = y₀) or no net
motion (y_f = y₀), and on every joint of a run whose reference is not a step or a
point-to-point move (:data:`gtctlc.sim.reference.POINT_TO_POINT`: a sum of sines, a
Fourier series, a circle; the trace's ``settings["reference"]["kind"]``, also each
record's ``reference``), which never settles on a final value.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from gtctlc.analysis.stepinfo import (
    rise_time,
    settled_value,
    settling_time,
    step_overshoot,
    tail_start,
)
from gtctlc.sim.reference import POINT_TO_POINT
from gtctlc.sim.trace import Trace

__all__ = [
    "METRIC_KEYS",
    "METRIC_UNITS",
    "PAIRED_KEYS",
    "SUMMARY_METRICS",
    "joint_metrics",
    "metrics_table",
    "post_transient_start",
    "trace_metrics",
]

#: The metric keys of every record, in table order (later versions add, never rename).
METRIC_KEYS = (
    "overshoot_pct",
    "overshoot_vs_reference_pct",
    "rise_time_s",
    "settling_time_s",
    "steady_state_error_rad",
    "rms_error_rad",
    "iae",
    "itae",
    "peak_torque_nm",
    "effort",
    "chattering",
    "torque_tv_per_s",
    "saturation_pct",
    "velocity_limit_pct",
    "transient_torque_tv_per_s",
    "transient_torque_d2_rms",
    "torque_d2_rms",
    "ise",
    "max_abs_error_rad",
)
#: Metrics of a run against its undisturbed twin (:mod:`gtctlc.analysis.pairs`): only on
#: the records of the scenarios they are defined for, in table order after METRIC_KEYS.
PAIRED_KEYS = (
    "dist_rms_rad",
    "dist_peak_rad",
    "post_transient_rms_rad",
    "delta_overshoot_pct",
    "delta_steady_state_error_rad",
    "delta_rms_error_rad",
)
#: The metrics a sweep summarises: its box plot, report table and CLI lines.
SUMMARY_METRICS = ("rms_error_rad", "itae", "overshoot_pct", "chattering")
#: Keys that identify a record.
ID_KEYS = ("scenario", "controller", "joint")
#: Units of the metrics, for axis labels.
METRIC_UNITS = {"overshoot_pct": "%", "overshoot_vs_reference_pct": "%", "rise_time_s": "s",
                "settling_time_s": "s", "steady_state_error_rad": "rad",
                "rms_error_rad": "rad", "iae": "rad·s", "itae": "rad·s²",
                "peak_torque_nm": "N·m", "effort": "N²·m²·s", "chattering": "N·m",
                "torque_tv_per_s": "N·m/s", "saturation_pct": "%", "velocity_limit_pct": "%",
                "transient_torque_tv_per_s": "N·m/s", "transient_torque_d2_rms": "N·m",
                "torque_d2_rms": "N·m", "ise": "rad²·s", "max_abs_error_rad": "rad",
                "dist_rms_rad": "rad", "dist_peak_rad": "rad",
                "post_transient_rms_rad": "rad", "delta_overshoot_pct": "points",
                "delta_steady_state_error_rad": "rad", "delta_rms_error_rad": "rad"}


def _trapezoid(y: np.ndarray, t: np.ndarray) -> float:
    return float(np.trapezoid(y, t)) if t.size > 1 else 0.0


def post_transient_start(t: np.ndarray, settling_time_s: float) -> int:
    """Index of the first sample of the post-transient window: the first sample at or
    after the settling time [s], or the middle sample if the joint never settles."""
    if not math.isfinite(settling_time_s):
        return t.size // 2
    return int(np.searchsorted(t - t[0], settling_time_s, side="left"))


def _increments(t: np.ndarray, tau: np.ndarray, k0: int) -> tuple[float, float]:
    """(RMS Δτ [N·m], Σ|Δτ| per second [N·m/s]) over samples k0 … N; NaN if < 2 samples."""
    d = np.diff(tau[k0:])
    span = float(t[-1] - t[k0]) if d.size else 0.0
    if d.size == 0 or span <= 0:
        return math.nan, math.nan
    return float(np.sqrt(np.mean(d**2))), float(np.sum(np.abs(d)) / span)


def _second_difference_rms(tau: np.ndarray) -> float:
    """RMS of Δ²τ_k = τ_{k+2} − 2τ_{k+1} + τ_k [N·m] over the samples given; NaN if < 3."""
    d2 = np.diff(tau, 2)
    return float(np.sqrt(np.mean(d2**2))) if d2.size else math.nan


def _roughness(t: np.ndarray, tau: np.ndarray, k0: int) -> dict[str, float]:
    """Chattering over the transient (samples 0 … k0) and Δ²τ after it (k0 … N)."""
    span = float(t[k0] - t[0]) if k0 < t.size else math.nan
    tv = float(np.sum(np.abs(np.diff(tau[:k0 + 1]))) / span) if span > 0 else math.nan
    return {"transient_torque_tv_per_s": tv,
            "transient_torque_d2_rms": _second_difference_rms(tau[:k0 + 1]),
            "torque_d2_rms": _second_difference_rms(tau[k0:])}


#: The step-response metrics (NaN without a step).
_STEP_KEYS = ("overshoot_pct", "overshoot_vs_reference_pct", "rise_time_s", "settling_time_s")


def _step_metrics(t: np.ndarray, q: np.ndarray, r: float) -> dict[str, float]:
    """Overshoot (vs y_f and vs r), rise and settling time; NaN without a step."""
    y0 = float(q[0])
    if r == y0:
        return dict.fromkeys(_STEP_KEYS, math.nan)
    y_f = settled_value(q)
    return {"overshoot_pct": step_overshoot(q, y0, y_f),
            "overshoot_vs_reference_pct": step_overshoot(q, y0, r),
            "rise_time_s": rise_time(t, q, y0, y_f),
            "settling_time_s": settling_time(t, q, y0, y_f)}


def joint_metrics(t: np.ndarray, q: np.ndarray, q_d: np.ndarray, tau: np.ndarray,
                  saturated: np.ndarray | None = None, v: np.ndarray | None = None,
                  velocity_limit: float | None = None, step: bool = True
                  ) -> dict[str, float]:
    """Every metric of one joint.

    Args:
        t: Sample times (N+1,) [s].
        q: Position (N+1,) [rad].
        q_d: Desired position (N+1,) [rad].
        tau: Applied torque (N+1,) [N·m].
        saturated: Whether the torque was clipped, (N+1,) bool.
        v: Velocity (N+1,) [rad/s], for ``velocity_limit_pct``.
        velocity_limit: The joint's speed limit [rad/s] (None, 0 or inf: none).
        step: The reference is a step or point-to-point move; False: the step metrics
            are NaN.
    """
    if t.size == 0:  # a run that diverged at its first sample
        return dict.fromkeys(METRIC_KEYS, math.nan)
    e = q_d - q
    steps = (_step_metrics(t, q, float(q_d[-1])) if step
             else dict.fromkeys(_STEP_KEYS, math.nan))
    k0 = post_transient_start(t, steps["settling_time_s"])
    chattering, tv = _increments(t, tau, k0)
    return {
        **steps,
        "steady_state_error_rad": float(np.mean(e[tail_start(e.size):])),
        "rms_error_rad": float(np.sqrt(np.mean(e**2))),
        "iae": _trapezoid(np.abs(e), t),
        "itae": _trapezoid((t - t[0]) * np.abs(e), t),
        "peak_torque_nm": float(np.max(np.abs(tau))),
        "effort": _trapezoid(tau**2, t),
        "chattering": chattering,
        "torque_tv_per_s": tv,
        "saturation_pct": (float(np.mean(saturated) * 100.0)
                           if saturated is not None and saturated.size else 0.0),
        "velocity_limit_pct": _over_limit_pct(v, velocity_limit),
        **_roughness(t, tau, k0),
        "ise": _trapezoid(e**2, t),
        "max_abs_error_rad": float(np.max(np.abs(e))),
    }


def _over_limit_pct(v: np.ndarray | None, limit: float | None) -> float:
    """Share [%] of samples with |v| > limit; NaN without a velocity or a finite limit."""
    if v is None or limit is None or not 0 < limit < math.inf:
        return math.nan
    return float(np.mean(np.abs(v) > limit) * 100.0)


def trace_metrics(trace: Trace) -> list[dict]:
    """One record per joint: scenario, controller, joint, the reference's kind
    (``reference``; ``"step"`` for a trace that does not say), then :data:`METRIC_KEYS`."""
    records = []
    limits = trace.settings.get("velocity_limits") or [None] * trace.n
    kind = (trace.settings.get("reference") or {}).get("kind", "step")
    for i, joint in enumerate(trace.joint_names):
        m = joint_metrics(trace.t, trace.q[:, i], trace.q_d[:, i], trace.tau[:, i],
                          trace.saturated[:, i], trace.v[:, i], limits[i],
                          step=kind in POINT_TO_POINT)
        records.append({"scenario": trace.scenario, "controller": trace.controller,
                        "joint": joint, "reference": kind, **m})
    return records


def metrics_table(traces: Iterable[Trace]) -> list[dict]:
    """Records of every joint of every trace, in order."""
    return [rec for trace in traces for rec in trace_metrics(trace)]
