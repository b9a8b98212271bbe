"""How large the disturbance of scenario 2 is: per joint, in N·m (N on a prismatic joint)
and as a share of the limit.

The noise's variance is power_fraction · P_signal (:mod:`gtctlc.sim.disturbance`), P_signal
the signal run's torque variance or mean square as the config's ``power_of`` says; so its
standard deviation is σ = √(power_fraction · P_signal) [N·m]. :func:`noise_rows` gives,
per joint, P_signal, that σ, the standard deviation of the realisation the runs saw (over
their horizon) and σ as a share of the effort limit; :func:`noise_html` is the report's
paragraph and table.
"""

from __future__ import annotations

import html
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.output.html import Column, table

if TYPE_CHECKING:
    from gtctlc.study.suite_result import SuiteResult

__all__ = ["NOISE_COLUMNS", "noise_html", "noise_line", "noise_rows"]

#: The columns of the noise table.
NOISE_COLUMNS = (Column("joint"), Column("signal_power", "P_signal", "N²·m²"),
                 Column("std_nm", "noise std σ", "N·m"),
                 Column("std_measured_nm", "σ of the realisation", "N·m"),
                 Column("std_pct_of_limit", "σ / effort limit", "%"))


def noise_rows(result: SuiteResult) -> list[dict]:
    """Per joint: P_signal [N²·m²], σ = √(power_fraction·P_signal) [N·m], the realisation's
    sample standard deviation [N·m], and σ over the effort limit [%]; [] without noise."""
    if result.signal_power is None or result.disturbance is None:
        return []
    d = result.experiment.config.scenarios.disturbance
    robot = result.experiment.robot
    sigma = np.sqrt(d.power_fraction * np.asarray(result.signal_power, dtype=float))
    measured = np.std(result.disturbance, axis=0)
    limits = np.asarray(robot.effort_limits, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.where(limits > 0, 100.0 * sigma / limits, np.nan)
    return [{"joint": name, "signal_power": float(p), "std_nm": float(s),
             "std_measured_nm": float(m), "std_pct_of_limit": float(c)}
            for name, p, s, m, c in zip(robot.joint_names, result.signal_power, sigma,
                                        measured, share, strict=True)]


def _columns(result: SuiteResult) -> list[Column]:
    """:data:`NOISE_COLUMNS` in the arm's joints' units (N and N² on a prismatic joint)."""
    from gtctlc.robot.units import joint_units, units_label

    joints = joint_units(result.experiment.robot.model)
    return [Column(c.key, c.header, units_label(c.unit, joints), c.resolution)
            for c in NOISE_COLUMNS]


def noise_html(result: SuiteResult) -> str:
    """The report's paragraph on the noise's size: its definition and the table."""
    rows = noise_rows(result)
    if not rows:
        return ""
    d = result.experiment.config.scenarios.disturbance
    what = ("variance" if d.power_of == "variance"
            else "mean square, the constant part (gravity's) included")
    return (f"<p>The noise: a Gaussian sample every {d.sample_time * 1e3:g} ms, held, of "
            f"variance {d.power_fraction:g} × P_signal, P_signal being the "
            f"{html.escape(what)}, of {html.escape(d.signal_controller)}'s torque in its "
            f"undisturbed step (power_of = \"{html.escape(d.power_of)}\"); "
            f"σ = √({d.power_fraction:g}·P_signal) "
            "per joint, beside the standard deviation of the realisation these runs saw "
            "and σ as a share of the joint's effort limit.</p>"
            + table(rows, _columns(result)))


def noise_line(result: SuiteResult) -> str:
    """The console's line on the noise: σ per joint [N·m; N on a prismatic joint, each
    value with its unit on an arm with both] and as % of the effort limits."""
    from gtctlc.robot.units import joint_units

    rows = noise_rows(result)
    if not rows:
        return ""
    power_of = result.experiment.config.scenarios.disturbance.power_of
    effort = [u.effort for u in joint_units(result.experiment.robot.model)]
    mixed = len(set(effort)) > 1
    sigma = ", ".join(f"{r['std_nm']:.3g}" + (f" {u}" if mixed else "")
                      for r, u in zip(rows, effort, strict=True))
    unit = "" if mixed else f" {effort[0]}"
    share = ", ".join(f"{r['std_pct_of_limit']:.3g}" for r in rows)
    return (f"The noise's std σ per joint: {sigma}{unit} = {share} % of the effort limits "
            f"(power_of = {power_of}).")
