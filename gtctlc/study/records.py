"""A suite's metric records, as :attr:`SuiteResult.records <gtctlc.study.suite.SuiteResult>`
gives them.

Per scenario × controller × joint: the run's metrics (:mod:`gtctlc.output.metrics`), the
metrics against its undisturbed twin (:mod:`gtctlc.output.pairs`: the disturbance's
effect, the model error's degradation) and its ``status`` (ok / flagged / diverged) and
``flags`` (:mod:`gtctlc.output.health`, the config's ``[health]`` thresholds, each run
judged against its controller's design: :mod:`gtctlc.study.designs`). With
``seeds = N`` > 1 each record has its ``seed``, and the seeded scenarios' mean and 95 %
interval rows follow each joint's seeds (:mod:`gtctlc.study.seeds`,
:mod:`gtctlc.output.seed_stats`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from gtctlc.output.health import records_with_health
from gtctlc.output.pairs import with_pairs
from gtctlc.study.designs import run_designs

if TYPE_CHECKING:
    from gtctlc.study.suite import SuiteResult

__all__ = ["suite_records"]


def suite_records(result: SuiteResult) -> list[dict]:
    """The records of a suite result (module docstring)."""
    exp = result.experiment
    records = with_pairs(records_with_health(result.traces, exp.config.health,
                                             run_designs(exp, result.traces, result.designs)),
                         result.traces, result.twins)
    if not result.seeded:
        return records
    from gtctlc.study.seeds import with_seed_records

    return with_seed_records(result, records)
