"""The comparison with the paper: two-sided rules judged per controller and by family,
only for the paper's experiment, with a ``why`` computed from the run."""

from __future__ import annotations

import copy
import tomllib

import numpy as np
import pytest

from gtctlc.analysis.comparison import compare_with_paper
from gtctlc.config import load_config, parse_config, shipped_config
from gtctlc.controllers.ctc import damping_for_overshoot, overshoot_for_damping
from gtctlc.errors import ConfigError
from gtctlc.output.tables import comparison_markdown
from gtctlc.study.suite import run_suite

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

FAMILIES = {n: n for n in ("CTC", "SMC", "FSMC", "CTLC", "GTFSMC", "GTCTLC")}


def _records(values: dict[str, dict], status: str = "ok") -> list[dict]:
    """One joint per controller; defaults that reproduce every claim but the rise time's."""
    base = {"overshoot_pct": 6.44, "rise_time_s": 0.3, "steady_state_error_rad": -1.6e-5}
    return [{"scenario": "step", "controller": name, "joint": "j1", **base, **v,
             "status": status} for name, v in values.items()]


def _verdict(rows, claim_start: str, controller: str) -> str:
    return next(r["verdict"] for r in rows
                if r["claim"].startswith(claim_start) and r["controller"] == controller)


@pytest.mark.parametrize("pct", [1.32, 6.44, 20.0])
def test_the_damping_ratio_for_an_overshoot_against_python_control(pct):
    import control  # here: it imports pyplot and scipy.signal, 2 s of every collection

    zeta = damping_for_overshoot(pct)
    wn = 5.0
    info = control.step_info(control.tf([wn ** 2], [1.0, 2 * zeta * wn, wn ** 2]),
                             T=np.linspace(0.0, 10.0, 20001))  # sampled at 0.5 ms
    assert info["Overshoot"] == pytest.approx(pct, abs=1e-3)
    assert overshoot_for_damping(zeta) == pytest.approx(pct, rel=1e-12)
    assert overshoot_for_damping(1.0) == 0.0 and overshoot_for_damping(2.0) == 0.0


def test_overshoot_rules_are_two_sided():
    rows = compare_with_paper(_records({
        "CTC": {"overshoot_pct": 6.0}, "SMC": {"overshoot_pct": 5.73},
        "GTFSMC": {"overshoot_pct": 0.0}, "GTCTLC": {"overshoot_pct": 1.7}}))
    assert _verdict(rows, "CTC/SMC overshoot", "CTC") == "reproduced"       # 0.44 ≤ 0.5
    assert _verdict(rows, "CTC/SMC overshoot", "SMC") == "not reproduced"   # 0.71 > 0.5
    assert _verdict(rows, "GTFSMC/GTCTLC overshoot", "GTFSMC") == "not reproduced"  # 0 ≠ 1.32
    assert _verdict(rows, "GTFSMC/GTCTLC overshoot", "GTCTLC") == "reproduced"
    below = {r["controller"]: r["verdict"] for r in rows
             if r["claim"] == "gain-tuned overshoot below CTC/SMC"}
    assert below == {"GTFSMC vs CTC": "reproduced", "GTFSMC vs SMC": "reproduced",
                     "GTCTLC vs CTC": "reproduced", "GTCTLC vs SMC": "reproduced"}


def test_steady_state_error_rules():
    rows = compare_with_paper(_records({
        "CTC": {"steady_state_error_rad": -1.6e-5}, "SMC": {"steady_state_error_rad": 1.6e-5},
        "GTFSMC": {"steady_state_error_rad": 9e-6}, "GTCTLC": {"steady_state_error_rad": 0.02}}))
    assert _verdict(rows, "CTC/SMC steady", "CTC") == "reproduced"
    assert _verdict(rows, "CTC/SMC steady", "SMC") == "not reproduced"  # the wrong sign
    assert _verdict(rows, "GTFSMC/GTCTLC steady", "GTFSMC") == "reproduced"
    assert _verdict(rows, "GTFSMC/GTCTLC steady", "GTCTLC") == "not reproduced"
    tiny = compare_with_paper(_records({"CTC": {"steady_state_error_rad": -1e-14}}))
    assert _verdict(tiny, "CTC/SMC steady", "CTC") == "not reproduced"  # not the magnitude


