"""The paper's claims beyond the step: disturbance (figs. 11-13), model error (fig. 14),
chattering and the conclusion, each judged on the scenario it is about.

Disturbance rejection is measured against each controller's undisturbed twin
(:mod:`gtctlc.analysis.pairs`), model error as the degradation against the nominal run.
Two-sided rules (values per joint, j1 / j2 / …):

* "fairly fluctuations in trajectory responses" (figs. 11-13): the noise visibly moves
  each of the paper's six, dist_peak ≥ 0.5 % of the step on some joint (the size of a
  wiggle one sees on the paper's figures of a 1 rad step);
* "GTCTLC and GTFSMC as the robust controllers" under the disturbance: the gain-tuned
  law's dist_rms below the baseline's on every joint, per pair;
* "CTC and SMC work very well when all parameters are known": on the nominal step, a
  healthy run with |e_ss| ≤ 0.1 % of the step on every joint (the paper's own −1.6e-5
  rad passes; the model-free laws' 2 % offset and CTC's under the model error do not);
* "GTCTLC and GTFSMC are more robust to changes of the parameters" (fig. 14 shows CTC,
  SMC, FSMC beside them): the gain-tuned law's largest Δ RMS over the joints (a
  controller is as robust as its worst joint) below the other's, per pair;
* "solved chattering phenomenon" (conclusion), against the sign-switching SMC (φ = 0)
  of the same run: the gain-tuned run is not flagged chattering, and its RMS Δ²τ over the
  transient and after it is ≤ 1 % of the reference's on every joint; n/a without a
  reference that chatters;
* "the overall system performance has improved with respect to SMC and CTC"
  (conclusion): the gain-tuned law beats the baseline on all three of the aspects above
  that the paper measures (step RMS error, disturbance rejection, model error), per pair;
* the fuzzy estimate replaces "the mathematical nonlinear equivalent part" (conclusion):
  the gain-tuned law runs without the arm's model (its family's registry entry), at the
  price of the static offset under gravity, which the why gives;
* "the performance ... of CTC, CTLC, SMC and FSMC is sensitive to the gain updating
  factor" (conclusion): n/a, a suite runs one set of gains (``gtctlc sweep`` and
  ``gtctlc tune`` measure sensitivity).
"""

from __future__ import annotations

import numpy as np

from gtctlc.analysis.claim_rows import (
    PAPER_SIX,
    Claim,
    Context,
    Run,
    missing,
    pair_rows,
    row,
    vec,
)
from gtctlc.controllers.registry import BASELINE, GAIN_TUNED

__all__ = ["robust_rows"]

#: A fluctuation the eye sees on the paper's figures: this share of the step [1].
VISIBLE_SHARE = 0.005
#: "Solved chattering": Δ²τ at most this share of the sign-switching reference's.
SMOOTH_SHARE = 0.01
#: "Very well" with the exact model: |e_ss| at most this share of the step [1].
ESS_EXACT_SHARE = 1e-3
_DIST, _ME, _END = "figs. 11-13", "fig. 14", "conclusion"


def _fluctuation_rows(ctx: Context) -> list[dict]:
    c = Claim("fluctuations in the responses under the disturbance", _DIST, "fairly fluctuations",
              f"dist_peak ≥ {VISIBLE_SHARE:.1%} of the step on some joint")
    runs = ctx.of_types(PAPER_SIX, "disturbance")
    if not runs:
        return missing(c, "disturbed")
    out = []
    for r in runs:
        peak, step = r.get("dist_peak_rad", "disturbance"), np.abs(ctx.step_size)
        ok = bool(np.any(peak >= VISIBLE_SHARE * step))
        why = (f"the peak of q − q⁰ against the undisturbed twin, {vec(100 * peak / step, '.2g')}"
               f" % of the step; dist RMS {vec(r.get('dist_rms_rad', 'disturbance'), '.3g')} rad")
        out.append(row(c, r, vec(peak, ".3g", " rad"), ok, why, [(r, "disturbance")]))
    return out


def _pairs(c: Claim, a: list[Run], b: list[Run], judge, scenarios: tuple[str, ...]
           ) -> list[dict]:
    return pair_rows(c, a, b, judge, scenarios, "compared")


