"""The paper suite end to end: every artefact, real PNGs, HTML that draws the arm offline."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest

from gtctlc.analysis.comparison import COLUMNS, PAPER_CLAIMS
from gtctlc.cli import main
from gtctlc.viz import empty_scene_html

from browser import Page, changed_fraction, decode_png, open_animation, render
from test_comparison import verdicts_by_hand

MIN_CHANGED_FRACTION = 0.01  # the arm must change ≥ 1 % of the pixels of the empty scene
METRIC_KEYS = ("scenario", "controller", "joint", "overshoot_pct", "rise_time_s",
               "settling_time_s", "steady_state_error_rad", "rms_error_rad", "iae", "itae",
               "peak_torque_nm", "effort", "chattering")
CONTROLLERS = ("CTC", "SMC", "FSMC", "CTLC", "GTFSMC", "GTCTLC", "SMC-sgn")  # the six and
# the sign-switching reference for chattering
SCENARIOS = ("step", "disturbance", "model_error")


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "run"
    assert main(["run", "--out", str(out), "--duration", "0.5", "--quiet"]) == 0
    return out


def test_manifest_lists_every_artefact(run_folder):
    manifest = json.loads((run_folder / "manifest.json").read_text())
    listed = {a["path"]: a["size"] for a in manifest["artefacts"]}
    on_disk = {p.relative_to(run_folder).as_posix(): p.stat().st_size
               for p in run_folder.rglob("*") if p.is_file() and p.name != "manifest.json"}
    assert listed == on_disk
    for name in ("report.html", "metrics.json", "metrics.csv", "metrics.md", "comparison.md",
                 "comparison.json", "config.toml", "versions.json", "failures.json"):
        assert name in listed, name
    for s in SCENARIOS:
        assert f"animations/{s}.html" in listed and f"figures/{s}.png" in listed
        for c in CONTROLLERS:
            assert f"traces/{s}-{c}.npz" in listed
    assert sorted(p for p in listed if p.startswith(("animations/", "figures/"))
                  and p.count("/") == 1) == sorted(
        [f"animations/{s}.html" for s in SCENARIOS] + [f"figures/{s}.png" for s in SCENARIOS])
    assets = [p.split("/")[-1] for p in listed if p.startswith("animations/assets/")]
    assert len([a for a in assets if a.endswith(".min.js")]) == 1  # the viewer, once
    assert len([a for a in assets if a.startswith("geometry-")]) == 1  # the meshes, once


def test_traces_are_compressed_and_load_back_bit_for_bit(run_folder):
    """Lossless: what the suite computed (metrics.json) is what the saved traces give."""
    import zipfile

    from gtctlc.analysis.metrics import trace_metrics
    from gtctlc.sim.trace import Trace

    records = {(r["scenario"], r["controller"], r["joint"]): r
               for r in json.loads((run_folder / "metrics.json").read_text())}
    for path in sorted((run_folder / "traces").glob("*-*.npz")):
        with zipfile.ZipFile(path) as zf:
            assert all(m.compress_type == zipfile.ZIP_DEFLATED for m in zf.infolist())
        tr = Trace.load(path)
        for rec in trace_metrics(tr):
            ours = records[(tr.scenario, tr.controller, rec["joint"])]
            for key in ("rms_error_rad", "iae", "peak_torque_nm", "effort"):
                assert rec[key] == ours[key] or (np.isnan(rec[key]) and np.isnan(ours[key]))


def test_metrics_cover_every_scenario_controller_joint(run_folder):
    records = json.loads((run_folder / "metrics.json").read_text())
    assert len(records) == 3 * 7 * 3
    assert {(r["scenario"], r["controller"]) for r in records} == {
        (s, c) for s in SCENARIOS for c in CONTROLLERS}
    for r in records:
        assert set(METRIC_KEYS) <= set(r)


def test_versions_seed_and_config_used(run_folder):
    import pinocchio

    import gtctlc

    versions = json.loads((run_folder / "versions.json").read_text())
    assert versions["gtctlc"] == gtctlc.__version__ and versions["pin"] == pinocchio.__version__
    config = tomllib.loads((run_folder / "config.toml").read_text())
    assert versions["seed"] == config["seed"] == 2011
    assert config["simulation"]["duration"] == 0.5  # the override, as actually used


def test_comparison_sets_the_paper_beside_ours(run_folder):
    rows = json.loads((run_folder / "comparison.json").read_text())
    # figs. 8-10: overshoot 2 + 2, below 4, rise time 2 sets, e_ss and RMS 0 2 + 2,
    # baseline e_ss 2, RMS and e_ss below 4 + 4; figs. 11-13: fluctuations 6, rejection 4,
    # exact model 2; fig. 14: 6 pairs; conclusion: chattering 2, overall 4, model-free 2,
    # sensitivity 1 (n/a)
    assert len(rows) == 24 + 12 + 6 + 9
    assert all(tuple(r) == COLUMNS and r["why"] for r in rows)
    metrics = json.loads((run_folder / "metrics.json").read_text())
    assert {(r["claim"], r["controller"]): r["verdict"] for r in rows} \
        == verdicts_by_hand(metrics)
    text = (run_folder / "comparison.md").read_text()
    assert str(PAPER_CLAIMS["overshoot_gt_pct"]) in text and "6.44" in text
    assert "not reproduced" in (run_folder / "report.html").read_text()
    assert tomllib.loads((run_folder / "config.toml").read_text())["paper_experiment"] is True


def test_pngs_decode_and_are_not_blank(run_folder):
    from matplotlib.image import imread

    pngs = sorted((run_folder / "figures").glob("*.png"))
    assert len(pngs) == 3
    for p in pngs:
        img = imread(p)[..., :3]
        assert img.shape[0] > 300 and img.shape[1] > 300
        dark = (img.mean(axis=2) < 0.5).mean()  # lines, text and axes
        assert 0.005 < dark < 0.5, (p.name, dark)
        rgb = np.round(img * 255).astype(np.uint32) @ np.array([1 << 16, 1 << 8, 1], np.uint32)
        assert len(np.unique(rgb)) > 20  # several line colours (one integer per colour)


def test_every_html_loads_offline_without_errors_and_draws_the_arms(run_folder, browser):
    empty = Page(browser, empty_scene_html(run_folder.parent / "empty" / "empty.html"))
    empty.wait_for("window.gtctlc && window.gtctlc.ready")
    empty_png = decode_png(empty.screenshot())
    empty.close()
    pages = sorted((run_folder / "animations").glob("*.html"))
    assert [p.stem for p in pages] == sorted(SCENARIOS)
    for path in pages:
        page = open_animation(browser, path, paused=True)
        legend = page.evaluate("document.getElementById('gtctlc-legend').innerText")
        assert all(c in legend for c in CONTROLLERS), legend
        page.evaluate("gtctlc.seek(0.25)")
        assert changed_fraction(decode_png(page.screenshot()), empty_png) > MIN_CHANGED_FRACTION
        assert page.errors() == [], (path.name, page.errors())
        assert all(u.startswith(("file:", "data:", "blob:", "about:"))
                   for u in page.requests()), (path.name, page.requests())
        page.close()
    report = render(browser, run_folder / "report.html")
    assert report.errors == []


def test_every_phase_shows_progress_and_every_time_means_one_thing(tmp_path, capsys):
    """Plain lines off a terminal: each run, then each file written, with the wall time
    since its phase began (non-decreasing); the last line splits the total."""
    import re

    assert main(["run", "--out", str(tmp_path / "run"), "--duration", "0.05",
                 "--controllers", "CTC,SMC", "--scenarios", "step,model_error"]) == 0
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    runs = [ln for ln in lines if re.fullmatch(
        r"\[\d/4\] (step|model_error)/(CTC|SMC): ok \(at \d+\.\d\d s\)", ln)]
    files = [ln for ln in lines if re.fullmatch(r"\[\d/7\] [^:]+: at \d+\.\d\d s", ln)]
    assert len(runs) == 4 and len(files) == 7, lines
    written = [ln.split("] ", 1)[1].split(":")[0] for ln in files]
    assert written[:2] == ["metrics, comparison, config", "traces"]
    assert set(written[2:]) == {"animations/step.html", "animations/model_error.html",
                                "figures/step.png", "figures/model_error.png", "report.html"}
    assert written[-1] == "report.html"
    for group in (runs, files):
        times = [float(re.search(r"at (\d+\.\d+) s", ln).group(1)) for ln in group]
        assert times == sorted(times)
    out = captured.out.splitlines()
    assert max(len(line) for line in out if not line.startswith("Results in")) <= 100
    last = " ".join(line.strip() for line in out[out.index(next(
        line for line in out if line.startswith("Results in"))) + 1:])
    assert re.fullmatch(r"\d+\.\d s in all: setup \d+\.\d s, simulation \d+\.\d s, "
                        r"analysis \d+\.\d s, writing \d+\.\d s "
                        r"\(tables, traces \d+\.\d s, animations \d+\.\d s, figures "
                        r"\d+\.\d s\)", last), last
