"""The comparison with the paper: claims judged by family, not by display name."""

from __future__ import annotations

import copy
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
    assert claim["ours"].startswith("CTC fast ") and claim["supported"] is not None


def test_paper_claims_are_not_judged_on_a_sine_reference():
    cfg = load_config("paper").with_duration(0.2)
    records = run_suite(cfg, scenarios=["step"]).records
    assert any(r["supported"] is not None for r in compare_with_paper(records))
    assert all(r["supported"] is None
               for r in compare_with_paper(records, reference_kind="sine"))
