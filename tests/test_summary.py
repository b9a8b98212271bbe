"""The per-scenario summary and number formatting shared by console, report and Jupyter."""

from __future__ import annotations

import math

import pytest

from gtctlc.analysis.metrics import METRIC_KEYS, PAIRED_KEYS
from gtctlc.config.scenario_registry import registered_scenarios
from gtctlc.output.html import Column, number, table
from gtctlc.output.summary import (
    RESOLUTION,
    SUMMARY_KEYS,
    is_tracking,
    scenario_summary,
    summary_cell,
    summary_columns,
    summary_html,
    summary_text,
)


@pytest.mark.parametrize(("value", "resolution", "text"), [
    (1.745e-11, RESOLUTION["overshoot_pct"], "0"),  # numerical dust, not overshoot
    (2.9e-15, RESOLUTION["steady_state_error_rad"], "0"),
    (-1.6e-5, RESOLUTION["steady_state_error_rad"], "-1.6e-05"),
    (6.4412345, 1e-3, "6.441"),
    (0.123456, 0.0, "0.1235"),
    (12345.678, 0.0, "1.235e+04"),
    (math.nan, 0.0, "—"),
    (math.inf, 0.0, "∞"),
    (True, 0.0, "yes"),
    (7, 0.0, "7"),
    ("ok", 0.0, "ok"),
    (None, 0.0, ""),
])
def test_number(value, resolution, text):
    assert number(value, resolution=resolution) == text


def _records():
    rows = []
    for controller, scale, status in (("CTC", 1.0, "ok"), ("SMC", 2.0, "diverged")):
        for j, joint in enumerate(("j1", "j2", "j3")):
            rows.append({"scenario": "step", "controller": controller, "joint": joint,
                         "overshoot_pct": scale * (j + 1) if j != 1 else math.nan,
                         "rise_time_s": 0.1 * scale * (3 - j),
                         "settling_time_s": 0.5 + j,
                         "steady_state_error_rad": (-1) ** j * 1e-3 * (j + 1) * scale,
                         "rms_error_rad": [0.02, 0.05, 0.01][j] * scale,
                         "status": status if j == 2 else "ok"})
    rows.append({**rows[0], "scenario": "disturbance"})
    return rows


def test_each_cell_is_the_worst_joint_and_names_it():
    rows = scenario_summary(_records(), "step")
    assert [r["controller"] for r in rows] == ["CTC", "SMC"]
    ctc, smc = rows
    assert ctc["overshoot_pct"] == 3.0 and ctc["overshoot_pct_joint"] == "j3"  # NaN skipped
    assert ctc["rise_time_s"] == pytest.approx(0.3) and ctc["rise_time_s_joint"] == "j1"
    assert ctc["settling_time_s"] == 2.5 and ctc["settling_time_s_joint"] == "j3"
    # the largest |e_ss|, its sign kept: +3e-3 on j3 beats −2e-3 on j2
    assert ctc["steady_state_error_rad"] == pytest.approx(3e-3)
    assert ctc["steady_state_error_rad_joint"] == "j3"
    assert smc["steady_state_error_rad"] == pytest.approx(6e-3)
    assert ctc["rms_error_rad"] == 0.05 and ctc["rms_error_rad_joint"] == "j2"
    assert ctc["status"] == ctc["health"] == "ok" and smc["health"] == "diverged"
    assert scenario_summary(_records(), "disturbance")[0]["controller"] == "CTC"


def test_a_negative_error_can_be_the_worst():
    records = [{"scenario": "model_error", "controller": "C", "joint": j,
                "delta_steady_state_error_rad": v, "delta_overshoot_pct": o}
               for j, v, o in (("a", 0.01, -4.0), ("b", -0.05, 1.0), ("c", 0.02, 0.5))]
    (row,) = scenario_summary(records, "model_error")
    assert row["delta_steady_state_error_rad"] == -0.05
    assert row["delta_steady_state_error_rad_joint"] == "b"
    assert row["delta_overshoot_pct"] == 1.0 and row["delta_overshoot_pct_joint"] == "b"


