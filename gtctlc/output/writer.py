"""Writing a run folder: tables, comparison with the paper, figures, animations, report.

:func:`write_run` turns a :class:`~gtctlc.study.suite.SuiteResult` into a folder::

    report.html          index linking everything below
    metrics.json/.csv/.md  scenario × controller × joint, every metric
    comparison.json/.md  the paper's claims beside ours, per controller: reproduced, not
                         reproduced or n/a, and why (only for the paper's experiment)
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
(:mod:`gtctlc.output.runfolder`). :func:`run_and_write` is what ``gtctlc run`` does: the
suite and its folder, on one pool of worker processes.
"""

from __future__ import annotations

import json
import platform
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from gtctlc.output.animations import animatable, write_animations
from gtctlc.output.estimates import write_estimates
from gtctlc.output.figures import write_figures
from gtctlc.output.report import report_html
from gtctlc.output.runfolder import staged_run_folder
from gtctlc.output.tables import comparison_markdown, write_metrics
from gtctlc.study.experiment import resolved_config
from gtctlc.study.suite import SuiteResult
from gtctlc.warning_log import merged, recorded

__all__ = ["run_and_write", "warnings_text", "write_contents", "write_run"]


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


def _write_tables(result: SuiteResult, folder: Path, records: list[dict],
                  comparison: list[dict]) -> None:
    """metrics.*, comparison.*, failures.json, config.toml (as it ran), versions.json."""
    write_metrics(records, folder)
    (folder / "comparison.json").write_text(json.dumps(comparison, indent=1) + "\n")
    (folder / "comparison.md").write_text(comparison_markdown(comparison), encoding="utf-8")
    (folder / "failures.json").write_text(json.dumps(
        [f.__dict__ for f in result.failures]
        + [{**f.__dict__, "seed": k} for k, f in result.seed_failures], indent=1) + "\n")
    (folder / "config.toml").write_text(resolved_config(
        result.experiment, result.scenarios(), result.controllers(),
        result.signal_power).to_toml(), encoding="utf-8")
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
              traces: bool | None = None, quiet: bool = True) -> Path:
    """Write the whole run folder for a suite result (staged, renamed when complete).

    ``result.timings`` gains the wall time [s] of each part: ``tables`` (metrics,
    comparison, config, and the traces), ``animations``, ``figures`` (on worker
    processes alongside the others when the suite used workers) and ``writing`` (all
    of it, from start to the folder renamed into place).

    Args:
        result: What :func:`gtctlc.study.suite.run_suite` returned.
        dest: The run folder to create.
        force: Replace an existing gtctlc run folder
            (:func:`gtctlc.output.runfolder.check_free`).
        figures, animations, traces: Override the config's ``[output]`` switches.
        quiet: No progress output (else a line, or a bar on a terminal, per file).

    Returns:
        The run folder's path.
    """
    manifest: dict = {}
    t_start = time.perf_counter()
    with staged_run_folder(dest, force=force, manifest_extra=manifest) as folder:
        manifest.update(write_contents(result, folder, figures=figures,
                                       animations=animations, traces=traces, quiet=quiet))
    result.timings["writing"] = time.perf_counter() - t_start
    return Path(dest).expanduser().resolve()


