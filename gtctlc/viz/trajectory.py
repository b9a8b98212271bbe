"""A trace as Meshcat keyframes: checked, resampled at fps, posed link by link.

:func:`check_trace` validates the times and joint positions, :func:`placements` computes
every visual geometry's world pose at each frame time (``pin.interpolate`` between the
bracketing samples, then ``pin.forwardKinematics`` + ``pin.updateGeometryPlacements``),
and :func:`keyframes` turns those into one track per moving Meshcat node.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from gtctlc.errors import ArgumentError, ShapeError

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pinocchio as pin

__all__ = ["Drawn", "Layer", "check_trace", "keyframes", "placements"]

#: (layer node, joint trajectory (N, nq), ghost RGBA or None) of the arm and its ghost.
Layer = tuple[str, np.ndarray, "tuple[float, ...] | None"]
#: (geometry id, layer node, Meshcat node name, mesh scale (3,)) of a drawn geometry.
Drawn = tuple[int, str, str, np.ndarray]


def check_trace(
    model: pin.Model, t: np.ndarray, q: np.ndarray, q_ghost: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Validate and convert a trace to float arrays; see :meth:`MeshcatExporter.export`."""
    t_arr = np.asarray(t, dtype=float)
    if t_arr.ndim != 1 or t_arr.size < 1:
        raise ShapeError(f"t has shape {t_arr.shape}; expected (N,) with N >= 1 [s]")
    if not np.all(np.isfinite(t_arr)):
        raise ArgumentError("t contains NaN or inf; expected finite sample times [s]")
    if t_arr.size > 1 and not np.all(np.diff(t_arr) > 0):
        raise ArgumentError("t is not strictly increasing; expected sample times [s]")
    arrays: list[np.ndarray | None] = []
    for name, value in (("q", q), ("q_ghost", q_ghost)):
        if value is None:
            arrays.append(None)
            continue
        arr = np.asarray(value, dtype=float)
        if arr.shape != (t_arr.size, model.nq):
            raise ShapeError(
                f"{name} has shape {arr.shape}; expected (N, nq) = ({t_arr.size}, {model.nq})"
            )
        if not np.all(np.isfinite(arr)):
            raise ArgumentError(f"{name} contains NaN or inf; expected finite joint positions")
        arrays.append(arr)
    q_arr = arrays[0]
    assert q_arr is not None  # q is required; only the ghost may be absent
    return t_arr, q_arr, arrays[1]


def keyframes(vis: Any, model: pin.Model, visual_model: pin.GeometryModel,
               t: np.ndarray, layers: list[Layer], drawn: list[Drawn],
               fps: float) -> list[tuple[Any, np.ndarray]]:
    """Keyframes at fps, resampled from the trace: (node, xyz+quat (F, 7)) per moving node.

    Every drawn node also gets its static transform (with the mesh scale), showing q[0].
    """
    import pinocchio as pin

    n_frames = int(math.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    frame_times = t[0] + np.arange(n_frames) / fps
    data = model.createData()
    gdata = pin.GeometryData(visual_model)
    tracks: list[tuple[Any, np.ndarray]] = []
    for layer, traj, _ in layers:
        mine = [d for d in drawn if d[1] == layer]
        poses = placements(model, data, visual_model, gdata, t, traj, frame_times,
                           [gid for gid, _, _, _ in mine])
        for k_geom, (_, _, name, scale) in enumerate(mine):
            node = vis[layer][name]
            static = pin.XYZQUATToSE3(poses[0, k_geom]).homogeneous
            static[:3, :3] = static[:3, :3] @ np.diag(scale)
            node.set_transform(static)
            if n_frames > 1 and np.ptp(poses[:, k_geom], axis=0).max() > 1e-9:
                tracks.append((node, poses[:, k_geom]))
    return tracks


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
