"""A still of a scenario's comparison animation, for report.html: a small inline SVG.

Each controller's arm is drawn as a stick figure through its joints' origins to its last
frame (Pinocchio forward kinematics) at the instant the arms differ most, side by side in
the animation's order and colours, each over the reference pose (dashed); the report
links it to the animation. Orthographic, seen from 30° azimuth and 15° elevation.
"""

from __future__ import annotations

import html
import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from gtctlc.study.suite_result import SuiteResult

__all__ = ["spread_instant", "stick_points", "thumbnail_svg"]

REFERENCE_STROKE = "#c79100"  # the animation's gold ghost, darker on a white page


def spread_instant(qs: list[np.ndarray], stride: int = 10) -> int:
    """The sample index at which the arms' joint positions differ most (largest spread
    across arms on the joint where it is largest), looking at every ``stride``-th."""
    n = min(q.shape[0] for q in qs)
    if n <= 1 or len(qs) == 1:
        return n - 1
    idx = np.arange(0, n, stride)
    stack = np.stack([q[idx] for q in qs])  # (arms, samples, joints)
    spread = np.ptp(stack, axis=0).max(axis=1)
    return int(idx[int(np.argmax(spread))])


def stick_points(model, q: np.ndarray) -> np.ndarray:
    """(points, 3) [m]: the world origin, each joint's origin, then the last frame's."""
    import pinocchio as pin

    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    points = [np.zeros(3)] + [data.oMi[j].translation.copy() for j in range(1, model.njoints)]
    points.append(data.oMf[model.nframes - 1].translation.copy())
    return np.array(points)


def _project(points: np.ndarray, azimuth: float = 30.0, elevation: float = 15.0
             ) -> np.ndarray:
    az, el = math.radians(azimuth), math.radians(elevation)
    right = np.array([-math.sin(az), math.cos(az), 0.0])
    up = np.array([-math.cos(az) * math.sin(el), -math.sin(az) * math.sin(el), math.cos(el)])
    return np.column_stack([points @ right, points @ up])


def _polyline(uv: np.ndarray, stroke: str, *, dashed: bool = False, width: float = 3.0) -> str:
    pts = " ".join(f"{u:.1f},{v:.1f}" for u, v in uv)
    dash = " stroke-dasharray='5 4'" if dashed else ""
    return (f"<polyline points='{pts}' fill='none' stroke='{stroke}' stroke-width='{width}'"
            f" stroke-linecap='round' stroke-linejoin='round'{dash}/>")


def thumbnail_svg(result: SuiteResult, scenario: str, *, width: int = 560,
                  height: int = 200) -> str:
    """The SVG still of one scenario (see the module docstring)."""
    from gtctlc.output.animations import scenario_arms

    robot, arms, ref = scenario_arms(result, scenario)
    k = spread_instant([arm.q for arm in arms])
    model = robot.model
    figures = [_project(stick_points(model, arm.q[min(k, arm.q.shape[0] - 1)]))
               for arm in arms]
    ghost = _project(stick_points(model, ref.q[min(k, ref.q.shape[0] - 1)]))
    every = np.concatenate([*figures, ghost])
    span_u = float(np.ptp(every[:, 0])) or 1.0
    step = 1.3 * span_u
    lo = every.min(axis=0)
    total_u, total_v = step * (len(arms) - 1) + span_u, float(np.ptp(every[:, 1])) or 1.0
    scale = min((width - 20) / total_u, (height - 40) / total_v)

    def to_px(uv: np.ndarray, i: int) -> np.ndarray:
        x = 10 + (uv[:, 0] - lo[0] + i * step) * scale
        y = height - 28 - (uv[:, 1] - lo[1]) * scale
        return np.column_stack([x, y])

    esc = html.escape
    parts = []
    for i, (arm, fig) in enumerate(zip(arms, figures, strict=True)):
        parts.append(_polyline(to_px(ghost, i), REFERENCE_STROKE, dashed=True, width=2.0))
        parts.append(_polyline(to_px(fig, i), arm.color or "#1f77b4"))
        x = 10 + (i * step + span_u / 2) * scale
        parts.append(f"<text x='{x:.1f}' y='{height - 8}' text-anchor='middle' "
                     f"font-size='12' fill='{arm.color or '#1f77b4'}'>{esc(arm.label)}</text>")
    t = float(arms[0].t[min(k, arms[0].t.size - 1)])
    return (f"<svg xmlns='http://www.w3.org/2000/svg' width='{width}' height='{height}' "
            f"viewBox='0 0 {width} {height}' role='img'><title>{esc(scenario)}: the arms at "
            f"t = {t:.2f} s over the reference pose (dashed)</title>"
            "<rect width='100%' height='100%' fill='#f7f8fb'/>" + "".join(parts)
            + f"<text x='{width - 8}' y='16' text-anchor='end' font-size='12' "
            f"fill='#444'>t = {t:.2f} s</text></svg>")
