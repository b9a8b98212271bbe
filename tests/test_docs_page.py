"""`make bench`'s table in the docs' performance page, written from a results JSON."""

from __future__ import annotations

import json

import pytest

from benchmarks.docs_page import BEGIN, END, PAGE, render, verdict_rows, write_page

RESULTS = {
    "started": "2026-12-24 05:00:00", "finished": "2026-12-24 05:20:00",
    "cpu": "AMD EPYC 7B13", "cpus": 2, "system": "Linux x86_64", "python": "3.11.7",
    "args": [], "load_start": 0.41, "load_end": 1.93,
    "benchmarks": [
        {"name": "control_step", "rows": [{"controller": "CTC", "floor_us": 7.68},
                                          {"controller": "SMC", "floor_us": 6.06}],
         "report": "Run-step cost, µs per run-step:\n"
                   "  law floor B=64  verdicts (B=64 ≤ 0.7, B=1 ≤ today)\n"
                   "  CTC   7.68  4.63 0.60×  ok, MISSED by 1.09×\n"
                   "Laws beyond the paper; target ≤ 1.3× beside:\n"
                   "  ISMC 1.17 1.03  ok, ok\n"},
        {"name": "sweep", "machine": {"pure_python_speedup_median": 1.87,
                                      "pure_python_speedup_best": 1.95},
         "report": "Sweep throughput, target ≥ 1.8× on 2 workers at n = 200:\n"
                   "  n = 200, 2 s: 2 vs 1: 1.71× wall  MISSED by 1.05× (wall)\n"
                   "  sweep --n 2: 3.10 s against its runs 1.20 s + start-up 0.05 s = "
                   "2.48× (target ≤ 1.5)  MISSED by 1.65×\n"
                   "  this machine's own 2-process ceiling: 1.87×\n"},
        {"name": "fuzzy", "report": "fuzzy layer: paper_tau_fuzzy | 12 pieces\n  a | b\n"},
    ]}

HAND = "# Performance\n\nHand-written text | with a pipe.\n\n"
TAIL = "\n## One run: earlier\n\nKept as it was.\n"


def test_verdict_rows_take_each_verdict_line_and_its_target():
    rows = verdict_rows("sweep", RESULTS["benchmarks"][1]["report"])
    assert [r["verdict"] for r in rows] == ["MISSED by 1.05× (wall)", "MISSED by 1.65×"]
    assert rows[0]["target"] == "target ≥ 1.8× on 2 workers at n = 200"  # the header's
    assert rows[1]["target"] == "target ≤ 1.5"  # its own
    assert rows[0]["measured"] == "n = 200, 2 s: 2 vs 1: 1.71× wall"
    step = verdict_rows("control_step", RESULTS["benchmarks"][0]["report"])
    assert step == [{"benchmark": "control_step", "measured": "CTC   7.68  4.63 0.60×",
                     "target": "verdicts (B=64 ≤ 0.7, B=1 ≤ today)",
                     "verdict": "ok, MISSED by 1.09×"},
                    {"benchmark": "control_step", "measured": "ISMC 1.17 1.03",
                     "target": "target ≤ 1.3× beside", "verdict": "ok, ok"}]
    assert verdict_rows("fuzzy", "fuzzy layer: 12 pieces\n  a b\n") == [
        {"benchmark": "fuzzy", "measured": "fuzzy layer: 12 pieces", "target": "",
         "verdict": "—"}]