def _dist_judge(ctx: Context):
    def judge(g: Run, b: Run):
        a, z = g.get("dist_rms_rad", "disturbance"), b.get("dist_rms_rad", "disturbance")
        pred = {n: ctx.ev(n).get("dist_rms_predicted_rad") for n in (g.name, b.name)}
        why = f"dist RMS {g.name} {vec(a, '.3g')}, {b.name} {vec(z, '.3g')} rad"
        if all(v is not None for v in pred.values()):
            why += (f"; small-signal (the loop linearised at rest, white noise of the applied "
                    f"intensity): {g.name} {vec(pred[g.name], '.3g')}, {b.name} "
                    f"{vec(pred[b.name], '.3g')} rad, the stiffer law moving less")
        return f"{vec(a, '.3g')} vs {b.name} {vec(z, '.3g')} rad", bool(np.all(a < z)), why
    return judge


def _disturbance_rows(ctx: Context) -> list[dict]:
    better = Claim("GTFSMC/GTCTLC reject the disturbance better than CTC/SMC", _DIST,
                   "the robust controllers", "gain-tuned dist_rms < the baseline's on every "
                   "joint")
    exact = Claim("CTC/SMC work very well when all parameters are known", _DIST,
                  "very well", f"nominal step ok (not flagged) and |e_ss| ≤ {ESS_EXACT_SHARE:.1%} "
                  "of the step on every joint")
    rows = _pairs(better, ctx.role(GAIN_TUNED, "disturbance"), ctx.role(BASELINE,
                  "disturbance"), _dist_judge(ctx), ("disturbance",))
    base = ctx.role(BASELINE)
    if not base:
        return rows + missing(exact, "CTC/SMC")
    for r in base:
        e, flags = r.get("steady_state_error_rad"), r.flags("step")
        ok = not flags and bool(np.all(np.abs(e) <= ESS_EXACT_SHARE * np.abs(ctx.step_size)))
        ev = ctx.ev(r.name)
        predicted = vec(ev.get("rest_offset_rad", e), ".3g")
        why = (f"its model cancels gravity: predicted offset {predicted} rad, measured "
               f"{vec(e, '.3g')} rad; health {', '.join(flags) or 'ok'}")
        if "rest_offset_on_plant_rad" in ev:
            why += (f"; with the model error the predicted offset is "
                    f"{vec(ev['rest_offset_on_plant_rad'], '.3g')} rad: the accuracy is the "
                    "model's")
        rows.append(row(exact, r, vec(e, ".3g", " rad"), ok, why, [(r, "step")]))
    return rows


def _model_error_rows(ctx: Context) -> list[dict]:
    c = Claim("GTFSMC/GTCTLC more robust to model error than CTC, SMC, FSMC", _ME,
              "more robust", "gain-tuned largest Δ RMS over the joints < the other's")

    def judge(g: Run, o: Run):
        a, z = g.get("delta_rms_error_rad", "model_error"), o.get("delta_rms_error_rad",
                                                                  "model_error")
        parts = [f"Δ RMS {g.name} {vec(a, '.3g')}, {o.name} {vec(z, '.3g')} rad"]
        for x in (g, o):
            ev = ctx.ev(x.name)
            d_ess = vec(x.get("delta_steady_state_error_rad", "model_error"), ".3g")
            pred = ""
            if "rest_offset_on_plant_rad" in ev and "rest_offset_rad" in ev:
                pred = vec(np.subtract(ev["rest_offset_on_plant_rad"], ev["rest_offset_rad"]),
                           ".3g") + " predicted (the static offset on the perturbed plant), "
            parts.append(f"{x.name} Δ e_ss {pred}{d_ess} measured, Δ overshoot "
                         f"{vec(x.get('delta_overshoot_pct', 'model_error'), '.3g')} points")
        return (f"{np.max(a):.3g} vs {o.name} {np.max(z):.3g} rad",
                bool(np.max(a) < np.max(z)), "; ".join(parts))

    others = ctx.of_types(["CTC", "SMC", "FSMC"], "model_error")
    return _pairs(c, ctx.role(GAIN_TUNED, "model_error"), others, judge, ("model_error",))


