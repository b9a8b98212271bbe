"""Analysis: what finished runs mean, as pure functions of traces, configs and data.

* :mod:`~gtctlc.analysis.metrics` (per-joint metrics of a Trace) and
  :mod:`~gtctlc.analysis.stepinfo` (overshoot, rise and settling time as ``stepinfo``).
* :mod:`~gtctlc.analysis.pairs`: a run against its undisturbed twin.
* :mod:`~gtctlc.analysis.health`: ok, flagged or diverged, each run judged against its
  controller's design.
* :mod:`~gtctlc.analysis.seed_stats`: mean and 95 % interval over seeds.
* :mod:`~gtctlc.analysis.comparison` (with :mod:`~gtctlc.analysis.claim_rows`,
  :mod:`~gtctlc.analysis.claims_step`, :mod:`~gtctlc.analysis.claims_robust`): the
  paper's claims beside ours, judged, with the whys of
  :mod:`~gtctlc.analysis.paper_evidence`.
* Predictions the whys cite: :mod:`~gtctlc.analysis.static_offset` (the rest point and
  the loop linearised there), :mod:`~gtctlc.analysis.decoupled_step` (a law through
  the step, each joint alone), :mod:`~gtctlc.analysis.noise_response` (the loop at rest
  under white noise).

Nothing here simulates with the engine or writes files: the study
(:mod:`gtctlc.study`) runs and hands its traces here; the output (:mod:`gtctlc.output`)
writes and draws what comes back.
"""

from gtctlc._lazy import lazy_exports

_WHERE = {
    "METRIC_KEYS": "gtctlc.analysis.metrics",
    "metrics_table": "gtctlc.analysis.metrics",
    "trace_metrics": "gtctlc.analysis.metrics",
    "PAPER_CLAIMS": "gtctlc.analysis.comparison",
    "compare_with_paper": "gtctlc.analysis.comparison",
}
__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