def test_the_rise_time_is_judged_for_the_set():
    """One row per set, not per controller: the four fuzzy laws within ±25 % of their
    median on every joint reproduce it; one of them 30 % slow refutes it for the set. The
    baselines are not in that set."""
    rises = {"FSMC": 0.30, "CTLC": 0.32, "GTFSMC": 0.29, "GTCTLC": 0.31, "CTC": 0.9}
    rows = compare_with_paper(_records({n: {"rise_time_s": v} for n, v in rises.items()}))
    fuzzy = [r for r in rows if r["claim"] == "about the same rise time (the four fuzzy laws)"]
    assert [(r["controller"], r["verdict"]) for r in fuzzy] == [
        ("FSMC, CTLC, GTFSMC, GTCTLC", "reproduced")]
    named = [r for r in rows if r["claim"].startswith("about the same rise time (the sent")]
    assert [(r["controller"], r["verdict"]) for r in named] == [  # CTC at 0.9 s: +200 %
        ("GTFSMC, GTCTLC, CTC", "not reproduced")]
    assert "not run: SMC" in named[0]["why"]
    slow = compare_with_paper(_records({**{n: {"rise_time_s": v} for n, v in rises.items()},
                                        "CTLC": {"rise_time_s": 0.40}}))  # median 0.305
    assert _verdict(slow, "about the same rise time (the four", "FSMC, CTLC, GTFSMC, GTCTLC") \
        == "not reproduced"


def test_a_renamed_ctc_is_judged_as_a_ctc():
    records = _records({"fast CTC": {}, "SMC": {}, "GTFSMC": {"overshoot_pct": 1.0}})
    families = {"fast CTC": "CTC", "SMC": "SMC", "GTFSMC": "GTFSMC"}
    rows = compare_with_paper(records, families=families)
    assert _verdict(rows, "CTC/SMC overshoot", "fast CTC") == "reproduced"
    # by display name alone the renamed CTC is not a CTC
    by_name = compare_with_paper(records)
    assert {r["controller"] for r in by_name if r["claim"].startswith("CTC/SMC overshoot")} \
        == {"SMC"}


def test_a_missing_family_or_a_diverged_run():
    rows = compare_with_paper(_records({"GTFSMC": {"overshoot_pct": 1.32}}))
    base = [r for r in rows if r["claim"].startswith("CTC/SMC")]
    assert base and all(r["verdict"] == "n/a" and r["controller"] == "—" for r in base)
    assert _verdict(rows, "GTFSMC/GTCTLC overshoot", "GTFSMC") == "reproduced"
    diverged = compare_with_paper(_records({"CTC": {}}, status="diverged"))
    assert _verdict(diverged, "CTC/SMC overshoot", "CTC") == "not reproduced"


def test_paper_claims_are_not_judged_on_a_sine_reference():
    rows = compare_with_paper(_records({"CTC": {}}), reference_kind="sine")
    assert rows and all(r["verdict"] == "n/a" for r in rows)


def test_the_markdown_escapes_the_rules_bars():
    text = comparison_markdown(compare_with_paper(_records({"CTC": {}})))
    header = text.splitlines()[0]
    assert "\\|OS − 6.44\\|" in text
    assert all(line.replace("\\|", "").count("|") == header.count("|")
               for line in text.splitlines()[2:])


def test_only_the_papers_experiment_is_compared():
    assert load_config("paper").paper_experiment is True
    for name in ("ur5", "panda", "double_pendulum"):
        assert load_config(name).paper_experiment is False
    cfg = load_config("paper").with_duration(0.2)
    data = tomllib.loads(shipped_config("paper").read_text())
    data["paper_experiment"] = False
    other = parse_config(data, source=shipped_config("paper")).with_duration(0.2)
    assert run_suite(cfg, scenarios=["step"]).comparison()
    assert run_suite(other, scenarios=["step"]).comparison() == []
    assert "nothing is compared" in comparison_markdown([])
    data["paper_experiment"] = "yes"
    with pytest.raises(ConfigError, match="paper_experiment"):
        parse_config(data)


def test_a_suite_with_a_renamed_ctc_reports_it():
    data = tomllib.loads(shipped_config("paper").read_text())
    controllers = copy.deepcopy(data["controllers"])
    controllers["CTC fast"] = {"type": "CTC", **controllers.pop("CTC")}
    controllers["order"] = ["CTC fast", "SMC", "GTFSMC", "GTCTLC"]
    data["controllers"] = controllers
    data["simulation"]["duration"] = 0.2
    data["scenarios"]["disturbance"]["signal_controller"] = "CTC fast"
    result = run_suite(parse_config(data, source=shipped_config("paper")), scenarios=["step"])
    rows = result.comparison()
    assert any(r["controller"] == "CTC fast" for r in rows
               if r["claim"].startswith("CTC/SMC overshoot"))


