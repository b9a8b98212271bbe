"""The paper's step-tracking claims (figs. 8-10), judged on the step scenario.

The paper: "the GTCLC and GTFSMC overshoot (1.32%) are lower than CTC and SMC (6.44%),
all of them have about the same rise time. Besides the Steady State and RMS error in
GTCTLC and GTFSMC (Steady State error = 0 and RMS error = 0) are fairly lower than CTC
and SMC (Steady State error = −1.6×10⁻⁵)." Every rule is two-sided and holds on every
joint (values per joint, j1 / j2 / …):

* CTC, SMC overshoot ≈ 6.44 % and GTFSMC, GTCTLC ≈ 1.32 %: |OS − claim| ≤ 0.5 points
  (a correct CTC lands within 0.03; ±0.5 still rejects a saturated one at 5.7 %, and 0 %
  does not reproduce 1.32 %);
* gain-tuned overshoot, RMS error and |e_ss| below CTC's (SMC's), one row per pair: the
  gain-tuned law's largest overshoot below the baseline's smallest; its RMS error and
  |e_ss| below the baseline's on every joint;
* about the same rise time, a claim about a set, judged once for the set: every member
  within ±25 % of the set's median on every joint. Two readings: the four fuzzy laws
  (FSMC, CTLC, GTFSMC, GTCTLC, as DESIGN states the claim) and the four the sentence
  names (GTCTLC, GTFSMC, CTC, SMC);
* GTFSMC, GTCTLC steady-state error 0: |e_ss| ≤ 1e-5 rad (which separates 0 from the
  baselines' claimed −1.6e-5); CTC, SMC −1.6e-5 rad: negative and within a factor 3;
* GTFSMC, GTCTLC RMS error 0: no step response has a zero RMS error over its run (the
  transient is in it), so the claim is read after the transient: the RMS error after
  the settling time ≤ 1e-5 rad.
"""

from __future__ import annotations

import math

import numpy as np

from gtctlc.analysis.claim_rows import FUZZY, Claim, Context, Run, missing, pair_rows, row, vec
from gtctlc.controllers.ctc import damping_for_overshoot, overshoot_for_damping
from gtctlc.controllers.registry import BASELINE, GAIN_TUNED

__all__ = ["PAPER_CLAIMS", "step_rows"]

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
#: |min S·sgn S(0)| under this share of |S(0)| is rounding: S kept its sign.
SURFACE_TOL = 1e-5
_SRC = "figs. 8-10"


def _small_signal(e: dict, target: float) -> list[str]:
    parts = []
    if "zeta" in e:
        implied = vec([overshoot_for_damping(z) for z in e["zeta"]], ".3g", " %", 1e-3)
        parts.append(f"small-signal: ζ linearised at rest {vec(e['zeta'], '.3f')} (a "
                     f"second-order step with it overshoots {implied})")
    parts.append(f"{target} % needs ζ = {damping_for_overshoot(target):.4f}")
    return parts


def _smc_why(e: dict) -> str:
    s_min, s0 = np.asarray(e["surface_min"]), np.asarray(e.get("surface_start", 1.0))
    if np.all(s_min >= -SURFACE_TOL * s0):
        return (f"S kept its sign in this run (min S·sgn S(0) = {vec(s_min, '.2g')} rad/s), "
                "so e, a first-order filter of S, could not overshoot; that holds for the "
                "exact model with decoupled joints (Ṡ = −M⁻¹K·sat(S/φ), M⁻¹K diagonal): "
                "coupling or a model error can make S change sign")
    return (f"S changed sign (min S·sgn S(0) = {vec(s_min, '.2g')} rad/s): with coupled "
            "joints or a model error e can overshoot")


def _large_signal_why(e: dict, target: float) -> list[str]:
    parts = []
    if "alpha_min" in e:
        a_min, a_rest = np.asarray(e["alpha_min"]), np.asarray(e["alpha_rest"])
        text = (f"far from the target α = A(S₀) falls to {vec(a_min, '.2f')} "
                f"({vec(a_rest, '.2f')} at rest)")
        if "kp" in e:  # GTCTLC: K_p and K_v scaled together, ζ by √α
            text += (f": K_p and K_v ×α there, ζ ×√(α/α_rest) ≈ "
                     f"{vec(np.asarray(e['zeta']) * np.sqrt(a_min / a_rest), '.2f')}")
        parts.append(text)
    if "decoupled_overshoot_pct" in e:
        parts.append("large-signal, the law itself through the step with each joint alone "
                     f"(the others held at their reference): "
                     f"{vec(e['decoupled_overshoot_pct'], '.3g', ' %', 1e-3)}; what the run "
                     "adds is the joints' coupling")
    if "kv_for_claim" in e:
        found = e["kv_for_claim"]
        parts.append(f"on this arm K_v = {vec(found['kv'], '.4g')} gives "
                     f"{vec(found['overshoot_pct'], '.3g', ' %')} (simulated, all joints at "
                     f"once; — where no K_v within ×1/8 … ×8 gives {target} %)")
    return parts