def test_the_page_gets_the_table_between_its_markers(tmp_path):
    page = tmp_path / "performance.md"
    page.write_text(HAND + BEGIN + "\nold numbers\n" + END + TAIL)
    data = json.loads(json.dumps(RESULTS))  # as read back from latest.json
    write_page(data, page)
    text = page.read_text()
    assert text.startswith(HAND + BEGIN + "\n") and text.endswith(END + TAIL)
    assert "old numbers" not in text
    section = text[text.index(BEGIN) + len(BEGIN):text.index(END)]
    assert ("Run 2026-12-24 05:00:00 – 2026-12-24 05:20:00 UTC, `python -m benchmarks` (a "
            "full run)") in section
    assert "`python -m benchmarks --only sweep`" in render({**data, "args": ["--only",
                                                                         "sweep"]})
    assert "AMD EPYC 7B13, 2 CPUs, Linux x86_64; Python 3.11.7" in section
    assert "load average (1 min) 0.4 at the start and 1.9 at the end" in section
    assert "6.06–7.68 µs per run-step over the 2 laws" in section  # the floor
    assert "1.87× (median; best 1.95×)" in section  # the 2-process ceiling
    table = [ln for ln in section.splitlines() if ln.startswith("| ")]
    assert table[0] == "| benchmark | measured | target | verdict |"
    assert table[1:] == [
        "| control_step | CTC 7.68 4.63 0.60× | verdicts (B=64 ≤ 0.7, B=1 ≤ today) "
        "| ok, MISSED by 1.09× |",
        "| control_step | ISMC 1.17 1.03 | target ≤ 1.3× beside | ok, ok |",
        "| sweep | n = 200, 2 s: 2 vs 1: 1.71× wall | target ≥ 1.8× on 2 workers at n = 200 "
        "| MISSED by 1.05× (wall) |",
        "| sweep | sweep --n 2: 3.10 s against its runs 1.20 s + start-up 0.05 s = 2.48× "
        "| target ≤ 1.5 | MISSED by 1.65× |",
        "| fuzzy | fuzzy layer: paper_tau_fuzzy \\| 12 pieces |  | — |"]
    assert section.count("```text") == 3  # every report in full
    write_page(data, page)  # again: the same page, nothing doubled
    assert page.read_text() == text
    assert render(data) in text


@pytest.mark.parametrize("text", ["no markers", END + "\n" + BEGIN, BEGIN + BEGIN + END])
def test_a_page_without_its_markers_is_refused(tmp_path, text):
    page = tmp_path / "performance.md"
    page.write_text(text)
    with pytest.raises(ValueError, match="around the generated section"):
        write_page(RESULTS, page)
    assert page.read_text() == text


def test_the_docs_page_has_its_markers_once():
    text = PAGE.read_text()
    assert text.count(BEGIN) == 1 and text.count(END) == 1
    assert text.index(BEGIN) < text.index(END)


@pytest.mark.parametrize(("line", "measured", "target"), [
    # a bare bound in the measurement is not the target when the line names one
    ("  the analysis on 2 workers ≥ 1.29 s: 1.11× the simulation's 1.16 s there "
     "(target ≤ 0.5)  MISSED by 2.23×",
     "the analysis on 2 workers ≥ 1.29 s: 1.11× the simulation's 1.16 s there",
     "target ≤ 0.5"),
    # the target first inside parentheses: the rest stays in them
    ("  the suite 2.41× that (target ≤ 1.5; its mixed batch alone 2.28×)  MISSED by 1.61×",
     "the suite 2.41× that (its mixed batch alone 2.28×)", "target ≤ 1.5"),
    # the target last inside parentheses, a verdict after them
    ("  2 vs 1: 1.75× wall (median of 3 pairs; target ≥ 1.8)  MISSED by 1.03× (wall)",
     "2 vs 1: 1.75× wall (median of 3 pairs)", "target ≥ 1.8"),
    ("  1.96× (median of pairs; target ≥ 1.8) ok; rows identical: True",
     "1.96× (median of pairs); rows identical: True", "target ≥ 1.8"),
    # a verdict in parentheses leaves no empty pair
    ("  suite: mixed 10.27 µs = 0.61× (ok), by family 0.85× (ok); same: True",
     "suite: mixed 10.27 µs = 0.61×, by family 0.85×; same: True", ""),
    # a bare comparison is the target where nothing else is named
    ("  paper 10 s: 16.1 MB (≤ 15; traces 12.6) = 0.97×  MISSED",
     "paper 10 s: 16.1 MB (traces 12.6) = 0.97×", "≤ 15"),
])
def test_a_rows_measurement_keeps_its_own_words_and_balanced_parentheses(line, measured,
                                                                         target):
    (row,) = verdict_rows("x", line)
    assert (row["measured"], row["target"]) == (measured, target)