# ------------------------------------------------------------- the paper's own run
def test_the_why_on_the_papers_step(paper_suite):
    exp = paper_suite.experiment
    ev = paper_suite.evidence()
    step = {tr.controller: tr for tr in paper_suite.traces if tr.scenario == "step"}
    q_goal = step["CTC"].q_d[-1]
    m_jj = np.diag(exp.robot.mass_matrix(q_goal))
    # CTC: ζ = K_v/(2√K_p) in closed form; no offset (it models gravity)
    g = exp.config.controller("CTC").gains
    np.testing.assert_allclose(ev["CTC"]["zeta"],
                               np.asarray(g["kv"]) / (2 * np.sqrt(g["kp"])), rtol=1e-5)
    assert ev["CTC"]["rest_offset_rad"] == [0.0, 0.0, 0.0]
    # SMC: P = Kλ/φ, D = M_jj λ + K/φ at the goal (sat is linear inside the layer)
    s = {k: np.asarray(v, float) for k, v in exp.config.controller("SMC").gains.items()}
    kphi = s["k"] / s["phi"]
    zeta = (m_jj * s["lam"] + kphi) / (2 * np.sqrt(m_jj * kphi * s["lam"]))
    np.testing.assert_allclose(ev["SMC"]["zeta"], zeta, rtol=1e-5)
    assert min(ev["SMC"]["surface_min"]) >= -1e-5  # S keeps its sign: no overshoot
    assert ev["SMC"]["sign_switching"] is False and ev["SMC-sgn"]["sign_switching"] is True
    # the model-free laws: the predicted offset is where the simulation settles
    for name in ("FSMC", "CTLC", "GTFSMC", "GTCTLC"):
        measured = step[name].e[-1]
        np.testing.assert_allclose(ev[name]["rest_offset_rad"], measured, atol=1e-6)
        assert abs(measured[1]) > 0.019  # joint 2 carries the gravity


def test_the_suggested_kv_gives_the_claimed_overshoot(paper_suite):
    """GTCTLC's K_v "for 1.32 %", run as a config of its own (the suite, not the search),
    overshoots 1.32 % on every joint; the small-signal K_v = 2ζ√K_p would give 0.78 % on
    joint 1 and 0 elsewhere, which is why it is no longer suggested for this law."""
    found = paper_suite.evidence()["GTCTLC"]["kv_for_claim"]
    assert found["target"] == 1.32
    data = tomllib.loads(shipped_config("paper").read_text())
    data["controllers"]["GTCTLC"]["kv"] = found["kv"]
    result = run_suite(parse_config(data, source=shipped_config("paper")),
                       scenarios=["step"], controllers=["GTCTLC"])
    got = [r["overshoot_pct"] for r in result.records]
    np.testing.assert_allclose(got, 1.32, atol=0.06)
    np.testing.assert_allclose(got, found["overshoot_pct"], rtol=1e-9)
    kp = np.asarray(data["controllers"]["GTCTLC"]["kp"])
    data["controllers"]["GTCTLC"]["kv"] = (2 * damping_for_overshoot(1.32) * np.sqrt(kp)).tolist()
    closed = run_suite(parse_config(data, source=shipped_config("paper")),
                       scenarios=["step"], controllers=["GTCTLC"]).records
    assert closed[0]["overshoot_pct"] == pytest.approx(0.78, abs=0.01)


def test_the_whys_hold_where_they_are_applied(paper_suite):
    """Each why labels what it predicts: GTCTLC's small-signal 1.95 % beside the run's
    6.51 %, its large-signal model (each joint alone) at 5 % on joint 1, α at its floor
    0.3 far from the target; SMC's sign argument stated for a decoupled exact model (under
    the model error SMC does overshoot); CTC's linear loop stated exact."""
    rows = paper_suite.comparison()
    why = {r["controller"]: r["why"] for r in rows if r["claim"].startswith(
        ("CTC/SMC overshoot", "GTFSMC/GTCTLC overshoot"))}
    assert "small-signal: ζ linearised at rest 0.782" in why["GTCTLC"] and "1.95" in why["GTCTLC"]
    ev = paper_suite.evidence()["GTCTLC"]
    assert 4.5 < ev["decoupled_overshoot_pct"][0] < 6.6  # the run: 6.51 %
    assert "large-signal" in why["GTCTLC"] and "falls to 0.30" in why["GTCTLC"]
    assert "exact for this law" in why["CTC"]
    assert "decoupled joints" in why["SMC"] and "cannot overshoot" not in why["SMC"]
    smc_me = [r["overshoot_pct"] for r in paper_suite.records
              if r["scenario"] == "model_error" and r["controller"] == "SMC"]
    assert max(smc_me) > 0.05  # 0.068 %: with a model error S changes sign
    assert all("SMC-sgn" not in r["controller"] for r in rows
               if not r["claim"].endswith("chattering phenomenon"))


