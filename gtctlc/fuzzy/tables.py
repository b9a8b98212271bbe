"""The paper's fuzzy tables: τ_fuzzy (Table 1) and our default gain supervisor A(·).

Both are data, built from sets and rules; a config may replace either (``[fuzzy.tau]``,
``[fuzzy.alpha]``, read by :meth:`MamdaniSystem.from_dict
<gtctlc.fuzzy.mamdani.MamdaniSystem.from_dict>`).
"""

from __future__ import annotations

from gtctlc.fuzzy.mamdani import MamdaniSystem
from gtctlc.fuzzy.sets import FuzzyVariable, TriangularSet, evenly_spaced_sets

__all__ = ["PAPER_INPUT_SETS", "PAPER_OUTPUT_SETS", "default_alpha_supervisor",
           "paper_tau_fuzzy"]

PAPER_INPUT_SETS = ("NB", "NM", "NS", "Z", "PS", "PM", "PB")
PAPER_OUTPUT_SETS = ("LL", "ML", "SL", "Z", "SR", "MR", "LR")


def paper_tau_fuzzy() -> MamdaniSystem:
    """The paper's τ_fuzzy (Table 1): S in [-1, 1] [-] -> τ in [-85, 85] [N·m].

    Input S: 7 evenly spaced triangular sets NB NM NS Z PS PM PB. Output τ: 7 evenly spaced
    sets LL ML SL Z SR MR LR. Rules NB->LL, NM->ML, NS->SL, Z->Z, PS->SR, PM->MR, PB->LR;
    min implication, max aggregation, centroid. The end sets are shoulders, so τ saturates
    at ±(85 - 170/6/3) ≈ ±75.56 N·m.
    """
    inp = FuzzyVariable("S", (-1.0, 1.0), evenly_spaced_sets(PAPER_INPUT_SETS, (-1.0, 1.0)))
    out = FuzzyVariable("tau", (-85.0, 85.0),
                        evenly_spaced_sets(PAPER_OUTPUT_SETS, (-85.0, 85.0)))
    return MamdaniSystem(inp, out, dict(zip(PAPER_INPUT_SETS, PAPER_OUTPUT_SETS, strict=True)))


def default_alpha_supervisor() -> MamdaniSystem:
    """Our default gain supervisor A(·): S₀ in [-1, 1] [-] -> α in [0.2, 1.0] [-].

    The paper gives no rule table; ours is symmetric in S₀, with α near 1 on the surface
    and falling as |S₀| grows. Input S₀: the 7 evenly spaced sets NB..PB. Output α on the
    universe [0.2, 1.0], so α in (0, 1] by construction, with 4 sets:
    VS (0.2, 0.2, 0.5), S (0.2, 0.5, 0.75), M (0.5, 0.75, 1.0), L (0.85, 1.0, 1.0).
    Rules: Z->L; NS, PS->M; NM, PM->S; NB, PB->VS; min implication. Then α(0) = 0.95,
    α(±1/3) = 0.75, α(±2/3) ≈ 0.483, α(|S₀| >= 1) = 0.3, non-increasing in |S₀|.
    """
    inp = FuzzyVariable("S0", (-1.0, 1.0), evenly_spaced_sets(PAPER_INPUT_SETS, (-1.0, 1.0)))
    out = FuzzyVariable("alpha", (0.2, 1.0), (
        TriangularSet("VS", 0.2, 0.2, 0.5), TriangularSet("S", 0.2, 0.5, 0.75),
        TriangularSet("M", 0.5, 0.75, 1.0), TriangularSet("L", 0.85, 1.0, 1.0)))
    rules = {"NB": "VS", "NM": "S", "NS": "M", "Z": "L", "PS": "M", "PM": "S", "PB": "VS"}
    return MamdaniSystem(inp, out, rules)
