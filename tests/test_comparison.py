"""The comparison with the paper: claims judged by family, not by display name."""

from __future__ import annotations

import copy
import math
import tomllib

import pytest

from gtctlc.config import load_config, parse_config, shipped_config
from gtctlc.output.comparison import compare_with_paper
from gtctlc.study.suite import run_suite

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")


def _records(overshoot: dict[str, float]) -> list[dict]:
    return [{"scenario": "step", "controller": name, "joint": "j1", "overshoot_pct": os_,
             "rise_time_s": 0.3, "steady_state_error_rad": 0.0}
            for name, os_ in overshoot.items()]


def test_a_renamed_ctc_is_judged_as_a_ctc():
    records = _records({"fast CTC": 6.5, "SMC": 6.0, "GTFSMC": 1.0, "GTCTLC": 1.2})
    families = {"fast CTC": "CTC", "SMC": "SMC", "GTFSMC": "GTFSMC", "GTCTLC": "GTCTLC"}
    rows = {r["claim"]: r for r in compare_with_paper(records, families=families)}
    base = rows["CTC/SMC overshoot ≈ 6.44 %"]
    assert base["ours"] == "fast CTC 6.5 %, SMC 6 %" and base["supported"] is True
    assert rows["gain-tuned overshoot below CTC/SMC"]["supported"] is True
    # by display name alone the renamed CTC is not a CTC
    by_name = {r["claim"]: r for r in compare_with_paper(records)}
    assert by_name["CTC/SMC overshoot ≈ 6.44 %"]["ours"] == "SMC 6 %"


def test_a_missing_family_is_not_applicable():
    rows = compare_with_paper(_records({"GTFSMC": 1.0}), families={"GTFSMC": "GTFSMC"})
    assert [r["supported"] for r in rows] == [True, None, None, None, True, None]


def test_a_suite_with_a_renamed_ctc_reports_it(tmp_path):
    data = tomllib.loads(shipped_config("paper").read_text())
    controllers = copy.deepcopy(data["controllers"])
    controllers["CTC fast"] = {"type": "CTC", **controllers.pop("CTC")}
    controllers["order"] = ["CTC fast", "SMC", "GTFSMC", "GTCTLC"]
    data["controllers"] = controllers
    data["simulation"]["duration"] = 0.2
    data["scenarios"]["disturbance"]["signal_controller"] = "CTC fast"
    cfg = parse_config(data, source=shipped_config("paper"))
    result = run_suite(cfg, scenarios=["step"])
    assert result.families["CTC fast"] == "CTC"
    rows = compare_with_paper(result.records, families=result.families)
    claim = next(r for r in rows if r["claim"] == "CTC/SMC overshoot ≈ 6.44 %")
    assert claim["ours"].startswith("CTC fast ")
    assert claim["supported"] is verdicts_by_hand(result.records, result.families)[1]


def test_paper_claims_are_not_judged_on_a_sine_reference():
    cfg = load_config("paper").with_duration(0.2)
    records = run_suite(cfg, scenarios=["step"]).records
    judged = [r["supported"] for r in compare_with_paper(records)]
    assert judged == verdicts_by_hand(records) and None not in judged
    assert all(r["supported"] is None
               for r in compare_with_paper(records, reference_kind="sine"))


# ---------------------------------------------------------------------- verdicts
GT, BASE = ("GTFSMC", "GTCTLC"), ("CTC", "SMC")


def verdicts_by_hand(records: list[dict], families: dict | None = None) -> list[bool]:
    """The six claims' rules (the module docstring) applied to step records with every
    role present: the worst joint (largest |value|) of each controller."""
    fam = families or {r["controller"]: r["controller"] for r in records}

    def worst(roles, key):
        out = []
        for c in dict.fromkeys(r["controller"] for r in records):
            vals = [r[key] for r in records if r["controller"] == c
                    and r["scenario"] == "step" and fam[c] in roles
                    and r[key] is not None and not math.isnan(r[key])]
            out += [max(vals, key=abs)] if vals else []
        return out

    os_gt, os_base = worst(GT, "overshoot_pct"), worst(BASE, "overshoot_pct")
    tr_gt, tr_base = worst(GT, "rise_time_s"), worst(BASE, "rise_time_s")
    mean_tr = sum(tr_base) / len(tr_base)
    return [all(v <= 2.64 for v in os_gt), all(abs(v - 6.44) <= 1.0 for v in os_base),
            max(os_gt) < min(os_base), all(abs(v - mean_tr) <= 0.25 * mean_tr for v in tr_gt),
            all(abs(v) <= 1e-5 for v in worst(GT, "steady_state_error_rad")),
            all(abs(v) <= 1e-4 for v in worst(BASE, "steady_state_error_rad"))]


