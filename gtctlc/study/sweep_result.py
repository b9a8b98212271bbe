"""A sweep's result: its table, summary statistics and output files.

Outputs of :meth:`SweepResult.write` (``gtctlc sweep --out DIR``): ``sweep.csv`` (one row
per plant × controller × joint), ``summary.csv`` (per controller, joint and metric:
counts, failure and divergence rates, mean, std, min, percentiles 5/25/50/75/95, max),
``plants.csv`` (one row per plant), ``sweep.json`` (the seed actually used among it),
``config.toml``, the box plot ``sweep_box.png``/``.svg`` (:func:`gtctlc.plots.plot_sweep`)
and ``report.html`` (all of it on one page). In Jupyter a SweepResult shows its summary.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gtctlc.analysis.metrics import SUMMARY_METRICS

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.study.executors import Executor
    from gtctlc.study.plants import PlantSpec, SweepSpec

__all__ = ["PERCENTILES", "STATUSES", "SUMMARY_METRICS", "SweepResult", "summarize"]

#: Run statuses in the table.
STATUSES = ("ok", "diverged", "error")
#: Percentiles of summary.csv [%].
PERCENTILES = (5, 25, 50, 75, 95)


@dataclass
class SweepResult:
    """A finished (or interrupted) sweep.

    Attributes:
        config: The config that ran.
        plants: The plants, by index.
        controllers: The controllers, in order.
        rows: One dict per plant × controller × joint, in that order (finished runs only).
        spec: The distribution (None for explicit plants).
        backend: Executor name and worker count, e.g. ``"process×2"``.
        total_runs: Plant × controller runs asked for.
        finished_runs: Runs that finished (ok, diverged or error).
        interrupted: Ctrl-C cut the sweep short.
        seconds: Wall time of the runs [s].
        noise_power: Per-joint noise power used [N²·m²·s], or None.
    """

    config: Config
    plants: list[PlantSpec]
    controllers: list[str]
    rows: list[dict] = field(default_factory=list)
    spec: SweepSpec | None = None
    backend: str = "serial"
    total_runs: int = 0
    finished_runs: int = 0
    interrupted: bool = False
    seconds: float = 0.0
    noise_power: tuple[float, ...] | None = None
    _summary: tuple | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def table(self):
        """The rows as a pandas DataFrame (plant, controller, joint columns kept)."""
        import pandas as pd

        return pd.DataFrame(self.rows, columns=_columns())

    def summary(self) -> list[dict]:
        """Summary records: see :func:`summarize` (computed once for the table and the
        controllers; again after rows are added or removed or the controllers change)."""
        key = (id(self.rows), len(self.rows), tuple(self.controllers))
        if self._summary is None or self._summary[0] != key:
            self._summary = (key, summarize(self.rows, self.controllers))
        return [dict(r) for r in self._summary[1]]

    @property
    def runs_per_second(self) -> float:
        """Finished runs per wall-clock second."""
        return self.finished_runs / self.seconds if self.seconds > 0 else math.nan

    def status_counts(self) -> dict[str, dict[str, int]]:
        """Runs per status, by controller."""
        out = {c: dict.fromkeys(STATUSES, 0) for c in self.controllers}
        seen = set()
        for r in self.rows:
            key = (r["plant"], r["controller"])
            if key not in seen:
                seen.add(key)
                out[r["controller"]][r["status"]] += 1
        return out

    def plot(self, metrics: Sequence[str] = SUMMARY_METRICS, axes=None):
        """Box plots (points overlaid) of metrics per controller, one column per joint
        (see :func:`gtctlc.plots.plot_sweep`)."""
        from gtctlc.plots import plot_sweep

        return plot_sweep(self.rows, self.controllers, metrics, axes=axes)

    def write(self, folder: str | Path, *, figures: bool = True,
              executor: Executor | None = None) -> list[Path]:
        """Write sweep.csv, summary.csv, plants.csv, sweep.json, config.toml, the box plot
        and report.html.

        Args:
            folder: Where (created if missing).
            figures: Also the box plot (:mod:`gtctlc.study.sweep_figure`).
            executor: An open executor with worker processes (e.g. the one the sweep ran
                on, left open): the box plot is drawn there while this process writes
                the tables; default: drawn here.
        """
        from gtctlc.output.alongside import alongside
        from gtctlc.study.sweep_figure import BOX_STEM, write_box_plot

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        draw = figures and bool(self.rows)
        pool = executor if draw and executor is not None and executor.name != "serial" \
            else None
        with alongside(pool) as background:  # an interrupt: the drawing is not waited for
            drawing = (background.submit(write_box_plot, self, folder, SUMMARY_METRICS, pool)
                       if pool is not None else None)
            paths = self._write_tables(folder)
            if draw:
                paths += (drawing.result() if drawing is not None
                          else write_box_plot(self, folder, SUMMARY_METRICS))
        from gtctlc.output.study_reports import sweep_report_html

        paths.append(folder / "report.html")
        paths[-1].write_text(sweep_report_html(self, f"{BOX_STEM}.png" if draw else None),
                             encoding="utf-8")
        return paths

    def _write_tables(self, folder: Path) -> list[Path]:
        """sweep.csv, summary.csv, plants.csv, sweep.json and config.toml."""
        paths = [folder / "sweep.csv", folder / "summary.csv", folder / "plants.csv",
                 folder / "sweep.json", folder / "config.toml"]
        paths[0].write_text(_csv(self.rows, _columns()), encoding="utf-8")
        summ = self.summary()
        paths[1].write_text(_csv(summ, list(summ[0]) if summ else ["controller"]),
                            encoding="utf-8")
        paths[2].write_text(self._plants_csv(), encoding="utf-8")
        paths[3].write_text(json.dumps(self._meta(), indent=1) + "\n")
        paths[4].write_text(self.config.to_toml(), encoding="utf-8")
        return paths

    def _repr_html_(self) -> str:
        """The summary table (all joints pooled), as Jupyter shows this result."""
        from gtctlc.output.study_reports import sweep_result_html

        return sweep_result_html(self)

    def _plants_csv(self) -> str:
        n = len(self._joint_names())
        names = self._joint_names()
        rows = []
        for i, p in enumerate(self.plants):
            pj = p.per_joint(n)
            row: dict[str, Any] = {"plant": i, "label": p.label or f"plant{i}"}
            for key, vals in pj.items():
                row.update({f"{key}[{names[j]}]": v for j, v in enumerate(vals)})
            row["payload_mass"] = p.payload_mass
            row["payload_frame"] = (p.payload_frame or
                                    self.config.scenarios.model_error.payload_frame or "")
            row["disturbance_seed"] = p.disturbance_seed
            rows.append(row)
        return _csv(rows, list(rows[0]) if rows else ["plant"])

    def _joint_names(self) -> list[str]:
        names = list(dict.fromkeys(r["joint"] for r in self.rows))
        if not names:
            from gtctlc.study.cache import experiment_for

            names = experiment_for(self.config).robot.joint_names
        return names

    def _meta(self) -> dict:
        return {
            "config": self.config.name,
            "spec": None if self.spec is None else dataclasses.asdict(self.spec),
            "plants": len(self.plants),
            "controllers": self.controllers,
            "backend": self.backend,
            "total_runs": self.total_runs,
            "finished_runs": self.finished_runs,
            "complete": self.finished_runs == self.total_runs,
            "interrupted": self.interrupted,
            "seconds": self.seconds,
            "runs_per_second": self.runs_per_second,
            "noise_power": None if self.noise_power is None else list(self.noise_power),
            "status_counts": self.status_counts(),
        }


def _columns() -> list[str]:
    from gtctlc.analysis.metrics import METRIC_KEYS

    return ["plant", "label", "controller", "joint", "status", "message", "mass_scale",
            "inertia_scale", "payload_mass", "extra_viscous_friction", "disturbance_seed",
            *METRIC_KEYS]


def _csv(rows: Sequence[dict], columns: Sequence[str]) -> str:
    import csv
    import io

    from gtctlc.output.cells import csv_cell

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([csv_cell(c) for c in columns])
    for r in rows:
        w.writerow(["" if r.get(k) is None else (repr(r[k]) if isinstance(r[k], float)
                                                  else csv_cell(r[k])) for k in columns])
    return buf.getvalue()


def summarize(rows: Sequence[dict], controllers: Sequence[str] | None = None) -> list[dict]:
    """Per controller × joint (and ``"all"`` joints pooled) × metric statistics.

    Rates count runs (plant × controller): failure_rate = (diverged + error) / runs,
    divergence_rate = diverged / runs. The statistics are over the finite values of the
    ok runs (``n_values`` of them): mean, sample std (ddof = 1; NaN below 2 values), min,
    the percentiles :data:`PERCENTILES` (linear interpolation) and max.

    Args:
        rows: Table rows as :func:`~gtctlc.study.sweep.run_block` makes them.
        controllers: Order of the controllers (default: first appearance).
    """
    import numpy as np

    from gtctlc.analysis.metrics import METRIC_KEYS

    names = list(controllers or dict.fromkeys(r["controller"] for r in rows))
    joints = list(dict.fromkeys(r["joint"] for r in rows))
    keys = [k for k in METRIC_KEYS if any(k in r for r in rows)]
    out = []
    for c in names:
        mine = [r for r in rows if r["controller"] == c]
        runs: dict[int, str] = {}
        for r in mine:
            runs.setdefault(r["plant"], r["status"])
        n_runs = len(runs)
        counts = {s: sum(1 for v in runs.values() if v == s) for s in STATUSES}
        rates = {
            "n_runs": n_runs, "n_ok": counts["ok"], "n_diverged": counts["diverged"],
            "n_error": counts["error"],
            "failure_rate": ((counts["diverged"] + counts["error"]) / n_runs
                             if n_runs else math.nan),
            "divergence_rate": counts["diverged"] / n_runs if n_runs else math.nan,
        }
        for joint in [*joints, "all"]:
            sel = [r for r in mine if r["status"] == "ok" and joint in (r["joint"], "all")]
            cols = np.array([[r[key] for r in sel] for key in keys],
                            dtype=float).reshape(len(keys), len(sel))
            for key, stats in zip(keys, _column_stats(cols), strict=True):
                out.append({"controller": c, "joint": joint, "metric": key, **rates, **stats})
    return out


def _column_stats(cols) -> list[dict[str, float]]:
    """The statistics of :func:`summarize` of each row of ``cols`` (metric × run) over
    its finite values: the rows without a NaN or an infinity all at once, one NumPy call
    per statistic (each row reduced along its contiguous axis: the same bits as row by
    row), the others one by one."""
    import numpy as np

    finite = np.isfinite(cols)
    whole = finite.all(axis=1) & (cols.shape[1] > 0)
    out: list[dict[str, float]] = [{} for _ in range(len(cols))]
    if whole.any():
        for i, stats in zip(np.flatnonzero(whole), _row_stats(cols[whole]), strict=True):
            out[i] = stats
    for i in np.flatnonzero(~whole):
        vals = cols[i][finite[i]]
        out[i] = _row_stats(vals[None, :])[0] if vals.size else {
            "n_values": 0, "mean": math.nan, "std": math.nan, "min": math.nan,
            **{f"p{p}": math.nan for p in PERCENTILES}, "max": math.nan}
    return out


def _row_stats(block) -> list[dict[str, float]]:
    """n_values, mean, sample std (NaN below 2 values), min, percentiles and max of each
    row of a finite (rows × values) block, values ≥ 1."""
    import numpy as np

    block = np.ascontiguousarray(block)
    n = block.shape[1]
    pct = np.percentile(block, PERCENTILES, axis=1)
    mean, low, high = block.mean(axis=1), block.min(axis=1), block.max(axis=1)
    std = block.std(axis=1, ddof=1) if n > 1 else np.full(len(block), math.nan)
    return [{"n_values": n, "mean": float(mean[k]), "std": float(std[k]),
             "min": float(low[k]),
             **{f"p{p}": float(v) for p, v in zip(PERCENTILES, pct[:, k], strict=True)},
             "max": float(high[k])} for k in range(len(block))]
