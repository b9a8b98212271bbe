"""Writing a run folder: tables, comparison with the paper, figures, animations, report.

:func:`write_run` turns a :class:`~gtctlc.study.suite.SuiteResult` into a folder::

    report.html          index linking everything below
    metrics.json/.csv/.md  scenario × controller × joint, every metric
    comparison.json/.md  the paper's claims beside ours, per controller: reproduced, not
                         reproduced or n/a, and why (only for the paper's experiment)
    realism.csv          with a [realism] that is not ideal: the records under the ideal
                         loop and under the config's, a ``realism`` column first
    failures.json        runs that diverged (time, joint, message)
    warnings.txt         every warning of the run, in full, one per line (the console
                         shows each as one short line pointing here)
    figures/<scenario>.png  one figure per scenario: position, error, torque per joint
    figures/estimates-<scenario>-<controller>.png  an adaptive law's θ̂(t) (APBC's runs)
    animations/*.html    one page per scenario comparing the controllers (Meshcat's
                         viewer, offline), and assets/ (viewer, player, meshes, once)
    videos/*.mp4, .gif   with output.video: the same comparisons as video, rendered
                         offline (:mod:`gtctlc.output.videos`)
    traces/*.npz         every trace, zlib-compressed and lossless (tau left out when it
                         is tau_cmd), .csv too with output.trace_csv; the shared noise;
                         with seeds = N, seed k's runs as <scenario>-<controller>-seed<k>
    config.toml          the config as it ran: every gain resolved, only the scenarios
                         and controllers that ran (plus the disturbance's signal one),
                         the disturbance's signal_power as measured
    versions.json        gtctlc, pin, numpy, python versions and the seed
    manifest.json        every artefact with its path, size and SHA-256

The folder is staged and renamed into place only when complete
(:mod:`gtctlc.output.runfolder`). Everything written is read from the result (its
records, comparison and config as it ran were computed once by the study); nothing here
simulates or builds a controller. :func:`gtctlc.study.run.run_and_write` is what
``gtctlc run`` does: the suite and its folder, on one pool of worker processes.
"""

from __future__ import annotations

import json
import platform
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.output.alongside import alongside
from gtctlc.output.animations import animatable, write_animations
from gtctlc.output.estimates import write_estimates
from gtctlc.output.figures import write_figures
from gtctlc.output.report import report_html
from gtctlc.output.runfolder import staged_run_folder
from gtctlc.output.tables import comparison_markdown, records_to_csv, write_metrics
from gtctlc.progress import Progress
from gtctlc.version import installed_version
from gtctlc.warning_log import merged, recorded

if TYPE_CHECKING:
    from gtctlc.study.suite_result import SuiteResult

__all__ = ["warnings_text", "write_contents", "write_run"]


