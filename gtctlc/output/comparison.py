"""The paper's claims beside ours: one row per claim and controller, each judged
``reproduced``, ``not reproduced`` or ``n/a``, with a ``why`` computed from the run.

Only a config that declares itself the paper's experiment (``paper_experiment = true``, as
paper.toml does) is compared (:meth:`gtctlc.study.suite.SuiteResult.comparison`); only
its step scenario is judged (the paper's claims are about steps); controllers are taken
by family (:mod:`gtctlc.controllers.registry`: the gain-tuned GTFSMC/GTCTLC and the
CTC/SMC baselines), not by display name. Every rule is two-sided and holds on every
joint (values are per joint, j1 / j2 / …):

* CTC, SMC overshoot ≈ 6.44 % and GTFSMC, GTCTLC overshoot ≈ 1.32 %:
  |OS − claim| ≤ 0.5 points. A correct CTC lands within 0.03 points; ±0.5 still rejects a
  saturated CTC (5.7 %) and a claimed 1.32 % is not reproduced by 0 %.
* gain-tuned overshoot below CTC's (SMC's): the gain-tuned controller's largest overshoot
  below the baseline's smallest, one row per pair.
* about the same rise time: every joint within ±25 % of that joint's median over the
  step scenario's controllers.
* GTFSMC, GTCTLC steady-state error 0: |e_ss| ≤ 1e-5 rad (which separates 0 from the
  baselines' claimed −1.6e-5).
* CTC, SMC steady-state error −1.6e-5 rad: negative and within a factor 3 of it
  (−4.8e-5 … −5.3e-6 rad), the order of magnitude.

The ``why`` column (from :func:`gtctlc.output.paper_evidence.paper_evidence`): beside an
overshoot, the damping ratio ζ of the closed loop linearised at its rest point, the
overshoot a second-order step with that ζ has, the ζ the claim needs (and the K_v that
gives it, for laws with K_p, K_v) and, for SMC, that its surface S keeps its sign (e, a
first-order filter of S, cannot overshoot); beside a steady-state error, the predicted
static offset of the law under gravity (:mod:`gtctlc.controllers.static_offset`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from gtctlc.controllers.ctc import damping_for_overshoot, overshoot_for_damping
from gtctlc.controllers.registry import BASELINE, GAIN_TUNED, Role, of_role
from gtctlc.output.metrics import records_to_markdown

__all__ = ["COLUMNS", "PAPER_CLAIMS", "compare_with_paper", "comparison_markdown"]

#: The paper's section-6 numbers (step scenario).
PAPER_CLAIMS = {
    "overshoot_gt_pct": 1.32,
    "overshoot_ctc_smc_pct": 6.44,
    "steady_state_error_gt_rad": 0.0,
    "steady_state_error_ctc_smc_rad": -1.6e-5,
}
#: The rules' tolerances (reasons in the module docstring).
OVERSHOOT_TOL_PTS = 0.5
RISE_TIME_TOL = 0.25
ESS_ZERO_RAD = 1e-5
ESS_FACTOR = 3.0
#: The columns of a comparison row, in table order.
COLUMNS = ("claim", "controller", "paper", "ours", "verdict", "rule", "why")
_VERDICT = {True: "reproduced", False: "not reproduced", None: "n/a"}


def _vec(values, fmt: str = ".4g", unit: str = "") -> str:
    """Per-joint values as 'a / b / c unit'."""
    return " / ".join(f"{v:{fmt}}" for v in values) + unit


class _Run:
    """One controller's step-scenario numbers, per joint, read from the metric records."""

    def __init__(self, records: Sequence[dict], scenario: str, name: str):
        mine = [r for r in records if r["scenario"] == scenario and r["controller"] == name]
        self.name = name
        self.diverged = any(r.get("status") == "diverged" for r in mine)
        self.get: Callable[[str], np.ndarray] = lambda key: np.array(
            [math.nan if r.get(key) is None else float(r[key]) for r in mine])


