"""The sweep's box plot: the same pixels drawn here or on the workers, with or without
pyplot; the summary computed once per table."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from gtctlc.cli import main
from gtctlc.config import shipped_config
from gtctlc.study.sweep_figure import BoxPlotTask, box_plot_files

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

#: Rows of a small table, written out so that a fresh interpreter can rebuild them.
ROWS_CODE = ("[{'plant': p, 'controller': c, 'joint': j, 'status': 'ok' if p else 'diverged', "
             "'itae': float(p * (k + 1)) + 0.1 * i, 'chattering': 0.1 * p + i} "
             "for p in range(5) for k, c in enumerate(('CTC', 'SMC', 'mine')) "
             "for i, j in enumerate(('joint1', 'joint2'))]")


def _task(formats=("png",)) -> BoxPlotTask:
    return BoxPlotTask(tuple(eval(ROWS_CODE)), ("CTC", "SMC", "mine"),  # noqa: S307
                       ("itae", "chattering"), formats)


def test_the_box_plot_without_pyplot_has_the_same_pixels_as_with_it():
    # a fresh interpreter (no pyplot, no MPLBACKEND: a Figure of its own) against this
    # process with pyplot imported (pyplot's figure): the same PNG bytes
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    code = ("import sys, os; os.environ.pop('MPLBACKEND', None)\n"
            "from gtctlc.study.sweep_figure import BoxPlotTask, box_plot_files\n"
            f"rows = {ROWS_CODE}\n"
            "png = box_plot_files(BoxPlotTask(tuple(rows), ('CTC', 'SMC', 'mine'), "
            "('itae', 'chattering'), ('png',)))['png']\n"
            "assert 'matplotlib.pyplot' not in sys.modules\n"
            "sys.stdout.buffer.write(png)\n")
    env = {k: v for k, v in __import__("os").environ.items() if k != "MPLBACKEND"}
    fresh = subprocess.run([sys.executable, "-c", code], capture_output=True, check=True,
                           env=env).stdout
    before = set(plt.get_fignums())
    here = box_plot_files(_task())["png"]
    assert fresh[:8] == b"\x89PNG\r\n\x1a\n" and fresh == here
    assert set(plt.get_fignums()) - before  # drawn through pyplot here (then closed below)
    plt.close("all")


def test_the_box_plot_files_are_one_drawing_per_format():
    files = box_plot_files(_task(("png", "svg")))
    assert list(files) == ["png", "svg"]
    svg = ET.fromstring(files["svg"])
    texts = {t.text for t in svg.iter("{http://www.w3.org/2000/svg}text")}
    # SVG text stays text: the joints, the title and the failed runs' labels are there
    assert {"joint1", "joint2", "Monte Carlo sweep: 5 plants"} <= texts
    assert any(t and "(1 failed)" in t for t in texts)
    assert files["png"] == box_plot_files(_task())["png"]  # the same pixels alone


def _sweep(out, workers: str) -> list[str]:
    return ["sweep", str(shipped_config("paper")), "--n", "2", "--duration", "0.2",
            "--controllers", "CTC,SMC", "--workers", workers, "--no-disturbance", "--out",
            str(out), "--quiet"]


def test_the_cli_draws_the_box_plot_on_its_workers_with_the_same_pixels(tmp_path, capsys):
    assert main(_sweep(tmp_path / "serial", "1")) == 0
    assert main(_sweep(tmp_path / "pool", "2")) == 0
    capsys.readouterr()
    for name in ("sweep.csv", "summary.csv", "plants.csv", "sweep_box.png"):
        assert (tmp_path / "serial" / name).read_bytes() == \
            (tmp_path / "pool" / name).read_bytes(), name
    svg = ET.fromstring((tmp_path / "pool" / "sweep_box.svg").read_bytes())
    assert svg.tag == "{http://www.w3.org/2000/svg}svg"
    report = (tmp_path / "pool" / "report.html").read_text()
    assert "sweep_box.png" in report and "sweep_box.svg" in report


def test_the_summary_is_computed_again_when_the_table_changes():
    from gtctlc.study.sweep_result import SweepResult, summarize

    rows = eval(ROWS_CODE)  # noqa: S307
    result = SweepResult(config=None, plants=[], controllers=["CTC", "SMC", "mine"],  # type: ignore[arg-type]
                         rows=rows[:6])
    first = result.summary()
    assert first == summarize(rows[:6], ["CTC", "SMC", "mine"])
    first[0]["mean"] = -1.0  # the caller's copy
    assert result.summary() == summarize(rows[:6], ["CTC", "SMC", "mine"])
    result.rows.extend(rows[6:])
    assert result.summary() == summarize(rows, ["CTC", "SMC", "mine"]) != first
    result.controllers = ["SMC"]
    assert result.summary() == summarize(rows, ["SMC"])
    assert {r["controller"] for r in result.summary()} == {"SMC"}
