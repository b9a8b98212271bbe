"""The paper's claims beside ours: every claim of its section 6 (figs. 8-14) and of its
conclusion, one row per claim and controller (or pair, or set), each judged
``reproduced``, ``not reproduced`` or ``n/a`` with a ``why`` computed from the run.

Only a config that declares itself the paper's experiment (``paper_experiment = true``, as
paper.toml does) is compared (:meth:`gtctlc.study.suite.SuiteResult.comparison`).
Controllers are taken by family (:mod:`gtctlc.controllers.registry`: the gain-tuned
GTFSMC/GTCTLC, the CTC/SMC baselines, the four fuzzy laws), not by display name; a
sign-switching SMC (φ = 0 on every joint) is the reference for the chattering claim and
takes part in no other. Each claim is judged on the scenario it is about: the step claims
(:mod:`gtctlc.analysis.claims_step`) on the step runs, the disturbance and model-error
claims on those runs against their undisturbed twins, the chattering and the
conclusion's claims as :mod:`gtctlc.analysis.claims_robust` says. Every rule is two-sided;
a claim about a set (the rise time) is judged once, for the set; a diverged run
reproduces nothing.

The ``why`` column (from :func:`gtctlc.analysis.paper_evidence.paper_evidence`) says what
holds where: beside an overshoot, the damping ratio of the loop linearised at rest (a
small-signal figure, labelled so), and for the gain-tuned laws the large-signal picture
(α through the step, the law through the step with each joint alone) and the K_v that
gives the claimed overshoot on this arm (simulated); for SMC whether S kept its sign
(which stops e overshooting only with an exact, decoupled model); beside an e_ss, the
predicted static offset under gravity; beside the disturbance's effect, the small-signal
white-noise response of the linearised loop; beside a model error's Δ e_ss, the static
offset predicted on the perturbed plant.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from gtctlc.analysis.claim_rows import COLUMNS, Context, Run
from gtctlc.analysis.claims_robust import robust_rows
from gtctlc.analysis.claims_step import PAPER_CLAIMS, step_rows

__all__ = ["COLUMNS", "PAPER_CLAIMS", "compare_with_paper"]


def compare_with_paper(records: list[dict], scenario: str = "step",
                       reference_kind: str = "step",
                       families: Mapping[str, str] | None = None,
                       evidence: Mapping[str, dict] | None = None,
                       references: Sequence[str] = (),
                       step_size: float | Sequence[float] | np.ndarray = 1.0) -> list[dict]:
    """Set each of the paper's claims beside this run's numbers.

    Args:
        records: The metric records (with ``status`` and the paired metrics of
            :mod:`gtctlc.analysis.pairs`), scenario × controller × joint.
        scenario: The step scenario's name (the step claims read its records; each
            other claim the scenario it is about).
        reference_kind: The reference's kind: anything but a step makes every verdict n/a.
        families: Controller name → family (its config ``type``; default: the names are
            the families), so that a renamed CTC is still a CTC.
        evidence: Controller name → what the ``why`` column cites
            (:func:`gtctlc.analysis.paper_evidence.paper_evidence`); without it ``why``
            gives only what the records hold.
        references: Controllers outside the paper's six (the sign-switching SMC): only
            the chattering claim reads them.
        step_size: The step per joint [rad] (the paper's: 1 rad).

    Returns:
        One dict per row, with :data:`COLUMNS` as keys; a claim whose controllers did
        not run has one row, controller ``—``, verdict n/a.
    """
    names = list(dict.fromkeys(r["controller"] for r in records))
    fam = dict(families) if families is not None else {n: n for n in names}
    ctx = Context({n: Run(records, n, scenario) for n in names}, names, fam, evidence or {},
                  tuple(references), np.asarray(step_size, dtype=float))
    rows = step_rows(ctx) + robust_rows(ctx)
    if reference_kind != "step":
        for r in rows:
            r.update(verdict="n/a", why=f"the reference is a {reference_kind}, and the "
                     "paper's claims are about a step")
    return rows
