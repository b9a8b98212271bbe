"""Which of an experiment's controllers run the paper's laws: those its comparison judges.

The paper's claims (:mod:`gtctlc.analysis.comparison`) take controllers by family. A
controller of one of the paper's families with an integral term (``ki`` given and not
all 0: FSMC-I and CTLC-I of ``beyond.toml``) is not the paper's law, and a family the
paper does not have (ISMC, STSMC, ASMC, PBC, APBC, a user's) has no claim: neither takes
part in the comparison, which stays about the paper's six (and the sign-switching SMC
its chattering claim is judged against).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from gtctlc.analysis.claim_rows import PAPER_SIX

if TYPE_CHECKING:
    from gtctlc.study.experiment import Experiment

__all__ = ["paper_families", "with_integral"]


def with_integral(experiment: Experiment) -> list[str]:
    """The controllers whose integral term ``ki`` is given and not all 0, by name."""
    out = []
    for c in experiment.config.controllers:
        ki = experiment.controller(c.name).gains().get("ki")
        if ki is not None and np.any(np.asarray(ki, dtype=float) != 0):
            out.append(c.name)
    return out


def paper_families(experiment: Experiment) -> dict[str, str]:
    """Each controller running one of the paper's six laws, with its family (its config
    ``type``), by name: the families the paper's comparison reads."""
    integral = set(with_integral(experiment))
    return {c.name: c.type for c in experiment.config.controllers
            if c.type in PAPER_SIX and c.name not in integral}