def test_the_predictions_beside_the_disturbance_and_the_model_error(paper_suite):
    """The small-signal white-noise response of each law's loop at rest is within 35 % of
    the measured dist_rms (15 % for the linear CTC: one 10 s realisation of a response
    whose correlation time is ~0.2 s has a ~10 % spread in its RMS), and it ranks them:
    the stiff FSMC and GTFSMC move 3-9× less than CTC on joint 2 in both. The static
    offset on the perturbed plant predicts Δ e_ss to 1e-6 rad."""
    ev = paper_suite.evidence()
    records = paper_suite.records
    measured = {}
    for name in ("CTC", "SMC", "FSMC", "CTLC", "GTFSMC", "GTCTLC"):
        dist = [r["dist_rms_rad"] for r in records
                if r["scenario"] == "disturbance" and r["controller"] == name]
        tol = 0.15 if name == "CTC" else 0.35
        np.testing.assert_allclose(ev[name]["dist_rms_predicted_rad"], dist, rtol=tol)
        measured[name] = dist
        d_ess = [r["delta_steady_state_error_rad"] for r in records
                 if r["scenario"] == "model_error" and r["controller"] == name]
        predicted = np.subtract(ev[name]["rest_offset_on_plant_rad"],
                                ev[name]["rest_offset_rad"])
        np.testing.assert_allclose(predicted, d_ess, atol=1e-6)
    for name in ("FSMC", "GTFSMC"):
        for got in (measured, {n: ev[n]["dist_rms_predicted_rad"] for n in measured}):
            assert 3 < got["CTC"][1] / got[name][1] < 12


def test_the_verdicts_on_the_papers_run(paper_suite):
    rows = paper_suite.comparison()
    records = [r for r in paper_suite.records if r["scenario"] == "step"]
    ctc = [r["overshoot_pct"] for r in records if r["controller"] == "CTC"]
    assert len(ctc) == 3 and all(abs(v - 6.44) <= 0.1 for v in ctc)
    assert _verdict(rows, "CTC/SMC overshoot", "CTC") == "reproduced"
    assert _verdict(rows, "CTC/SMC overshoot", "SMC") == "not reproduced"
    # a model-free law holds gravity only with an offset: never e_ss = 0 on joint 2
    assert _verdict(rows, "GTFSMC/GTCTLC steady", "GTFSMC") == "not reproduced"
    why = next(r["why"] for r in rows if r["claim"].startswith("GTFSMC/GTCTLC steady")
               and r["controller"] == "GTCTLC")
    assert "predicted static offset" in why and "0.02" in why
    need = next(r["why"] for r in rows if r["claim"].startswith("GTFSMC/GTCTLC overshoot")
                and r["controller"] == "GTCTLC")
    # ζ for 1.32 %: −ln 0.0132/√(π² + ln² 0.0132) = 0.80924 (by hand)
    assert "ζ = 0.8092" in need
    # every claim of figs. 8-14 and the conclusion, each with its verdict by hand
    assert {(r["claim"], r["controller"]): r["verdict"] for r in rows} \
        == verdicts_by_hand(paper_suite.records)
    assert {r["source"] for r in rows} == {"figs. 8-10", "figs. 11-13", "fig. 14", "conclusion"}
    # GTCTLC under the disturbance: 7.01 mrad on joint 1 against SMC's 6.93
    assert _verdict(rows, "GTFSMC/GTCTLC reject", "GTCTLC vs SMC") == "not reproduced"
    assert _verdict(rows, "GTFSMC/GTCTLC reject", "GTFSMC vs SMC") == "reproduced"
    assert _verdict(rows, "GTFSMC/GTCTLC solved the chattering", "GTFSMC") == "reproduced"