def _overshoot_why(run: Run, target: float, ctx: Context) -> str:
    e = ctx.ev(run.name)
    parts = _small_signal(e, target)
    if "kp" in e and ctx.uses_model(run.name):
        need = damping_for_overshoot(target)
        kv = vec([2 * need * math.sqrt(k) for k in e["kp"]], ".4g")
        parts[-1] += (f" (K_v = 2ζ√K_p = {kv}; exact for this law, whose model linearises "
                      "the arm: its large-signal loop is the linear one)")
    if "surface_min" in e:
        parts.append(_smc_why(e))
    return "; ".join(parts + _large_signal_why(e, target))


def _overshoot_rows(runs: list[Run], target: float, who: str, ctx: Context) -> list[dict]:
    c = Claim(f"{who} overshoot ≈ {target} %", _SRC, f"{target} %",
              f"|OS − {target}| ≤ {OVERSHOOT_TOL_PTS} points on every joint")
    if not runs:
        return missing(c, who)
    return [row(c, r, vec(r.get("overshoot_pct"), ".4g", " %", 1e-3),
                bool(np.all(np.abs(r.get("overshoot_pct") - target) <= OVERSHOOT_TOL_PTS)),
                _overshoot_why(r, target, ctx), [(r, "step")]) for r in runs]


def _pair_rows(c: Claim, gt: list[Run], base: list[Run], judge) -> list[dict]:
    """One row per (gain-tuned, baseline) pair of step runs."""
    return pair_rows(c, gt, base, judge, ("step",), "CTC/SMC")


def _below_rows(gt: list[Run], base: list[Run], ctx: Context) -> list[dict]:
    c = Claim("gain-tuned overshoot below CTC/SMC", _SRC, "1.32 % < 6.44 %",
              "largest gain-tuned overshoot < smallest of the baseline")

    def judge(g: Run, b: Run):
        hi, lo = np.max(g.get("overshoot_pct")), np.min(b.get("overshoot_pct"))
        why = f"{g.name} up to {hi:.4g} %, {b.name} at least {lo:.4g} %"
        if "surface_min" in ctx.ev(b.name):
            why += f"; {b.name}: {_smc_why(ctx.ev(b.name)).split(', so')[0]}"
        return f"{hi:.4g} % vs {b.name} {lo:.4g} %", bool(hi < lo), why

    return _pair_rows(c, gt, base, judge)


def _per_joint_below(key: str, label: str, unit: str, magnitude: bool = False):
    def judge(g: Run, b: Run):
        a, z = g.get(key), b.get(key)
        if magnitude:
            a, z = np.abs(a), np.abs(z)
        return (f"{vec(a, '.3g')} vs {b.name} {vec(z, '.3g')} {unit}", bool(np.all(a < z)),
                f"{label} per joint: {g.name} {vec(a, '.3g')}, {b.name} {vec(z, '.3g')} {unit}")
    return judge


def _error_below_rows(gt: list[Run], base: list[Run]) -> list[dict]:
    rms = Claim("gain-tuned RMS error below CTC/SMC", _SRC, "GT < CTC, SMC",
                "gain-tuned RMS error < the baseline's on every joint")
    ess = Claim("gain-tuned steady-state error below CTC/SMC", _SRC, "0 < 1.6e-05 rad",
                "gain-tuned |e_ss| < the baseline's on every joint")
    return (_pair_rows(rms, gt, base, _per_joint_below("rms_error_rad", "RMS error", "rad"))
            + _pair_rows(ess, gt, base, _per_joint_below("steady_state_error_rad", "|e_ss|",
                                                         "rad", magnitude=True)))


def _rise_set(c: Claim, runs: list[Run], wanted: list[str], ctx: Context) -> list[dict]:
    """One row for a set: every member within ±25 % of the set's median on every joint."""
    present = [r.name for r in runs]
    if len(runs) < 2:
        return missing(c, "pair of " + "/".join(wanted))
    rise = np.array([r.get("rise_time_s") for r in runs], dtype=float)
    if not np.any(np.isfinite(rise)):  # no rise at all (a reference that is not a step)
        return [row(c, ", ".join(present), "n/a", None, "no rise time: nothing rose")]
    median = np.nanmedian(rise, axis=0)
    dev = rise / median - 1.0
    worst = np.unravel_index(np.nanargmax(np.abs(dev)), dev.shape)
    ran = {ctx.families.get(n) for n in present}
    absent = [f for f in wanted if f not in ran]
    why = (f"set median {vec(median, '.4g', ' s')}; per member " + "; ".join(
        f"{r.name} {vec(100 * d, '+.0f', ' %')}" for r, d in zip(runs, dev, strict=True))
        + f"; farthest: {runs[worst[0]].name} on joint {worst[1] + 1}")
    if absent:
        why += f"; not run: {', '.join(absent)}"
    ours = " / ".join(f"{np.nanmin(rise[:, j]):.3g}–{np.nanmax(rise[:, j]):.3g} s"
                      for j in range(rise.shape[1]))
    return [row(c, ", ".join(present), ours,
                bool(np.all(np.abs(dev) <= RISE_TIME_TOL)), why, [(r, "step") for r in runs])]


