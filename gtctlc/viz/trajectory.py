"""A trace as keyframes: checked, resampled at fps, posed link by link.

:func:`check_trace` validates the times and joint positions, :func:`frame_times` is the
animation's timeline, :func:`placements` computes every visual geometry's world pose at
each frame time (``pin.interpolate`` between the bracketing samples, then
``pin.forwardKinematics`` + ``pin.updateGeometryPlacements``; a trace that ends early
holds its last pose), and :func:`swept_box` bounds the geometries over every frame.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.errors import ArgumentError, ShapeError

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pinocchio as pin

__all__ = ["box_corners", "check_fps", "check_trace", "frame_times", "placements",
           "rotation_matrices", "swept_box"]


def check_trace(model: pin.Model, t: np.ndarray, q: np.ndarray,
                name: str = "q") -> tuple[np.ndarray, np.ndarray]:
    """A trace as float arrays: t (N,) strictly increasing [s], q (N, nq) finite [rad or m].

    Raises:
        ShapeError: t is not (N,) with N ≥ 1, or q is not (N, nq).
        ArgumentError: NaN or inf, or times not strictly increasing.
    """
    t_arr = np.asarray(t, dtype=float)
    if t_arr.ndim != 1 or t_arr.size < 1:
        raise ShapeError(f"t has shape {t_arr.shape}; expected (N,) with N >= 1 [s]")
    if not np.all(np.isfinite(t_arr)):
        raise ArgumentError("t contains NaN or inf; expected finite sample times [s]")
    if t_arr.size > 1 and not np.all(np.diff(t_arr) > 0):
        raise ArgumentError("t is not strictly increasing; expected sample times [s]")
    arr = np.asarray(q, dtype=float)
    if arr.shape != (t_arr.size, model.nq):
        raise ShapeError(
            f"{name} has shape {arr.shape}; expected (N, nq) = ({t_arr.size}, {model.nq})"
        )
    if not np.all(np.isfinite(arr)):
        raise ArgumentError(f"{name} contains NaN or inf; expected finite joint positions")
    return t_arr, arr


def check_fps(fps: float) -> float:
    """fps as a float; ArgumentError unless finite and > 0 [frames/s]."""
    value = float(fps)
    if not (math.isfinite(value) and value > 0):
        raise ArgumentError(f"fps={fps!r} frames/s; expected a finite number > 0")
    return value


def frame_times(t_start: float, t_end: float, fps: float) -> np.ndarray:
    """Frame k at t_start + k / fps, up to t_end [s] (one frame when t_end = t_start)."""
    n_frames = int(math.floor((t_end - t_start) * fps + 1e-9)) + 1
    return t_start + np.arange(n_frames) / fps


def placements(
    model: pin.Model,
    data: pin.Data,
    visual_model: pin.GeometryModel,
    gdata: pin.GeometryData,
    t: np.ndarray,
    q: np.ndarray,
    frame_times: np.ndarray,
    gids: list[int],
) -> np.ndarray:
    """World poses of the listed geometries at each frame time.

    Returns:
        Array (F, G, 7): position [m] then unit quaternion (x, y, z, w), the quaternion
        sign kept continuous from frame to frame.
    """
    import pinocchio as pin

    poses = np.empty((frame_times.size, len(gids), 7))
    if t.size > 1:
        lo = np.clip(np.searchsorted(t, frame_times, side="right") - 1, 0, t.size - 2)
        alpha = np.clip((frame_times - t[lo]) / (t[lo + 1] - t[lo]), 0.0, 1.0)
    for k in range(frame_times.size):
        if t.size == 1:
            qk = q[0]
        else:
            i = int(lo[k])
            qk = pin.interpolate(model, q[i], q[i + 1], float(alpha[k]))
        pin.forwardKinematics(model, data, qk)
        pin.updateGeometryPlacements(model, data, visual_model, gdata)
        for j, gid in enumerate(gids):
            poses[k, j] = pin.SE3ToXYZQUAT(gdata.oMg[gid])
    # q and -q are the same rotation; keep neighbours in one hemisphere (smooth keys).
    quat = poses[..., 3:]
    if frame_times.size > 1:
        steps = np.sign(np.einsum("kgi,kgi->kg", quat[1:], quat[:-1]))
        steps[steps == 0] = 1.0
        quat[1:] *= np.cumprod(steps, axis=0)[..., None]
    return poses


def box_corners(poses: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """World positions (F, G, 8, 3) [m] of the corners of local boxes (G, 2, 3) at poses
    (F, G, 7)."""
    corners = np.stack(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij"), -1).reshape(8, 3)
    local = boxes[:, corners, [0, 1, 2]]  # (G, 8, 3)
    world = np.einsum("fgij,gkj->fgki", rotation_matrices(poses[..., 3:]), local)
    return world + poses[..., None, :3]


def swept_box(poses: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """World box (2, 3) [m] of geometries with local boxes (G, 2, 3) at poses (F, G, 7)."""
    points = box_corners(poses, boxes).reshape(-1, 3)
    return np.array([points.min(axis=0), points.max(axis=0)])


def rotation_matrices(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) stored (x, y, z, w)."""
    x, y, z, w = np.moveaxis(quat, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)
