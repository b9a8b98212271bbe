"""report.html: a run folder on one page, in the order of the paper.

After a few lines about the run (arm, horizon, controllers, their health) come the
scenarios in the paper's order (step, disturbance, model error), each with a summary
(one row per controller: the metrics of what the scenario is about, each on its worst
joint and naming it, and its health; :mod:`gtctlc.output.summary`), its figure, and a
still of its animation linking to it; then the paper's
claims beside ours (for the paper's config only), the runs that diverged, every warning
of the run in full (as warnings.txt), every metric of every joint in a table that scrolls
inside its own box, what each metric means with its unit, and the files. Nothing is
wider than the window.
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import TYPE_CHECKING

from gtctlc.config.scenario_registry import in_run_order, known
from gtctlc.output.html import Column, figure, page, table

if TYPE_CHECKING:
    from gtctlc.study.suite_result import SuiteResult

__all__ = ["heading", "is_paper_config", "report_html", "scenario_order"]


def is_paper_config(cfg) -> bool:
    """Whether a config declares itself the paper's experiment (``paper_experiment =
    true``, as the shipped ``paper`` does): only its runs are set beside the paper's
    claims."""
    return bool(cfg.paper_experiment)


def scenario_order(scenarios: list[str]) -> list[str]:
    """The scenarios that ran in the registry's order (the paper's: step, disturbance,
    model error, then those registered after them), any others after them."""
    return in_run_order(scenarios)


def heading(name: str) -> str:
    """A scenario's section heading (its registry row's; else its name)."""
    row = known(name)
    return row.heading if row is not None else name


def report_html(result: SuiteResult, folder: Path, comparison: list[dict]) -> str:
    """The page of a run folder being written (its figures/ and animations/ linked).

    Args:
        result: The suite that ran.
        folder: The (staging) run folder, whose figures and animations it links.
        comparison: The rows of :func:`gtctlc.analysis.comparison.compare_with_paper`.
    """
    records = result.records
    order = scenario_order(result.scenarios())
    if not is_paper_config(result.experiment.config):
        comparison = []
    parts = [_intro(result, records), _contents(order, bool(comparison), bool(result.warnings),
                                                bool(result.realism_records))]
    for i, scenario in enumerate(order, 1):
        parts.append(_scenario(result, records, folder, scenario, i))
    if comparison:
        parts.append(_comparison(comparison))
    if result.realism_records:
        parts.append(_realism(result))
    if result.failures or result.seed_failures:
        parts.append("<h2 id='diverged'>Runs that diverged</h2><ul>" + "".join(
            f"<li>{html.escape(f.message)}</li>" for f in result.failures) + "".join(
            f"<li>seed {k}: {html.escape(f.message)}</li>" for k, f in result.seed_failures)
            + "</ul>")
    if result.warnings:
        parts.append(_warnings(result.warnings))
    parts += [_every_metric(records, result), _definitions(records), _files(folder)]
    return page(f"gtctlc run: {result.experiment.config.name}", parts)


def _intro(result: SuiteResult, records: list[dict]) -> str:
    from gtctlc.analysis.health import health_line

    esc = html.escape
    cfg, robot = result.experiment.config, result.experiment.robot
    sim = cfg.simulation
    seeds = (f" ({cfg.seeds} seeds: noise realisations and model-error plants)"
             if result.seeded else "")
    return (f"<p>{esc(cfg.description)}</p>"
            f"<p>Arm <b>{esc(robot.name)}</b> ({robot.nv} joints: "
            f"{esc(', '.join(robot.joint_names))}); {sim.duration:g} s per run, control every "
            f"{sim.control_dt * 1e3:g} ms; seed {cfg.seed}{seeds}. Controllers: "
            f"{esc(', '.join(result.controllers()))}.</p>"
            f"<p><b>{esc(health_line(records))}</b></p>")


def _contents(order: list[str], comparison: bool, warned: bool = False,
              realism: bool = False) -> str:
    links = [(f"#{s}", f"{i}. {heading(s)}") for i, s in enumerate(order, 1)]
    if comparison:
        links.append(("#paper", "the paper's claims"))
    if realism:
        links.append(("#realism", "ideal loop against the config's"))
    if warned:
        links.append(("#warnings", "warnings"))
    links += [("#metrics", "every metric"), ("#definitions", "what the metrics mean"),
              ("#files", "files")]
    return "<p class='muted'>" + " · ".join(
        f"<a href='{h}'>{html.escape(t)}</a>" for h, t in links) + "</p>"


def _scenario(result: SuiteResult, records: list[dict], folder: Path, scenario: str,
              number: int) -> str:
    """One scenario: heading, what it is, the summary, the figure, the animation."""
    from gtctlc.analysis.seed_stats import seeds_note
    from gtctlc.output.summary import summary_html
    from gtctlc.robot.units import joint_unit_map

    esc = html.escape
    row = known(scenario)
    parts = [f"<h2 id='{esc(scenario)}'>{number}. {esc(heading(scenario))}</h2>"
             f"<p>{esc(row.title if row else scenario)}. One row per "
             "controller: each metric on its worst joint, named in brackets (the largest; "
             "a steady-state error largest in magnitude, with its sign)."
             f"{esc(row.note if row else '')}</p>",
             summary_html(records, scenario, units=joint_unit_map(result.experiment.robot))]
    if seeds_note(records, scenario):
        parts.append(f"<p>{esc(seeds_note(records, scenario))}</p>")
    if row is not None and row.disturbance == "noise":
        from gtctlc.output.noise import noise_html

        parts.append(noise_html(result))
    png = folder / "figures" / f"{scenario}.png"
    if png.is_file():
        svg = png.with_suffix(".svg")
        link = f"figures/{svg.name}" if svg.is_file() else f"figures/{png.name}"
        parts.append(figure(f"figures/{png.name}", "Per joint (rows): the position against "
                            "the reference and the tracking error over the transient, the "
                            "applied torque over the whole run", link=link))
    page_file = folder / "animations" / f"{scenario}.html"
    if page_file.is_file():
        parts.append(_animation(result, scenario, page_file, folder))
    return "\n".join(parts)


def _animation(result: SuiteResult, scenario: str, page_file: Path, folder: Path) -> str:
    """The still of the animation, linking to it, and the per-run pages if any."""
    from gtctlc.output.thumbnail import thumbnail_svg

    esc = html.escape
    href = f"animations/{page_file.name}"
    runs = sorted(p for p in (folder / "animations").glob(f"{scenario}-*.html"))
    more = (" One controller per page: " + ", ".join(
        f"<a href='animations/{esc(p.name)}'>{esc(p.stem.split('-', 1)[1])}</a>" for p in runs)
        + ".") if runs else ""
    return (f"<p><a class='thumb' href='{esc(href)}' title='play the animation'>"
            f"{thumbnail_svg(result, scenario)}</a><br><a href='{esc(href)}'>Play the "
            "animation</a>: every controller's arm side by side on one timeline, the "
            "reference pose as a translucent ghost, with play/pause, a slider and looping "
            f"(offline; keep animations/assets/ next to it).{more}</p>")


def _comparison(comparison: list[dict]) -> str:
    keys = list(dict.fromkeys(k for row in comparison for k in row))
    rows = [{k: "n/a" if v is None else v for k, v in row.items()} for row in comparison]
    return ("<h2 id='paper'>The paper's claims beside ours</h2><p>The paper's numbers for "
            "the step scenario, ours per controller and joint, the verdict with the "
            "two-sided rule it follows (on every joint), and why, computed from the run "
            "(comparison.md, comparison.json).</p>"
            + table(rows, keys, scroll=True))


def _realism(result: SuiteResult) -> str:
    """The controllers' key metrics and ranks under the ideal loop and the config's."""
    from gtctlc.analysis.metrics import METRIC_UNITS
    from gtctlc.analysis.realism_ranking import KEY_METRICS, RANK_METRIC, realism_ranking

    esc = html.escape
    (a, first), (b, second) = result.realism_records.items()
    scenario = "step" if any(r["scenario"] == "step" for r in first) else first[0]["scenario"]
    rows = realism_ranking(first, second, (a, b), scenario)
    cols: list[Column | str] = ["controller"]
    for loop in (a, b):
        cols += [Column(f"{k} ({loop})", unit=METRIC_UNITS.get(k, "")) for k, _ in KEY_METRICS]
        cols += [f"status ({loop})", f"rank ({loop})"]
    cols.append("rank change")
    moved = [r["controller"] for r in rows if r["rank change"]]
    change = (f"The ranking changes for {esc(', '.join(moved))}." if moved else
              "The ranking does not change.")
    return (f"<h2 id='realism'>The ideal loop against {esc(b)}</h2><p>The same suite run "
            f"under the ideal loop ({esc(a)}: the true state, the torque at once, no "
            f"Coulomb friction) and under this config's ({esc(b)}), at the same rates; "
            f"each controller on {esc(heading(scenario))}, each metric on its worst joint "
            "(effort: the sum over the joints). Ranked by "
            f"<b>{esc(RANK_METRIC)}</b>, the RMS tracking error on the worst joint, "
            "smallest first (a run that diverged ranks last); rank change = rank under "
            f"{esc(a)} − rank under {esc(b)} (> 0: better under {esc(b)}). {change} "
            "Both sets of records: <a href='realism.csv'>realism.csv</a>.</p>"
            + table(rows, cols, scroll=True))


def _warnings(texts: list[str]) -> str:
    """Every warning of the run in full, as warnings.txt keeps them."""
    return ("<h2 id='warnings'>Warnings</h2><p>Every warning of the run, in full "
            "(<a href='warnings.txt'>warnings.txt</a>; the console shows each on one "
            "line):</p><ul>" + "".join(f"<li>{html.escape(t)}</li>" for t in texts)
            + "</ul>")


def _every_metric(records: list[dict], result: SuiteResult) -> str:
    from gtctlc.analysis.health import flags_text
    from gtctlc.analysis.metrics import METRIC_KEYS, METRIC_UNITS, PAIRED_KEYS
    from gtctlc.output.summary import RESOLUTION
    from gtctlc.robot.units import joint_units, units_label

    joints = joint_units(result.experiment.robot.model)  # a prismatic joint's: m, N
    cols: list[Column | str] = ["scenario", "controller", "joint"]
    cols += ["seed"] if any("seed" in r for r in records) else []
    cols += [Column(k, k, units_label(METRIC_UNITS.get(k, ""), joints), RESOLUTION.get(k, 0.0))
             for k in (*METRIC_KEYS, *PAIRED_KEYS) if any(k in r for r in records)]
    cols += ["status", "flags"]
    rows = [{**r, "flags": flags_text(r.get("flags") or [], r.get("expected_flags") or [])}
            for r in records]
    return ("<h2 id='metrics'>Every metric of every joint</h2><p>"
            "<a href='metrics.csv'>metrics.csv</a> · <a href='metrics.json'>metrics.json</a>"
            " · <a href='metrics.md'>metrics.md</a>; values under a metric's resolution "
            "are shown as 0; a blank cell is a metric not defined for that scenario. The "
            "step metrics of the disturbance runs (overshoot, rise and settling time, "
            "e_ss) are computed as for any run, but they describe the noise: the "
            "disturbance's effect is dist_rms_rad and dist_peak_rad.</p>"
            + table(rows, cols, scroll=True, row_class="status"))


def _definitions(records: list[dict]) -> str:
    from gtctlc.analysis.health import EXPECTED_LEGEND
    from gtctlc.analysis.metrics import METRIC_UNITS
    from gtctlc.output.definitions import FLAG_DEFINITIONS, METRIC_DEFINITIONS

    esc = html.escape
    items = []
    for key, (short, text) in METRIC_DEFINITIONS.items():
        if any(key in r for r in records):
            unit = METRIC_UNITS.get(key)
            items.append(f"<dt>{esc(key)}{f' [{esc(unit)}]' if unit else ''}</dt>"
                         f"<dd>{esc(short)}: {esc(text)}</dd>")
    flags = "".join(f"<dt>{esc(f)}</dt><dd>{esc(text)}</dd>"
                    for f, text in FLAG_DEFINITIONS.items())
    return ("<h2 id='definitions'>What the metrics mean</h2><p>Per joint, with e = q_d − q "
            "[rad], y₀ = q(0), y_f the settled value (the mean of q over the last 5 % of the "
            "samples), r = q_d(T) and τ the applied torque. "
            "In the summaries, each metric is the controller's worst joint.</p>"
            f"<dl class='defs'>{''.join(items)}</dl><p>A run's health is <b>ok</b>, "
            "<b>diverged</b> (it stopped early; its metrics cover what it ran) or "
            "<b>flagged</b> with each check it fails (thresholds: the config's [health]):"
            f"</p><dl class='defs'>{flags}</dl><p>{esc(EXPECTED_LEGEND)}.</p>")


def _files(folder: Path) -> str:
    names = ["config.toml", "comparison.md", "failures.json", "warnings.txt",
             "versions.json", "manifest.json"]
    if (folder / "realism.csv").is_file():
        names.insert(1, "realism.csv")
    if (folder / "traces").is_dir():
        names.append("traces/")
    return "<h2 id='files'>Files</h2><p>" + " · ".join(
        f"<a href='{n}'>{n}</a>" for n in names) + "</p>"