# ------------------------------------------- verdicts by hand (issue 16's, on these rules)
GT, BASE = ("GTFSMC", "GTCTLC"), ("CTC", "SMC")
FUZZY = ("FSMC", "CTLC", "GTFSMC", "GTCTLC")
SIX = ("CTC", "SMC", "FSMC", "CTLC", "GTFSMC", "GTCTLC")
_VERDICT = {True: "reproduced", False: "not reproduced"}


def verdicts_by_hand(records: list[dict], reference: str = "SMC-sgn"
                     ) -> dict[tuple[str, str], str]:
    """(claim, controller) → verdict: the claim modules' docstring rules applied by hand
    to records in which every controller ran every scenario there is and none diverged
    (names = families, but for the sign-switching reference), for a 1 rad step."""
    def vals(name, key, scenario="step"):
        return [r[key] for r in records if r["controller"] == name and r["scenario"] == scenario]

    def flags(name):
        return {f for r in records if r["controller"] == name and r["scenario"] == "step"
                for f in r["flags"]}

    ran = {s: [n for n in SIX if vals(n, "joint", s)] for s in ("step", "disturbance",
                                                              "model_error")}
    names = ran["step"]
    gt, base = [n for n in GT if n in names], [n for n in BASE if n in names]
    out = {}
    for group, target, who in ((base, 6.44, "CTC/SMC"), (gt, 1.32, "GTFSMC/GTCTLC")):
        for c in group:
            out[f"{who} overshoot ≈ {target} %", c] = _VERDICT[
                all(abs(v - target) <= 0.5 for v in vals(c, "overshoot_pct"))]
    for g in gt:
        for b in base:
            pair = f"{g} vs {b}"
            out["gain-tuned overshoot below CTC/SMC", pair] = _VERDICT[
                max(vals(g, "overshoot_pct")) < min(vals(b, "overshoot_pct"))]
    for claim, members in (("about the same rise time (the four fuzzy laws)",
                            [n for n in FUZZY if n in names]),
                           ("about the same rise time (the sentence's four: GTCTLC, GTFSMC, "
                            "CTC, SMC)", gt + base)):
        rises = [vals(n, "rise_time_s") for n in members]
        median = [float(np.median(col)) for col in zip(*rises, strict=True)]
        out[claim, ", ".join(members)] = _VERDICT[all(
            abs(v / m - 1) <= 0.25 for row in rises for v, m in zip(row, median, strict=True))]
    for c in gt:
        out["GTFSMC/GTCTLC steady-state error 0", c] = _VERDICT[
            all(abs(v) <= 1e-5 for v in vals(c, "steady_state_error_rad"))]
        out["GTFSMC/GTCTLC RMS error 0", c] = _VERDICT[
            all(abs(v) <= 1e-5 for v in vals(c, "post_transient_rms_rad"))]
    for c in base:
        out["CTC/SMC steady-state error -1.6e-05 rad", c] = _VERDICT[
            all(v < 0 and 1.6e-5 / 3 <= -v <= 4.8e-5 for v in vals(c, "steady_state_error_rad"))]
    for g in gt:
        for b in base:
            pair = f"{g} vs {b}"
            for claim, key, f in (("gain-tuned RMS error below CTC/SMC", "rms_error_rad", float),
                                  ("gain-tuned steady-state error below CTC/SMC",
                                   "steady_state_error_rad", abs)):
                out[claim, pair] = _VERDICT[all(f(a) < f(z) for a, z in zip(
                    vals(g, key), vals(b, key), strict=True))]
    out.update(_robust_by_hand(vals, flags, ran, reference))
    return out


