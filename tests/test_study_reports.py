"""report.html of a sweep and of a tuning, their tables in Jupyter, the seed recorded."""

from __future__ import annotations

import json

import pytest

from gtctlc.cli import main
from gtctlc.config import load_config
from gtctlc.study.tune import TuneSpec, tune

from browser import Page
from html_tables import Tables

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")


@pytest.fixture(scope="module")
def sweep_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "sw"
    assert main(["sweep", "paper", "--n", "2", "--duration", "0.2", "--controllers", "CTC,SMC",
                 "--workers", "1", "--no-disturbance", "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    result = tune(load_config("paper"), TuneSpec("CTC", duration=0.2, popsize=4, maxiter=3))
    folder = tmp_path_factory.mktemp("tune")
    result.write(folder)
    return result, folder


def test_sweep_json_records_the_seed_it_used(sweep_folder, tmp_path):
    meta = json.loads((sweep_folder / "sweep.json").read_text())
    assert meta["spec"]["seed"] == load_config("paper").seed == 2011
    other = tmp_path / "seven"
    assert main(["sweep", "paper", "--n", "1", "--duration", "0.1", "--controllers", "CTC",
                 "--workers", "1", "--no-disturbance", "--seed", "7", "--no-figures",
                 "--out", str(other), "--quiet"]) == 0
    assert json.loads((other / "sweep.json").read_text())["spec"]["seed"] == 7


def test_sweep_report_has_the_box_plot_and_the_summary(sweep_folder):
    page = (sweep_folder / "report.html").read_text()
    parsed = Tables(page)
    assert parsed.images == ["sweep_box.png"] and (sweep_folder / "sweep_box.png").is_file()
    counts, summary = parsed.tables
    assert counts[0] == ["controller", "ok", "diverged", "error"]
    assert counts[1:] == [["CTC", "2", "0", "0"], ["SMC", "2", "0", "0"]]
    header = summary[0]
    assert header[:4] == ["controller", "metric", "runs", "failure rate"]
    metrics = {row[1] for row in summary[1:]}
    assert "rms_error_rad [rad]" in metrics and "chattering [N·m]" in metrics
    csv_rows = [line.split(",") for line in
                (sweep_folder / "summary.csv").read_text().splitlines()]
    cols = csv_rows[0]
    want = next(r for r in csv_rows[1:] if r[cols.index("controller")] == "SMC"
                and r[cols.index("joint")] == "all" and r[cols.index("metric")] == "itae")
    shown = next(r for r in summary[1:] if r[0] == "SMC" and r[1].startswith("itae"))
    assert float(shown[header.index("mean")]) == pytest.approx(
        float(want[cols.index("mean")]), rel=5e-4)  # 4 significant digits


def test_tune_report_has_the_table_and_the_convergence_curve(tuned):
    result, folder = tuned
    page = (folder / "report.html").read_text()
    parsed = Tables(page)
    assert parsed.images == ["tune_convergence.png"]
    (rows,) = parsed.tables
    assert rows[0] == ["item", "unit", "before", "after"]
    assert [r[0] for r in rows[1:]] == [r["item"] for r in result.table()]
    assert [r[2:] for r in rows[1:]] == [[r["before"], r["after"]] for r in result.table()]
    from matplotlib.image import imread

    img = imread(folder / "tune_convergence.png")
    assert img.shape[0] > 200 and len(result.history) == result.nit >= 1
    assert f"seed {load_config('paper').seed}" in page  # the seed actually used
    assert json.loads((folder / "tune.json").read_text())["spec"]["seed"] == 2011


def test_results_render_as_tables_in_jupyter(sweep_folder, tuned):
    from gtctlc.study.plants import SweepSpec
    from gtctlc.study.sweep import run_sweep

    sweep = run_sweep(load_config("paper").with_duration(0.1), SweepSpec(n=1, disturbance=False),
                      controllers=["CTC"])
    (table,) = Tables(sweep._repr_html_()).tables
    assert table[0][:2] == ["controller", "metric"] and {r[0] for r in table[1:]} == {"CTC"}
    result, _ = tuned
    (table,) = Tables(result._repr_html_()).tables
    assert table[0] == ["item", "unit", "before", "after"] and len(table) == 1 + len(
        result.table())


@pytest.mark.parametrize("which", ["sweep", "tune"])
def test_reports_render_without_sideways_overflow(browser, sweep_folder, tuned, which):
    folder = sweep_folder if which == "sweep" else tuned[1]
    page = Page(browser, folder / "report.html", width=1280, height=800)
    page.wait_for("document.readyState === 'complete' && [...document.images].every("
                  "i => i.complete)")
    assert page.evaluate("document.documentElement.scrollWidth") <= 1280
    assert page.evaluate("[...document.images].every(i => i.naturalWidth > 0)")
    assert page.errors() == []
    page.close()