def _paper_like(changes: dict | None = None) -> list[dict]:
    """Step records where every claim holds (two joints each), then ``changes``:
    (controller, joint index, key) → value; disturbance records with wild values that
    must not count."""
    base = {"CTC": (6.5, 0.30, -1.6e-5), "SMC": (6.0, 0.32, 2e-5),
            "GTFSMC": (1.3, 0.29, 0.0), "GTCTLC": (1.1, 0.35, -4e-6)}
    records = [{"scenario": "step", "controller": name, "joint": f"j{j}",
                "overshoot_pct": os_ * (1 - 0.1 * j), "rise_time_s": tr,
                "steady_state_error_rad": ss * (1 - 0.5 * j)}
               for name, (os_, tr, ss) in base.items() for j in range(2)]
    for (name, j, key), value in (changes or {}).items():
        next(r for r in records if r["controller"] == name and r["joint"] == f"j{j}")[key] = value
    return records + [{**r, "scenario": "disturbance", "overshoot_pct": 50.0,
                       "rise_time_s": 9.0, "steady_state_error_rad": 1.0} for r in records]


#: The claims (indices) made false per case, at or just past the rule's boundary (with
#: claims 0 and 1 true, claim 2 holds: it can only fail beside one of them).
FALSE_ONES = {
    "gt overshoot 2.65 %": ({("GTCTLC", 1, "overshoot_pct"): 2.65}, {0}),
    "ctc overshoot 7.45 %": ({("CTC", 0, "overshoot_pct"): 7.45}, {1}),
    "smc overshoot 5.43 % on its worst joint": ({("SMC", 0, "overshoot_pct"): 5.43,
                                                 ("SMC", 1, "overshoot_pct"): 5.43}, {1}),
    "gt above the smallest baseline": ({("GTFSMC", 0, "overshoot_pct"): 6.1}, {0, 2}),
    "rise time 26 % slow": ({("GTFSMC", 0, "rise_time_s"): 0.31 * 1.26,
                             ("GTFSMC", 1, "rise_time_s"): 0.31 * 1.26}, {3}),
    "rise time 26 % fast": ({("GTCTLC", 0, "rise_time_s"): 0.31 * 0.74,
                             ("GTCTLC", 1, "rise_time_s"): 0.31 * 0.74}, {3}),
    "gt steady error -1.1e-5": ({("GTFSMC", 1, "steady_state_error_rad"): -1.1e-5}, {4}),
    "baseline steady error 1.1e-4": ({("CTC", 1, "steady_state_error_rad"): 1.1e-4}, {5}),
}


def test_known_true_records_support_every_claim():
    records = _paper_like()
    assert [r["supported"] for r in compare_with_paper(records)] == [True] * 6
    assert verdicts_by_hand(records) == [True] * 6
    edge = _paper_like({("GTCTLC", 0, "overshoot_pct"): 2.64,
                        ("CTC", 0, "overshoot_pct"): 7.43, ("SMC", 0, "overshoot_pct"): 5.45,
                        ("GTFSMC", 0, "steady_state_error_rad"): 1e-5,
                        ("CTC", 0, "steady_state_error_rad"): -1e-4})
    assert [r["supported"] for r in compare_with_paper(edge)] == [True] * 6


@pytest.mark.parametrize("changes, false", FALSE_ONES.values(), ids=FALSE_ONES.keys())
def test_known_false_records_refute_exactly_those_claims(changes, false):
    records = _paper_like(changes)
    got = [r["supported"] for r in compare_with_paper(records)]
    assert got == verdicts_by_hand(records)
    assert got == [i not in false for i in range(6)]
