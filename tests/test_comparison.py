"""The comparison with the paper: two-sided rules judged per controller and by family,
only for the paper's experiment, with a ``why`` computed from the run."""

from __future__ import annotations

import copy
import math
import tomllib

import numpy as np
import pytest

from gtctlc.config import load_config, parse_config, shipped_config
from gtctlc.controllers.ctc import damping_for_overshoot, overshoot_for_damping
from gtctlc.errors import ConfigError
from gtctlc.output.comparison import compare_with_paper, comparison_markdown
from gtctlc.output.paper_evidence import paper_evidence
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
    below = {r["controller"]: r["verdict"] for r in rows if r["claim"].startswith("gain-tuned")}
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


def test_rise_time_against_the_median_of_every_controller():
    rises = {"CTC": 0.40, "SMC": 0.70, "FSMC": 0.35, "GTFSMC": 0.45}  # median 0.425 s
    rows = compare_with_paper(_records({n: {"rise_time_s": v} for n, v in rises.items()}))
    got = {r["controller"]: r["verdict"] for r in rows if r["claim"] == "about the same rise time"}
    # 0.7/0.425 − 1 = +65 %, 0.35/0.425 − 1 = −17.6 %, the others within ±6 %
    assert got == {"CTC": "reproduced", "SMC": "not reproduced", "FSMC": "reproduced",
                   "GTFSMC": "reproduced"}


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
    ev = paper_evidence(paper_suite)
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
    # the model-free laws: the predicted offset is where the simulation settles
    for name in ("FSMC", "CTLC", "GTFSMC", "GTCTLC"):
        measured = step[name].e[-1]
        np.testing.assert_allclose(ev[name]["rest_offset_rad"], measured, atol=1e-6)
        assert abs(measured[1]) > 0.019  # joint 2 carries the gravity


def test_the_verdicts_on_the_papers_step(paper_suite):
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
    # ζ for 1.32 %: −ln 0.0132/√(π² + ln² 0.0132) = 0.80924 (by hand), K_v = 2ζ√K_p
    assert "ζ = 0.8092" in need
    kp = load_config("paper").controller("GTCTLC").gains["kp"]
    assert f"{2 * 0.809244 * math.sqrt(kp[0]):.4g}" in need


# ------------------------------------------- verdicts by hand (issue 16's, on these rules)
GT, BASE = ("GTFSMC", "GTCTLC"), ("CTC", "SMC")
_VERDICT = {True: "reproduced", False: "not reproduced"}