def test_each_scenario_has_its_own_columns():
    """A noise-driven run's overshoot, settling and e_ss are no summary's: the disturbance
    is summarised by its effect against the twin, the model error by its deltas."""
    keys = {row.name: [c.key for c in summary_columns(row.name)]
            for row in registered_scenarios()}
    assert keys["step"][1:-1] == list(SUMMARY_KEYS)
    assert keys["disturbance"][1:-1] == ["dist_rms_rad", "dist_peak_rad",
                                         "post_transient_rms_rad", "effort", "chattering"]
    assert keys["model_error"][1:-1] == ["delta_overshoot_pct", "delta_steady_state_error_rad",
                                         "delta_rms_error_rad", "effort"]
    for scenario in ("disturbance", "model_error"):
        assert not {"overshoot_pct", "settling_time_s", "steady_state_error_rad"} & set(
            keys[scenario])
    every = {k for row in registered_scenarios() for k in row.metrics}
    assert every <= set(RESOLUTION) and every <= set(METRIC_KEYS) | set(PAIRED_KEYS)
    assert "effort" in keys["step"] and "effort" in keys["disturbance"] \
        and "effort" in keys["model_error"]
    assert [c.key for c in summary_columns("sine")] == keys["step"]  # any other: the step's


@pytest.mark.parametrize(("value", "joint", "text"), [
    (6.4682, "joint3", "6.468 (joint3)"),
    (-0.018612, "j3", "-0.01861 (j3)"),
    (1.7e-11, "joint1", "0"),  # under the resolution: no joint is worse
    (math.nan, "", "—"),
])
def test_one_function_formats_a_cell(value, joint, text):
    col = summary_columns()[1]  # overshoot, resolution 1e-3 %
    assert summary_cell({col.key: value, f"{col.key}_joint": joint}, col) == text
    assert summary_cell({"controller": "CTC"}, summary_columns()[0]) == "CTC"


def test_console_summary_is_aligned_and_wraps_at_the_width():
    text = summary_text(_records(), "step")
    lines = text.splitlines()
    assert max(len(line) for line in lines) <= 100
    head, units = lines[0].split(), lines[1].split()
    assert head[:3] == ["controller", "overshoot", "rise"] and units[:2] == ["%", "s"]
    assert lines[2].split()[:3] == ["CTC", "3", "(j3)"]  # the joint, labelled by its index
    assert lines[3].split()[0] == "SMC"
    # numbers right-aligned under their heading and unit
    end = lines[0].index("rise") + len("rise")
    assert lines[1][:end].endswith("s") and lines[2][:end].endswith("0.3 (j1)")
    # the step's eight metrics do not fit in 60 characters: blocks, each with the
    # controller column, the health in the last
    narrow = summary_text(_records(), "step", width=60).split("\n\n")
    assert len(narrow) == 3 and all(len(line) <= 60 for b in narrow for line in b.splitlines())
    assert [b.splitlines()[-2].split()[0] for b in narrow] == ["CTC"] * 3
    assert narrow[-1].splitlines() == ["controller  health", "CTC         ok",
                                       "SMC         diverged"]  # no unit line without units


def test_prismatic_joints_are_in_m_and_n_in_the_summary():
    """Each column's unit is its joints': m and N on a prismatic one (j2 here), and where
    a column mixes both kinds each cell says its own (its worst joint's) unit."""
    from gtctlc.robot.units import PRISMATIC, REVOLUTE

    records = [{**r, "effort": 10.0 * (i + 1)} for i, r in enumerate(_records())]
    mixed = {"j1": REVOLUTE, "j2": PRISMATIC, "j3": REVOLUTE}
    lines = summary_text(records, "step", units=mixed).splitlines()
    assert lines[1].split() == ["%", "s", "s", "rad", "or", "m", "rad", "or", "m", "N²·m²·s",
                                "or", "N²·s", "N·m", "or", "N"]  # %, s: no joint's unit
    # CTC: RMS worst on j2 (0.05, prismatic), e_ss on j3 (+0.003, revolute), effort
    # largest on j3 (30, the third record): N²·m²·s
    ctc = lines[2]
    assert "0.05 m (j2)" in ctc and "0.003 rad (j3)" in ctc and "30 N²·m²·s (j3)" in ctc
    # the HTML summary the same, with the full joint names
    html = summary_html(records, "step", units=mixed)
    assert "RMS [rad or m]" in html and "<td class='num'>0.05 m (j2)</td>" in html
    # one kind only: the column's unit says it, the cells do not repeat it
    lines = summary_text(records, "step", units=dict.fromkeys(mixed, PRISMATIC)).splitlines()
    assert lines[1].split() == ["%", "s", "s", "m", "m", "N²·s", "N", "N"]
    assert lines[2].split()[7:11] == ["0.003", "(j3)", "0.05", "(j2)"]  # no unit repeated
    # no units given: revolute, as the summary always was
    assert summary_text(records, "step") == summary_text(
        records, "step", units=dict.fromkeys(mixed, REVOLUTE))


