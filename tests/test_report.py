"""report.html and the console summary of `gtctlc run`: the paper's order, every metric
defined with its unit, the paper comparison only for the paper's config, a thumbnail
linking each animation, nothing wider than a 1280 px window, console lines ≤ 100."""

from __future__ import annotations

import contextlib
import copy
import io
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from gtctlc.analysis.health import FLAGS
from gtctlc.analysis.metrics import METRIC_KEYS, PAIRED_KEYS
from gtctlc.cli import main
from gtctlc.config.shipped import shipped_config
from gtctlc.output.definitions import FLAG_DEFINITIONS, METRIC_DEFINITIONS
from gtctlc.output.thumbnail import spread_instant, stick_points

from browser import Page
from html_tables import Tables

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

SCENARIOS = ("step", "disturbance", "model_error")  # the paper's order
CONTROLLERS = ("CTC", "GTCTLC")
#: Each metric's unit, from its definition: e in rad, t in s, τ in N·m.
UNITS = {"overshoot_pct": "%", "overshoot_vs_reference_pct": "%", "rise_time_s": "s",
         "settling_time_s": "s", "steady_state_error_rad": "rad", "rms_error_rad": "rad",
         "iae": "rad·s",  # ∫|e| dt
         "itae": "rad·s²",  # ∫ t|e| dt
         "peak_torque_nm": "N·m", "effort": "N²·m²·s",  # ∫ τ² dt
         "chattering": "N·m",  # RMS of Δτ
         "torque_tv_per_s": "N·m/s", "saturation_pct": "%", "velocity_limit_pct": "%",
         "transient_torque_tv_per_s": "N·m/s", "transient_torque_d2_rms": "N·m",  # Δ²τ
         "torque_d2_rms": "N·m", "dist_rms_rad": "rad", "dist_peak_rad": "rad",
         "post_transient_rms_rad": "rad", "delta_overshoot_pct": "points",
         "delta_steady_state_error_rad": "rad", "delta_rms_error_rad": "rad",
         "ise": "rad²·s",  # ∫ e² dt
         "max_abs_error_rad": "rad"}
#: The summary's headings per scenario: what each scenario is about (no step metrics
#: for the noise-driven runs), effort in every one.
HEADINGS = {
    "step": ["overshoot [%]", "rise [s]", "settling [s]", "e_ss [rad]", "RMS [rad]",
             "effort [N²·m²·s]", "chattering [N·m]", "transient Δ²τ [N·m]"],
    "disturbance": ["dist RMS [rad]", "dist peak [rad]", "RMS after settling [rad]",
                    "effort [N²·m²·s]", "chattering [N·m]"],
    "model_error": ["Δ overshoot [points]", "Δ e_ss [rad]", "Δ RMS [rad]", "effort [N²·m²·s]"],
}


def _run(out, config="paper", *extra) -> str:
    """`gtctlc run` into ``out``; its console output."""
    # the scenarios listed out of the paper's order: the report puts them back in it
    args = ["run", str(config), "--out", str(out), "--duration", "0.3", "--controllers",
            ",".join(CONTROLLERS), "--scenarios", "model_error,step,disturbance", *extra]
    console = io.StringIO()
    with contextlib.redirect_stdout(console):
        assert main(args) == 0
    return console.getvalue()


@dataclass(frozen=True)
class Run:
    folder: Path
    console: str


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory) -> Run:
    """The shipped paper config, run once for the module: its folder and console."""
    out = tmp_path_factory.mktemp("report") / "paper"
    return Run(out, _run(out))


def test_sections_come_in_the_papers_order_each_with_its_figure_and_animation(paper_run):
    page = (paper_run.folder / "report.html").read_text()
    ids = re.findall(r"<h2 id='([^']+)'>", page)
    assert ids == [*SCENARIOS, "paper", "metrics", "definitions", "files"]
    sections = re.split(r"<h2 id=", page)[1:]
    for scenario, text in zip(SCENARIOS, sections, strict=False):
        assert f"src='figures/{scenario}.png'" in text
        assert text.count(f"href='animations/{scenario}.html'") == 2  # the still and a link
        assert "<svg" in text and all(f">{c}</text>" in text for c in CONTROLLERS)
        summary, *more = Tables(text).tables
        assert summary[0] == ["controller", *HEADINGS[scenario], "health"]
        assert [row[0] for row in summary[1:]] == list(CONTROLLERS)
        for row in summary[1:]:  # each number names the joint it is the worst on
            assert all(re.fullmatch(r"(0|—|-?[0-9.e+-]+ \(joint[123]\))", v) for v in row[1:-1])
        if scenario == "disturbance":  # and the noise's size per joint (test_noise)
            (noise,) = more
            assert noise[0][:3] == ["joint", "P_signal [N²·m²]", "noise std σ [N·m]"]
            assert [row[0] for row in noise[1:]] == ["joint1", "joint2", "joint3"]
        else:
            assert more == []


def test_the_full_table_scrolls_inside_its_box_with_units(paper_run):
    page = (paper_run.folder / "report.html").read_text()
    metrics = page.split("<h2 id='metrics'>")[1].split("<h2 ")[0]
    assert "<div class='scroll'><table>" in metrics
    (full,) = Tables(metrics).tables
    assert full[0][:3] == ["scenario", "controller", "joint"]
    assert full[0][3:-2] == [f"{k} [{UNITS[k]}]" for k in (*METRIC_KEYS, *PAIRED_KEYS)]
    assert len(full) == 1 + len(SCENARIOS) * len(CONTROLLERS) * 3  # 3 joints