def _robust_by_hand(vals, flags, ran, reference):
    out = {}
    dist = ran["disturbance"]
    for c in dist:
        out["fluctuations in the responses under the disturbance", c] = _VERDICT[
            any(v >= 0.005 for v in vals(c, "dist_peak_rad", "disturbance"))]
    better = "GTFSMC/GTCTLC reject the disturbance better than CTC/SMC"
    for g in (n for n in GT if n in dist):
        for b in (n for n in BASE if n in dist):
            out[better, f"{g} vs {b}"] = _VERDICT[all(a < z for a, z in zip(
                vals(g, "dist_rms_rad", "disturbance"), vals(b, "dist_rms_rad", "disturbance"),
                strict=True))]
    for c in (n for n in BASE if n in ran["step"]):
        out["CTC/SMC work very well when all parameters are known", c] = _VERDICT[
            not flags(c) and all(abs(v) <= 1e-3 for v in vals(c, "steady_state_error_rad"))]
    me = ran["model_error"]
    worst = {c: max(vals(c, "delta_rms_error_rad", "model_error")) for c in me}
    for g in (n for n in GT if n in me):
        for o in (n for n in ("CTC", "SMC", "FSMC") if n in me):
            out["GTFSMC/GTCTLC more robust to model error than CTC, SMC, FSMC",
                f"{g} vs {o}"] = _VERDICT[worst[g] < worst[o]]
    ref = {k: vals(reference, k) for k in ("transient_torque_d2_rms", "torque_d2_rms")}
    for g in (n for n in GT if n in ran["step"]):
        if not ref["torque_d2_rms"] or "chattering" not in flags(reference):
            verdict = "n/a"
        else:
            verdict = _VERDICT["chattering" not in flags(g) and all(
                a / z <= 0.01 for k in ref for a, z in zip(vals(g, k), ref[k], strict=True))]
        out["GTFSMC/GTCTLC solved the chattering phenomenon", g] = verdict
        out["the fuzzy estimate replaces the nonlinear equivalent part", g] = "reproduced"
    for g in (n for n in GT if n in dist and n in me):
        for b in (n for n in BASE if n in dist and n in me):
            pair = f"{g} vs {b}"
            rms = all(a < z for a, z in zip(vals(g, "rms_error_rad"), vals(b, "rms_error_rad"),
                                            strict=True))
            out["overall performance improved over CTC and SMC", pair] = _VERDICT[
                rms and out[better, pair] == "reproduced" and worst[g] < worst[b]]
    out["CTC, CTLC, SMC, FSMC are sensitive to the gain updating factor", "—"] = "n/a"
    return out


#: Records where every claim holds: per controller (step overshoot, rise, e_ss, RMS,
#: RMS after settling, transient Δ²τ; disturbance dist_rms, dist_peak; model-error Δ RMS).
PAPER_LIKE = {
    "CTC": (6.6, 0.30, -1.6e-5, 0.20, 1e-6, 1e-3, 0.012, 0.03, 0.04),
    "SMC": (6.2, 0.32, -2e-5, 0.21, 1e-6, 2e-3, 0.008, 0.02, 0.04),
    "FSMC": (0.0, 0.30, 0.02, 0.18, 0.02, 0.5, 0.003, 0.008, 0.02),
    "CTLC": (3.0, 0.31, 0.02, 0.19, 0.02, 0.2, 0.006, 0.015, 0.03),
    "GTFSMC": (1.4, 0.29, 0.0, 0.15, 0.0, 0.4, 0.0025, 0.008, 0.01),
    "GTCTLC": (1.2, 0.31, -4e-6, 0.16, 2e-6, 0.2, 0.007, 0.018, 0.012),
    # the reference: it would break the rise time, the disturbance and model-error claims
    "SMC-sgn": (0.0, 0.6, 0.0, 0.3, 1e-3, 300.0, 0.001, 0.004, 0.005),
}


def _paper_like(changes: dict | None = None) -> list[dict]:
    """Records where every claim holds (two joints each), then ``changes``:
    (scenario, controller, joint index, key) → value."""
    records = []
    for name, (os_, tr, ss, rms, post, d2, dist, peak, d_rms) in PAPER_LIKE.items():
        ref = name == "SMC-sgn"
        for j in range(2):
            health = {"status": "flagged" if ref else "ok",
                      "flags": ["saturated", "chattering"] if ref else []}
            base = {"controller": name, "joint": f"j{j}", "effort": 100.0}
            records += [
                {"scenario": "step", **base, "overshoot_pct": os_ - 0.1 * j,
                 "rise_time_s": tr, "steady_state_error_rad": ss * (1 - 0.5 * j),
                 "rms_error_rad": rms, "post_transient_rms_rad": post,
                 "transient_torque_d2_rms": d2, "torque_d2_rms": d2 / 1e4 if not ref else 350,
                 **health},
                # step metrics of a noise-driven run are wild: they must not count
                {"scenario": "disturbance", **base, "overshoot_pct": 50.0, "rise_time_s": 9.0,
                 "steady_state_error_rad": 1.0, "dist_rms_rad": dist, "dist_peak_rad": peak,
                 **health},
                {"scenario": "model_error", **base, "overshoot_pct": 40.0,
                 "delta_rms_error_rad": d_rms * (1 - 0.2 * j), **health}]
    for (scenario, name, j, key), value in (changes or {}).items():
        next(r for r in records if (r["scenario"], r["controller"], r["joint"])
             == (scenario, name, f"j{j}"))[key] = value
    return records


