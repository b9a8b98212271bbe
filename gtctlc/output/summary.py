"""A scenario at a glance: one row per controller, its key metrics on its worst joint.

The console, report.html and Jupyter show the same summary: per scenario and
controller, the overshoot, rise and settling time, steady-state and RMS error, each the
worst over the joints (the largest; for the steady-state error the largest in
magnitude, with its sign), the joint with the largest RMS error, and the run's health
(``ok``, ``flagged: <flags>`` or ``diverged``, :mod:`gtctlc.output.health`).
Numbers have 4 significant digits; a value below the metric's resolution
(:data:`RESOLUTION`) is printed as 0, so numerical dust (1.7e-11 %) reads as what it is.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from gtctlc.output.html import Column, number

__all__ = ["RESOLUTION", "SUMMARY_KEYS", "scenario_summary", "summary_columns",
           "summary_text"]

#: The metrics of the summary, in column order.
SUMMARY_KEYS = ("overshoot_pct", "rise_time_s", "settling_time_s", "steady_state_error_rad",
                "rms_error_rad")
#: The smallest magnitude each metric reports as nonzero: below it a value is rounding
#: (1e-5 of a 1 rad step in %, 1 µs, 1 nrad, 1 µN·m …).
RESOLUTION = {
    "overshoot_pct": 1e-3, "overshoot_vs_reference_pct": 1e-3, "rise_time_s": 1e-6,
    "settling_time_s": 1e-6, "steady_state_error_rad": 1e-9, "rms_error_rad": 1e-9,
    "iae": 1e-9, "itae": 1e-9, "peak_torque_nm": 1e-6, "effort": 1e-9, "chattering": 1e-6,
    "torque_tv_per_s": 1e-6, "saturation_pct": 1e-6, "velocity_limit_pct": 1e-6,
}
_SHORT = {"overshoot_pct": "overshoot", "rise_time_s": "rise", "settling_time_s": "settling",
          "steady_state_error_rad": "e_ss", "rms_error_rad": "RMS"}


def summary_columns() -> list[Column]:
    """The summary's columns: key, heading, unit and resolution."""
    from gtctlc.output.metrics import METRIC_UNITS

    return [Column("controller"),
            *[Column(k, _SHORT[k], METRIC_UNITS.get(k, ""), RESOLUTION[k])
              for k in SUMMARY_KEYS],
            Column("worst_joint", "worst joint"), Column("health")]


def _worst(values: list[float], signed: bool = False) -> float:
    finite = [v for v in values if isinstance(v, int | float) and math.isfinite(v)]
    if not finite:
        return math.nan
    return max(finite, key=abs) if signed else max(finite)


def scenario_summary(records: Sequence[dict], scenario: str) -> list[dict]:
    """One row per controller of a scenario, in record order (see the module docstring).

    Args:
        records: Metric records (scenario × controller × joint), with ``status``.
        scenario: Which scenario.
    """
    rows = []
    by_controller: dict[str, list[dict]] = {}
    for r in records:
        if r["scenario"] == scenario:
            by_controller.setdefault(r["controller"], []).append(r)
    for controller, recs in by_controller.items():
        row: dict = {"controller": controller}
        for key in SUMMARY_KEYS:
            row[key] = _worst([r.get(key, math.nan) for r in recs],
                              signed=key == "steady_state_error_rad")
        rms = [r.get("rms_error_rad", math.nan) for r in recs]
        finite = [(v, r["joint"]) for v, r in zip(rms, recs, strict=True) if math.isfinite(v)]
        row["worst_joint"] = max(finite)[1] if finite else ""
        statuses = [str(r.get("status", "ok")) for r in recs]
        row["status"] = next((s for s in ("diverged", "flagged") if s in statuses), "ok")
        flags = list(dict.fromkeys(f for r in recs for f in (r.get("flags") or [])))
        row["health"] = f"flagged: {', '.join(flags)}" if row["status"] == "flagged" and \
            flags else row["status"]
        rows.append(row)
    return rows


def summary_text(records: Sequence[dict], scenario: str) -> str:
    """:func:`scenario_summary` as an aligned plain-text table for the console (about 80
    characters wide): numbers right-aligned, names left; the controller, the five key
    metrics and the status alone (the worst joints: report.html; the flags: the run
    health line, :func:`gtctlc.output.health.health_line`)."""
    cols = [*summary_columns()[:-2], Column("status", "health")]
    rows = scenario_summary(records, scenario)
    cells = [[c.heading() for c in cols]] + [
        [number(r.get(c.key), resolution=c.resolution) for c in cols] for r in rows]
    widths = [max(len(line[i]) for line in cells) for i in range(len(cols))]
    text_cols = {0, len(cols) - 1}
    lines = ["  ".join(v.ljust(w) if i in text_cols else v.rjust(w)
                       for i, (v, w) in enumerate(zip(line, widths, strict=True))).rstrip()
             for line in cells]
    return "\n".join(lines) + "\n"

