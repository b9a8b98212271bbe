"""The pieces every claim of the paper is judged with: the runs, the roles, the rows.

:class:`Context` holds one suite's metric records by controller (:class:`Run`), each
controller's family, the evidence the ``why`` column cites
(:mod:`gtctlc.analysis.paper_evidence`) and which controllers are references outside the
paper's six (the sign-switching SMC: it takes part in the chattering claim only). A claim
module (:mod:`gtctlc.analysis.claims_step`, :mod:`gtctlc.analysis.claims_robust`) turns a
Context into rows with :func:`row`; :mod:`gtctlc.analysis.comparison` brings them together.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from gtctlc.controllers.registry import FAMILIES, Role, family, of_role
from gtctlc.errors import GtctlcError

__all__ = ["COLUMNS", "FUZZY", "PAPER_SIX", "Claim", "Context", "Run", "missing", "pair_rows",
           "row", "vec"]

#: The columns of a comparison row, in table order.
COLUMNS = ("claim", "source", "controller", "paper", "ours", "verdict", "rule", "why")
_VERDICT = {True: "reproduced", False: "not reproduced", None: "n/a"}
#: The families that take the fuzzy torque τ_fuzzy: the paper's four fuzzy laws.
FUZZY = tuple(f.type for f in FAMILIES if "tau_fuzzy" in f.inputs)
#: The paper's six families: those with a role in its comparison and the fuzzy laws.
PAPER_SIX = tuple(f.type for f in FAMILIES if f.role or f.type in FUZZY)


def vec(values, fmt: str = ".4g", unit: str = "", tiny: float = 0.0) -> str:
    """Per-joint values as 'a / b / c unit' (— for NaN, 0 for |v| < tiny)."""
    return " / ".join("—" if not math.isfinite(v) else "0" if abs(v) < tiny else f"{v:{fmt}}"
                      for v in np.asarray(values, dtype=float)) + unit


class Run:
    """One controller's numbers per scenario and joint, read from the metric records (the
    step scenario, whatever its name in the records, as ``"step"``)."""

    def __init__(self, records: Sequence[dict], name: str, step: str = "step"):
        self.name = name
        self._by: dict[str, list[dict]] = {}
        for r in records:
            if r["controller"] == name:  # the step scenario under its own name
                self._by.setdefault("step" if r["scenario"] == step else r["scenario"],
                                    []).append(r)

    def has(self, scenario: str) -> bool:
        """Whether the controller ran this scenario."""
        return scenario in self._by

    def get(self, key: str, scenario: str = "step") -> np.ndarray:
        """A metric per joint (NaN where it is missing)."""
        return np.array([math.nan if r.get(key) is None else float(r[key])
                         for r in self._by.get(scenario, [])])

    def diverged(self, scenario: str = "step") -> bool:
        return any(r.get("status") == "diverged" for r in self._by.get(scenario, []))

    def flags(self, scenario: str = "step") -> list[str]:
        return list(dict.fromkeys(f for r in self._by.get(scenario, [])
                                  for f in (r.get("flags") or [])))


@dataclass(frozen=True)
class Claim:
    """What the paper says, where, and the rule it is judged by."""

    claim: str
    source: str
    paper: str
    rule: str


@dataclass
class Context:
    """Everything the claims read (module docstring); ``step_size`` is the step per joint
    [rad] (the paper's: 1 rad)."""

    runs: dict[str, Run]
    names: list[str]
    families: Mapping[str, str]
    evidence: Mapping[str, dict] = field(default_factory=dict)
    references: Sequence[str] = ()
    step_size: float | np.ndarray = 1.0

    def ev(self, name: str) -> dict:
        return dict(self.evidence.get(name, {}))

    def uses_model(self, name: str) -> bool:
        """Whether the controller's family uses the arm's model (False if unknown)."""
        try:
            return family(self.families.get(name, name)).uses_model
        except GtctlcError:
            return False

    def _of(self, types: Sequence[str], scenario: str) -> list[Run]:
        """The runs of these families (in that order, then run order), references out."""
        names = [n for n in self.names if self.families.get(n) in types
                 and n not in self.references and self.runs[n].has(scenario)]
        return [self.runs[n] for n in sorted(names, key=lambda n: types.index(
            self.families[n]))]

    def role(self, role: Role, scenario: str = "step") -> list[Run]:
        """The controllers of a role in the paper's comparison (CTC/SMC, the gain-tuned)."""
        return self._of(of_role(role), scenario)

    def of_types(self, types: Sequence[str], scenario: str = "step") -> list[Run]:
        return self._of(types, scenario)

    def reference(self) -> Run | None:
        """The sign-switching reference for chattering, if one ran its step."""
        for n in self.references:
            if n in self.runs and self.runs[n].has("step"):
                return self.runs[n]
        return None


def row(claim: Claim, who: Run | str | None, ours: str, ok: bool | None, why: str,
        involved: Sequence[tuple[Run, str]] = ()) -> dict:
    """One row. ``who``: the controller (a Run), a label (pairs, sets) or None; a run in
    ``involved`` (run, scenario) that diverged makes the verdict not reproduced."""
    bad = [f"{r.name} ({s})" for r, s in involved if r.diverged(s)]
    if bad:
        ok, why = False, f"the run diverged: {', '.join(bad)}; " + why
    name = who.name if isinstance(who, Run) else (who or "—")
    return dict(zip(COLUMNS, (claim.claim, claim.source, name, claim.paper, ours,
                              _VERDICT[ok], claim.rule, why), strict=True))


def missing(claim: Claim, who: str) -> list[dict]:
    """The one n/a row of a claim none of whose controllers ran."""
    return [row(claim, None, "n/a", None, f"no {who} controller ran")]


def pair_rows(claim: Claim, first: Sequence[Run], second: Sequence[Run], judge,
              scenarios: Sequence[str], who: str) -> list[dict]:
    """One row per (first, second) pair, ``judge(a, b) → (ours, ok, why)``; a diverged run
    of either in ``scenarios`` reproduces nothing; n/a when either side did not run
    (``who``: what the second side is, for the message)."""
    if not first or not second:
        return missing(claim, "gain-tuned" if not first else who)
    out = []
    for a in first:
        for b in second:
            ours, ok, why = judge(a, b)
            out.append(row(claim, f"{a.name} vs {b.name}", ours, ok, why,
                           [(x, s) for x in (a, b) for s in scenarios]))
    return out