def _verdicts(records):
    return {(r["claim"], r["controller"]): r["verdict"] for r in compare_with_paper(
        records, families={n: "SMC" if n == "SMC-sgn" else n for n in PAPER_LIKE},
        references=["SMC-sgn"])}


#: The rows made false per case, just past the rule's boundary.
OVERALL = "overall performance improved over CTC and SMC"
FALSE_ONES = {
    "gt overshoot 1.83 %": ({("step", "GTCTLC", 1, "overshoot_pct"): 1.83},
                            {("GTFSMC/GTCTLC overshoot ≈ 1.32 %", "GTCTLC")}),
    "gt overshoot 0.81 %": ({("step", "GTFSMC", 0, "overshoot_pct"): 0.81},
                            {("GTFSMC/GTCTLC overshoot ≈ 1.32 %", "GTFSMC")}),
    "ctc overshoot 6.95 %": ({("step", "CTC", 0, "overshoot_pct"): 6.95},
                             {("CTC/SMC overshoot ≈ 6.44 %", "CTC")}),
    "smc overshoot 0 %": ({("step", "SMC", 0, "overshoot_pct"): 0.0},
                          {("CTC/SMC overshoot ≈ 6.44 %", "SMC"),
                           ("gain-tuned overshoot below CTC/SMC", "GTFSMC vs SMC"),
                           ("gain-tuned overshoot below CTC/SMC", "GTCTLC vs SMC")}),
    # the fuzzy set's joint-1 median becomes (0.30 + 0.31)/2 = 0.305 s: 0.39 s is 28 % slow
    "rise time 28 % slow": ({("step", "GTFSMC", 0, "rise_time_s"): 0.39},
                            {("about the same rise time (the four fuzzy laws)",
                              "FSMC, CTLC, GTFSMC, GTCTLC")}),
    "gt steady error -1.1e-5": ({("step", "GTFSMC", 1, "steady_state_error_rad"): -1.1e-5},
                                {("GTFSMC/GTCTLC steady-state error 0", "GTFSMC"),
                                 ("gain-tuned steady-state error below CTC/SMC", "GTFSMC vs CTC"),
                                 ("gain-tuned steady-state error below CTC/SMC",
                                  "GTFSMC vs SMC")}),
    "baseline steady error 5e-5": ({("step", "CTC", 1, "steady_state_error_rad"): -5e-5},
                                   {("CTC/SMC steady-state error -1.6e-05 rad", "CTC")}),
    "baseline steady error of the wrong sign": (
        {("step", "SMC", 1, "steady_state_error_rad"): 1.6e-5},
        {("CTC/SMC steady-state error -1.6e-05 rad", "SMC")}),
    "gt RMS after settling 2e-5": ({("step", "GTCTLC", 0, "post_transient_rms_rad"): 2e-5},
                                   {("GTFSMC/GTCTLC RMS error 0", "GTCTLC")}),
    "gt RMS error above CTC's on one joint": (
        {("step", "GTFSMC", 1, "rms_error_rad"): 0.205},
        {("gain-tuned RMS error below CTC/SMC", "GTFSMC vs CTC"), (OVERALL, "GTFSMC vs CTC")}),
    "gt |e_ss| above CTC's on joint 2": (
        {("step", "GTCTLC", 1, "steady_state_error_rad"): -9e-6},  # CTC's is 8e-6
        {("gain-tuned steady-state error below CTC/SMC", "GTCTLC vs CTC")}),
    "no visible fluctuation": ({("disturbance", "FSMC", j, "dist_peak_rad"): 0.004
                                for j in (0, 1)},
                               {("fluctuations in the responses under the disturbance",
                                 "FSMC")}),
    "gtctlc moves more than smc under noise": (
        {("disturbance", "GTCTLC", 0, "dist_rms_rad"): 0.009},  # SMC 0.008, CTC 0.012
        {("GTFSMC/GTCTLC reject the disturbance better than CTC/SMC", "GTCTLC vs SMC"),
         (OVERALL, "GTCTLC vs SMC")}),
    "ctc flagged on the step": ({("step", "CTC", 0, "flags"): ["saturated"]},
                                {("CTC/SMC work very well when all parameters are known",
                                  "CTC")}),
    "smc's offset 0.2 % of the step": (
        {("step", "SMC", 0, "steady_state_error_rad"): -2e-3},
        {("CTC/SMC work very well when all parameters are known", "SMC"),
         ("CTC/SMC steady-state error -1.6e-05 rad", "SMC")}),
    "gtfsmc degrades more than fsmc": (
        {("model_error", "GTFSMC", 0, "delta_rms_error_rad"): 0.021},  # FSMC's worst 0.02
        {("GTFSMC/GTCTLC more robust to model error than CTC, SMC, FSMC", "GTFSMC vs FSMC")}),
    "gtctlc 1.3 % as rough as the reference": (
        {("step", "GTCTLC", 0, "transient_torque_d2_rms"): 4.0},  # 4/300
        {("GTFSMC/GTCTLC solved the chattering phenomenon", "GTCTLC")}),
    "gtfsmc flagged chattering": ({("step", "GTFSMC", 1, "flags"): ["chattering"]},
                                  {("GTFSMC/GTCTLC solved the chattering phenomenon",
                                    "GTFSMC")}),
}


