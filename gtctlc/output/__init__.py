"""Outputs: what is made from finished runs, never re-simulating.

* :mod:`~gtctlc.analysis.metrics`: per-joint metrics of a Trace, tables, CSV/JSON/Markdown.
* :mod:`~gtctlc.analysis.comparison`: the paper's claims beside ours, judged by family.
* :mod:`~gtctlc.analysis.paper_evidence`: the comparison's ``why``, from the run and its
  laws at rest (static offsets, damping ratios; no simulation).
* :mod:`~gtctlc.output.report`: report.html, the index of a run folder.
* :mod:`~gtctlc.output.runfolder`: run folders staged, guarded (what ``--force`` may
  replace) and renamed into place; :mod:`~gtctlc.output.staging` (abandoned staging
  folders) and :mod:`~gtctlc.output.rename` (no-replace rename) serve it.
* :mod:`~gtctlc.output.writer`: a suite's whole run folder (:func:`write_run`) and
  ``gtctlc run``'s :func:`run_and_write`.
"""

from gtctlc._lazy import lazy_exports

_WHERE = {
    "METRIC_KEYS": "gtctlc.analysis.metrics",
    "metrics_table": "gtctlc.analysis.metrics",
    "trace_metrics": "gtctlc.analysis.metrics",
    "PAPER_CLAIMS": "gtctlc.analysis.comparison",
    "compare_with_paper": "gtctlc.analysis.comparison",
    "staged_run_folder": "gtctlc.output.runfolder",
    "run_and_write": "gtctlc.output.writer",
    "write_run": "gtctlc.output.writer",
}
__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
