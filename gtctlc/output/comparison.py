"""The paper's claims beside ours: each judged reproduced, not reproduced or n/a.

Only the step scenario is judged (the paper's claims are about steps), and controllers
are taken by family (:mod:`gtctlc.controllers.registry`: the gain-tuned GTCTLC/GTFSMC
against the CTC/SMC baselines), not by display name.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from gtctlc.controllers.registry import BASELINE, GAIN_TUNED, Role, of_role
from gtctlc.output.metrics import records_to_markdown

__all__ = ["PAPER_CLAIMS", "compare_with_paper", "comparison_markdown"]

#: The paper's section-6 numbers (step scenario).
PAPER_CLAIMS = {
    "overshoot_gt_pct": 1.32,
    "overshoot_ctc_smc_pct": 6.44,
    "steady_state_error_gt_rad": 0.0,
    "steady_state_error_ctc_smc_rad": -1.6e-5,
}


def _members(records: list[dict], scenario: str, role: Role,
             families: Mapping[str, str] | None) -> list[str]:
    """The controllers of a scenario whose family has ``role``, by family name (then run
    order); ``families`` maps controller name → family (default: the name itself)."""
    names = list(dict.fromkeys(r["controller"] for r in records if r["scenario"] == scenario))
    fam = dict(families) if families is not None else {n: n for n in names}
    members = [n for n in names if fam.get(n) in of_role(role)]
    return sorted(members, key=lambda n: fam[n])


def _values(records, scenario: str, controllers: Sequence[str], key: str) -> dict[str, float]:
    """Worst-joint value of a metric per controller (max |·| keeps the sign)."""
    out = {}
    for c in controllers:
        vals = [r[key] for r in records if r["scenario"] == scenario and r["controller"] == c]
        vals = [v for v in vals if v is not None and not math.isnan(v)]
        if vals:
            out[c] = max(vals, key=abs)
    return out


def _fmt(d: dict[str, float], unit: str = "") -> str:
    return ", ".join(f"{k} {v:.4g}{unit}" for k, v in d.items()) or "n/a"


def compare_with_paper(records: list[dict], scenario: str = "step",
                       reference_kind: str = "step",
                       families: Mapping[str, str] | None = None) -> list[dict]:
    """Set each of the paper's step-scenario claims beside this run's numbers.

    Controllers are identified by family (their config ``type``, through ``families``:
    controller name → family; default: the names are the families), so a renamed CTC is
    still a CTC. Each metric is taken at the worst joint of each controller. Rules:

    * overshoot of GTCTLC/GTFSMC ≈ 1.32 %: supported if every gain-tuned controller
      overshoots by at most 2 × 1.32 % on every joint;
    * overshoot of CTC/SMC ≈ 6.44 %: supported if each lies within ±1 point of it;
    * gain-tuned overshoot below CTC/SMC's: supported if the largest gain-tuned
      overshoot is below the smallest CTC/SMC overshoot;
    * about the same rise time: supported if every gain-tuned rise time is within
      ±25 % of the mean CTC/SMC rise time;
    * gain-tuned steady-state error 0: supported if |e_ss| ≤ 1e-5 rad;
    * CTC/SMC steady-state error −1.6 × 10⁻⁵ rad: supported if |e_ss| ≤ 1e-4 rad
      (the order of magnitude; its sign depends on the model).

    Returns:
        One dict per claim: claim, paper, ours, supported (True/False/None when a
        controller is missing, or for every claim when the reference is not a step,
        which the paper's claims are about), rule.
    """
    gt = _members(records, scenario, GAIN_TUNED, families)
    base = _members(records, scenario, BASELINE, families)
    m = {(role, key): _values(records, scenario, names, key)
         for role, names in (("gt", gt), ("base", base))
         for key in ("overshoot_pct", "rise_time_s", "steady_state_error_rad")}

    def judged(ok, *needed):
        return None if reference_kind != "step" or not all(needed) else bool(ok)

    return [{"claim": claim, "paper": paper, "ours": ours, "supported": judged(ok(), *needed),
             "rule": rule} for claim, paper, ours, ok, needed, rule in _claims(m)]


def _claims(m: dict) -> list[tuple]:
    """(claim, paper, ours, judgement, values it needs, rule) for each claim."""
    P = PAPER_CLAIMS
    os_gt, os_base = m["gt", "overshoot_pct"], m["base", "overshoot_pct"]
    tr_gt, tr_base = m["gt", "rise_time_s"], m["base", "rise_time_s"]
    ss_gt, ss_base = m["gt", "steady_state_error_rad"], m["base", "steady_state_error_rad"]

    def same_rise_time() -> bool:
        mean = np.mean(list(tr_base.values())) if tr_base else math.nan
        return bool(tr_base) and all(abs(v - mean) <= 0.25 * mean for v in tr_gt.values())

    return [
        ("GTCTLC/GTFSMC overshoot ≈ 1.32 %", f"{P['overshoot_gt_pct']} %", _fmt(os_gt, " %"),
         lambda: all(v <= 2 * P["overshoot_gt_pct"] for v in os_gt.values()), (os_gt,),
         "every joint ≤ 2.64 %"),
        ("CTC/SMC overshoot ≈ 6.44 %", f"{P['overshoot_ctc_smc_pct']} %", _fmt(os_base, " %"),
         lambda: all(abs(v - P["overshoot_ctc_smc_pct"]) <= 1.0 for v in os_base.values()),
         (os_base,), "worst joint within ±1 point"),
        ("gain-tuned overshoot below CTC/SMC", "1.32 % < 6.44 %",
         f"{_fmt(os_gt, ' %')} vs {_fmt(os_base, ' %')}",
         lambda: os_gt and os_base and max(os_gt.values()) < min(os_base.values()),
         (os_gt, os_base), "max gain-tuned < min CTC/SMC"),
        ("about the same rise time", "about the same",
         f"{_fmt(tr_gt, ' s')} vs {_fmt(tr_base, ' s')}", same_rise_time, (tr_gt, tr_base),
         "within ±25 % of the mean CTC/SMC rise time"),
        ("gain-tuned steady-state error 0", "0 rad", _fmt(ss_gt, " rad"),
         lambda: all(abs(v) <= 1e-5 for v in ss_gt.values()), (ss_gt,), "|e_ss| ≤ 1e-5 rad"),
        ("CTC/SMC steady-state error −1.6e-5 rad", "-1.6e-05 rad", _fmt(ss_base, " rad"),
         lambda: all(abs(v) <= 1e-4 for v in ss_base.values()), (ss_base,),
         "|e_ss| ≤ 1e-4 rad (order of magnitude)"),
    ]


def comparison_markdown(rows: list[dict]) -> str:
    """The comparison as a Markdown table."""
    mark = {True: "yes", False: "no", None: "n/a"}
    recs = [{**r, "supported": mark[r["supported"]]} for r in rows]
    return records_to_markdown(recs, ["claim", "paper", "ours", "supported", "rule"])
