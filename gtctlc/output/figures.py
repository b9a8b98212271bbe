"""A run folder's figures: one per scenario, drawn once, here or on a pool's workers.

``figures/<scenario>.png`` (and ``.svg``/``.pdf`` with ``[output] figure_formats``) shows,
for every joint, the position against the reference and the tracking error over the
config's ``figure_window`` (the transient), and the applied torque over the whole run
(:func:`gtctlc.plots.plot_scenario`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from gtctlc.study.suite_result import SuiteResult

__all__ = ["write_figures"]


@dataclass(frozen=True)
class _FigureTask:
    """One scenario's figure: its traces, window, formats and where to save it."""

    scenario: str
    title: str
    traces: tuple
    window: float | None
    formats: tuple[str, ...]
    folder: Path
    units: tuple = ()


@dataclass(frozen=True)
class _WriteFailed:
    """An OSError saving a figure (a full disk …), sent back as data: the run folder's
    guard reports it as one line, as for any file it writes."""

    errno: int | None
    strerror: str | None
    filename: str | None

    def error(self) -> OSError:
        return OSError(self.errno, self.strerror, self.filename)


def _draw_figure(task: _FigureTask) -> list[Path] | _WriteFailed:
    from gtctlc.plots import plot_scenario, save_figure

    fig = plot_scenario(task.traces, title=task.title, t_max=task.window,
                        units=task.units or None)
    try:
        return save_figure(fig, task.folder, task.scenario, formats=task.formats)
    except OSError as exc:
        return _WriteFailed(exc.errno, exc.strerror, str(exc.filename or task.folder /
                                                         f"{task.scenario}.{task.formats[0]}"))


def write_figures(result: SuiteResult, folder: Path,
                  on_figure: Callable[[Path], None] | None = None, *, executor=None) -> None:
    """Every scenario's figure; on an executor's workers if given, else here.

    Args:
        result: The suite.
        folder: The run folder's ``figures/``.
        on_figure: Called with each figure's first file as it is done (from a thread).
        executor: An open :class:`~gtctlc.study.executors.Executor` to draw on (left
            open), e.g. the pool the suite ran on; default: drawn in this process.
    """
    from gtctlc.errors import TaskFailed
    from gtctlc.output.animations import scenario_title
    from gtctlc.robot.units import joint_units

    out = result.experiment.config.output
    robot = result.experiment.robot.name
    tasks = [_FigureTask(scenario, f"{robot}, {scenario}: {scenario_title(scenario)}",
                         tuple(t for t in result.traces if t.scenario == scenario),
                         out.figure_window, tuple(out.figure_formats), folder,
                         tuple(joint_units(result.experiment.robot.model)))
             for scenario in result.scenarios()]

    def done_one(i: int, paths) -> None:
        if on_figure is not None and isinstance(paths, list) and paths:
            on_figure(paths[0])

    if executor is None:
        drawn = []
        for i, task in enumerate(tasks):
            drawn.append(_draw_figure(task))
            done_one(i, drawn[-1])
    else:
        done = executor.run(_draw_figure, tasks, on_result=done_one)
        if done.interrupted:
            raise KeyboardInterrupt
        if done.errors:
            raise TaskFailed(done.errors[0])
        drawn = [r for _, r in done.ordered()]
    for r in drawn:
        if isinstance(r, _WriteFailed):
            raise r.error()
