"""A sweep's box plot, ``sweep_box.png`` and ``.svg``: drawn here, or on the workers the
sweep ran on while this process writes the tables.

The figure (:func:`gtctlc.plots.plot_sweep`) needs only a few columns of the table; a
:class:`BoxPlotTask` carries them to a worker, which returns the files' bytes (the
folder is written here, so a remote worker writes nothing of it). With two workers or
more, each format is its own task (the PNG and the SVG drawn side by side); the PNG is
the same bytes however it was drawn (tested; an SVG differs from save to save anyway in
its date and element ids, matplotlib's own).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from gtctlc.study.executors import Executor
    from gtctlc.study.sweep_result import SweepResult

__all__ = ["BOX_FORMATS", "BOX_STEM", "FIGURE_MODULES", "BoxPlotTask", "box_plot_files",
           "write_box_plot"]

#: The box plot's file name, without its format.
BOX_STEM = "sweep_box"
#: Its formats: the PNG that report.html shows, the SVG it links to.
BOX_FORMATS = ("png", "svg")
#: What a worker that draws it imports (matplotlib's Figure and Agg renderer, about
#: 0.35 s): a sweep's workers preload them once in the forkserver, while the main
#: process builds the experiment, instead of each worker when the figure comes.
FIGURE_MODULES = ("gtctlc.plots", "matplotlib.figure", "matplotlib.backends.backend_agg")
#: The columns of the table that the box plot reads (besides the metrics).
_KEYS = ("plant", "controller", "joint", "status")


@dataclass(frozen=True)
class BoxPlotTask:
    """What a worker needs to draw the box plot.

    Attributes:
        rows: The table's rows, reduced to the plant, controller, joint, status and the
            plotted metrics.
        controllers: Box order.
        metrics: The metric keys, one row of panels each.
        formats: The files to make (``"png"``, ``"svg"``).
    """

    rows: tuple[dict, ...]
    controllers: tuple[str, ...]
    metrics: tuple[str, ...]
    formats: tuple[str, ...]


def box_plot_files(task: BoxPlotTask) -> dict[str, bytes]:
    """Draw the box plot once; its files' bytes, by format (the task a worker runs)."""
    from gtctlc.plots import figure_bytes, plot_sweep

    return figure_bytes(plot_sweep(task.rows, task.controllers, task.metrics), task.formats)


def _tasks(result: SweepResult, metrics: Sequence[str], workers: int) -> list[BoxPlotTask]:
    keys = (*_KEYS, *metrics)
    rows = tuple({k: r[k] for k in keys} for r in result.rows)
    formats = [(f,) for f in BOX_FORMATS] if workers > 1 else [BOX_FORMATS]
    return [BoxPlotTask(rows, tuple(result.controllers), tuple(metrics), f) for f in formats]


def write_box_plot(result: SweepResult, folder: Path, metrics: Sequence[str],
                   executor: Executor | None = None) -> list[Path]:
    """Draw the box plot (on the executor's workers if given, one format each when it has
    two or more), then write its files into ``folder`` here; their paths, PNG first.

    Raises:
        TaskFailed: the drawing raised on a worker.
        KeyboardInterrupt: the executor was interrupted meanwhile.
    """
    from gtctlc.errors import TaskFailed

    tasks = _tasks(result, metrics, 1 if executor is None else executor.workers)
    if executor is None:
        drawn = [box_plot_files(t) for t in tasks]
    else:
        done = executor.run(box_plot_files, tasks)
        if done.interrupted:
            raise KeyboardInterrupt
        if done.errors:
            raise TaskFailed(done.errors[0])
        drawn = [r for _, r in done.ordered()]
    paths = []
    for files in drawn:
        for fmt, data in files.items():
            paths.append(folder / f"{BOX_STEM}.{fmt}")
            paths[-1].write_bytes(data)
    return paths