def compare_with_paper(records: list[dict], scenario: str = "step",
                       reference_kind: str = "step",
                       families: Mapping[str, str] | None = None,
                       evidence: Mapping[str, dict] | None = None) -> list[dict]:
    """Set each of the paper's step-scenario claims beside this run's numbers.

    Args:
        records: The metric records (with ``status``), scenario × controller × joint.
        scenario: The scenario judged.
        reference_kind: The reference's kind: anything but a step makes every verdict n/a.
        families: Controller name → family (its config ``type``; default: the names are
            the families), so that a renamed CTC is still a CTC.
        evidence: Controller name → what the ``why`` column cites
            (:func:`gtctlc.output.paper_evidence.paper_evidence`); without it ``why``
            gives only what the records hold.

    Returns:
        One dict per claim and controller, with :data:`COLUMNS` as keys; a claim whose
        family did not run has one row, controller ``—``, verdict n/a.
    """
    names = list(dict.fromkeys(r["controller"] for r in records if r["scenario"] == scenario))
    fam = dict(families) if families is not None else {n: n for n in names}
    runs = {n: _Run(records, scenario, n) for n in names}
    ev = evidence or {}

    def role(r: Role) -> list[_Run]:  # in the registry's order of families, then run order
        order = of_role(r)
        return [runs[n] for n in sorted((n for n in names if fam.get(n) in order),
                                        key=lambda n: order.index(fam[n]))]

    gt, base = role(GAIN_TUNED), role(BASELINE)
    P = PAPER_CLAIMS
    rows = (_overshoot_rows(base, P["overshoot_ctc_smc_pct"], "CTC/SMC", ev)
            + _overshoot_rows(gt, P["overshoot_gt_pct"], "GTFSMC/GTCTLC", ev)
            + _below_rows(gt, base, ev)
            + _rise_rows([runs[n] for n in names])
            + _ess_zero_rows(gt, ev)
            + _ess_baseline_rows(base, ev))
    if reference_kind != "step":
        for r in rows:
            r.update(verdict="n/a", why=f"the reference is a {reference_kind}, and the "
                     "paper's claims are about a step")
    return rows


def _row(claim: str, run: _Run | None, paper: str, ours: str, ok: bool | None, rule: str,
         why: str) -> dict:
    if run is not None and run.diverged:
        ok, why = False, "the run diverged; " + why
    return dict(zip(COLUMNS, (claim, run.name if run else "—", paper, ours, _VERDICT[ok],
                              rule, why), strict=True))


def _missing(claim: str, paper: str, rule: str, who: str) -> list[dict]:
    return [_row(claim, None, paper, "n/a", None, rule, f"no {who} controller ran")]


def _overshoot_why(run: _Run, target: float, ev: Mapping[str, dict]) -> str:
    """ζ at the rest point, the overshoot it implies, the ζ (and K_v) the target needs."""
    e = ev.get(run.name, {})
    need = damping_for_overshoot(target)
    parts = []
    if "zeta" in e:
        zeta = e["zeta"]
        implied = _vec([overshoot_for_damping(z) for z in zeta], ".3g", " %")
        parts.append(f"ζ linearised at rest {_vec(zeta, '.3f')} (a second-order step with "
                     f"it overshoots {implied})")
    kv = (f" (K_v = 2ζ√K_p = {_vec([2 * need * math.sqrt(k) for k in e['kp']], '.4g')})"
          if "kp" in e else "")
    parts.append(f"{target} % needs ζ = {need:.4f}{kv}")
    if "surface_min" in e:
        parts.append(f"S keeps its sign (min S·sgn S(0) = {_vec(e['surface_min'], '.2g')} "
                     "rad/s), so e, a first-order filter of S, cannot overshoot")
    return "; ".join(parts)


def _overshoot_rows(runs: list[_Run], target: float, who: str,
                    ev: Mapping[str, dict]) -> list[dict]:
    claim, paper = f"{who} overshoot ≈ {target} %", f"{target} %"
    rule = f"|OS − {target}| ≤ {OVERSHOOT_TOL_PTS} points on every joint"
    if not runs:
        return _missing(claim, paper, rule, who)
    return [_row(claim, r, paper, _vec(r.get("overshoot_pct"), ".4g", " %"),
                 bool(np.all(np.abs(r.get("overshoot_pct") - target) <= OVERSHOOT_TOL_PTS)),
                 rule, _overshoot_why(r, target, ev)) for r in runs]