def _rise_rows(ctx: Context) -> list[dict]:
    rule = f"every member within ±{RISE_TIME_TOL:.0%} of the set's median on every joint"
    fuzzy = Claim("about the same rise time (the four fuzzy laws)", _SRC, "about the same",
                  rule)
    named = Claim("about the same rise time (the sentence's four: GTCTLC, GTFSMC, CTC, SMC)",
                  _SRC, "about the same", rule)
    four = [*ctx.role(GAIN_TUNED), *ctx.role(BASELINE)]
    return (_rise_set(fuzzy, ctx.of_types(FUZZY), list(FUZZY), ctx)
            + _rise_set(named, four, ["GTCTLC", "GTFSMC", "CTC", "SMC"], ctx))


def _offset_why(run: Run, ctx: Context) -> str:
    pred = ctx.ev(run.name).get("rest_offset_rad")
    if pred is None:
        return "measured over the last 5 % of the run"
    measured = vec(run.get("steady_state_error_rad"), ".4g", " rad")
    return (f"predicted static offset under gravity (τ_law(e) = g(q_d − e)) "
            f"{vec(pred, '.4g', ' rad')}, measured {measured}")


def _zero_rows(gt: list[Run], ctx: Context) -> list[dict]:
    ess = Claim("GTFSMC/GTCTLC steady-state error 0", _SRC, "0 rad",
                f"|e_ss| ≤ {ESS_ZERO_RAD:g} rad on every joint")
    rms = Claim("GTFSMC/GTCTLC RMS error 0", _SRC, "0 rad",
                f"RMS error after the settling time ≤ {ESS_ZERO_RAD:g} rad on every joint")
    if not gt:
        return missing(ess, "gain-tuned") + missing(rms, "gain-tuned")
    rows = [row(ess, r, vec(r.get("steady_state_error_rad"), ".3g", " rad"),
                bool(np.all(np.abs(r.get("steady_state_error_rad")) <= ESS_ZERO_RAD)),
                _offset_why(r, ctx), [(r, "step")]) for r in gt]
    for r in gt:
        after = r.get("post_transient_rms_rad")
        why = (f"over the whole run {vec(r.get('rms_error_rad'), '.3g', ' rad')} (the "
               "transient of any step response is in it, so the claim is read after it); "
               + _offset_why(r, ctx))
        rows.append(row(rms, r, vec(after, ".3g", " rad"),
                        bool(np.all(np.abs(after) <= ESS_ZERO_RAD)), why, [(r, "step")]))
    return rows


def _ess_baseline_rows(base: list[Run], ctx: Context) -> list[dict]:
    claim_v = PAPER_CLAIMS["steady_state_error_ctc_smc_rad"]
    lo, hi = abs(claim_v) / ESS_FACTOR, abs(claim_v) * ESS_FACTOR
    c = Claim(f"CTC/SMC steady-state error {claim_v:g} rad", _SRC, f"{claim_v:g} rad",
              f"negative and within ×{ESS_FACTOR:g} ({-hi:.2g} … {-lo:.2g} rad) on every joint")
    if not base:
        return missing(c, "CTC/SMC")
    rows = []
    for r in base:
        e = r.get("steady_state_error_rad")
        rows.append(row(c, r, vec(e, ".3g", " rad"),
                        bool(np.all((e < 0) & (np.abs(e) >= lo) & (np.abs(e) <= hi))),
                        _offset_why(r, ctx), [(r, "step")]))
    return rows


def step_rows(ctx: Context) -> list[dict]:
    """Every step claim's rows (module docstring), in the paper's order."""
    gt, base = ctx.role(GAIN_TUNED), ctx.role(BASELINE)
    P = PAPER_CLAIMS
    return (_overshoot_rows(base, P["overshoot_ctc_smc_pct"], "CTC/SMC", ctx)
            + _overshoot_rows(gt, P["overshoot_gt_pct"], "GTFSMC/GTCTLC", ctx)
            + _below_rows(gt, base, ctx)
            + _rise_rows(ctx)
            + _zero_rows(gt, ctx)
            + _ess_baseline_rows(base, ctx)
            + _error_below_rows(gt, base))
