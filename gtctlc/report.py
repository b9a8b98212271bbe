"""The run folder: tables, comparison with the paper, figures, animations, report.html.

:func:`write_run` turns a :class:`~gtctlc.study.suite.SuiteResult` into a folder::

    report.html          index linking everything below
    metrics.json/.csv/.md  scenario × controller × joint, every metric
    comparison.json/.md  the paper's claims beside ours, each judged
    failures.json        runs that diverged (time, joint, message)
    figures/*.png, *.svg tracking, tracking error, torque (chattering)
    animations/*.html    Meshcat animations, one per run, playable offline
    traces/*.npz         every trace (and .csv with output.trace_csv), the shared noise
    config.toml          the config as it ran: every gain resolved, only the scenarios
                         and controllers that ran (plus the disturbance's signal one)
    versions.json        gtctlc, pin, numpy, python versions and the seed
    manifest.json        every artefact with its path, size and SHA-256

The folder is staged and renamed into place only when complete
(:mod:`gtctlc.runfolder`).
"""

from __future__ import annotations

import html
import json
import math
import platform
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gtctlc.controllers.registry import BASELINE, GAIN_TUNED, Role, of_role
from gtctlc.metrics import records_to_markdown, write_metrics
from gtctlc.runfolder import staged_run_folder
from gtctlc.study.experiment import resolved_config
from gtctlc.study.suite import SuiteResult

__all__ = ["PAPER_CLAIMS", "compare_with_paper", "write_run"]

#: The paper's section-6 numbers (step scenario).
PAPER_CLAIMS = {
    "overshoot_gt_pct": 1.32,
    "overshoot_ctc_smc_pct": 6.44,
    "steady_state_error_gt_rad": 0.0,
    "steady_state_error_ctc_smc_rad": -1.6e-5,
}
def _members(records: list[dict], scenario: str, role: Role,
             families: Mapping[str, str] | None) -> list[str]:
    """The controllers of a scenario whose family has ``role``, by family name (then run
    order); ``families`` maps controller name → family (default: the name itself)."""
    names = list(dict.fromkeys(r["controller"] for r in records if r["scenario"] == scenario))
    fam = dict(families) if families is not None else {n: n for n in names}
    members = [n for n in names if fam.get(n) in of_role(role)]
    return sorted(members, key=lambda n: fam[n])


def _values(records, scenario: str, controllers: Sequence[str], key: str) -> dict[str, float]:
    """Worst-joint value of a metric per controller (max |·| keeps the sign)."""
    out = {}
    for c in controllers:
        vals = [r[key] for r in records if r["scenario"] == scenario and r["controller"] == c]
        vals = [v for v in vals if v is not None and not math.isnan(v)]
        if vals:
            out[c] = max(vals, key=abs)
    return out


def _fmt(d: dict[str, float], unit: str = "") -> str:
    return ", ".join(f"{k} {v:.4g}{unit}" for k, v in d.items()) or "n/a"


def compare_with_paper(records: list[dict], scenario: str = "step",
                       reference_kind: str = "step",
                       families: Mapping[str, str] | None = None) -> list[dict]:
    """Set each of the paper's step-scenario claims beside this run's numbers.

    Controllers are identified by family (their config ``type``, through ``families``:
    controller name → family; default: the names are the families), so a renamed CTC is
    still a CTC. Each metric is taken at the worst joint of each controller. Rules:

    * overshoot of GTCTLC/GTFSMC ≈ 1.32 %: supported if every gain-tuned controller
      overshoots by at most 2 × 1.32 % on every joint;
    * overshoot of CTC/SMC ≈ 6.44 %: supported if each lies within ±1 point of it;
    * gain-tuned overshoot below CTC/SMC's: supported if the largest gain-tuned
      overshoot is below the smallest CTC/SMC overshoot;
    * about the same rise time: supported if every gain-tuned rise time is within
      ±25 % of the mean CTC/SMC rise time;
    * gain-tuned steady-state error 0: supported if |e_ss| ≤ 1e-5 rad;
    * CTC/SMC steady-state error −1.6 × 10⁻⁵ rad: supported if |e_ss| ≤ 1e-4 rad
      (the order of magnitude; its sign depends on the model).

    Returns:
        One dict per claim: claim, paper, ours, supported (True/False/None when a
        controller is missing, or for every claim when the reference is not a step,
        which the paper's claims are about), rule.
    """
    gt = _members(records, scenario, GAIN_TUNED, families)
    base = _members(records, scenario, BASELINE, families)
    m = {(role, key): _values(records, scenario, names, key)
         for role, names in (("gt", gt), ("base", base))
         for key in ("overshoot_pct", "rise_time_s", "steady_state_error_rad")}

    def judged(ok, *needed):
        return None if reference_kind != "step" or not all(needed) else bool(ok)

    return [{"claim": claim, "paper": paper, "ours": ours, "supported": judged(ok(), *needed),
             "rule": rule} for claim, paper, ours, ok, needed, rule in _claims(m)]


