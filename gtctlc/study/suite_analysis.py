"""What a suite's runs mean, computed once when the suite has run: :func:`analyse`.

:func:`gtctlc.study.suite.run_suite` calls it once its traces are in: it builds each
scenario's plant and each controller's design once, and fills the
:class:`~gtctlc.study.suite_result.SuiteResult` with data the output only reads: the
metric records (:mod:`gtctlc.study.records`: metrics, pairs, health, seed statistics),
the sign-switching SMCs, for the paper's experiment the evidence
(:mod:`gtctlc.study.evidence`) and the comparison with the paper
(:mod:`gtctlc.analysis.comparison`), and the config as it ran. Given the suite's open
executor, the evidence's simulations run on its workers meanwhile.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from gtctlc.analysis.comparison import compare_with_paper
from gtctlc.analysis.seed_stats import configured_records
from gtctlc.study.designs import controller_designs
from gtctlc.study.evidence import simulated_evidence, suite_evidence
from gtctlc.study.experiment import resolved_config
from gtctlc.study.paper_laws import paper_families
from gtctlc.study.records import suite_records

if TYPE_CHECKING:
    from gtctlc.study.experiment import Experiment
    from gtctlc.study.suite_result import SuiteResult

__all__ = ["analyse", "sign_switching"]


def sign_switching(exp: Experiment) -> list[str]:
    """The SMCs with φ = 0 on every joint (K·sgn S): the paper comparison's reference for
    chattering, outside the paper's six."""
    out = []
    for c in exp.config.controllers:
        if c.type == "SMC":
            phi = np.asarray(exp.controller(c.name).gains()["phi"], float)
            if np.all(phi == 0):
                out.append(c.name)
    return out


def analyse(result: SuiteResult, executor=None) -> None:
    """Fill ``result``'s plants, designs, records, sign-switching SMCs, evidence,
    comparison and config as it ran (module docstring), once.

    Args:
        result: The suite's result, its traces in.
        executor: An open executor with 2 or more workers: the evidence's simulations (the
            K_v search, the decoupled models) run there while this process computes the
            rest (:func:`gtctlc.study.evidence.simulated_evidence`); the same numbers.
    """
    from gtctlc.sim.reference import Step

    exp = result.experiment
    cfg = exp.config
    ran = result.scenarios()
    steps = [t for t in (*result.twins, *result.traces) if t.scenario == "step"]
    simulated = simulated_evidence(exp, steps, executor) if cfg.paper_experiment else None
    result.plants = {s: exp.plant(s) for s in ran}
    result.designs = controller_designs(exp)
    result.records = suite_records(result)
    result.sign_switching = sign_switching(exp)
    if cfg.paper_experiment:
        result.paper_evidence = suite_evidence(exp, steps, ran, result.disturbance,
                                               result.plants, simulated)
        ref = exp.reference
        result.comparison_rows = compare_with_paper(
            configured_records(result.records), families=paper_families(exp),
            reference_kind=cfg.reference.kind, evidence=result.paper_evidence,
            references=result.sign_switching,
            step_size=ref.amplitude if isinstance(ref, Step) else 1.0)
    result.config_as_run = resolved_config(exp, ran, result.controllers(),
                                           result.signal_power)