def _below_rows(gt: list[_Run], base: list[_Run], ev: Mapping[str, dict]) -> list[dict]:
    claim, paper = "gain-tuned overshoot below CTC/SMC", "1.32 % < 6.44 %"
    rule = "largest gain-tuned overshoot < smallest of the baseline"
    if not gt or not base:
        return _missing(claim, paper, rule, "gain-tuned" if not gt else "CTC/SMC")
    rows = []
    for g in gt:
        for b in base:
            hi, lo = np.max(g.get("overshoot_pct")), np.min(b.get("overshoot_pct"))
            why = f"{g.name} up to {hi:.4g} %, {b.name} at least {lo:.4g} %"
            if "surface_min" in ev.get(b.name, {}):
                why += f"; {b.name} cannot overshoot (its S keeps its sign)"
            rows.append(_row(claim, g, paper, f"{hi:.4g} % vs {b.name} {lo:.4g} %",
                             bool(hi < lo), rule, why) | {"controller": f"{g.name} vs {b.name}"})
    return rows


def _rise_rows(runs: list[_Run]) -> list[dict]:
    claim, paper = "about the same rise time", "about the same"
    rule = f"every joint within ±{RISE_TIME_TOL:.0%} of the joint's median over all"
    if not runs:
        return _missing(claim, paper, rule, "step")
    median = np.nanmedian(np.array([r.get("rise_time_s") for r in runs]), axis=0)
    rows = []
    for r in runs:
        dev = r.get("rise_time_s") / median - 1.0
        rows.append(_row(claim, r, paper, _vec(r.get("rise_time_s"), ".4g", " s"),
                         bool(np.all(np.abs(dev) <= RISE_TIME_TOL)), rule,
                         f"median {_vec(median, '.4g', ' s')}; this one "
                         f"{_vec(100 * dev, '+.0f', ' %')}"))
    return rows


def _offset_why(run: _Run, ev: Mapping[str, dict]) -> str:
    pred = ev.get(run.name, {}).get("rest_offset_rad")
    if pred is None:
        return "measured over the last 5 % of the run"
    measured = _vec(run.get("steady_state_error_rad"), ".4g", " rad")
    return (f"predicted static offset under gravity (τ_law(e) = g(q_d − e)) "
            f"{_vec(pred, '.4g', ' rad')}, measured {measured}")


def _ess_zero_rows(gt: list[_Run], ev: Mapping[str, dict]) -> list[dict]:
    claim, paper = "GTFSMC/GTCTLC steady-state error 0", "0 rad"
    rule = f"|e_ss| ≤ {ESS_ZERO_RAD:g} rad on every joint"
    if not gt:
        return _missing(claim, paper, rule, "gain-tuned")
    return [_row(claim, r, paper, _vec(r.get("steady_state_error_rad"), ".3g", " rad"),
                 bool(np.all(np.abs(r.get("steady_state_error_rad")) <= ESS_ZERO_RAD)), rule,
                 _offset_why(r, ev)) for r in gt]


def _ess_baseline_rows(base: list[_Run], ev: Mapping[str, dict]) -> list[dict]:
    claim_v = PAPER_CLAIMS["steady_state_error_ctc_smc_rad"]
    claim, paper = f"CTC/SMC steady-state error {claim_v:g} rad", f"{claim_v:g} rad"
    lo, hi = abs(claim_v) / ESS_FACTOR, abs(claim_v) * ESS_FACTOR
    rule = f"negative and within ×{ESS_FACTOR:g} ({-hi:.2g} … {-lo:.2g} rad) on every joint"
    if not base:
        return _missing(claim, paper, rule, "CTC/SMC")
    rows = []
    for r in base:
        e = r.get("steady_state_error_rad")
        rows.append(_row(claim, r, paper, _vec(e, ".3g", " rad"),
                         bool(np.all((e < 0) & (np.abs(e) >= lo) & (np.abs(e) <= hi))), rule,
                         _offset_why(r, ev)))
    return rows


def comparison_markdown(rows: list[dict]) -> str:
    """The comparison as a Markdown table (a sentence when there is none)."""
    if not rows:
        return ("This config does not declare itself the paper's experiment "
                "(paper_experiment = true): nothing is compared with the paper.\n")
    return records_to_markdown(rows, list(COLUMNS))