def _chattering_rows(ctx: Context) -> list[dict]:
    c = Claim("GTFSMC/GTCTLC solved the chattering phenomenon", _END, "solved",
              f"not flagged chattering; RMS Δ²τ over the transient and after it ≤ "
              f"{SMOOTH_SHARE:.0%} of the sign-switching SMC's on every joint")
    gt = ctx.role(GAIN_TUNED)
    ref = ctx.reference()
    if not gt:
        return missing(c, "gain-tuned")
    if ref is None:
        return [row(c, r, "n/a", None, "no sign-switching SMC (φ = 0) ran: no reference for "
                    "chattering (the paper config has one, SMC-sgn)") for r in gt]
    keys = ("transient_torque_d2_rms", "torque_d2_rms")
    if "chattering" not in ref.flags("step"):
        return [row(c, r, "n/a", None, f"the reference {ref.name} does not chatter on this "
                    "arm (not flagged): no baseline to judge by") for r in gt]
    out = []
    for r in gt:
        share = np.maximum(*(r.get(k) / ref.get(k) for k in keys))
        flagged = "chattering" in r.flags("step")
        why = (f"RMS Δ²τ over the transient {vec(r.get(keys[0]), '.2g')} vs {ref.name} "
               f"{vec(ref.get(keys[0]), '.3g')} N·m, after it {vec(r.get(keys[1]), '.2g')} vs "
               f"{vec(ref.get(keys[1]), '.3g')} N·m; {ref.name} is flagged "
               f"{', '.join(ref.flags('step'))}")
        out.append(row(c, r, f"{vec(100 * share, '.2g')} % of {ref.name}'s",
                       not flagged and bool(np.all(share <= SMOOTH_SHARE)), why,
                       [(r, "step")]))
    return out


def _conclusion_rows(ctx: Context) -> list[dict]:
    overall = Claim("overall performance improved over CTC and SMC", _END, "improved",
                    "better on step RMS error (every joint), dist_rms (every joint) and "
                    "model-error Δ RMS (worst joint)")
    model = Claim("the fuzzy estimate replaces the nonlinear equivalent part", _END,
                  "no model needed", "the law runs without the arm's model")
    gain = Claim("CTC, CTLC, SMC, FSMC are sensitive to the gain updating factor", _END,
                 "sensitive", "a sensitivity needs runs at several gains")

    def judge(g: Run, b: Run):
        rms = bool(np.all(g.get("rms_error_rad") < b.get("rms_error_rad")))
        dist = bool(np.all(g.get("dist_rms_rad", "disturbance")
                           < b.get("dist_rms_rad", "disturbance")))
        me = bool(np.max(g.get("delta_rms_error_rad", "model_error"))
                  < np.max(b.get("delta_rms_error_rad", "model_error")))
        said = {True: "better", False: "not better"}
        why = (f"step RMS error {said[rms]}, disturbance {said[dist]}, model error "
               f"{said[me]} (the rows above)")
        return f"{sum((rms, dist, me))} of 3 aspects", rms and dist and me, why

    gt = [g for g in ctx.role(GAIN_TUNED) if g.has("disturbance") and g.has("model_error")]
    base = [b for b in ctx.role(BASELINE) if b.has("disturbance") and b.has("model_error")]
    rows = _pairs(overall, gt, base, judge, ("step", "disturbance", "model_error"))
    for r in ctx.role(GAIN_TUNED):
        free = not ctx.uses_model(r.name)
        off = ctx.ev(r.name).get("rest_offset_rad")
        why = ("it is built without the arm's model (handed the joint count only)" if free
               else "its family uses the arm's model")
        if off is not None:
            why += f"; the price of no gravity model: static offset {vec(off, '.3g')} rad"
        rows.append(row(model, r, "model-free" if free else "uses the model", free, why))
    rows.append(row(gain, None, "n/a", None, "a suite runs one set of gains per controller; "
                    "`gtctlc sweep` and `gtctlc tune` measure how the results move with them"))
    return rows


def robust_rows(ctx: Context) -> list[dict]:
    """Every claim of the module docstring, in the paper's order."""
    return (_fluctuation_rows(ctx) + _disturbance_rows(ctx) + _model_error_rows(ctx)
            + _chattering_rows(ctx) + _conclusion_rows(ctx))