def test_known_true_records_reproduce_every_claim():
    records = _paper_like()
    got = _verdicts(records)
    assert got == verdicts_by_hand(records)
    assert {v for k, v in got.items() if k[1] != "—"} == {"reproduced"}
    # overshoot 2 + 2, below 4, rise 2 sets, e_ss 0 and RMS 0 2 + 2, baseline e_ss 2, RMS
    # and e_ss below 4 + 4; fluctuations 6, disturbance 4, very well 2, model error 6,
    # chattering 2, overall 4, model-free 2, sensitivity 1
    assert len(got) == 2 + 2 + 4 + 2 + 4 + 2 + 8 + 6 + 4 + 2 + 6 + 2 + 4 + 2 + 1


@pytest.mark.parametrize("changes, false", FALSE_ONES.values(), ids=FALSE_ONES.keys())
def test_known_false_records_refute_exactly_those_rows(changes, false):
    records = _paper_like(changes)
    got = _verdicts(records)
    assert got == verdicts_by_hand(records)
    assert {k for k, v in got.items() if v == "not reproduced"} == false


def test_chattering_needs_a_reference_that_chatters():
    quiet = _paper_like({("step", "SMC-sgn", j, "flags"): [] for j in (0, 1)})
    got = _verdicts(quiet)
    assert got == verdicts_by_hand(quiet)
    assert got[("GTFSMC/GTCTLC solved the chattering phenomenon", "GTFSMC")] == "n/a"
    rows = compare_with_paper(_paper_like())  # no reference named: n/a, and it says why
    chat = [r for r in rows if r["claim"].endswith("chattering phenomenon")]
    assert {r["verdict"] for r in chat} == {"n/a"} and "no sign-switching SMC" in chat[0]["why"]


def test_a_law_that_needed_the_model_would_not_replace_it(monkeypatch):
    from gtctlc.analysis.claim_rows import Context

    monkeypatch.setattr(Context, "uses_model", lambda self, name: True)
    got = _verdicts(_paper_like())
    assert got[("the fuzzy estimate replaces the nonlinear equivalent part", "GTCTLC")] \
        == "not reproduced"


def test_a_suite_without_the_step_still_judges_the_disturbance():
    """--scenarios disturbance: the disturbance claims are judged on the disturbance runs
    (against their twins); the step claims have no step run to read: n/a."""
    records = [r for r in _paper_like() if r["scenario"] == "disturbance"]
    got = _verdicts(records)
    assert got[("GTFSMC/GTCTLC reject the disturbance better than CTC/SMC", "GTFSMC vs CTC")] \
        == "reproduced"
    assert got[("fluctuations in the responses under the disturbance", "FSMC")] == "reproduced"
    assert got[("CTC/SMC overshoot ≈ 6.44 %", "—")] == "n/a"
    assert got[("GTFSMC/GTCTLC solved the chattering phenomenon", "—")] == "n/a"


def test_a_sine_reference_gets_no_step_model_and_every_verdict_n_a():
    data = tomllib.loads(shipped_config("paper").read_text())
    data["reference"] = {"kind": "sines", "sines": [{"amplitude": 0.2, "frequency": 0.5}]}
    data["simulation"]["duration"] = 0.3
    result = run_suite(parse_config(data, source=shipped_config("paper")),
                       controllers=["CTC", "GTCTLC"])
    assert {r["verdict"] for r in result.comparison()} == {"n/a"}
    ev = result.evidence()["GTCTLC"]
    assert "alpha_min" in ev and "decoupled_overshoot_pct" not in ev and "kv_for_claim" not in ev
