"""The scene of a comparison page: arms posed on one timeline, laid out, framed, labelled.

:func:`build_scene` turns arms (one per controller, each a joint trajectory on the same
robot) and the reference into the page's spec, the JSON the player
(``static/player.js``) reads: the geometries the page uses (by uuid, each stored once),
one material per colour, one group per arm (its side-by-side offset) holding one node
per visual geometry, the keyframes of every moving node (float32, one blob), the legend,
the labels and the camera's bounding box and view direction.

Units: times [s], joint positions [rad or m], lengths [m], angles [deg] where named.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from gtctlc.errors import ArgumentError, RobotError
from gtctlc.viz.geometry import GeometryCache, Lowered
from gtctlc.viz.trajectory import check_trace, frame_times, placements, swept_box

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pinocchio as pin

__all__ = ["DEFAULT_COLORS", "REFERENCE_COLOR", "REFERENCE_LABEL", "REFERENCE_OPACITY",
           "Arm", "Layout", "build_scene", "empty_scene"]

#: Arm colours when none are given (matplotlib's tab10, as the figures use).
DEFAULT_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
                  "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
#: The reference ghost: translucent gold, a colour no controller family uses.
REFERENCE_COLOR = "#ffc400"
REFERENCE_OPACITY = 0.35
REFERENCE_LABEL = "reference (q_d)"
Layout = str  # "side" or "overlay"
_LAYOUTS = ("side", "overlay")


@dataclass(frozen=True)
class Arm:
    """One arm on a page: a controller's run.

    Attributes:
        label: Its name in the legend and above it (e.g. the controller's name).
        t: Sample times (N,), strictly increasing [s].
        q: Joint positions (N, nq) [rad or m].
        color: ``"#rrggbb"``, or None for the next default colour.
        note: A remark in the legend (e.g. ``"diverged at 0.84 s"``).
    """

    label: str
    t: np.ndarray
    q: np.ndarray
    color: str | None = None
    note: str = ""


@dataclass
class _Posed:
    """One arm (or the reference) on the timeline."""

    geoms: list[tuple[int, Lowered]]  # (geometry id, lowered) of the drawn geometries
    poses: np.ndarray  # (F, G, 7) position [m] and quaternion (x, y, z, w)
    tracks: list[int | None]  # keyframe track of each geometry (None: it never moves)
    box: np.ndarray  # (2, 3) swept box [m]


class _Keys:
    """The page's keyframes: per moving node, F positions then F quaternions (float32)."""

    def __init__(self) -> None:
        self.blocks: list[np.ndarray] = []

    def add(self, poses: np.ndarray) -> int:
        self.blocks.append(np.concatenate([poses[:, :3].reshape(-1), poses[:, 3:].reshape(-1)]))
        return len(self.blocks) - 1

    def b64(self) -> str:
        raw = np.concatenate(self.blocks).astype("<f4").tobytes() if self.blocks else b""
        return base64.b64encode(raw).decode("ascii")


class _Materials:
    """One three.js material per (colour, opacity, flat shading, overlay rank)."""

    def __init__(self, overlay: bool) -> None:
        self.overlay = overlay
        self.items: list[dict] = []
        self._ids: dict[tuple, str] = {}

    def get(self, color: str, opacity: float, flat: bool, rank: int) -> str:
        key = (color, opacity, flat, rank)
        if key not in self._ids:
            mat: dict[str, Any] = {"uuid": f"m{len(self.items)}", "type": "MeshPhongMaterial",
                                   "color": _rgb(color), "shininess": 30, "side": 2}
            if flat:
                mat["flatShading"] = True
            if opacity < 1:  # a translucent ghost, pushed back in depth: where it coincides
                # with its arm (on target) the arm is drawn cleanly, without z-fighting
                mat.update(transparent=True, opacity=opacity, depthWrite=False,
                           polygonOffset=True, polygonOffsetFactor=2, polygonOffsetUnits=8)
            elif self.overlay and rank:  # coincident arms: a fixed order instead of stripes
                mat.update(polygonOffset=True, polygonOffsetFactor=2 * rank,
                           polygonOffsetUnits=16 * rank)
            self.items.append(mat)
            self._ids[key] = mat["uuid"]
        return self._ids[key]


def _rgb(color: str) -> int:
    text = str(color)
    if len(text) != 7 or text[0] != "#":
        raise ArgumentError(f"color={color!r}; expected '#rrggbb'")
    try:
        return int(text[1:], 16)
    except ValueError:
        raise ArgumentError(f"color={color!r}; expected '#rrggbb'") from None


def _pose(model: pin.Model, visual_model: pin.GeometryModel, cache: GeometryCache,
          t: np.ndarray, q: np.ndarray, frames: np.ndarray, keys: _Keys,
          moving_only: bool) -> _Posed:
    """Pose the drawable geometries of one arm at every frame (moving ones get tracks)."""
    import pinocchio as pin

    geoms = []
    for gid, geom in enumerate(visual_model.geometryObjects):
        if moving_only and geom.parentJoint == 0:
            continue  # fixed to the world: the ghost's copy would sit on the arm's
        lowered = cache.get(geom)
        if lowered is not None:
            geoms.append((gid, lowered))
    if not geoms:
        raise RobotError(f"none of the {visual_model.ngeoms} visual geometries of model "
                         f"{model.name!r} can be drawn")
    poses = placements(model, model.createData(), visual_model, pin.GeometryData(visual_model),
                       t, q, frames, [gid for gid, _ in geoms])
    tracks: list[int | None] = []
    for k in range(len(geoms)):
        moves = frames.size > 1 and float(np.ptp(poses[:, k], axis=0).max()) > 1e-9
        tracks.append(keys.add(poses[:, k]) if moves else None)
    box = swept_box(poses, np.array([lowered.box for _, lowered in geoms]))
    return _Posed(geoms, poses, tracks, box)


def _offsets(boxes: list[np.ndarray], n: int, layout: Layout) -> tuple[list[np.ndarray], int]:
    """Each arm's offset [m] and the row's axis: along the horizontal axis (x or y) on
    which the arms' swept box is thinnest, 1.15 box widths apart (overlay: none)."""
    union = np.array([np.min([b[0] for b in boxes], 0), np.max([b[1] for b in boxes], 0)])
    extent = union[1] - union[0]
    row_axis = 0 if extent[0] <= extent[1] else 1
    spacing = 1.15 * extent[row_axis] + 0.05 * max(float(extent[2]), 1e-3)
    offsets = []
    for i in range(n):
        offset = np.zeros(3)
        if layout == "side":
            offset[row_axis] = (i - (n - 1) / 2) * spacing
        offsets.append(offset)
    return offsets, row_axis


def _view(union: np.ndarray, row_axis: int, azimuth: float, elevation: float) -> list[float]:
    """Unit vector from the scene to the camera: ``azimuth`` [deg] off the row's normal,
    ``elevation`` [deg] above the floor, from the side the arms reach towards."""
    normal = 1 - row_axis
    side = 1.0 if union[0, normal] + union[1, normal] >= 0 else -1.0
    az, el = math.radians(azimuth), math.radians(elevation)
    d = np.zeros(3)
    d[normal] = side * math.cos(el) * math.cos(az)
    d[row_axis] = side * math.cos(el) * math.sin(az) * (1 if normal == 0 else -1)
    d[2] = math.sin(el)
    return d.tolist()


def _colmajor(m: np.ndarray) -> list[float]:
    """A 4×4 matrix as three.js reads it (column-major), 7 significant digits."""
    return [float(f"{v:.7g}") for v in np.asarray(m, dtype=float).T.reshape(16)]


def _links(posed: _Posed, materials: _Materials, color: str, opacity: float,
           rank: int) -> list[dict]:
    import pinocchio as pin

    return [{"geometry": lowered.uuid,
             "material": materials.get(color, opacity, lowered.flat, rank),
             "matrix": _colmajor(lowered.intrinsic),
             "pose0": _colmajor(pin.XYZQUATToSE3(posed.poses[0, k]).homogeneous),
             "track": posed.tracks[k]}
            for k, (_, lowered) in enumerate(posed.geoms)]


def _reference_entries(ref: _Posed, offsets: list[np.ndarray], layout: Layout,
                       materials: _Materials, first: int) -> tuple[list[dict], dict, dict]:
    """The ghosts (one per arm side by side, one in overlay), their legend row and label."""
    at = offsets if layout == "side" else offsets[:1]
    ghosts = [{"label": REFERENCE_LABEL, "offset": off.tolist(),
               "links": _links(ref, materials, REFERENCE_COLOR, REFERENCE_OPACITY, 0)}
              for off in at]
    indices = list(range(first, first + len(ghosts)))
    where = " on every arm" if len(ghosts) > 1 else ""
    legend = {"label": REFERENCE_LABEL, "color": REFERENCE_COLOR, "opacity": REFERENCE_OPACITY,
              "arms": indices, "note": f"the desired pose, translucent{where}"}
    moving = [k for k, track in enumerate(ref.tracks) if track is not None]
    last = moving[-1] if moving else len(ref.geoms) - 1  # the outermost moving link
    tag = {"text": REFERENCE_LABEL, "reference": True, "arm": indices[0],
           "node": f"a{indices[0]}g{last}"}
    return ghosts, legend, tag


def build_scene(model: pin.Model, visual_model: pin.GeometryModel, arms: Sequence[Arm], *,
                reference: tuple[np.ndarray, np.ndarray] | None, cache: GeometryCache,
                fps: float, layout: Layout = "side",
                view: tuple[float, float] = (20.0, 15.0)) -> tuple[dict, dict[str, dict]]:
    """The page's spec and the geometries it uses (uuid → three.js JSON).

    Args:
        model, visual_model: The robot every arm is (kinematics and visual geometry).
        arms: The arms, in legend order.
        reference: (t (N,) [s], q_d (N, nq)) drawn as a translucent ghost, or None.
        cache: Where lowered geometries come from (shared by a folder's pages).
        fps: Frames per second; the timeline runs from the earliest first sample to the
            latest last one, and an arm whose trace ends early holds its last pose.
        layout: ``"side"``: the arms in a row, each with its ghost; ``"overlay"``: all
            at one place with one ghost.
        view: Camera azimuth off the row's normal and elevation [deg].
    """
    if not arms:
        raise ArgumentError("no arm to animate; expected at least one Arm")
    if layout not in _LAYOUTS:
        raise ArgumentError(f"layout={layout!r}; expected one of: {', '.join(_LAYOUTS)}")
    checked = [check_trace(model, arm.t, arm.q) for arm in arms]
    ref = None if reference is None else check_trace(model, *reference, name="q_d")
    spans = checked + ([ref] if ref is not None else [])
    frames = frame_times(min(t[0] for t, _ in spans), max(t[-1] for t, _ in spans), fps)
    keys, materials = _Keys(), _Materials(layout == "overlay")
    posed = [_pose(model, visual_model, cache, t, q, frames, keys, False) for t, q in checked]
    ghost = None if ref is None else _pose(model, visual_model, cache, *ref, frames, keys, True)
    boxes = [p.box for p in posed] + ([ghost.box] if ghost is not None else [])
    offsets, row_axis = _offsets(boxes, len(arms), layout)
    colors = [arm.color or DEFAULT_COLORS[i % len(DEFAULT_COLORS)] for i, arm in enumerate(arms)]
    specs, legend, tags, scene_boxes = [], [], [], []
    for i, (arm, p) in enumerate(zip(arms, posed, strict=True)):
        specs.append({"label": arm.label, "offset": offsets[i].tolist(),
                      "links": _links(p, materials, colors[i], 1.0, i)})
        legend.append({"label": arm.label, "color": colors[i], "opacity": 1.0, "arms": [i],
                       "note": arm.note})
        box = p.box + offsets[i]
        scene_boxes.append(box)
        if layout == "side" or len(arms) == 1:  # overlaid arms: the legend names them
            top = float(box[1, 2] + 0.03 * (box[1, 2] - box[0, 2]))
            tags.append({"text": arm.label, "color": colors[i], "arm": i,
                         "at": [*((box[0, :2] + box[1, :2]) / 2).tolist(), top]})
    if ghost is not None:
        ghosts, row, tag = _reference_entries(ghost, offsets, layout, materials, len(specs))
        scene_boxes += [ghost.box + np.array(g["offset"]) for g in ghosts]
        specs += ghosts
        legend.append(row)
        tags.append(tag)
    used = {lowered.uuid: lowered.payload for p in [*posed, *([ghost] if ghost else [])]
            for _, lowered in p.geoms}
    bbox = np.array([np.min([b[0] for b in scene_boxes], 0),
                     np.max([b[1] for b in scene_boxes], 0)])
    spec = {"fps": fps, "n_frames": int(frames.size), "geometries": sorted(used),
            "materials": materials.items, "arms": specs, "legend": legend, "tags": tags,
            "keys": keys.b64(),
            "camera": {"bbox": bbox.tolist(), "view": _view(bbox, row_axis, *view),
                       "fov": 30.0, "margin": 1.04}}
    return spec, used


def empty_scene() -> dict:
    """The spec of a page with nothing in it (Meshcat's grid and background only)."""
    box = [[-0.5, -0.5, 0.0], [0.5, 0.5, 1.0]]
    return {"fps": 30.0, "n_frames": 1, "geometries": [], "materials": [], "arms": [],
            "legend": [], "tags": [], "keys": "",
            "camera": {"bbox": box, "view": _view(np.array(box), 0, 20.0, 15.0), "fov": 30.0,
                       "margin": 1.04}}
