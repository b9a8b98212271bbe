"""``seeds = N``: each metric's mean and 95 % interval over the seeds of a scenario.

With ``seeds = N`` > 1 every record carries its ``seed`` (0 … N − 1; the step scenario,
deterministic, has seed 0 only), and each (scenario, controller, joint) of a seeded
scenario gets three more rows, ``seed`` = ``"mean"``, ``"ci95_low"``, ``"ci95_high"``:
per metric, over the seeds where it is finite (n of them),

    mean ± t₀.₉₇₅,ₙ₋₁ · s/√n,      s the sample standard deviation (ddof = 1),

the Student-t 95 % confidence interval of the mean (the seeds are independent draws of
the same noise and plant distribution); NaN where n < 2. Their status is the worst of the
seeds' (diverged, flagged, ok) and their flags every seed's. With one seed nothing here
changes a record: there is no ``seed`` key at all, and the tables are today's.

The summaries (console, report) then show each seeded scenario's mean rows, and beside
them, for the same worst joint, mean [low, high] (:func:`interval_rows`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["AGGREGATES", "configured_records", "interval_html", "interval_rows",
           "interval_text", "seeded_records", "summary_records", "t_interval"]

#: The ``seed`` labels of the aggregate rows.
AGGREGATES = ("mean", "ci95_low", "ci95_high")
#: The record keys that are not metrics.
_NOT_METRICS = ("scenario", "controller", "joint", "status", "flags", "seed")
_WORST_STATUS = ("diverged", "flagged", "ok")


def t_interval(values: Sequence[float], level: float = 0.95) -> tuple[float, float, float]:
    """(mean, low, high) of the finite values: the Student-t interval of the mean at
    ``level``; the bounds NaN with fewer than two values (the mean NaN with none)."""
    from scipy.stats import t

    x = np.asarray([v for v in values if isinstance(v, int | float) and math.isfinite(v)],
                   dtype=float)
    if x.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(np.mean(x))
    if x.size < 2:
        return mean, math.nan, math.nan
    half = float(t.ppf(0.5 + level / 2, x.size - 1) * np.std(x, ddof=1) / math.sqrt(x.size))
    return mean, mean - half, mean + half


def _aggregate(rows: list[dict]) -> list[dict]:
    """The mean, ci95_low and ci95_high rows of one (scenario, controller, joint)."""
    first = rows[0]
    statuses = {r.get("status", "ok") for r in rows}
    status = next((s for s in _WORST_STATUS if s in statuses), "ok")
    flags = list(dict.fromkeys(f for r in rows for f in (r.get("flags") or [])))
    metrics = [k for k in first if k not in _NOT_METRICS]
    stats = {k: t_interval([r.get(k, math.nan) for r in rows]) for k in metrics}
    ids = {k: first[k] for k in ("scenario", "controller", "joint")}
    return [{**ids, **{k: stats[k][i] for k in metrics}, "status": status, "flags": flags,
             "seed": label} for i, label in enumerate(AGGREGATES)]


def seeded_records(base: Sequence[dict], by_seed: Mapping[int, Sequence[dict]]) -> list[dict]:
    """Seed 0's records (``base``) and each seed's, tagged with ``seed``, grouped by
    scenario, controller and joint, each seeded group followed by its aggregate rows."""
    groups: dict[tuple, list[dict]] = {}
    for seed, rows in [(0, base), *sorted(by_seed.items())]:
        for r in rows:
            key = (r["scenario"], r["controller"], r["joint"])
            groups.setdefault(key, []).append({**r, "seed": seed})
    out: list[dict] = []
    for rows in groups.values():
        out += rows
        if len(rows) > 1:
            out += _aggregate(rows)
    return out


def summary_records(records: Sequence[dict]) -> list[dict]:
    """The records a scenario's summary reads: a seeded scenario's mean rows, any other
    scenario's runs (with one seed: the records themselves)."""
    if not any("seed" in r for r in records):
        return list(records)
    seeded = {r["scenario"] for r in records if r.get("seed") == "mean"}
    return [r for r in records if (r.get("seed") == "mean") == (r["scenario"] in seeded)
            and (r["scenario"] in seeded or r.get("seed") == 0)]


def configured_records(records: Sequence[dict]) -> list[dict]:
    """Seed 0's records: the runs of the configured noise and plant (the paper's
    experiment, which the paper comparison judges); with one seed the records themselves."""
    return [r for r in records if r.get("seed", 0) == 0]


