"""How the controllers' ranking changes between two digital loops (``ideal`` and a preset).

From the metric records of one config's suite under two loops
(:func:`gtctlc.study.realism_pair.run_realism_pair`, or ``gtctlc run`` of a config whose
``[realism]`` is not ideal), :func:`realism_ranking` gives one row per controller: its key
metrics on one scenario (default the step) under each loop, each on its worst joint,
its health under each, and its rank under each by :data:`RANK_METRIC` (the RMS tracking
error [rad] on the worst joint: smaller is better; a run that diverged ranks after every
run that did not, whatever its error). Pure: it reads records, it runs nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

__all__ = ["KEY_METRICS", "RANK_METRIC", "controller_status", "realism_ranking",
           "tagged_records"]

#: The metric the controllers are ranked by (worst joint, smaller is better).
RANK_METRIC = "rms_error_rad"
#: Each controller's metrics shown under each loop: (record key, how the joints combine).
KEY_METRICS = (("rms_error_rad", "max"), ("steady_state_error_rad", "max_abs"),
               ("overshoot_pct", "max"), ("effort", "sum"), ("chattering", "max"))
_COMBINE: dict[str, Callable[[list[float]], float]] = {
    "max": max, "sum": sum, "max_abs": lambda xs: max(abs(x) for x in xs)}
_STATUS_ORDER = ("ok", "flagged", "diverged")


def controller_status(rows: Sequence[dict]) -> str:
    """A controller's health over its joints' records: the worst of ok < flagged < diverged."""
    worst = max((_STATUS_ORDER.index(r.get("status", "ok")) for r in rows), default=0)
    return _STATUS_ORDER[worst]


def _per_controller(records: Sequence[dict], scenario: str) -> dict[str, dict]:
    """Each controller's combined key metrics and status on ``scenario`` (seed 0's)."""
    by: dict[str, list[dict]] = {}
    for r in records:
        if r["scenario"] == scenario and not r.get("seed"):
            by.setdefault(r["controller"], []).append(r)
    out = {}
    for name, rows in by.items():
        values = {}
        for key, how in KEY_METRICS:
            xs = [r[key] for r in rows if r.get(key) is not None]
            values[key] = _COMBINE[how](xs) if xs else None
        out[name] = {**values, "status": controller_status(rows)}
    return out


def _ranks(metrics: dict[str, dict]) -> dict[str, int]:
    """1 = best: by RANK_METRIC, the diverged (or unmeasured) after the others; ties keep
    the controllers' order."""
    def key(name: str) -> tuple:
        m = metrics[name]
        value = m[RANK_METRIC]
        bad = m["status"] == "diverged" or value is None or value != value
        return (bad, value if not bad else 0.0)

    return {name: i for i, name in enumerate(sorted(metrics, key=key), 1)}


def realism_ranking(first: Sequence[dict], second: Sequence[dict],
                    names: tuple[str, str] = ("ideal", "preset"),
                    scenario: str = "step") -> list[dict]:
    """One row per controller (in the first set's order): its key metrics, status and
    rank under each loop (keys ``"<metric> (<loop>)"``, ``"status (<loop>)"``,
    ``"rank (<loop>)"``) and ``"rank change"`` (first rank − second rank: > 0 it moved up
    under the second loop).

    Args:
        first, second: The two suites' metric records (scenario × controller × joint).
        names: The two loops' names, for the keys.
        scenario: The scenario compared (its records under both).

    Raises:
        ValueError: the two sets do not hold the same controllers on ``scenario``.
    """
    a, b = _per_controller(first, scenario), _per_controller(second, scenario)
    if list(a) != list(b):
        raise ValueError(f"the two loops ran different controllers on {scenario!r}: "
                         f"{list(a)} and {list(b)}")
    ranks = _ranks(a), _ranks(b)
    rows = []
    for ctrl in a:
        row: dict = {"controller": ctrl}
        for loop, metrics, rank in zip(names, (a, b), ranks, strict=True):
            for key, _ in KEY_METRICS:
                row[f"{key} ({loop})"] = metrics[ctrl][key]
            row[f"status ({loop})"] = metrics[ctrl]["status"]
            row[f"rank ({loop})"] = rank[ctrl]
        row["rank change"] = ranks[0][ctrl] - ranks[1][ctrl]
        rows.append(row)
    return rows


def tagged_records(sets: Mapping[str, Sequence[dict]]) -> list[dict]:
    """Both sets of records in one list, each with its loop's name first (``realism``):
    what realism.csv holds."""
    return [{"realism": loop, **r} for loop, records in sets.items() for r in records]
