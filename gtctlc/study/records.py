"""A suite's metric records, as :attr:`SuiteResult.records <gtctlc.study.suite.SuiteResult>`
gives them.

Per scenario × controller × joint: the run's metrics (:mod:`gtctlc.analysis.metrics`), the
metrics against its undisturbed twin (:mod:`gtctlc.analysis.pairs`: the disturbance's
effect, the model error's degradation) and its ``status`` (ok / flagged / diverged) and
``flags`` (:mod:`gtctlc.analysis.health`, the config's ``[health]`` thresholds, each run
judged against its controller's design: :mod:`gtctlc.study.designs`), and after them,
for a controller that declares some, its ``expected_flags``.

Every run is judged with the controller's undisturbed step on the nominal arm beside it:
the suite's own step run, or the twin the suite ran for the purpose when it did not run
the step (:attr:`SuiteResult.twins <gtctlc.study.suite.SuiteResult>`). It is the twin of
the disturbance's effect and of the model error's deltas, and the rest that a disturbed
run's ``offset`` check needs (:func:`gtctlc.analysis.health.records_with_health`).

With ``seeds = N`` > 1 (:mod:`gtctlc.study.seeds`) each record has its ``seed``, and the
seeded scenarios' mean and 95 % interval rows follow each joint's seeds
(:mod:`gtctlc.analysis.seed_stats`), every metric included: the paired ones too. The step
is deterministic and runs once, so each seed is paired with that one step: seed k's
disturbance run with the same controller's undisturbed step on the same (nominal) plant,
and seed k's model-error run, on plant k, with the nominal step (its ``delta_*`` are
plant k's degradation against the nominal arm, the same yardstick for every seed).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from gtctlc.analysis.health import records_with_health
from gtctlc.analysis.pairs import STEP, with_pairs
from gtctlc.sim.trace import Trace
from gtctlc.study.designs import run_designs

if TYPE_CHECKING:
    from gtctlc.study.suite_result import SuiteResult

__all__ = ["judged_records", "suite_records", "with_seed_records"]


def suite_records(result: SuiteResult) -> list[dict]:
    """The records of a suite result (module docstring)."""
    records = judged_records(result, result.traces)
    if not result.seeded:
        return records
    return with_seed_records(result, records)


def _steps(result: SuiteResult) -> list[Trace]:
    """Each controller's undisturbed step on the nominal arm: the suite's, or its twin."""
    return [t for t in (*result.twins, *result.traces) if t.scenario == STEP]


def judged_records(result: SuiteResult, traces: Sequence[Trace]) -> list[dict]:
    """The records of ``traces`` (the suite's, or one seed's), each run judged and paired
    with its controller's step (module docstring)."""
    exp = result.experiment
    steps = _steps(result)
    beside = [t for t in steps if not any(t is u for u in traces)]
    judged = [*beside, *traces]
    records = records_with_health(judged, exp.config.health,
                                  run_designs(exp, judged, result.designs))
    rows = sum(t.n for t in beside)  # records_with_health keeps the order: theirs first
    expected = {c.name: list(c.expected_flags) for c in exp.config.controllers
                if c.expected_flags}
    return [{**r, "expected_flags": expected[r["controller"]]} if r["controller"] in expected
            else r for r in with_pairs(records[rows:], traces, steps)]


def with_seed_records(result: SuiteResult, base: list[dict]) -> list[dict]:
    """Seed 0's records (``base``), every other seed's (judged and paired as seed 0's,
    with the one step), and the seeded scenarios' mean and 95 % interval rows
    (:func:`gtctlc.analysis.seed_stats.seeded_records`)."""
    from gtctlc.analysis.seed_stats import seeded_records

    by_seed = {}
    for k in dict.fromkeys(k for k, _ in result.seeded):
        by_seed[k] = judged_records(result, [t for kk, t in result.seeded if kk == k])
    return seeded_records(base, by_seed)