def _worst_joint(rows: list[dict], key: str) -> dict | None:
    finite = [r for r in rows if isinstance(r.get(key), int | float) and math.isfinite(r[key])]
    if not finite:
        return None
    signed = key == "steady_state_error_rad"
    return max(finite, key=lambda r: abs(r[key]) if signed else r[key])


def interval_rows(records: Sequence[dict], scenario: str) -> list[dict]:
    """Per controller of a seeded scenario: for each summary metric, on the joint whose
    mean is the worst (as the summary picks it), ``(mean, low, high)``; [] when the
    scenario ran one seed."""
    from gtctlc.output.summary import SUMMARY_KEYS

    by_label = {label: [r for r in records if r["scenario"] == scenario
                        and r.get("seed") == label] for label in AGGREGATES}
    if not by_label["mean"]:
        return []
    bounds = {(r["controller"], r["joint"], label): r
              for label in AGGREGATES[1:] for r in by_label[label]}
    out = []
    for controller in dict.fromkeys(r["controller"] for r in by_label["mean"]):
        means = [r for r in by_label["mean"] if r["controller"] == controller]
        row: dict = {"controller": controller,
                     "seeds": 1 + max(int(r["seed"]) for r in records
                                      if r["scenario"] == scenario
                                      and isinstance(r.get("seed"), int))}
        for key in SUMMARY_KEYS:
            worst = _worst_joint(means, key)
            if worst is None:
                row[key] = (math.nan, math.nan, math.nan)
                continue
            lo = bounds[(controller, worst["joint"], "ci95_low")][key]
            hi = bounds[(controller, worst["joint"], "ci95_high")][key]
            row[key] = (worst[key], lo, hi)
        out.append(row)
    return out


def _cells(row: dict) -> dict[str, str]:
    """Each summary metric of an interval row as ``mean [low, high]``."""
    from gtctlc.output.html import number
    from gtctlc.output.summary import RESOLUTION, SUMMARY_KEYS

    out = {}
    for key in SUMMARY_KEYS:
        mean, lo, hi = (number(v, resolution=RESOLUTION.get(key, 0.0)) for v in row[key])
        out[key] = f"{mean} [{lo}, {hi}]"
    return out


def interval_text(records: Sequence[dict], scenario: str, width: int = 100) -> str:
    """:func:`interval_rows` as console lines of at most ``width`` characters."""
    from gtctlc.output.metrics import METRIC_UNITS

    rows = interval_rows(records, scenario)
    if not rows:
        return ""
    lines = [f"Over {rows[0]['seeds']} seeds, each metric's mean [95 % interval, Student t] "
             "on its worst joint:"]
    for row in rows:
        cells = [f"{_SHORT.get(k, k)} {v} {METRIC_UNITS.get(k, '')}".rstrip()
                 for k, v in _cells(row).items()]
        line = f"  {row['controller']}: {cells[0]}"
        for cell in cells[1:]:  # whole cells per line
            if len(line) + 2 + len(cell) > width:
                lines.append(line + ";")
                line = f"      {cell}"
            else:
                line += f"; {cell}"
        lines.append(line)
    return "\n".join(lines) + "\n"


def interval_html(records: Sequence[dict], scenario: str) -> str:
    """:func:`interval_rows` as the report's table (empty with one seed)."""
    from gtctlc.output.html import Column, table
    from gtctlc.output.metrics import METRIC_UNITS

    rows = interval_rows(records, scenario)
    if not rows:
        return ""
    cols = [Column("controller"), *[Column(k, _SHORT.get(k, k), METRIC_UNITS.get(k, ""))
                                    for k in _cells(rows[0])]]
    return (f"<p>Over {rows[0]['seeds']} seeds (noise realisations and model-error plants, "
            "seed 0 the configured ones): the rows above are the means; here each "
            "metric's mean [95 % interval of the mean, Student t] on the same joint.</p>"
            + table([{"controller": r["controller"], **_cells(r)} for r in rows], cols,
                    scroll=True))


_SHORT = {"overshoot_pct": "overshoot", "rise_time_s": "rise", "settling_time_s": "settling",
          "steady_state_error_rad": "e_ss", "rms_error_rad": "RMS"}