def _claims(m: dict) -> list[tuple]:
    """(claim, paper, ours, judgement, values it needs, rule) for each claim."""
    P = PAPER_CLAIMS
    os_gt, os_base = m["gt", "overshoot_pct"], m["base", "overshoot_pct"]
    tr_gt, tr_base = m["gt", "rise_time_s"], m["base", "rise_time_s"]
    ss_gt, ss_base = m["gt", "steady_state_error_rad"], m["base", "steady_state_error_rad"]

    def same_rise_time() -> bool:
        mean = np.mean(list(tr_base.values())) if tr_base else math.nan
        return bool(tr_base) and all(abs(v - mean) <= 0.25 * mean for v in tr_gt.values())

    return [
        ("GTCTLC/GTFSMC overshoot ≈ 1.32 %", f"{P['overshoot_gt_pct']} %", _fmt(os_gt, " %"),
         lambda: all(v <= 2 * P["overshoot_gt_pct"] for v in os_gt.values()), (os_gt,),
         "every joint ≤ 2.64 %"),
        ("CTC/SMC overshoot ≈ 6.44 %", f"{P['overshoot_ctc_smc_pct']} %", _fmt(os_base, " %"),
         lambda: all(abs(v - P["overshoot_ctc_smc_pct"]) <= 1.0 for v in os_base.values()),
         (os_base,), "worst joint within ±1 point"),
        ("gain-tuned overshoot below CTC/SMC", "1.32 % < 6.44 %",
         f"{_fmt(os_gt, ' %')} vs {_fmt(os_base, ' %')}",
         lambda: os_gt and os_base and max(os_gt.values()) < min(os_base.values()),
         (os_gt, os_base), "max gain-tuned < min CTC/SMC"),
        ("about the same rise time", "about the same",
         f"{_fmt(tr_gt, ' s')} vs {_fmt(tr_base, ' s')}", same_rise_time, (tr_gt, tr_base),
         "within ±25 % of the mean CTC/SMC rise time"),
        ("gain-tuned steady-state error 0", "0 rad", _fmt(ss_gt, " rad"),
         lambda: all(abs(v) <= 1e-5 for v in ss_gt.values()), (ss_gt,), "|e_ss| ≤ 1e-5 rad"),
        ("CTC/SMC steady-state error −1.6e-5 rad", "-1.6e-05 rad", _fmt(ss_base, " rad"),
         lambda: all(abs(v) <= 1e-4 for v in ss_base.values()), (ss_base,),
         "|e_ss| ≤ 1e-4 rad (order of magnitude)"),
    ]


def comparison_markdown(rows: list[dict]) -> str:
    """The comparison as a Markdown table."""
    mark = {True: "yes", False: "no", None: "n/a"}
    recs = [{**r, "supported": mark[r["supported"]]} for r in rows]
    return records_to_markdown(recs, ["claim", "paper", "ours", "supported", "rule"])


