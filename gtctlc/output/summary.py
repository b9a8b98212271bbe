"""A scenario at a glance: one row per controller, each metric on its worst joint.

The console, report.html and Jupyter show the same summary. Each scenario has the
columns that measure what it is about (its registry row's ``metrics``,
:mod:`gtctlc.config.scenario_registry`):

* ``step``: overshoot, rise and settling time, steady-state and RMS error, effort,
  the post-transient chattering (RMS Δτ) and the transient's RMS Δ²τ;
* ``disturbance``: the disturbance's effect against the undisturbed twin (RMS and peak of
  q − q⁰), the RMS error after the twin's settling time, effort and chattering. A
  noise-driven run's overshoot, settling time or e_ss describe the noise, not the
  controller: they are in the full table only;
* ``model_error``: the degradation against the nominal run (Δ overshoot, Δ e_ss, Δ RMS)
  and effort.

A scenario whose reference is not a step or a point-to-point move (the records'
``reference``, :data:`gtctlc.sim.reference.POINT_TO_POINT`) has no step metrics: its
columns are the tracking metrics (the row's ``tracking_metrics``: ISE, IAE, ITAE, RMS and
max |e|, effort, and chattering; under model error Δ RMS beside them).

Each cell is the worst over the joints (the largest; for an e_ss or a Δ e_ss the largest
in magnitude, with its sign) and names the joint it is on (:func:`summary_cell`, the one
place a cell is formatted; with ``seeds = N`` > 1 a seeded scenario's cell is the mean
over the seeds and its 95 % interval, :mod:`gtctlc.analysis.seed_stats`), and each row
ends with the run's health (``ok``, ``flagged: <flags>`` with an expected flag marked
``*``, or ``diverged``, :mod:`gtctlc.analysis.health`; over seeds, the worst seed's).
Numbers have 4 significant digits; a value below the metric's resolution (:data:`RESOLUTION`) is
printed as 0, so numerical dust (1.7e-11 %) reads as what it is. Units are the joints'
(given as ``units``, joint name → :class:`~gtctlc.robot.units.JointUnits`): a column of
prismatic joints says m and N where revolute ones say rad and N·m, and on an arm with
both each cell of such a column states its own unit (``0.02 m (j1)``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence

from gtctlc.config.scenario_registry import scenario_names, scenario_row
from gtctlc.output.html import Column, number, table
from gtctlc.robot.units import REVOLUTE, JointUnits, unit_for, units_label

__all__ = ["RESOLUTION", "SUMMARY_KEYS", "is_tracking",
           "joint_labels", "scenario_summary", "summary_cell", "summary_columns",
           "summary_html", "summary_keys", "summary_text"]

#: The step summary's metrics (what a scenario the registry does not know falls back to).
SUMMARY_KEYS = scenario_row("step").metrics
#: Metrics whose worst joint is the largest in magnitude, the sign kept.
_SIGNED = ("steady_state_error_rad", "delta_steady_state_error_rad")
#: The smallest magnitude each metric reports as nonzero: below it a value is rounding
#: (1e-5 of a 1 rad step in %, 1 µs, 1 nrad, 1 µN·m …).
RESOLUTION = {
    "overshoot_pct": 1e-3, "overshoot_vs_reference_pct": 1e-3, "rise_time_s": 1e-6,
    "settling_time_s": 1e-6, "steady_state_error_rad": 1e-9, "rms_error_rad": 1e-9,
    "iae": 1e-9, "itae": 1e-9, "peak_torque_nm": 1e-6, "effort": 1e-9, "chattering": 1e-6,
    "torque_tv_per_s": 1e-6, "saturation_pct": 1e-6, "velocity_limit_pct": 1e-6,
    "transient_torque_tv_per_s": 1e-6, "transient_torque_d2_rms": 1e-6,
    "torque_d2_rms": 1e-6, "dist_rms_rad": 1e-9, "dist_peak_rad": 1e-9,
    "post_transient_rms_rad": 1e-9, "delta_overshoot_pct": 1e-3,
    "delta_steady_state_error_rad": 1e-9, "delta_rms_error_rad": 1e-9,
    "ise": 1e-15, "max_abs_error_rad": 1e-9,
}
_SHORT = {"overshoot_pct": "overshoot", "rise_time_s": "rise", "settling_time_s": "settling",
          "steady_state_error_rad": "e_ss", "rms_error_rad": "RMS", "effort": "effort",
          "chattering": "chattering", "transient_torque_d2_rms": "transient Δ²τ",
          "dist_rms_rad": "dist RMS", "dist_peak_rad": "dist peak",
          "post_transient_rms_rad": "RMS after settling", "delta_overshoot_pct": "Δ overshoot",
          "delta_steady_state_error_rad": "Δ e_ss", "delta_rms_error_rad": "Δ RMS",
          "ise": "ISE", "iae": "IAE", "itae": "ITAE", "max_abs_error_rad": "max |e|"}


def summary_keys(name: str, tracking: bool = False) -> tuple[str, ...]:
    """The metrics of a scenario's summary, in column order (its registry row's; with
    ``tracking``, for a reference that is not a step); the step's for a name the
    registry does not know."""
    row = scenario_row(name) if name in scenario_names() else scenario_row("step")
    return row.summary_metrics(tracking)


def is_tracking(records: Sequence[dict], scenario: str) -> bool:
    """Whether a scenario's runs follow a reference that is not a step or a
    point-to-point move (the records' ``reference``; none: a step)."""
    from gtctlc.sim.reference import POINT_TO_POINT

    return any(r.get("reference", "step") not in POINT_TO_POINT for r in records
               if r["scenario"] == scenario)


def summary_columns(scenario: str = "step", tracking: bool = False,
                    joints: Iterable[JointUnits] = ()) -> list[Column]:
    """A scenario's summary columns (with ``tracking``, a reference that is not a step):
    key, heading, unit (over these joints' units, default revolute:
    :func:`~gtctlc.robot.units.units_label`) and resolution."""
    from gtctlc.analysis.metrics import METRIC_UNITS

    joints = list(joints)
    return [Column("controller"),
            *[Column(k, _SHORT[k], units_label(METRIC_UNITS.get(k, ""), joints), RESOLUTION[k])
              for k in summary_keys(scenario, tracking)],
            Column("health")]


def _units(records: Sequence[dict], scenario: str, units: Mapping[str, JointUnits] | None
           ) -> tuple[list[JointUnits], dict[str, Callable[[str], str]]]:
    """The units of a scenario's joints, and for each summary metric whose unit differs
    between them (an arm with prismatic and revolute joints) the unit of a joint's cell."""
    from gtctlc.analysis.metrics import METRIC_UNITS

    units = dict(units or {})
    names = dict.fromkeys(r["joint"] for r in records if r["scenario"] == scenario)
    joints = [units.get(j, REVOLUTE) for j in names]
    def cell_unit(unit: str) -> Callable[[str], str]:
        return lambda joint: unit_for(unit, units.get(joint, REVOLUTE))

    per_cell = {}
    for key in summary_keys(scenario):
        unit = METRIC_UNITS.get(key, "")
        if len({unit_for(unit, j) for j in joints}) > 1:
            per_cell[key] = cell_unit(unit)
    return joints, per_cell


def _worst(values: list[tuple[float, str]], signed: bool = False) -> tuple[float, str]:
    """(value, joint) of the worst joint; (NaN, "") when no value is a finite number."""
    finite = [(v, j) for v, j in values if isinstance(v, int | float) and math.isfinite(v)]
    if not finite:
        return math.nan, ""
    return max(finite, key=lambda p: abs(p[0]) if signed else p[0])


def scenario_summary(records: Sequence[dict], scenario: str) -> list[dict]:
    """One row per controller of a scenario, in record order (see the module docstring):
    per metric its worst value (``row[key]``) and the joint it is on
    (``row[key + "_joint"]``), the ``status`` and the ``health``.

    Args:
        records: Metric records (scenario × controller × joint), with ``status``.
        scenario: Which scenario.
    """
    from gtctlc.analysis.health import EXPECTED_MARK, flags_text
    from gtctlc.analysis.seed_stats import interval_bounds, summary_records

    rows = []
    by_controller: dict[str, list[dict]] = {}
    for r in summary_records(records):
        if r["scenario"] == scenario:
            by_controller.setdefault(r["controller"], []).append(r)
    bounds = interval_bounds(records, scenario)
    keys = summary_keys(scenario, is_tracking(records, scenario))
    for controller, recs in by_controller.items():
        row: dict = {"controller": controller}
        for key in keys:
            row[key], row[f"{key}_joint"] = _worst(
                [(r.get(key, math.nan), r["joint"]) for r in recs], signed=key in _SIGNED)
            if (controller, row[f"{key}_joint"]) in bounds:
                low, high = bounds[(controller, row[f"{key}_joint"])]
                row[f"{key}_ci95"] = (low.get(key, math.nan), high.get(key, math.nan))
        statuses = [str(r.get("status", "ok")) for r in recs]
        row["status"] = next((s for s in ("diverged", "flagged") if s in statuses), "ok")
        flags = list(dict.fromkeys(f for r in recs for f in (r.get("flags") or [])))
        expected: list[str] = next((r["expected_flags"] for r in recs
                                    if r.get("expected_flags")), [])
        flagged = row["status"] == "flagged" and flags
        row["health"] = f"flagged: {flags_text(flags, expected)}" if flagged else row["status"]
        # the console's status: flagged* when every flag is expected
        row["status_mark"] = row["status"] + EXPECTED_MARK * bool(
            flagged and set(flags) <= set(expected))
        rows.append(row)
    return rows


def summary_cell(row: dict, column: Column,
                 joint_label: Callable[[str], str] = str,
                 unit: Callable[[str], str] | None = None) -> str:
    """One cell of a summary: the value (4 significant digits, 0 under the column's
    resolution, — for none), with ``seeds = N`` > 1 the mean and its 95 % interval
    ``mean [low, high]``, then its unit if ``unit`` gives the joint's (a column of
    joints with different units), and after it the joint it is the worst on, e.g.
    ``6.468 (joint3)``, ``0.0223 [0.0201, 0.0245] (joint2)`` or ``0.02 m (lift)`` (not
    after a 0 or a [0, 0]: no joint is worse); other columns (controller, health) as
    they are."""
    value = row.get(column.key)
    text = number(value, resolution=column.resolution)
    bounds = row.get(f"{column.key}_ci95")
    zero = text in ("0", "—")
    if bounds is not None and text != "—":
        low, high = (number(v, resolution=column.resolution) for v in bounds)
        text, zero = f"{text} [{low}, {high}]", zero and low == high == "0"
    joint = row.get(f"{column.key}_joint")
    if not joint or zero or not isinstance(value, float):
        return text
    if unit is not None:
        text = f"{text} {unit(joint)}"
    return f"{text} ({joint_label(joint)})"


def joint_labels(records: Sequence[dict]) -> Callable[[str], str]:
    """Short joint labels for the console: the k-th joint of the records is ``jk``."""
    names = list(dict.fromkeys(r["joint"] for r in records))
    index = {name: f"j{i}" for i, name in enumerate(names, 1)}
    return lambda name: index.get(name, name)


def summary_html(records: Sequence[dict], scenario: str, *, scroll: bool = True,
                 units: Mapping[str, JointUnits] | None = None) -> str:
    """:func:`scenario_summary` as an HTML table (rows tinted by status), each cell as
    :func:`summary_cell` writes it, with full joint names and the joints' ``units``
    (module docstring); below it, where a flag is marked expected, what the mark
    means."""
    import html

    from gtctlc.analysis.health import EXPECTED_LEGEND, EXPECTED_MARK

    joints, per_cell = _units(records, scenario, units)
    cols = summary_columns(scenario, is_tracking(records, scenario), joints)
    summary = scenario_summary(records, scenario)
    rows = [{**{c.key: summary_cell(r, c, unit=per_cell.get(c.key)) for c in cols},
             "status": r["status"]} for r in summary]
    legend = (f"<p class='muted'>{html.escape(EXPECTED_LEGEND)}.</p>"
              if any(EXPECTED_MARK in r["health"] for r in summary) else "")
    return table(rows, cols, scroll=scroll, row_class="status",
                 numeric=[c.key for c in cols[1:-1]]) + legend


def summary_text(records: Sequence[dict], scenario: str, width: int = 100,
                 units: Mapping[str, JointUnits] | None = None) -> str:
    """:func:`scenario_summary` as aligned plain text for the console: a heading line
    and a unit line (where a column has a unit), numbers right-aligned with the joint as
    ``(jk)``, names left; the controller, the scenario's metrics and the status alone,
    ``flagged*`` where every flag is expected (the flags: the run health line,
    :func:`gtctlc.analysis.health.health_line`), in the joints' ``units`` (module
    docstring). Columns that do not fit in ``width`` characters go to a further block,
    which repeats the controller column."""
    joints, per_cell = _units(records, scenario, units)
    cols = [*summary_columns(scenario, is_tracking(records, scenario), joints)[:-1],
            Column("status_mark", "health")]
    label = joint_labels([r for r in records if r["scenario"] == scenario])
    rows = scenario_summary(records, scenario)
    cells = [[c.header or c.key for c in cols], [c.unit for c in cols]] + [
        [summary_cell(r, c, label, per_cell.get(c.key)) for c in cols] for r in rows]
    widths = [max(len(line[i]) for line in cells) for i in range(len(cols))]
    blocks: list[list[int]] = [[0]]
    for i in range(1, len(cols)):
        used = sum(widths[k] + 2 for k in blocks[-1])
        if used + widths[i] > width and len(blocks[-1]) > 1:
            blocks.append([0])
        blocks[-1].append(i)
    text = {0, len(cols) - 1}
    lines = []
    for b, block in enumerate(blocks):
        if b:
            lines.append("")
        out = ["  ".join(line[i].ljust(widths[i]) if i in text else line[i].rjust(widths[i])
                         for i in block).rstrip() for line in cells]
        lines += [out[0], *([out[1]] if out[1] else []), *out[2:]]  # no blank unit line
    return "\n".join(lines) + "\n"
