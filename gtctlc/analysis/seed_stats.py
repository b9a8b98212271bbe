"""``seeds = N``: each metric's mean and 95 % interval over the seeds of a scenario.

With ``seeds = N`` > 1 every record carries its ``seed`` (0 … N − 1; the step scenario,
deterministic, has seed 0 only), and each (scenario, controller, joint) of a seeded
scenario gets three more rows, ``seed`` = ``"mean"``, ``"ci95_low"``, ``"ci95_high"``:
per metric, over the seeds where it is finite (n of them),

    mean ± t₀.₉₇₅,ₙ₋₁ · s/√n,      s the sample standard deviation (ddof = 1),

the Student-t 95 % confidence interval of the mean (the seeds are independent draws of
the same noise and plant distribution); NaN where n < 2. Their status is the worst of the
seeds' (diverged, flagged, ok), their flags every seed's (and their ``expected_flags`` the
controller's). With one seed nothing here changes a record: there is no ``seed`` key at
all, and the tables are today's.

The summaries (console, report, Jupyter: :mod:`gtctlc.output.summary`) then show a seeded
scenario's mean rows, each cell as mean [low, high] on the joint whose mean is the worst
(:func:`summary_records`, :func:`interval_bounds`, :func:`seeds_note`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["AGGREGATES", "configured_records", "interval_bounds", "seed_count",
           "seeded_records", "seeds_note", "summary_records", "t_interval"]

#: The ``seed`` labels of the aggregate rows.
AGGREGATES = ("mean", "ci95_low", "ci95_high")
#: The record keys that are not metrics.
_NOT_METRICS = ("scenario", "controller", "joint", "reference", "status", "flags",
                "expected_flags", "seed")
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
    ids = {k: first[k] for k in ("scenario", "controller", "joint", "reference") if k in first}
    expected = {"expected_flags": first["expected_flags"]} if "expected_flags" in first else {}
    return [{**ids, **{k: stats[k][i] for k in metrics}, "status": status, "flags": flags,
             **expected, "seed": label} for i, label in enumerate(AGGREGATES)]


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


def interval_bounds(records: Sequence[dict], scenario: str
                    ) -> dict[tuple[str, str], tuple[dict, dict]]:
    """(controller, joint) → its (ci95_low, ci95_high) rows in a seeded scenario; {} when
    the scenario ran one seed."""
    rows = {(r["controller"], r["joint"], r["seed"]): r for r in records
            if r["scenario"] == scenario and r.get("seed") in AGGREGATES[1:]}
    return {(c, j): (low, rows[(c, j, AGGREGATES[2])])
            for (c, j, label), low in rows.items() if label == AGGREGATES[1]}


def seed_count(records: Sequence[dict], scenario: str) -> int:
    """How many seeds a scenario ran (1: not seeded; a seeded scenario has mean rows)."""
    rows = [r for r in records if r["scenario"] == scenario]
    if not any(r.get("seed") == AGGREGATES[0] for r in rows):
        return 1
    return 1 + max(r["seed"] for r in rows if isinstance(r.get("seed"), int))


def seeds_note(records: Sequence[dict], scenario: str) -> str:
    """What a seeded scenario's summary cells are (one sentence); "" with one seed."""
    n = seed_count(records, scenario)
    if n == 1:
        return ""
    return (f"Over {n} seeds (noise realisations and model-error plants, seed 0 the "
            "configured ones; each paired with the one undisturbed step): each cell is the "
            "mean [95 % interval of the mean, Student t] on the joint whose mean is the "
            "worst.")
