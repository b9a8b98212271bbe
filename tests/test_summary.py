"""The per-scenario summary and number formatting shared by console, report and Jupyter."""

from __future__ import annotations

import math

import pytest

from gtctlc.output.html import Column, number, table
from gtctlc.output.summary import RESOLUTION, SUMMARY_KEYS, scenario_summary, summary_text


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


def test_each_cell_is_the_worst_joint():
    rows = scenario_summary(_records(), "step")
    assert [r["controller"] for r in rows] == ["CTC", "SMC"]
    ctc, smc = rows
    assert ctc["overshoot_pct"] == 3.0  # max over joints, NaN skipped
    assert ctc["rise_time_s"] == pytest.approx(0.3) and ctc["settling_time_s"] == 2.5
    assert ctc["steady_state_error_rad"] == pytest.approx(3e-3)  # largest |e|, sign kept
    assert smc["steady_state_error_rad"] == pytest.approx(6e-3)
    assert ctc["rms_error_rad"] == 0.05 and ctc["worst_joint"] == "j2"
    assert ctc["status"] == ctc["health"] == "ok" and smc["health"] == "diverged"
    assert scenario_summary(_records(), "disturbance")[0]["controller"] == "CTC"


def test_console_summary_is_compact_and_aligned():
    text = summary_text(_records(), "step")
    lines = text.splitlines()
    assert len(lines) == 3 and max(len(line) for line in lines) < 90
    assert lines[0].split("  ")[:3] == ["controller", "overshoot [%]", "rise [s]"]
    assert lines[1].split() == ["CTC", "3", "0.3", "2.5", "0.003", "0.05", "ok"]
    assert lines[2].split()[-1] == "diverged"
    # numbers right-aligned under their heading
    end = lines[0].index("rise [s]") + len("rise [s]")
    assert lines[1][:end].endswith("0.3") and lines[2][:end].endswith("0.6")
    assert set(SUMMARY_KEYS) <= set(RESOLUTION)


def test_table_tints_rows_by_status_and_scrolls_when_asked():
    rows = scenario_summary(_records(), "step")
    html = table(rows, [Column("controller"), Column("rms_error_rad", "RMS", "rad")],
                 scroll=True, row_class="status")
    assert html.startswith("<div class='scroll'><table>") and "<th class='num'>RMS [rad]" in html
    assert "<tr class='diverged'>" in html and "<td class='text'>CTC</td>" in html
