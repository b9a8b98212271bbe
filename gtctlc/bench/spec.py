"""The success spec of a bench run: what a run must meet, checked joint by joint.

With e = q_d − q and a_j the task's travel on joint j (:mod:`gtctlc.bench.tasks`), a run
succeeds when it did not diverge and, on every joint:

* ``rms_pct``: √(mean e_j²) over the post-transient window t ≥ t_tr, as a share of
  |a_j| [%], is at most ``[bench] rms_pct``;
* ``ess_pct``: |e_ss,j| (:mod:`gtctlc.analysis.metrics`' mean error over the last 5 % of
  the run) over |a_j| [%] is at most ``ess_pct`` (step and quintic tasks);
* ``overshoot_pct``: ``stepinfo``'s overshoot [%] is at most ``overshoot_pct`` (step
  and quintic tasks; a joint with no net motion has none defined, and fails);
* ``saturation_pct``: the share of samples whose commanded torque exceeded the effort
  limit [%] is at most ``saturation_pct``;
* ``flags``: the run raises none of the health flags of ``[bench] fail_flags`` (default
  ``chattering``: a law that meets the error bounds by switching its torque at the
  sampling rate has not met its design) as :func:`gtctlc.analysis.health.run_health`
  computes them with the config's ``[health]`` thresholds. Every flag raised is
  recorded.

Each check's value is the worst joint's; the reason a run failed names every check it
failed, with the worst joint and the bound.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from gtctlc.config.bench import BenchConfig
    from gtctlc.config.health import HealthConfig
    from gtctlc.sim.trace import Trace
    from gtctlc.study.experiment import RunFailure

__all__ = ["CHECKS", "STEP_TASKS", "judge_run", "post_transient_rms"]

#: The spec's checks: (record key, [bench] key, label).
CHECKS = (("rms_pct", "rms_pct", "post-transient RMS error"),
          ("ess_pct", "ess_pct", "|e_ss|"),
          ("overshoot_pct", "overshoot_pct", "overshoot"),
          ("saturation_pct", "saturation_pct", "saturation"))
#: Tasks with a final value (where e_ss and overshoot are defined).
STEP_TASKS = ("step", "quintic")


def post_transient_rms(t: np.ndarray, e: np.ndarray, t_tr: float) -> np.ndarray:
    """√(mean e²) per joint over the samples with t ≥ t_tr, (n,) [rad or m]."""
    window = t >= t_tr - 1e-9 * max(1.0, abs(t_tr))
    return np.sqrt(np.mean(e[window] ** 2, axis=0))


def _per_joint(trace: Trace, records: list[dict], task: str, travel: np.ndarray,
               t_tr: float) -> dict:
    """Each check's value per joint (NaN where it does not apply)."""
    scale = np.abs(travel)
    step = task in STEP_TASKS
    nan = np.full(trace.n, math.nan)
    return {
        "rms_pct": post_transient_rms(trace.t, trace.q_d - trace.q, t_tr) / scale * 100.0,
        "ess_pct": (np.abs([r["steady_state_error_rad"] for r in records]) / scale * 100.0
                    if step else nan),
        "overshoot_pct": (np.array([r["overshoot_pct"] for r in records], dtype=float)
                          if step else nan),
        "saturation_pct": np.array([r["saturation_pct"] for r in records], dtype=float),
    }


def judge_run(trace: Trace, failure: RunFailure | None, task: str, travel: np.ndarray,
              t_tr: float, bench: BenchConfig, health: HealthConfig | None = None) -> dict:
    """The verdict of one run.

    Args:
        trace: The run's trace.
        failure: Its divergence, or None.
        task: The task's name (:data:`gtctlc.config.bench.BENCH_TASKS`).
        travel: The task's travel a per joint (n,) [rad or m].
        t_tr: Start of the post-transient window [s].
        bench: The spec's bounds and the flags that fail a run.
        health: The health flags' thresholds (default: ``[health]``'s defaults).

    Returns:
        ``success`` (bool), ``reason`` ("" for a success), each check's worst-joint
        value (:data:`CHECKS`; NaN where it does not apply or the run diverged) and
        ``flags``, the health flags raised (space-separated).
    """
    from gtctlc.analysis.health import run_health
    from gtctlc.analysis.metrics import trace_metrics

    if failure is not None:
        return {"success": False, "reason": f"diverged at t = {failure.time:.4g} s on joint "
                f"{failure.joint!r}", **{key: math.nan for key, _, _ in CHECKS},
                "flags": "diverged"}
    records = trace_metrics(trace)
    values = _per_joint(trace, records, task, travel, t_tr)
    _, flags = run_health(trace, [r["settling_time_s"] for r in records], health)
    reasons: list[str] = []
    out: dict[str, object] = {"flags": " ".join(flags)}
    for key, bound_key, label in CHECKS:
        v = values[key]
        bound = float(getattr(bench, bound_key))
        applies = task in STEP_TASKS or key in ("rms_pct", "saturation_pct")
        if not applies:
            out[key] = math.nan
            continue
        if np.any(np.isnan(v)):  # overshoot of a joint that did not move
            j = int(np.flatnonzero(np.isnan(v))[0])
            out[key] = math.nan
            reasons.append(f"{label} undefined on joint {trace.joint_names[j]!r} "
                           "(no net motion)")
            continue
        j = int(np.argmax(v))
        out[key] = float(v[j])
        if v[j] > bound:
            reasons.append(f"{label} {v[j]:.4g} % > {bound:g} % (joint "
                           f"{trace.joint_names[j]!r})")
    failing = [f for f in flags if f in bench.fail_flags]
    if failing:
        reasons.append(f"health flag{'s' if len(failing) > 1 else ''} {', '.join(failing)}")
    return {"success": not reasons, "reason": "; ".join(reasons), **out}