def test_summary_html_right_aligns_the_formatted_cells():
    html = summary_html(_records(), "step")
    assert "<td class='num'>3 (j3)</td>" in html and "<td class='text'>CTC</td>" in html
    assert "<tr class='diverged'>" in html


def test_table_tints_rows_by_status_and_scrolls_when_asked():
    rows = scenario_summary(_records(), "step")
    html = table(rows, [Column("controller"), Column("rms_error_rad", "RMS", "rad")],
                 scroll=True, row_class="status")
    assert html.startswith("<div class='scroll'><table>") and "<th class='num'>RMS [rad]" in html
    assert "<tr class='diverged'>" in html and "<td class='text'>CTC</td>" in html


def _tracking_records(kind: str = "circle"):
    """Two controllers on three joints tracking a reference that is not a step: no step
    metrics (NaN), the tracking metrics with a known worst joint each."""
    rows = []
    for controller, scale in (("CTC", 1.0), ("GTCTLC", 3.0)):
        for j, joint in enumerate(("j1", "j2", "j3")):
            rows.append({"scenario": "step", "controller": controller, "joint": joint,
                         "reference": kind, "overshoot_pct": math.nan,
                         "rise_time_s": math.nan, "settling_time_s": math.nan,
                         "ise": [1e-4, 4e-4, 2e-4][j] * scale,
                         "iae": [0.01, 0.02, 0.03][j] * scale,
                         "itae": [0.05, 0.01, 0.02][j] * scale,
                         "rms_error_rad": [0.003, 0.006, 0.004][j] * scale,
                         "max_abs_error_rad": [0.02, 0.01, 0.03][j] * scale,
                         "effort": [10.0, 900.0, 40.0][j] * scale,
                         "chattering": [0.1, 0.0, 0.2][j], "status": "ok", "flags": []})
    return rows


def test_a_tracking_run_is_summarised_by_its_tracking_metrics():
    """No overshoot, rise or settling column (they are NaN); each tracking cell is the
    worst joint, as by hand from the records above."""
    records = _tracking_records()
    assert is_tracking(records, "step") and not is_tracking(_records(), "step")
    assert not is_tracking(records, "disturbance")  # no such runs
    keys = [c.key for c in summary_columns("step", tracking=True)][1:-1]
    assert keys == ["ise", "iae", "itae", "rms_error_rad", "max_abs_error_rad", "effort",
                    "chattering"]
    ctc, gt = scenario_summary(records, "step")
    assert set(ctc) >= set(keys) and "overshoot_pct" not in ctc
    assert (ctc["ise"], ctc["ise_joint"]) == (4e-4, "j2")
    assert (ctc["iae"], ctc["iae_joint"]) == (0.03, "j3")
    assert (ctc["itae"], ctc["itae_joint"]) == (0.05, "j1")
    assert (gt["max_abs_error_rad"], gt["max_abs_error_rad_joint"]) == (
        pytest.approx(0.09), "j3")
    assert gt["effort"] == pytest.approx(2700.0) and gt["effort_joint"] == "j2"
    text = summary_text(records, "step")
    assert text.splitlines()[0].split()[:6] == ["controller", "ISE", "IAE", "ITAE", "RMS",
                                                "max"]
    assert "overshoot" not in text and "0.0004 (j2)" in text
    html = summary_html(records, "step")
    assert "max |e|" in html and "overshoot" not in html
    for kind in ("trapezoid", "quintic", "step"):  # a move to a goal keeps the step's
        assert not is_tracking(_tracking_records(kind), "step")
    model = [c.key for c in summary_columns("model_error", tracking=True)][1:-1]
    assert "delta_overshoot_pct" not in model and "delta_rms_error_rad" in model
    every = {k for row in registered_scenarios() for k in row.summary_metrics(True)}
    assert every <= set(RESOLUTION) and every <= set(METRIC_KEYS) | set(PAIRED_KEYS)
