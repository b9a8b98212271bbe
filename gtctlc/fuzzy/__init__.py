"""The fuzzy layer: pure functions of arrays, ``tau = system(S)``, any shape in and out.

* :mod:`~gtctlc.fuzzy.sets`: triangular sets and linguistic variables.
* :mod:`~gtctlc.fuzzy.mamdani`: SISO Mamdani inference (:class:`MamdaniSystem`).
* :mod:`~gtctlc.fuzzy.centroid`: the exact centroid, compiled into a polynomial table.
* :mod:`~gtctlc.fuzzy.tables`: the paper's τ_fuzzy (Table 1) and the default supervisor.
"""

from gtctlc.fuzzy.mamdani import IMPLICATIONS, MamdaniSystem
from gtctlc.fuzzy.sets import FuzzyVariable, TriangularSet, evenly_spaced_sets
from gtctlc.fuzzy.tables import (
    PAPER_INPUT_SETS,
    PAPER_OUTPUT_SETS,
    default_alpha_supervisor,
    paper_tau_fuzzy,
)

__all__ = ["IMPLICATIONS", "PAPER_INPUT_SETS", "PAPER_OUTPUT_SETS", "FuzzyVariable",
           "MamdaniSystem", "TriangularSet", "default_alpha_supervisor", "evenly_spaced_sets",
           "paper_tau_fuzzy"]
