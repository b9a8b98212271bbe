"""Run health: is this run's number worth reading? ``ok``, ``flagged`` or ``diverged``.

A run that diverged stopped early (its metrics cover the part it ran). A run that
finished is ``flagged`` with the name of every check it fails, ``ok`` otherwise. The
thresholds are the config's ``[health]`` table (:class:`gtctlc.config.HealthConfig`,
defaults in brackets); T is the run length, τ_max the effort limit, and windows are
consecutive spans of ``window`` [2 s] from t = 0 (a last span shorter than half a
window joins the one before; a run shorter than a window counts against a whole one), so
that a share neither shrinks as the horizon grows nor swells as it shrinks:

* ``saturated``: on some joint, |τ_cmd| > τ_max on more than ``saturated_pct`` [5 %] of
  the samples of some window.
* ``chattering``: on some joint, in the post-transient window of the metrics (from the
  settling time on, else the second half), the share of samples k where the torque
  increment Δτ_k = τ_{k+1} − τ_k reverses sign (Δτ_k·Δτ_{k−1} < 0), is larger than
  ``chattering_step_pct`` [1 %] of τ_max and is not the response to a step of the held
  disturbance at k exceeds ``chattering_share`` [0.10]. A period-2 oscillation scores 1.
* ``unsettled``: an undisturbed run towards a constant final reference in which some
  joint with a step has no settling time, settles only in the last 5 % of the run
  (where the settled value is taken), or still moves over that last 5 % by more than
  the 2 % settling band (a creep that "settles" onto its own end value is not settled).
* ``over_velocity`` (unless ``over_velocity = false``): on some joint with a URDF
  velocity limit, peak |q̇| > ``over_velocity_factor`` [5] × the limit, or |q̇| over the
  limit on more than ``over_velocity_pct`` [50 %] of some window. Loose on purpose: the
  paper's unit step needs 2–5 rad/s where the PUMA's motors allow 1.5–2.4 rad/s, so every
  controller that keeps the paper's rise times exceeds the limit briefly; the share of
  samples over it is reported as the metric ``velocity_limit_pct``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gtctlc.config import HealthConfig
from gtctlc.output.metrics import post_transient_start
from gtctlc.output.stepinfo import SETTLING_BAND, tail_start
from gtctlc.sim.trace import Trace

__all__ = ["FLAGS", "STATUSES", "health_line", "records_with_health", "run_health",
           "run_statuses", "worst_window_pct"]

#: The flags, in the order they are reported.
FLAGS = ("saturated", "chattering", "unsettled", "over_velocity")
#: A run's status: ok, flagged (with flags) or diverged.
STATUSES = ("ok", "flagged", "diverged")


def worst_window_pct(mask: np.ndarray, dt: float, window: float) -> np.ndarray:
    """Per column of a (samples, n) bool array: the largest share [%] of True over
    consecutive windows of ``window`` seconds from the first sample.

    A last window shorter than half a window joins the one before; a run shorter than
    one window is a window with its missing samples counted False, so that the share of
    a transient does not depend on the horizon (30 samples in the first 2 s are 1.5 %
    whether the run lasts 0.3 s or 10 s).
    """
    n_samples = mask.shape[0]
    if n_samples == 0:
        return np.zeros(mask.shape[1:])
    w = max(1, int(round(window / dt)))
    edges = [*range(0, n_samples, w), n_samples]
    if len(edges) > 2 and edges[-1] - edges[-2] < w / 2:
        edges.pop(-2)
    return np.max([100.0 * np.sum(mask[a:b], axis=0) / max(b - a, w)
                   for a, b in zip(edges[:-1], edges[1:], strict=True)], axis=0)


def _reversal_share(trace: Trace, j: int, settling: float, step_pct: float) -> float:
    """Share of post-transient samples with a large Δτ reversal not caused by the noise."""
    k0 = post_transient_start(trace.t, settling)
    d = np.diff(trace.tau[k0:, j])  # d[i] = Δτ at sample k0 + i
    if d.size < 2:
        return 0.0
    limit = float(trace.settings["effort_limits"][j])
    reversal = d[1:] * d[:-1] < 0  # at sample m = k0 + i + 1
    large = np.abs(d[1:]) > step_pct / 100.0 * limit
    dist = trace.tau_dist[k0:, j]
    noise_step = dist[1:-1] != dist[:-2]  # the held disturbance stepped at m
    return float(np.mean(reversal & large & ~noise_step))


def _unsettled(trace: Trace, settling: Sequence[float]) -> bool:
    """An undisturbed run to a constant final reference in which a joint with a step has
    no settling time, settles only in the last 5 %, or still drifts over the last 5 % by
    more than the settling band (creeping towards an end it has not reached)."""
    k = tail_start(trace.t.size)
    if np.any(trace.tau_dist != 0) or np.any(trace.q_d[k:] != trace.q_d[-1]):
        return False
    late = 0.95 * float(trace.t[-1] - trace.t[0])
    for j, s in enumerate(settling):
        y = trace.q[:, j]
        if trace.q_d[-1, j] == y[0]:
            continue  # no step
        step = abs(float(np.mean(y[k:])) - y[0])
        drift = float(np.ptp(y[k:]))
        if not math.isfinite(s) or s > late or drift > SETTLING_BAND * step:
            return True
    return False


def _over_velocity(trace: Trace, cfg: HealthConfig) -> bool:
    limits = np.asarray(trace.settings.get("velocity_limits") or [math.inf] * trace.n, float)
    has = np.isfinite(limits) & (limits > 0)
    if not cfg.over_velocity or not np.any(has):
        return False
    speed = np.abs(trace.v[:, has])
    peak = np.max(speed, axis=0) / limits[has]
    share = worst_window_pct(speed > limits[has], trace.dt, cfg.window)
    return bool(np.any(peak > cfg.over_velocity_factor) or np.any(share > cfg.over_velocity_pct))


def run_health(trace: Trace, settling: Sequence[float], cfg: HealthConfig | None = None
               ) -> tuple[str, list[str]]:
    """The status and flags of one run.

    Args:
        trace: The run.
        settling: Each joint's settling time [s] (the metrics'), NaN where it has none.
        cfg: The thresholds (default: :class:`~gtctlc.config.HealthConfig`'s).

    Returns:
        (status, flags): ``("diverged", [])`` for a run that stopped early, else
        ``("flagged", [...])`` or ``("ok", [])``.
    """
    cfg = cfg or HealthConfig()
    if not trace.success:
        return "diverged", []
    if trace.t.size < 2:
        return "ok", []
    flags = []
    sat = worst_window_pct(trace.saturated, trace.dt, cfg.window)
    if np.any(sat > cfg.saturated_pct):
        flags.append("saturated")
    if any(_reversal_share(trace, j, s, cfg.chattering_step_pct) > cfg.chattering_share
           for j, s in enumerate(settling)):
        flags.append("chattering")
    if _unsettled(trace, settling):
        flags.append("unsettled")
    if _over_velocity(trace, cfg):
        flags.append("over_velocity")
    return ("flagged" if flags else "ok"), flags


def records_with_health(traces: Sequence[Trace], cfg: HealthConfig | None = None
                        ) -> list[dict]:
    """The metric records of every run (:func:`gtctlc.output.metrics.trace_metrics`), each
    joint's record carrying its run's ``status`` and ``flags``."""
    from gtctlc.output.metrics import trace_metrics

    out = []
    for trace in traces:
        records = trace_metrics(trace)
        status, flags = run_health(trace, [r["settling_time_s"] for r in records], cfg)
        out += [{**r, "status": status, "flags": list(flags)} for r in records]
    return out


def run_statuses(records: Sequence[dict]) -> dict[tuple[str, str], tuple[str, list[str]]]:
    """(status, flags) of each run, by (scenario, controller), from its records."""
    return {(r["scenario"], r["controller"]): (r["status"], r["flags"]) for r in records}


def health_line(records: Sequence[dict]) -> str:
    """One line: how many runs are ok, flagged (which, and why) and diverged."""
    runs = run_statuses(records)
    count = {s: sum(v[0] == s for v in runs.values()) for s in STATUSES}
    flagged = [f"{sc}/{c}: {', '.join(fl)}" for (sc, c), (st, fl) in runs.items()
               if st == "flagged"]
    return (f"Run health: {count['ok']} ok, {count['flagged']} flagged"
            + (f" ({'; '.join(flagged)})" if flagged else "")
            + f", {count['diverged']} diverged.")
