"""A bench's result: one row per run, the scores, and its folder.

Score of a controller on a criterion = the share of its runs on that criterion (every
level × task) that succeeded [%]; its overall score = the mean of its criterion scores
(:func:`scores`). The folder (:meth:`BenchResult.write`): ``bench.csv`` (one row per run,
with why it failed), ``score.csv`` (controller × criterion, and ``overall``),
``report.html`` (:mod:`gtctlc.bench.report`) with its figures, and ``config.toml`` (the
config as it ran, every gain explicit: ``gtctlc bench config.toml`` repeats it).
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from gtctlc.bench.spec import CHECKS

if TYPE_CHECKING:
    from gtctlc.bench.runs import BenchBlock
    from gtctlc.config import Config
    from gtctlc.study.executors import Completed

__all__ = ["ROW_KEYS", "SCORE_KEYS", "BenchResult", "scores"]

#: Columns of bench.csv.
ROW_KEYS = ("criterion", "level_index", "level", "unit", "task", "controller", "success",
            "reason", *(key for key, _, _ in CHECKS), "flags")
#: Columns of score.csv.
SCORE_KEYS = ("controller", "criterion", "runs", "passed", "score_pct")


def scores(rows: Sequence[dict], controllers: Sequence[str],
           criteria: Sequence[str]) -> list[dict]:
    """Per controller: a row per criterion (runs, passed, score [%]) and ``overall`` (the
    mean of its criterion scores; runs and passed summed)."""
    out = []
    for name in controllers:
        own = [r for r in rows if r["controller"] == name]
        per: list[dict] = []
        for crit in criteria:
            runs = [r for r in own if r["criterion"] == crit]
            passed = sum(bool(r["success"]) for r in runs)
            per.append({"controller": name, "criterion": crit, "runs": len(runs),
                        "passed": passed,
                        "score_pct": 100.0 * passed / len(runs) if runs else math.nan})
        overall = (sum(p["score_pct"] for p in per) / len(per)) if per else math.nan
        out += per + [{"controller": name, "criterion": "overall",
                       "runs": sum(p["runs"] for p in per),
                       "passed": sum(p["passed"] for p in per), "score_pct": overall}]
    return out


def _csv(records: Sequence[dict], keys: Sequence[str]) -> str:
    from gtctlc.output.cells import csv_cell

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for r in records:
        w.writerow([csv_cell(r.get(k)) for k in keys])
    return buf.getvalue()


@dataclass
class BenchResult:
    """What a bench ran and found.

    Attributes:
        config: The config as it ran (every gain explicit, its ``[bench]``).
        controllers: Controller names, in config order.
        criteria: The criteria every run of which finished, in protocol order.
        not_run: The criteria asked for that did not finish (an interrupt).
        rows: One verdict per run, sorted (criterion, level, task, controller).
        interrupted: Ctrl-C cut the bench short.
        seconds: Wall time of the runs [s].
        backend: Where they ran (``serial×1``, ``process×2``, ``dask×2``).
    """

    config: Config
    controllers: list[str]
    criteria: list[str]
    not_run: list[str]
    rows: list[dict] = field(repr=False)
    interrupted: bool = False
    seconds: float = 0.0
    backend: str = "serial×1"

    @classmethod
    def collect(cls, config: Config, tasks: Sequence[BenchBlock], done: Completed,
                backend: str) -> BenchResult:
        """The rows of the finished blocks, the criteria kept whole."""
        from gtctlc.bench.criteria import CRITERION_NAMES
        from gtctlc.study.executors import TaskError

        order = sorted({t.criterion for t in tasks}, key=CRITERION_NAMES.index)  # protocol
        finished = {c for c in order
                    if all(i in done.results for i, t in enumerate(tasks) if t.criterion == c)}
        rows: list[dict] = []
        for i, r in done.ordered():
            t = tasks[i]
            if t.criterion not in finished:
                continue
            if isinstance(r, TaskError):  # every run of the block failed with it
                rows += [_error_row(t, name, li, x, str(r))
                         for name in t.controllers for li, x in t.levels]
            else:
                rows += r
        names = list(tasks[0].controllers) if tasks else []
        task_order = list(config.bench.tasks)
        rows.sort(key=lambda r: (order.index(r["criterion"]), r["level_index"],
                                 task_order.index(r["task"]), names.index(r["controller"])))
        return cls(config, names, [c for c in order if c in finished],
                   [c for c in order if c not in finished], rows, done.interrupted,
                   done.seconds, backend)

    def scores(self) -> list[dict]:
        """score.csv's rows (:func:`scores`)."""
        return scores(self.rows, self.controllers, self.criteria)

    def leaderboard(self) -> list[dict]:
        """One record per controller: its score per criterion and ``overall`` [%], best
        overall first (ties in config order)."""
        board = {name: {"controller": name} for name in self.controllers}
        for s in self.scores():
            board[s["controller"]][s["criterion"]] = s["score_pct"]
        rows = list(board.values())
        return sorted(rows, key=lambda r: -_or_minus(r.get("overall")))

    def write(self, folder: str | Path, *, figures: bool = True) -> list[Path]:
        """Write bench.csv, score.csv, config.toml and report.html (and its figures)
        into ``folder`` (the caller stages it:
        :func:`gtctlc.output.runfolder.staged_run_folder`)."""
        from gtctlc.bench.report import write_report

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        paths = []
        for name, text in (("bench.csv", _csv(self.rows, ROW_KEYS)),
                           ("score.csv", _csv(self.scores(), SCORE_KEYS)),
                           ("config.toml", self.config.to_toml())):
            (folder / name).write_text(text, encoding="utf-8")
            paths.append(folder / name)
        return paths + write_report(self, folder, figures=figures)


def _or_minus(value) -> float:
    return -1.0 if value is None or (isinstance(value, float) and math.isnan(value)) else value


def _error_row(t: BenchBlock, name: str, level_index: int, level: float, message: str) -> dict:
    from gtctlc.bench.criteria import criterion

    return {"criterion": t.criterion, "level_index": level_index, "level": level,
            "unit": criterion(t.criterion).unit, "task": t.task, "controller": name,
            "success": False, "reason": f"error: {message}",
            **{key: math.nan for key, _, _ in CHECKS}, "flags": "error"}