def test_every_metric_and_flag_is_defined_with_its_unit(paper_run):
    assert set(METRIC_DEFINITIONS) == set(METRIC_KEYS) | set(PAIRED_KEYS)
    assert set(FLAG_DEFINITIONS) == set(FLAGS)
    page = (paper_run.folder / "report.html").read_text()
    terms = re.findall(r"<dt>([^<]+)</dt><dd>([^<]+)</dd>",
                       page.split("<h2 id='definitions'>")[1])
    defined = dict(terms)
    for key in (*METRIC_KEYS, *PAIRED_KEYS):
        assert defined[f"{key} [{UNITS[key]}]"].strip(), key
    assert set(FLAGS) <= set(defined)


def test_only_the_papers_config_is_compared_with_the_paper(paper_run, tmp_path):
    data = tomllib.loads(shipped_config("paper").read_text())
    other = copy.deepcopy(data)
    other["name"] = "my_puma"
    other["paper_experiment"] = False  # a copy that no longer declares itself the paper's
    path = tmp_path / "my_puma.toml"
    path.write_text(tomli_w.dumps(other))
    console = _run(tmp_path / "mine", path, "--no-animations", "--no-figures")
    page = (tmp_path / "mine" / "report.html").read_text()
    assert "<h2 id='paper'>" not in page and "paper's claims" not in console
    assert "<h2 id='paper'>" in (paper_run.folder / "report.html").read_text()
    assert "paper's claims" in paper_run.console


def test_the_console_gives_one_line_per_claim(paper_run):
    from gtctlc.cli.run import claim_lines

    rows = [{"claim": "A", "source": "fig. 1", "controller": "X", "verdict": "reproduced"},
            {"claim": "A", "source": "fig. 1", "controller": "Y vs Z", "verdict": "n/a"},
            {"claim": "B", "source": "conclusion", "controller": "—", "verdict": "n/a"}]
    assert claim_lines(rows) == ["A [fig. 1]: X reproduced; Y vs Z n/a", "B [conclusion]: n/a"]
    text = " ".join(line.strip() for line in paper_run.console.splitlines())
    for claim in ("CTC/SMC overshoot ≈ 6.44 % [figs. 8-10]: CTC ",
                  "[fig. 14]: GTCTLC vs CTC", "solved the chattering phenomenon [conclusion]"):
        assert claim in text, claim


def test_console_summary_per_scenario_in_lines_of_at_most_100(paper_run):
    out = paper_run.console.splitlines()
    assert max(len(line) for line in out if not line.startswith("Results in")) <= 100
    heads = [i for i, line in enumerate(out)
             if line.endswith("each metric on the controller's worst joint (jk):")]
    assert [out[i].split(" (")[1].split(")")[0] for i in heads] == list(SCENARIOS)
    for i, scenario in zip(heads, SCENARIOS, strict=True):
        end = next(k for k in range(i + 1, len(out)) if k in heads or
                   out[k].startswith("Run health"))
        blocks = "\n".join(out[i + 1:end]).strip("\n").split("\n\n")
        seen, noise = [], []
        for block in map(str.splitlines, blocks):  # columns wrapped at 100 characters
            if block[0].startswith("The noise's std σ per joint: "):  # after its summary
                noise.append(block)
                continue
            assert block[0].split("  ")[0] == "controller"
            seen += [h for h in HEADINGS[scenario] if h.split(" [")[0] in block[0]]
            rows = block[-len(CONTROLLERS):]
            assert [r.split()[0] for r in rows] == list(CONTROLLERS)
            for r in rows:  # 4 significant digits at most, each naming its joint
                for v in re.findall(r"(\S+) \(j[123]\)", r):
                    assert len(re.sub(r"[-.]|e.*", "", v).lstrip("0")) <= 4, v
        assert seen == HEADINGS[scenario]
        assert len(noise) == (scenario == "disturbance")
        assert {r.split()[-1] for r in rows} <= {"ok", "flagged", "diverged"}
    assert not any(line.startswith("| scenario |") for line in out)  # the full table: files


def test_stick_figure_segments_are_the_links(puma):
    """Rigid links: each segment of the stick figure is as long as the joint placement
    (the URDF origin) it spans, at any pose."""
    model = puma.model
    lengths = [np.linalg.norm(model.jointPlacements[j].translation)
               for j in range(1, model.njoints)]
    for q in (np.zeros(model.nq), np.array([0.3, -1.1, 0.7])):
        points = stick_points(model, q)
        assert points.shape == (model.njoints + 1, 3)
        seg = np.linalg.norm(np.diff(points[:model.njoints], axis=0), axis=1)
        np.testing.assert_allclose(seg, lengths, atol=1e-12)


def test_the_still_is_where_the_arms_differ_most():
    t = np.arange(100)
    same = np.zeros((100, 2))
    apart = np.zeros((100, 2))
    apart[:, 1] = np.exp(-0.5 * ((t - 37) / 5.0) ** 2)  # largest gap at sample 37
    assert spread_instant([same, apart], stride=1) == 37
    assert spread_instant([same]) == 99  # one arm: its last pose


def test_report_renders_without_sideways_overflow_at_1280(browser, paper_run):
    page = Page(browser, paper_run.folder / "report.html", width=1280, height=800)
    page.wait_for("document.readyState === 'complete' && [...document.images].every("
                  "i => i.complete)")
    assert page.evaluate("document.documentElement.scrollWidth") <= 1280
    assert page.evaluate("[...document.images].every(i => i.naturalWidth > 0)")
    # the full table is wider than the page and scrolls inside its own box
    assert page.evaluate("(() => { const b = document.querySelector('#metrics ~ .scroll');"
                         " return b.scrollWidth > b.clientWidth; })()")
    assert page.evaluate("document.querySelectorAll('a.thumb svg').length") == len(SCENARIOS)
    assert page.errors() == []
    page.close()