def _versions(result: SuiteResult) -> dict:
    import pinocchio

    import gtctlc

    return {
        "gtctlc": gtctlc.__version__,
        "pin": pinocchio.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "seed": result.experiment.config.seed,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


@dataclass(frozen=True)
class _FigureTask:
    """One figure: its kind, the traces of one scenario, where to save it."""

    kind: str  # "tracking", "torque" or "error"
    scenario: str
    traces: tuple
    window: float | None
    folder: Path


def _draw_figure(task: _FigureTask) -> list[Path]:
    from gtctlc.plots import plot_error, plot_torque, plot_tracking, save_figure

    span = f" (first {task.window:g} s)" if task.window is not None else ""
    if task.kind == "tracking":
        fig = plot_tracking(task.traces, t_max=task.window,
                            title=f"{task.scenario}: step tracking{span}")
    elif task.kind == "error":
        fig = plot_error(task.traces, t_max=task.window,
                         title=f"{task.scenario}: tracking error{span}")
    else:
        fig = plot_torque(task.traces)
    return save_figure(fig, task.folder, f"{task.scenario}_{task.kind}")


def _figures(result: SuiteResult, folder: Path) -> None:
    """Every figure; on worker processes when the suite ran on several."""
    from gtctlc.errors import TaskFailed
    from gtctlc.study.executors import ProcessExecutor, SerialExecutor

    window = result.experiment.config.output.figure_window
    tasks = []
    for scenario in result.scenarios():
        traces = tuple(t for t in result.traces if t.scenario == scenario)
        kinds = ("tracking", "torque", "error") if scenario == "model_error" else (
            "tracking", "torque")
        tasks += [_FigureTask(kind, scenario, traces, window, folder) for kind in kinds]
    if result.executor is not None:  # the caller's pool, still open: reuse its workers
        done = result.executor.run(_draw_figure, tasks)
    else:
        executor = (ProcessExecutor(result.workers,
                                    preload=("gtctlc.plots", "matplotlib.pyplot"))
                    if result.workers > 1 else SerialExecutor())
        with executor:
            done = executor.run(_draw_figure, tasks)
    if done.interrupted:
        raise KeyboardInterrupt
    if done.errors:
        raise TaskFailed(done.errors[0])


def _animations(result: SuiteResult, folder: Path, fps: float) -> None:
    from gtctlc.viz import MeshcatExporter

    folder.mkdir(parents=True, exist_ok=True)
    with MeshcatExporter() as exporter:
        for tr in result.traces:
            if tr.t.size < 2:  # a run that diverged at once: nothing to animate
                continue
            robot = result.experiment.plant(tr.scenario)
            exporter.export(robot.model, robot.visual_model, tr.t, tr.q,
                            folder / f"{tr.scenario}-{tr.controller}.html",
                            q_ghost=tr.q_d, fps=fps,
                            title=f"{robot.name}: {tr.label}")


def _save_traces(result: SuiteResult, folder: Path, csv: bool) -> None:
    """Every trace as .npz (and .csv if asked), and the shared noise."""
    folder.mkdir()
    for tr in result.traces:
        tr.save_npz(folder / f"{tr.scenario}-{tr.controller}.npz", compress=False)
        if csv:
            tr.to_csv(folder / f"{tr.scenario}-{tr.controller}.csv")
    if result.disturbance is not None and result.signal_power is not None:
        np.savez_compressed(folder / "disturbance.npz", tau_dist=result.disturbance,
                            signal_power=result.signal_power)


def _report_html(result: SuiteResult, folder: Path, comparison: list[dict]) -> str:
    cfg = result.experiment.config
    esc = html.escape

    def table(rows: list[dict], keys: list[str]) -> str:
        head = "".join(f"<th>{esc(k)}</th>" for k in keys)
        body = []
        for r in rows:
            cells = []
            for k in keys:
                v = r.get(k, "")
                if isinstance(v, float):
                    v = "nan" if math.isnan(v) else f"{v:.4g}"
                elif v is True or v is False or v is None:
                    v = {True: "yes", False: "no", None: "n/a"}[v]
                cells.append(f"<td>{esc(str(v))}</td>")
            body.append("<tr>" + "".join(cells) + "</tr>")
        return f"<table><tr>{head}</tr>{''.join(body)}</table>"

    records = result.records
    keys = list(records[0].keys()) if records else []
    figs = sorted((folder / "figures").glob("*.png")) if (folder / "figures").is_dir() else []
    anims = (sorted((folder / "animations").glob("*.html"))
             if (folder / "animations").is_dir() else [])
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        f"<title>gtctlc run: {esc(cfg.name)}</title>",
        "<style>body{font-family:sans-serif;margin:2em;max-width:1200px}"
        "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;"
        "padding:2px 6px}img{max-width:100%}</style></head><body>",
        f"<h1>gtctlc run: {esc(cfg.name)}</h1><p>{esc(cfg.description)}</p>",
        f"<p>Robot <b>{esc(result.experiment.robot.name)}</b>, seed {cfg.seed}, "
        f"{cfg.simulation.duration} s at control_dt = {cfg.simulation.control_dt} s.</p>",
        "<h2>The paper's claims beside ours</h2>",
        table(comparison, ["claim", "paper", "ours", "supported", "rule"]),
    ]
    if result.failures:
        parts.append("<h2>Runs that diverged</h2><ul>" + "".join(
            f"<li>{esc(f.message)}</li>" for f in result.failures) + "</ul>")
    parts += ["<h2>Metrics</h2>",
              "<p><a href='metrics.csv'>metrics.csv</a> · <a href='metrics.json'>metrics.json"
              "</a> · <a href='metrics.md'>metrics.md</a></p>", table(records, keys)]
    if figs:
        parts.append("<h2>Figures</h2>")
        for p in figs:
            svg = p.with_suffix(".svg").name
            parts.append(f"<h3>{esc(p.stem)}</h3><a href='figures/{esc(svg)}'>"
                         f"<img src='figures/{esc(p.name)}' alt='{esc(p.stem)}'></a>")
    if anims:
        parts.append("<h2>Animations (Meshcat, offline)</h2><ul>" + "".join(
            f"<li><a href='animations/{esc(p.name)}'>{esc(p.stem)}</a></li>" for p in anims)
            + "</ul>")
    parts.append("<p><a href='config.toml'>config.toml</a> · <a href='versions.json'>"
                 "versions.json</a> · <a href='manifest.json'>manifest.json</a></p>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_run(result: SuiteResult, dest: str | Path, *, force: bool = False,
              figures: bool | None = None, animations: bool | None = None,
              traces: bool | None = None) -> Path:
    """Write the whole run folder for a suite result (staged, renamed when complete).

    Args:
        result: What :func:`gtctlc.study.suite.run_suite` returned.
        dest: The run folder to create.
        force: Replace an existing folder.
        figures, animations, traces: Override the config's ``[output]`` switches.

    Returns:
        The run folder's path.
    """
    cfg = result.experiment.config
    out = cfg.output
    figures = out.figures if figures is None else figures
    animations = out.animations if animations is None else animations
    traces = out.traces if traces is None else traces
    records = result.records
    comparison = compare_with_paper(records, reference_kind=cfg.reference.kind,
                                    families=result.families)
    run = {"config": cfg.name, "seed": cfg.seed, "scenarios": result.scenarios(),
           "controllers": result.controllers()}
    with staged_run_folder(dest, force=force, manifest_extra=run) as folder, \
            ThreadPoolExecutor(1) as background:
        t_start = time.perf_counter()
        # Figures on worker processes (when the suite used them) while this process
        # writes the tables, traces and animations; otherwise here, after them.
        parallel = figures and result.workers > 1
        drawing = background.submit(_figures, result, folder / "figures") if parallel else None
        t0 = time.perf_counter()
        write_metrics(records, folder)
        (folder / "comparison.json").write_text(json.dumps(comparison, indent=1) + "\n")
        (folder / "comparison.md").write_text(comparison_markdown(comparison))
        (folder / "failures.json").write_text(json.dumps(
            [f.__dict__ for f in result.failures], indent=1) + "\n")
        (folder / "config.toml").write_text(resolved_config(
            result.experiment, result.scenarios(), result.controllers()).to_toml())
        (folder / "versions.json").write_text(json.dumps(_versions(result), indent=1) + "\n")
        if traces:
            _save_traces(result, folder / "traces", out.trace_csv)
        result.timings["metrics"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        if animations:
            _animations(result, folder / "animations", out.animation_fps)
        result.timings["html"] = time.perf_counter() - t0
        if drawing is not None:
            drawing.result()  # re-raises a failure
            result.timings["figures"] = time.perf_counter() - t_start  # overlapped
        elif figures:
            t0 = time.perf_counter()
            _figures(result, folder / "figures")
            result.timings["figures"] = time.perf_counter() - t0
        (folder / "report.html").write_text(_report_html(result, folder, comparison))
    return Path(dest).expanduser().resolve()


def run_and_write(cfg, dest: str | Path, *, scenarios: Sequence[str] | None = None,
                  controllers: Sequence[str] | None = None, quiet: bool = True,
                  workers: int | None = None, force: bool = False,
                  figures: bool | None = None, animations: bool | None = None,
                  before_writing=None) -> tuple[SuiteResult, Path]:
    """Run a config's suite and write its run folder: what ``gtctlc run`` does.

    One pool of worker processes serves the simulations and then the figures; it starts
    (its forkserver importing Pinocchio) while this process builds the arm.

    Args:
        cfg: A validated Config.
        dest: The run folder.
        scenarios, controllers, quiet, workers: As for
            :func:`gtctlc.study.suite.run_suite` (workers default: serial for short suites).
        force, figures, animations: As for :func:`write_run`.
        before_writing: Called with the SuiteResult before the folder is written.

    Returns:
        (the SuiteResult, the run folder's path).
    """
    from contextlib import nullcontext

    from gtctlc.study.executors import ProcessExecutor
    from gtctlc.study.experiment import WORKER_MODULES, build_experiment
    from gtctlc.study.suite import run_suite, suite_workers

    workers = workers or suite_workers(cfg, scenarios, controllers)
    pool_cm = ProcessExecutor(workers, preload=WORKER_MODULES) if workers > 1 else nullcontext()
    with pool_cm as pool:
        if pool is not None:
            pool.start()
        exp = build_experiment(cfg)
        result = run_suite(exp, scenarios=scenarios, controllers=controllers, quiet=quiet,
                           workers=workers, executor=pool)
        if before_writing is not None:
            before_writing(result)
        folder = write_run(result, dest, force=force, figures=figures, animations=animations)
    return result, folder