def _versions(result: SuiteResult) -> dict:
    import pinocchio

    return {
        "gtctlc": installed_version(),
        "pin": pinocchio.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "seed": result.experiment.config.seed,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def _write_tables(result: SuiteResult, folder: Path, records: list[dict],
                  comparison: list[dict]) -> None:
    """metrics.*, comparison.*, failures.json, config.toml (as it ran), versions.json."""
    write_metrics(records, folder)
    if result.realism_records:  # the suite under the ideal loop and the config's
        from gtctlc.analysis.realism_ranking import tagged_records

        (folder / "realism.csv").write_text(
            records_to_csv(tagged_records(result.realism_records), first=("realism",)),
            encoding="utf-8")
    (folder / "comparison.json").write_text(json.dumps(comparison, indent=1) + "\n")
    (folder / "comparison.md").write_text(comparison_markdown(comparison), encoding="utf-8")
    (folder / "failures.json").write_text(json.dumps(
        [f.to_dict() for f in result.failures]
        + [{**f.to_dict(), "seed": k} for k, f in result.seed_failures], indent=1) + "\n")
    assert result.config_as_run is not None, "run_suite computes the config as it ran"
    (folder / "config.toml").write_text(result.config_as_run.to_toml(), encoding="utf-8")
    (folder / "versions.json").write_text(json.dumps(_versions(result), indent=1) + "\n")


def warnings_text(texts: Sequence[str]) -> str:
    """warnings.txt: how many, then each warning's full text on a line of its own."""
    if not texts:
        return "No warnings.\n"
    head = f"{len(texts)} warning{'s' if len(texts) != 1 else ''}, in full, one per line:"
    return "\n\n".join([head, *texts]) + "\n"


def _save_traces(result: SuiteResult, folder: Path, csv: bool) -> None:
    """Every trace as compressed .npz (lossless; and .csv if asked), and the shared noise."""
    folder.mkdir()
    named = [(f"{tr.scenario}-{tr.controller}", tr) for tr in result.traces]
    named += [(f"{tr.scenario}-{tr.controller}-seed{k}", tr) for k, tr in result.seeded]
    for stem, tr in named:
        tr.save_npz(folder / f"{stem}.npz")
        if csv:
            tr.to_csv(folder / f"{stem}.csv")
    if result.disturbance is not None and result.signal_power is not None:
        np.savez_compressed(folder / "disturbance.npz", tau_dist=result.disturbance,
                            signal_power=result.signal_power)


def _file_count(result: SuiteResult, figures: bool, animations: bool, traces: bool) -> int:
    """How many progress steps writing takes: tables, traces, pages, figures, report."""
    per_run = result.experiment.config.output.per_run_animations
    pages = len(result.scenarios()) * (1 + (len(result.controllers()) if per_run else 0))
    return (2 + int(traces) + (pages if animations else 0)
            + (len(result.scenarios()) if figures else 0))


def write_run(result: SuiteResult, dest: str | Path, *, force: bool = False,
              figures: bool | None = None, animations: bool | None = None,
              traces: bool | None = None, quiet: bool = True, executor=None) -> Path:
    """Write the whole run folder for a suite result (staged, renamed when complete).

    ``result.timings`` gains the wall time [s] of each part: ``tables`` (metrics,
    comparison, config, and the traces), ``animations``, ``figures`` (on the executor's
    workers alongside the others when one is given) and ``writing`` (all of it, from
    start to the folder renamed into place).

    Args:
        result: What :func:`gtctlc.study.suite.run_suite` returned.
        dest: The run folder to create.
        force: Replace an existing gtctlc run folder
            (:func:`gtctlc.output.runfolder.check_free`).
        figures, animations, traces: Override the config's ``[output]`` switches.
        quiet: No progress output (else a line, or a bar on a terminal, per file).
        executor: An open :class:`~gtctlc.study.executors.Executor` to draw the figures
            on, alongside the rest (left open); default: drawn here, after the rest.

    Returns:
        The run folder's path.
    """
    manifest: dict = {}
    t_start = time.perf_counter()
    with staged_run_folder(dest, force=force, manifest_extra=manifest) as folder:
        manifest.update(write_contents(result, folder, figures=figures,
                                       animations=animations, traces=traces, quiet=quiet,
                                       executor=executor))
    result.timings["writing"] = time.perf_counter() - t_start
    return Path(dest).expanduser().resolve()


def write_contents(result: SuiteResult, folder: Path, *, figures: bool | None = None,
                   animations: bool | None = None, traces: bool | None = None,
                   quiet: bool = True, videos: bool | None = None, executor=None) -> dict:
    """Write a suite result's artefacts into a (staging) folder; see :func:`write_run`.

    Returns:
        What the manifest records of the run: config, seed, scenarios, controllers.
    """
    cfg = result.experiment.config
    out = cfg.output
    figures = out.figures if figures is None else figures
    animations = out.animations if animations is None else animations
    videos = out.video if videos is None else videos
    during: list[str] = []  # writing's warnings, for warnings.txt
    with recorded(during):
        if (animations or videos) and not animatable(result.experiment.robot, videos=videos):
            animations = videos = False  # no visual geometry: figures and tables only
    traces = out.traces if traces is None else traces
    comparison = result.comparison_rows
    progress = Progress(_file_count(result, figures, animations, traces), quiet=quiet,
                        desc="writing", unit="file")
    # Figures on the executor's workers (when given) while this process writes the
    # tables, traces and animations; otherwise here, after them.
    pool = executor if figures else None
    try:
        with recorded(during), alongside(pool) as background:
            drawing = (background.submit(_figures, result, folder, progress, pool)
                       if pool is not None else None)
            _tables_traces_animations(result, folder, result.records, comparison, progress,
                                      traces=traces, animations=animations)
            if drawing is not None:
                result.timings["figures"] = drawing.result()  # re-raises a failure
            elif figures:
                result.timings["figures"] = _figures(result, folder, progress)
            if videos:
                _videos(result, folder, quiet)
        result.warnings = merged(result.warnings, during)  # writing's too (matplotlib …)
        (folder / "warnings.txt").write_text(warnings_text(result.warnings), encoding="utf-8")
        (folder / "report.html").write_text(report_html(result, folder, comparison),
                                             encoding="utf-8")
        progress.step(label="report.html")
    finally:
        progress.close()
    return {"config": cfg.name, "seed": cfg.seed, "scenarios": result.scenarios(),
            "controllers": result.controllers()}


def _tables_traces_animations(result: SuiteResult, folder: Path, records: list[dict],
                              comparison: list[dict], progress, *, traces: bool,
                              animations: bool) -> None:
    """The tables and traces, then the animations, each a progress step; their times."""
    out = result.experiment.config.output
    t0 = time.perf_counter()
    _write_tables(result, folder, records, comparison)
    progress.step(label="metrics, comparison, config")
    if traces:
        _save_traces(result, folder / "traces", out.trace_csv)
        progress.step(label="traces")
    result.timings["tables"] = time.perf_counter() - t0
    if animations:
        t0 = time.perf_counter()
        write_animations(result, folder / "animations", fps=out.animation_fps,
                         per_run=out.per_run_animations,
                         on_page=lambda p: progress.step(label=f"animations/{p.name}"))
        result.timings["animations"] = time.perf_counter() - t0


def _videos(result: SuiteResult, folder: Path, quiet: bool) -> None:
    """Each scenario's MP4 and GIF (their own progress lines); their wall time [s]."""
    from gtctlc.output.videos import VIDEOS, VideoOptions, write_videos

    out = result.experiment.config.output
    t0 = time.perf_counter()
    write_videos(result, folder / VIDEOS, VideoOptions(out.animation_fps, out.video_width,
                                                       out.video_height, out.video_gif),
                 quiet=quiet)
    result.timings["videos"] = time.perf_counter() - t0


def _figures(result: SuiteResult, folder: Path, progress, pool=None) -> float:
    """Draw the figures (a progress step each), on ``pool`` if given; their wall time [s]."""
    t0 = time.perf_counter()
    write_figures(result, folder / "figures", executor=pool,
                  on_figure=lambda p: progress.step(label=f"figures/{p.name}"))
    write_estimates(result, folder / "figures", result.experiment.config.output.figure_formats)
    return time.perf_counter() - t0
