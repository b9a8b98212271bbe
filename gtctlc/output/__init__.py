"""Outputs: files and pictures made from finished results; nothing here simulates.

Everything reads a result's data (a :class:`~gtctlc.study.suite_result.SuiteResult`: its
traces, and its records, comparison and config as it ran, computed once by the study):

* :mod:`~gtctlc.output.writer`: a suite's whole run folder (:func:`write_run`);
  :mod:`~gtctlc.output.tables` (metrics.json/.csv/.md, comparison.md),
  :mod:`~gtctlc.output.figures`, :mod:`~gtctlc.output.animations`,
  :mod:`~gtctlc.output.videos` and :mod:`~gtctlc.output.report` (report.html) its parts.
* :mod:`~gtctlc.output.summary`: a scenario at a glance (console, report, Jupyter);
  :mod:`~gtctlc.output.html`, :mod:`~gtctlc.output.cells`: pages, tables, safe cells.
* :mod:`~gtctlc.output.runfolder`: run folders staged, guarded (what ``--force`` may
  replace) and renamed into place; :mod:`~gtctlc.output.staging` (abandoned staging
  folders), :mod:`~gtctlc.output.rename` (no-replace rename),
  :mod:`~gtctlc.output.mounts` and :mod:`~gtctlc.output.addition` serve it.
* :mod:`~gtctlc.output.study_reports`: the sweep's and the tuner's report.html.

Running a suite and writing its folder (``gtctlc run``) is the study's:
:func:`gtctlc.study.run.run_and_write`.
"""

from gtctlc._lazy import lazy_exports

_WHERE = {
    "staged_run_folder": "gtctlc.output.runfolder",
    "write_run": "gtctlc.output.writer",
}
__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