def write_contents(result: SuiteResult, folder: Path, *, figures: bool | None = None,
                   animations: bool | None = None, traces: bool | None = None,
                   quiet: bool = True, videos: bool | None = None) -> dict:
    """Write a suite result's artefacts into a (staging) folder; see :func:`write_run`.

    Returns:
        What the manifest records of the run: config, seed, scenarios, controllers.
    """
    from gtctlc.progress import Progress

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
    records = result.records
    comparison = result.comparison()
    progress = Progress(_file_count(result, figures, animations, traces), quiet=quiet,
                        desc="writing", unit="file")
    # Figures on worker processes (when the suite used them) while this process writes
    # the tables, traces and animations; otherwise here, after them.
    pool = _figure_pool(result) if figures and result.workers > 1 else None
    background = ThreadPoolExecutor(1)
    try:
        with recorded(during):
            drawing = (background.submit(_figures, result, folder, progress, pool)
                       if pool is not None else None)
            _tables_traces_animations(result, folder, records, comparison, progress,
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
    except KeyboardInterrupt:  # SIGINT, SIGTERM, SIGHUP: the figures are not waited for
        abort = getattr(pool, "abort", None)
        if abort is not None:  # local processes: terminated now
            abort()
        raise
    finally:
        background.shutdown(wait=False, cancel_futures=True)
        if pool is not None and pool is not result.executor:
            pool.close()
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


def _figure_pool(result: SuiteResult):
    """The worker processes that draw the figures: the suite's own pool if it is still
    open, else new ones (which the figures' matplotlib import warms)."""
    from gtctlc.study.executors import ProcessExecutor

    if result.executor is not None:
        return result.executor
    return ProcessExecutor(result.workers, preload=("gtctlc.plots", "matplotlib.pyplot"))


def _figures(result: SuiteResult, folder: Path, progress, pool=None) -> float:
    """Draw the figures (a progress step each), on ``pool`` if given; their wall time [s]."""
    t0 = time.perf_counter()
    write_figures(result, folder / "figures", executor=pool,
                  on_figure=lambda p: progress.step(label=f"figures/{p.name}"))
    write_estimates(result, folder / "figures", result.experiment.config.output.figure_formats)
    return time.perf_counter() - t0


def _check_drawable(exp, animations: bool | None, quiet: bool) -> tuple[bool, bool]:
    """What the animations and videos need, before the runs: imageio-ffmpeg and the
    meshes (read on first use: one that cannot be is an error now, not after the runs);
    (animations, videos) to write: neither for an arm without visual geometry (one
    warning, :func:`~gtctlc.output.animations.animatable`)."""
    out = exp.config.output
    animations = out.animations if animations is None else animations
    if out.video:
        from gtctlc.viz.video import video_modules

        video_modules()
    if not (out.video or animations):
        return False, False
    drawable = animatable(exp.robot, quiet=quiet, videos=out.video)
    return animations and drawable, out.video and drawable


def _prepared(cfg, animations: bool | None, quiet: bool):
    """The experiment built and what its animations and videos need checked
    (:func:`_check_drawable`), with the warnings of both, kept for warnings.txt now (the
    caller's log fills only when its block ends, after the folder is written):
    (experiment, animations, videos, warnings)."""
    from gtctlc.study.experiment import build_experiment

    checks: list[str] = []
    with recorded(checks):
        exp = build_experiment(cfg)
        animations, videos = _check_drawable(exp, animations, quiet)
    return exp, animations, videos, checks


def run_and_write(cfg, dest: str | Path, *, scenarios: Sequence[str] | None = None,
                  controllers: Sequence[str] | None = None, quiet: bool = True,
                  workers: int | None = None, force: bool = False,
                  figures: bool | None = None, animations: bool | None = None,
                  before_writing=None, command: str = "python") -> tuple[SuiteResult, Path]:
    """Run a config's suite and write its run folder: what ``gtctlc run`` does.

    The staging folder is made first, so that an output location that cannot be
    written is an error before anything is simulated. One pool of worker processes
    serves the simulations and then the figures; it starts (its forkserver importing
    Pinocchio) while this process builds the arm.

    Args:
        cfg: A validated Config.
        dest: The run folder.
        scenarios, controllers, quiet, workers: As for
            :func:`gtctlc.study.suite.run_suite` (workers default: serial for short
            suites); ``quiet`` also for :func:`write_run`.
        force, figures, animations: As for :func:`write_run`.
        before_writing: Called with the SuiteResult before the folder is written.
        command: What runs it, for the manifest (``"run"`` from the command line).

    Returns:
        (the SuiteResult, the run folder's path).
    """
    from contextlib import nullcontext

    from gtctlc.config.selection import selected
    from gtctlc.study.executors import ProcessExecutor
    from gtctlc.study.experiment import WORKER_MODULES
    from gtctlc.study.main_guard import serial_if_unguarded
    from gtctlc.study.suite import run_suite, suite_workers

    log: list[str] = []
    with recorded(log):
        cfg = selected(cfg, scenarios, controllers)  # only what runs is built and checked
        workers = serial_if_unguarded(workers or suite_workers(cfg, scenarios, controllers),
                                      "run_and_write")
    manifest: dict = {}
    with staged_run_folder(dest, force=force, command=command,
                           manifest_extra=manifest) as folder, recorded(log):
        pool_cm = (ProcessExecutor(workers, preload=WORKER_MODULES) if workers > 1
                   else nullcontext())
        with pool_cm as pool:
            if pool is not None:
                pool.start()
            exp, animations, videos, checks = _prepared(cfg, animations, quiet)
            result = run_suite(exp, scenarios=scenarios, controllers=controllers,
                               quiet=quiet, workers=workers, executor=pool)
            result.warnings = merged(log, checks, result.warnings)
            if before_writing is not None:
                before_writing(result)
            t_start = time.perf_counter()
            manifest.update(write_contents(result, folder, figures=figures,
                                           animations=animations, quiet=quiet,
                                           videos=videos))
    result.timings["writing"] = time.perf_counter() - t_start
    return result, Path(dest).expanduser().resolve()
