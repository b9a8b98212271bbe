"""``gtctlc bench``: a robustness score for any arm and any controllers of a config.

* :mod:`~gtctlc.bench.criteria`: the criteria, one row each (name, unit, levels, level →
  variation), and those waiting for the realistic loop.
* :mod:`~gtctlc.bench.tasks`: the task set (step, quintic, sum of sines).
* :mod:`~gtctlc.bench.spec`: the success spec, judged per run.
* :mod:`~gtctlc.bench.runs`: one block of runs, one batch of the engine.
* :mod:`~gtctlc.bench.run`: :func:`run_bench`, the blocks on an executor.
* :mod:`~gtctlc.bench.result`: :class:`BenchResult`, the scores and the folder;
  :mod:`~gtctlc.bench.report` its report.html.
"""

from __future__ import annotations

from gtctlc._lazy import lazy_exports

__all__ = ["BenchResult", "run_bench", "scores"]

__getattr__, __dir__ = lazy_exports(__name__, {
    "BenchResult": "gtctlc.bench.result",
    "scores": "gtctlc.bench.result",
    "run_bench": "gtctlc.bench.run",
})
