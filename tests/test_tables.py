"""Records written as tables: metrics.json/.csv/.md exactly, the comparison's Markdown."""

from __future__ import annotations

import json
import math

import numpy as np

from gtctlc.analysis.metrics import METRIC_KEYS, metrics_table
from gtctlc.output.tables import records_to_csv, records_to_markdown, write_metrics
from gtctlc.sim.trace import Trace


def test_table_records_and_files(tmp_path):
    t = np.linspace(0, 1, 11)
    arr = np.zeros((11, 2))
    tr = Trace(t=t, q=arr, v=arr, q_d=arr + 1, v_d=arr, tau_cmd=arr, tau=arr, tau_dist=arr,
               saturated=arr.astype(bool), controller="X", scenario="step",
               joint_names=["a", "b"])
    records = metrics_table([tr, tr])
    assert len(records) == 4
    assert set(METRIC_KEYS) <= set(records[0]) and records[1]["joint"] == "b"
    paths = write_metrics(records, tmp_path)
    data = json.loads(paths[0].read_text())
    assert data[0]["overshoot_pct"] is None  # q never moves: NaN, written as null
    for key in ("scenario", "controller", "joint", *METRIC_KEYS):
        assert key in data[0]
    assert data[0]["steady_state_error_rad"] == 1.0
    assert "| scenario | controller | joint |" in paths[2].read_text()


def test_tables_as_text_exactly():
    """CSV (full precision, flags joined by ;), Markdown (4 digits, nan, flags joined by
    ", ") and JSON (NaN as null, one-space indent) of two records, character by character;
    written into a folder that does not exist yet, under the default stem."""
    records = [{"scenario": "step", "controller": "C", "joint": "a", "overshoot_pct": 1 / 3,
                "flags": ["saturated", "unsettled"]},
               {"scenario": "step", "controller": "C", "joint": "b",
                "overshoot_pct": math.nan, "flags": []}]
    assert records_to_csv(records) == (
        "scenario,controller,joint,overshoot_pct,flags\n"
        "step,C,a,0.3333333333333333,saturated;unsettled\n"
        "step,C,b,nan,\n")
    assert records_to_markdown(records) == (
        "| scenario | controller | joint | overshoot_pct | flags |\n"
        "|---|---|---|---|---|\n"
        "| step | C | a | 0.3333 | saturated, unsettled |\n"
        "| step | C | b | nan |  |\n")
    assert records_to_markdown(records, ["joint", "missing"]) == (
        "| joint | missing |\n|---|---|\n| a |  |\n| b |  |\n")


def test_metric_files_exactly(tmp_path):
    records = [{"scenario": "step", "controller": "C", "joint": "a", "iae": math.nan,
                "itae": 2.5}]
    folder = tmp_path / "new" / "deeper"
    paths = write_metrics(records, folder)
    assert [p.name for p in paths] == ["metrics.json", "metrics.csv", "metrics.md"]
    assert paths[0].read_text() == (
        '[\n {\n  "scenario": "step",\n  "controller": "C",\n  "joint": "a",\n'
        '  "iae": null,\n  "itae": 2.5\n }\n]\n')
    assert paths[1].read_text() == "scenario,controller,joint,iae,itae\nstep,C,a,nan,2.5\n"
    assert paths[2].read_text().endswith("| step | C | a | nan | 2.5 |\n")


def test_a_pipe_in_a_markdown_cell_is_escaped():
    text = records_to_markdown([{"scenario": "a|b", "controller": "C", "joint": "j"}])
    assert text.splitlines()[2] == "| a\\|b | C | j |"
