"""Metrics of a run against its undisturbed twin: disturbance rejection and model error.

A disturbed run's step metrics describe the noise as much as the controller: its
whole-run RMS error is the step's (the transient dominates it) and its "settling time"
is when the noise last left a 2 % band. What the disturbance did is the difference to the
same controller's undisturbed run on the same plant and horizon (its *twin*, the step
run of that controller), and what the model error did is the difference to the run on the
nominal plant. Per joint, with q the disturbed (or perturbed) run and q⁰ its twin:

* ``dist_rms_rad`` [rad] = √(mean (q − q⁰)²) and ``dist_peak_rad`` [rad] = max |q − q⁰|,
  over the samples both runs have (a run that diverged counts up to where it stopped);
* ``post_transient_rms_rad`` [rad]: the RMS of the disturbed run's error e = q_d − q after
  the twin's settling time (the second half of the run where the twin never settles):
  what is left once the step is over. The step runs get it too, after their own settling
  time, so that the two scenarios compare;
* on a ``model_error`` run (any scenario compared with the step that applies no noise),
  ``delta_overshoot_pct`` [points], ``delta_steady_state_error_rad``
  [rad] and ``delta_rms_error_rad`` [rad]: its overshoot, e_ss and RMS error minus those of
  the run on the nominal plant (positive: worse overshoot and RMS; e_ss keeps its sign).

:func:`with_pairs` adds them to the metric records of a suite. Where a controller's step
run is not among the suite's runs (``--scenarios disturbance``), the suite runs it as a
twin for this purpose alone (:attr:`gtctlc.study.suite.SuiteResult.twins`), so the keys
are never missing for lack of it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from gtctlc.analysis.metrics import post_transient_start, trace_metrics
from gtctlc.config.scenario_registry import scenario_names, scenario_row
from gtctlc.sim.trace import Trace

__all__ = ["DISTURBANCE", "MODEL_ERROR", "STEP", "disturbance_effect",
           "model_error_deltas", "post_transient_rms", "with_pairs"]

#: The scenarios whose runs are paired with their undisturbed twin (the step run).
STEP, DISTURBANCE, MODEL_ERROR = "step", "disturbance", "model_error"
_HEALTH = ("status", "flags")


def post_transient_rms(trace: Trace, settling: Sequence[float]) -> list[float]:
    """Per joint, the RMS of e = q_d − q [rad] from the settling time [s] given for that
    joint on (the second half of the run where it is NaN)."""
    e = trace.e
    out = []
    for j, s in enumerate(settling):
        k0 = post_transient_start(trace.t, s)
        out.append(float(np.sqrt(np.mean(e[k0:, j] ** 2))) if k0 < e.shape[0] else math.nan)
    return out


def disturbance_effect(disturbed: Trace, twin: Trace, twin_settling: Sequence[float]
                       ) -> list[dict[str, float]]:
    """Per joint: ``dist_rms_rad``, ``dist_peak_rad`` and ``post_transient_rms_rad`` of a
    disturbed run against its undisturbed twin (module docstring).

    Args:
        disturbed: The disturbed run.
        twin: The same controller's undisturbed run on the same plant and horizon.
        twin_settling: The twin's settling time per joint [s] (its metrics').
    """
    m = min(disturbed.t.size, twin.t.size)
    if m and not np.array_equal(disturbed.t[:m], twin.t[:m]):
        raise ValueError(f"{disturbed.label} and {twin.label} are not sampled alike")
    diff = disturbed.q[:m] - twin.q[:m]
    rms = np.sqrt(np.mean(diff**2, axis=0)) if m else np.full(disturbed.n, math.nan)
    peak = np.max(np.abs(diff), axis=0) if m else np.full(disturbed.n, math.nan)
    after = post_transient_rms(disturbed, twin_settling)
    return [{"dist_rms_rad": float(rms[j]), "dist_peak_rad": float(peak[j]),
             "post_transient_rms_rad": after[j]} for j in range(disturbed.n)]


def model_error_deltas(perturbed: dict, nominal: dict) -> dict[str, float]:
    """One joint's degradation: the model-error run's overshoot [%], e_ss and RMS error
    [rad] minus those of the nominal run (NaN where either is)."""
    return {f"delta_{k}": float(perturbed[k]) - float(nominal[k])
            for k in ("overshoot_pct", "steady_state_error_rad", "rms_error_rad")}


def _keyed(records: Sequence[dict]) -> dict[tuple[str, str, str], dict]:
    return {(r["scenario"], r["controller"], r["joint"]): r for r in records}


def _paired(tr: Trace, twin: Trace | None, own: list[dict] | None,
            nominal: list[dict] | None, by_key: dict) -> list[dict] | None:
    """One run's paired metrics by its registry row (module docstring): against itself
    without a twin, else the disturbance's effect (a noisy scenario) or the deltas."""
    row = scenario_row(tr.scenario)
    if row.twin is None:
        assert own is not None
        return [{"post_transient_rms_rad": v}
                for v in post_transient_rms(tr, [r["settling_time_s"] for r in own])]
    if twin is None or nominal is None:
        return None
    if row.disturbance == "noise":
        return disturbance_effect(tr, twin, [r["settling_time_s"] for r in nominal])
    return [model_error_deltas(by_key[(tr.scenario, tr.controller, j)], nom)
            for j, nom in zip(tr.joint_names, nominal, strict=True)]


def with_pairs(records: Sequence[dict], traces: Sequence[Trace],
               twins: Sequence[Trace] = ()) -> list[dict]:
    """The records with the paired metrics of the module docstring added (before
    ``status`` and ``flags``): the runs without a twin (the step) get
    ``post_transient_rms_rad``, the noisy ones the disturbance's effect, the others
    (the model error) the deltas; each run's twin and kind are its scenario's
    registry row's (:mod:`gtctlc.config.scenario_registry`).

    Args:
        records: The suite's metric records (with health).
        traces: The suite's runs.
        twins: Undisturbed step runs made only to pair with (not the suite's).
    """
    steps = {tr.controller: tr for tr in [*twins, *traces] if tr.scenario == STEP}
    step_metrics = {c: trace_metrics(tr) for c, tr in steps.items()}
    by_key = _keyed(records)
    extra: dict[tuple[str, str, str], dict] = {}
    registered = set(scenario_names())
    for tr in traces:
        if tr.scenario not in registered:
            continue
        own = None
        if scenario_row(tr.scenario).twin is None:  # against its own settling time
            own = (step_metrics[tr.controller] if steps.get(tr.controller) is tr
                   else trace_metrics(tr))
        values = _paired(tr, steps.get(tr.controller), own, step_metrics.get(tr.controller),
                         by_key)
        if values is not None:
            extra.update(zip([(tr.scenario, tr.controller, j) for j in tr.joint_names],
                             values, strict=True))
    out = []
    for r in records:
        add = extra.get((r["scenario"], r["controller"], r["joint"]), {})
        head = {k: v for k, v in r.items() if k not in _HEALTH}
        out.append({**head, **add, **{k: r[k] for k in _HEALTH if k in r}})
    return out
