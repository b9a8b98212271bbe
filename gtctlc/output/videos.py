"""A run folder's videos: each scenario's comparison as ``videos/<scenario>.mp4`` and ``.gif``.

The same scene as ``animations/<scenario>.html`` (every controller's arm side by side in
the figures' colours, each over the translucent reference, the legend, the labels, the
time), rendered offline by :func:`gtctlc.viz.video.export_video`. Two ways in:

* :func:`write_videos`: ``gtctlc run`` with ``[output] video = true`` writes them into
  the folder it stages, from the suite in memory;
* :func:`add_videos`: ``gtctlc animate RUN_FOLDER --video`` reads a finished folder
  (its ``config.toml``, ``manifest.json``, ``failures.json`` and ``traces/*.npz``),
  rebuilds the arm's visual geometry and adds them
  (:func:`~gtctlc.output.addition.adding_to_run_folder`: the manifest lists them, and
  nothing is left half-written).

Progress: a line per scenario's frames as they are rendered (every ~5 %), on stderr.
Units: frame rates [frames/s], sizes [px].
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from gtctlc.errors import ArgumentError, RunFolderError, TraceFileError
from gtctlc.names import check_name, check_unique, resolve_name
from gtctlc.output.animations import comparison_arms, scenario_arms, scenario_title

if TYPE_CHECKING:
    from gtctlc.robot import Robot
    from gtctlc.study.suite_result import SuiteResult
    from gtctlc.viz import Arm

__all__ = ["VIDEOS", "VideoOptions", "add_videos", "folder_arms", "video_names", "write_videos"]

VIDEOS = "videos"


@dataclass(frozen=True)
class VideoOptions:
    """How the videos are made.

    Attributes:
        fps: The MP4's frame rate [frames/s] (the GIF's is at most 15).
        width, height: The MP4's size [px] (the GIF is half as large).
        gif: Write the GIF beside each MP4.
    """

    fps: float = 30.0
    width: int = 1280
    height: int = 720
    gif: bool = True


def video_names(scenarios: Sequence[str], gif: bool) -> list[str]:
    """The files the videos of these scenarios are, relative to the run folder."""
    exts = (".mp4", ".gif") if gif else (".mp4",)
    return [f"{VIDEOS}/{s}{ext}" for s in scenarios for ext in exts]


def _export(robot: Robot, arms: list[Arm], ref: Arm, scenario: str, folder: Path,
            options: VideoOptions, quiet: bool) -> list[Path]:
    from gtctlc.progress import Progress
    from gtctlc.viz.geometry import GeometryCache
    from gtctlc.viz.video import export_video

    progress: Progress | None = None

    def step(done: int, total: int) -> None:
        nonlocal progress
        if progress is None:
            progress = Progress(total, quiet=quiet, desc=f"{VIDEOS}/{scenario}.mp4",
                                unit="frame")
        progress.step()

    try:
        return export_video(
            robot.model, robot.visual_model, arms, folder / f"{scenario}.mp4",
            reference=(ref.t, ref.q), title=f"{robot.name}: {scenario}",
            subtitle=scenario_title(scenario), fps=options.fps,
            width=options.width, height=options.height, gif=options.gif,
            cache=GeometryCache("triangles"), on_frame=step)
    finally:
        if progress is not None:
            progress.close()


def write_videos(result: SuiteResult, folder: Path, options: VideoOptions, *,
                 quiet: bool = True) -> list[Path]:
    """Every scenario's videos into ``folder`` (a run folder's ``videos/``) from a suite.

    Returns:
        The files written.
    """
    written: list[Path] = []
    for scenario in result.scenarios():
        robot, arms, ref = scenario_arms(result, scenario)
        written += _export(robot, arms, ref, scenario, folder, options, quiet)
    return written


def _read_json(folder: Path, name: str):
    try:
        return json.loads((folder / name).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise RunFolderError(f"cannot read {name} of run folder {str(folder)!r}: "
                             f"{getattr(exc, 'strerror', None) or exc}") from None


def _pick(scenarios: Sequence[str] | None, ran: list[str]) -> list[str]:
    """The scenarios asked for (any case, with a did-you-mean), of those the folder ran."""
    if scenarios is None:
        return ran
    picked = [resolve_name(name, ran, "scenario in this run folder", error=ArgumentError)
              for name in scenarios]
    if not picked:
        raise ArgumentError(f"no scenario given; expected some of: {', '.join(ran)}")
    check_unique(picked, "scenarios")
    return picked


def _listed(folder: Path, manifest: dict) -> tuple[list[str], list[str]]:
    """The scenarios and controllers a run folder's manifest lists, checked as a run's
    names are (:mod:`gtctlc.names`): they name the trace files read and the videos
    written, so an edited manifest cannot point outside the folder."""
    from gtctlc.config.scenario_registry import scenario_names

    where = f"run folder {str(folder)!r}: manifest.json"
    if not isinstance(manifest, dict):
        raise RunFolderError(f"{where} is not a gtctlc manifest")
    scenarios, controllers = manifest.get("scenarios", []), manifest.get("controllers", [])
    if not (isinstance(scenarios, list) and isinstance(controllers, list)):
        raise RunFolderError(f"{where} does not list its scenarios and controllers")
    for name in scenarios:
        if name not in scenario_names():
            raise RunFolderError(f"{where} lists the scenario {name!r}; expected some of: "
                                 f"{', '.join(scenario_names())}")
    for name in controllers:
        check_name(name, f"{where} lists a controller: name", error=RunFolderError)
    return list(scenarios), list(controllers)


def folder_arms(folder: Path, scenario: str, controllers: list[str],
                diverged: dict[tuple[str, str], float]) -> tuple[list[Arm], Arm]:
    """A run folder's Arms of one scenario, read from its traces (as
    :func:`~gtctlc.output.animations.comparison_arms`); ``diverged``: (scenario,
    controller) → when it stopped [s]."""
    from gtctlc.sim.trace import Trace

    traces = []
    for name in controllers:
        path = folder / "traces" / f"{scenario}-{name}.npz"
        if not path.is_file():
            raise TraceFileError(f"run folder {str(folder)!r} has no trace {path.name!r} "
                                 "(written with [output] traces = false?); expected "
                                 f"traces/<scenario>-<controller>.npz")
        trace = Trace.load(path)
        if (trace.scenario, trace.controller) != (scenario, name):
            raise TraceFileError(f"{str(path)!r} holds the run {trace.label!r}; expected "
                                 f"{scenario}/{name}")
        traces.append(trace)
    return comparison_arms(traces, controllers, {c: t for (s, c), t in diverged.items()
                                                 if s == scenario})


def add_videos(run_folder: str | Path, *, scenarios: Sequence[str] | None = None,
               options: VideoOptions | None = None, force: bool = False,
               quiet: bool = True) -> list[Path]:
    """Add each scenario's videos to a finished run folder (see the module docstring).

    Args:
        run_folder: A folder ``gtctlc run`` wrote.
        scenarios: Which (default: every scenario of the run; any case).
        options: Frame rate, size, GIF (default: the folder's config's
            ``animation_fps``, ``video_width``, ``video_height``, ``video_gif``).
        force: Replace videos the folder already has.
        quiet: No progress lines.

    Returns:
        The files added, in the run folder.

    Raises:
        RunFolderError: not a gtctlc run folder, or videos there already (without force).
        TraceFileError: a trace is missing. ArgumentError: an unknown scenario.
        VizError: imageio-ffmpeg is missing.
    """
    from gtctlc.config import load_config
    from gtctlc.output.addition import adding_to_run_folder
    from gtctlc.output.runfolder import run_folder_problem
    from gtctlc.robot.configured import build_robot
    from gtctlc.viz.video import video_modules

    folder = Path(run_folder).expanduser()
    problem = run_folder_problem(folder)
    if problem is not None:
        raise RunFolderError(f"cannot add videos to {str(run_folder)!r}: {problem}")
    video_modules()  # missing: say so before reading anything
    ran, controllers = _listed(folder, _read_json(folder, "manifest.json"))
    picked = _pick(scenarios, ran)
    try:
        diverged = {(f["scenario"], f["controller"]): float(f["time"])
                    for f in _read_json(folder, "failures.json")}
    except (TypeError, KeyError, ValueError):
        raise RunFolderError(f"run folder {str(folder)!r}: failures.json does not list "
                             "runs with their scenario, controller and time") from None
    cfg = load_config(folder / "config.toml")
    out = cfg.output
    options = options or VideoOptions(out.animation_fps, out.video_width, out.video_height,
                                      out.video_gif)
    by_scenario = {s: folder_arms(folder, s, controllers, diverged) for s in picked}
    robot = build_robot(cfg)
    names = video_names(picked, options.gif)
    with adding_to_run_folder(folder, names, force=force) as staging:
        for scenario, (arms, ref) in by_scenario.items():
            _export(robot, arms, ref, scenario, staging / VIDEOS, options, quiet)
    return [folder.resolve() / name for name in names]