def verdicts_by_hand(records: list[dict]) -> dict[tuple[str, str], str]:
    """(claim, controller) → verdict: the module docstring's rules applied by hand to
    step records in which every controller ran and none diverged (names = families)."""
    step = [r for r in records if r["scenario"] == "step"]
    names = list(dict.fromkeys(r["controller"] for r in step))

    def vals(name, key):
        return [r[key] for r in step if r["controller"] == name]

    out = {}
    for group, target, who in ((BASE, 6.44, "CTC/SMC"), (GT, 1.32, "GTFSMC/GTCTLC")):
        for c in (n for n in names if n in group):
            out[f"{who} overshoot ≈ {target} %", c] = _VERDICT[
                all(abs(v - target) <= 0.5 for v in vals(c, "overshoot_pct"))]
    for g in (n for n in names if n in GT):
        for b in (n for n in names if n in BASE):
            out["gain-tuned overshoot below CTC/SMC", f"{g} vs {b}"] = _VERDICT[
                max(vals(g, "overshoot_pct")) < min(vals(b, "overshoot_pct"))]
    joints = len(vals(names[0], "rise_time_s"))
    median = [sorted(vals(n, "rise_time_s")[j] for n in names) for j in range(joints)]
    median = [(m[(len(m) - 1) // 2] + m[len(m) // 2]) / 2 for m in median]
    for c in names:
        out["about the same rise time", c] = _VERDICT[all(
            abs(v / m - 1) <= 0.25 for v, m in zip(vals(c, "rise_time_s"), median, strict=True))]
    for c in (n for n in names if n in GT):
        out["GTFSMC/GTCTLC steady-state error 0", c] = _VERDICT[
            all(abs(v) <= 1e-5 for v in vals(c, "steady_state_error_rad"))]
    for c in (n for n in names if n in BASE):
        out["CTC/SMC steady-state error -1.6e-05 rad", c] = _VERDICT[
            all(v < 0 and 1.6e-5 / 3 <= -v <= 4.8e-5 for v in vals(c, "steady_state_error_rad"))]
    return out


def _paper_like(changes: dict | None = None) -> list[dict]:
    """Step records where every claim holds (two joints each), then ``changes``:
    (controller, joint index, key) → value; disturbance records with wild values that
    must not count."""
    base = {"CTC": (6.6, 0.30, -1.6e-5), "SMC": (6.2, 0.32, -2e-5),
            "GTFSMC": (1.4, 0.29, 0.0), "GTCTLC": (1.2, 0.31, -4e-6)}
    records = [{"scenario": "step", "controller": name, "joint": f"j{j}",
                "overshoot_pct": os_ - 0.1 * j, "rise_time_s": tr,
                "steady_state_error_rad": ss * (1 - 0.5 * j), "status": "ok"}
               for name, (os_, tr, ss) in base.items() for j in range(2)]
    for (name, j, key), value in (changes or {}).items():
        next(r for r in records if r["controller"] == name and r["joint"] == f"j{j}")[key] = value
    return records + [{**r, "scenario": "disturbance", "overshoot_pct": 50.0,
                       "rise_time_s": 9.0, "steady_state_error_rad": 1.0} for r in records]


#: The rows made false per case, just past the rule's boundary.
FALSE_ONES = {
    "gt overshoot 1.83 %": ({("GTCTLC", 1, "overshoot_pct"): 1.83},
                            {("GTFSMC/GTCTLC overshoot ≈ 1.32 %", "GTCTLC")}),
    "gt overshoot 0.81 %": ({("GTFSMC", 0, "overshoot_pct"): 0.81},
                            {("GTFSMC/GTCTLC overshoot ≈ 1.32 %", "GTFSMC")}),
    "ctc overshoot 6.95 %": ({("CTC", 0, "overshoot_pct"): 6.95},
                             {("CTC/SMC overshoot ≈ 6.44 %", "CTC")}),
    "smc overshoot 0 %": ({("SMC", 0, "overshoot_pct"): 0.0},
                          {("CTC/SMC overshoot ≈ 6.44 %", "SMC"),
                           ("gain-tuned overshoot below CTC/SMC", "GTFSMC vs SMC"),
                           ("gain-tuned overshoot below CTC/SMC", "GTCTLC vs SMC")}),
    # joint 1's median becomes (0.31 + 0.32)/2 = 0.315 s: 0.40 s is 27 % slow
    "rise time 27 % slow": ({("GTFSMC", 0, "rise_time_s"): 0.40},
                            {("about the same rise time", "GTFSMC")}),
    "gt steady error -1.1e-5": ({("GTFSMC", 1, "steady_state_error_rad"): -1.1e-5},
                                {("GTFSMC/GTCTLC steady-state error 0", "GTFSMC")}),
    "baseline steady error 5e-5": ({("CTC", 1, "steady_state_error_rad"): -5e-5},
                                   {("CTC/SMC steady-state error -1.6e-05 rad", "CTC")}),
    "baseline steady error of the wrong sign": (
        {("SMC", 1, "steady_state_error_rad"): 1.6e-5},
        {("CTC/SMC steady-state error -1.6e-05 rad", "SMC")}),
}


def _verdicts(records):
    return {(r["claim"], r["controller"]): r["verdict"] for r in compare_with_paper(records)}


def test_known_true_records_reproduce_every_claim():
    records = _paper_like()
    assert set(_verdicts(records).values()) == {"reproduced"}
    assert _verdicts(records) == verdicts_by_hand(records)
    assert len(_verdicts(records)) == 2 + 2 + 4 + 4 + 2 + 2


@pytest.mark.parametrize("changes, false", FALSE_ONES.values(), ids=FALSE_ONES.keys())
def test_known_false_records_refute_exactly_those_rows(changes, false):
    records = _paper_like(changes)
    got = _verdicts(records)
    assert got == verdicts_by_hand(records)
    assert {k for k, v in got.items() if v == "not reproduced"} == false
