"""Studies: experiments built from configs, and the many runs made of them.

* :mod:`~gtctlc.study.experiment`: a config made concrete (:class:`Experiment`), one run.
* :mod:`~gtctlc.study.suite`, :mod:`~gtctlc.study.suite_runs`: the paper's scenarios for
  every controller (:func:`run_suite`), one batch of the engine per controller.
* :mod:`~gtctlc.study.batching`: how many runs go into one batch, and equal blocks.
* :mod:`~gtctlc.study.plants`, :mod:`~gtctlc.study.sweep`,
  :mod:`~gtctlc.study.sweep_result`: Monte Carlo robustness (:func:`run_sweep`).
* :mod:`~gtctlc.study.tune`, :mod:`~gtctlc.study.tune_cost`,
  :mod:`~gtctlc.study.tune_result`: gain tuning by differential evolution (:func:`tune`).
* :mod:`~gtctlc.study.executors`: serial, local-process and Dask backends for the runs;
  :mod:`~gtctlc.study.cache`: one Experiment per config and worker;
  :mod:`~gtctlc.study.preload`: what a worker imports before its first task;
  :mod:`~gtctlc.progress`: progress lines.
"""

from gtctlc._lazy import lazy_exports

_WHERE = {
    "Experiment": "gtctlc.study.experiment",
    "build_experiment": "gtctlc.study.experiment",
    "run_one": "gtctlc.study.experiment",
    "SuiteResult": "gtctlc.study.suite_result",
    "run_suite": "gtctlc.study.suite",
    "PlantSpec": "gtctlc.study.plants",
    "SweepSpec": "gtctlc.study.plants",
    "SweepResult": "gtctlc.study.sweep_result",
    "run_sweep": "gtctlc.study.sweep",
    "CostWeights": "gtctlc.study.tune_cost",
    "TuneResult": "gtctlc.study.tune_result",
    "TuneSpec": "gtctlc.study.tune",
    "tune": "gtctlc.study.tune",
}
__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
