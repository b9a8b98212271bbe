"""Performance metrics of a run, per joint, and tables of them.

Every metric reads a :class:`~gtctlc.sim.trace.Trace`; nothing re-simulates. With
e = q_d − q [rad], T the run length [s] and τ the applied (saturated) torque:

* ``overshoot_pct`` [%]: largest excursion past the final value, in the step's
  direction, over the step size |q_final − q(0)| (0 when it never passes it).
* ``rise_time_s`` [s]: time from the 10 % to the 90 % crossing of the step (first
  crossings, linearly interpolated between samples); NaN if it never reaches 90 %.
* ``settling_time_s`` [s]: time after which |q − q_final| stays within 2 % of the step
  size (interpolated); NaN if it is outside the band at the end of the run.
* ``steady_state_error_rad`` [rad]: signed e, mean over the last 5 % of the samples.
* ``rms_error_rad`` [rad]: √(mean e²) over the run.
* ``iae`` [rad·s]: ∫|e| dt; ``itae`` [rad·s²]: ∫ t|e| dt (trapezoidal rule).
* ``peak_torque_nm`` [N·m]: max |τ|.
* ``effort`` [N²·m²·s]: ∫ τ² dt.
* ``chattering`` [N·m]: RMS of the control-step torque increment Δτ_k = τ_{k+1} − τ_k.
  A smooth torque gives ≈ 0 at a fine control period; a sign-switching torque gives
  about the switching amplitude.
* ``torque_tv_per_s`` [N·m/s]: total variation Σ|Δτ_k| / T, the torque's travel per second.
* ``saturation_pct`` [%]: share of samples where the commanded torque hit the limit.

Step metrics use q_final = q_d at the end of the run and the step size from the initial
position; when the step size is zero (a joint that should stay put) they are NaN.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from gtctlc.sim.trace import Trace

__all__ = [
    "METRIC_KEYS",
    "METRIC_UNITS",
    "joint_metrics",
    "metrics_table",
    "records_to_csv",
    "records_to_markdown",
    "rise_time",
    "settling_time",
    "step_overshoot",
    "trace_metrics",
    "write_metrics",
]

#: The metric keys of every record, in table order (later versions add, never rename).
METRIC_KEYS = (
    "overshoot_pct",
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
)
#: Keys that identify a record.
ID_KEYS = ("scenario", "controller", "joint")
#: Units of the metrics, for axis labels.
METRIC_UNITS = {"overshoot_pct": "%", "rise_time_s": "s", "settling_time_s": "s",
                "steady_state_error_rad": "rad", "rms_error_rad": "rad", "iae": "rad·s",
                "itae": "rad·s²", "peak_torque_nm": "N·m", "effort": "N²·m²·s",
                "chattering": "N·m", "torque_tv_per_s": "N·m/s", "saturation_pct": "%"}


def _trapezoid(y: np.ndarray, t: np.ndarray) -> float:
    return float(np.trapezoid(y, t)) if t.size > 1 else 0.0


def _first_crossing(t: np.ndarray, x: np.ndarray, level: float) -> float:
    """First time the rising signal x reaches level, interpolated; NaN if never."""
    above = np.flatnonzero(x >= level)
    if above.size == 0:
        return math.nan
    k = int(above[0])
    if k == 0:
        return float(t[0])
    x0, x1 = x[k - 1], x[k]
    return float(t[k - 1] + (level - x0) / (x1 - x0) * (t[k] - t[k - 1]))


def step_overshoot(y: np.ndarray, y0: float, y_final: float) -> float:
    """Overshoot [%] of a step response y from y0 to y_final (0 when it never passes)."""
    step = y_final - y0
    if step == 0:
        return math.nan
    x = (y - y0) / step  # normalised: 0 → 1
    return float(max(0.0, np.max(x) - 1.0) * 100.0)


def rise_time(t: np.ndarray, y: np.ndarray, y0: float, y_final: float,
              low: float = 0.1, high: float = 0.9) -> float:
    """10–90 % rise time [s] of a step response (first crossings, interpolated)."""
    step = y_final - y0
    if step == 0:
        return math.nan
    x = (y - y0) / step
    return _first_crossing(t, x, high) - _first_crossing(t, x, low)


def settling_time(t: np.ndarray, y: np.ndarray, y0: float, y_final: float,
                  band: float = 0.02) -> float:
    """Time [s] after which |y − y_final| ≤ band·|step| holds to the end; NaN if never."""
    step = y_final - y0
    if step == 0:
        return math.nan
    dev = np.abs(y - y_final) / abs(step)
    outside = np.flatnonzero(dev > band)
    if outside.size == 0:
        return float(t[0])
    k = int(outside[-1])
    if k == t.size - 1:
        return math.nan
    d0, d1 = dev[k], dev[k + 1]
    return float(t[k] + (d0 - band) / (d0 - d1) * (t[k + 1] - t[k]))


def joint_metrics(t: np.ndarray, q: np.ndarray, q_d: np.ndarray, tau: np.ndarray,
                  saturated: np.ndarray | None = None) -> dict[str, float]:
    """Every metric of one joint.

    Args:
        t: Sample times (N+1,) [s].
        q: Position (N+1,) [rad].
        q_d: Desired position (N+1,) [rad].
        tau: Applied torque (N+1,) [N·m].
        saturated: Whether the torque was clipped, (N+1,) bool.
    """
    if t.size == 0:  # a run that diverged at its first sample
        return dict.fromkeys(METRIC_KEYS, math.nan)
    e = q_d - q
    y0, y_final = float(q[0]), float(q_d[-1])
    duration = float(t[-1] - t[0]) if t.size > 1 else math.nan
    tail = max(1, int(math.ceil(0.05 * t.size)))
    dtau = np.diff(tau)
    return {
        "overshoot_pct": step_overshoot(q, y0, y_final),
        "rise_time_s": rise_time(t, q, y0, y_final),
        "settling_time_s": settling_time(t, q, y0, y_final),
        "steady_state_error_rad": float(np.mean(e[-tail:])),
        "rms_error_rad": float(np.sqrt(np.mean(e**2))),
        "iae": _trapezoid(np.abs(e), t),
        "itae": _trapezoid((t - t[0]) * np.abs(e), t),
        "peak_torque_nm": float(np.max(np.abs(tau))),
        "effort": _trapezoid(tau**2, t),
        "chattering": float(np.sqrt(np.mean(dtau**2))) if dtau.size else math.nan,
        "torque_tv_per_s": float(np.sum(np.abs(dtau)) / duration) if dtau.size else math.nan,
        "saturation_pct": (float(np.mean(saturated) * 100.0)
                           if saturated is not None and saturated.size else 0.0),
    }


def trace_metrics(trace: Trace) -> list[dict]:
    """One record per joint: scenario, controller, joint, then :data:`METRIC_KEYS`."""
    records = []
    for i, joint in enumerate(trace.joint_names):
        m = joint_metrics(trace.t, trace.q[:, i], trace.q_d[:, i], trace.tau[:, i],
                          trace.saturated[:, i])
        records.append({"scenario": trace.scenario, "controller": trace.controller,
                        "joint": joint, **m})
    return records


def metrics_table(traces: Iterable[Trace]) -> list[dict]:
    """Records of every joint of every trace, in order."""
    return [rec for trace in traces for rec in trace_metrics(trace)]


def _keys(records: Sequence[dict]) -> list[str]:
    keys = list(ID_KEYS) + [k for k in METRIC_KEYS if any(k in r for r in records)]
    for r in records:
        keys += [k for k in r if k not in keys]
    return keys


def _fmt(value) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return f"{value:.4g}"
    return str(value)


def records_to_csv(records: Sequence[dict]) -> str:
    """The records as CSV text (full precision)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=_keys(records), lineterminator="\n")
    writer.writeheader()
    for r in records:
        writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()})
    return buf.getvalue()


def records_to_markdown(records: Sequence[dict], keys: Sequence[str] | None = None) -> str:
    """The records as a GitHub-flavoured Markdown table (4 significant digits)."""
    keys = list(keys or _keys(records))
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in records:
        lines.append("| " + " | ".join(_fmt(r.get(k, "")) for k in keys) + " |")
    return "\n".join(lines) + "\n"


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_metrics(records: Sequence[dict], folder: str | Path, stem: str = "metrics") -> list[Path]:
    """Write ``<stem>.json`` (NaN as null), ``<stem>.csv`` and ``<stem>.md`` into folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    json_path = folder / f"{stem}.json"
    json_path.write_text(json.dumps([{k: _json_safe(v) for k, v in r.items()}
                                     for r in records], indent=1) + "\n")
    csv_path = folder / f"{stem}.csv"
    csv_path.write_text(records_to_csv(records))
    md_path = folder / f"{stem}.md"
    md_path.write_text(records_to_markdown(records))
    return [json_path, csv_path, md_path]
