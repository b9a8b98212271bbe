"""The scene of a comparison page: arms posed on one timeline, laid out, framed, labelled.

:func:`build_scene` turns arms (one per controller, each a joint trajectory on the same
robot) and the reference into the page's spec, the JSON the player
(``static/player.js``) reads: the geometries the page uses (by uuid, each stored once),
one material per colour, one group per arm (its side-by-side offset) holding one node
per visual geometry, the keyframes of every moving node (float32, one blob), the legend,
the labels and the camera's bounding box and view direction. Both it and the videos
(:mod:`gtctlc.viz.video`) start from :func:`compose_scene`, the comparison laid out
(:class:`Scene`): the same poses, offsets, colours, legend, labels and camera.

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

__all__ = ["CAMERA_FOV", "CAMERA_MARGIN", "DEFAULT_COLORS", "REFERENCE_COLOR",
           "REFERENCE_LABEL", "REFERENCE_OPACITY", "Arm", "Body", "Layout", "Posed", "Scene",
           "build_scene", "compose_scene", "empty_scene"]

#: Arm colours when none are given (matplotlib's tab10, as the figures use).
DEFAULT_COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
                  "#e377c2", "#7f7f7f", "#bcbd22", "#17becf")
#: The reference ghost: translucent gold, a colour no controller family uses.
REFERENCE_COLOR = "#ffc400"
REFERENCE_OPACITY = 0.35
REFERENCE_LABEL = "reference (q_d)"
#: The camera's vertical field of view [deg] and its distance's margin over the box.
CAMERA_FOV = 30.0
CAMERA_MARGIN = 1.04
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


@dataclass(frozen=True)
class Posed:
    """One arm (or the reference) on the timeline.

    Attributes:
        geoms: (geometry id, lowered geometry) of its drawn visual geometries.
        poses: (F, G, 7) each geometry's world pose at each frame: position [m] and
            quaternion (x, y, z, w), before the arm's side-by-side offset.
        moving: Whether each geometry moves over the frames (it then gets keyframes).
        box: (2, 3) its swept box [m], before the offset.
    """

    geoms: list[tuple[int, Lowered]]
    poses: np.ndarray
    moving: list[bool]
    box: np.ndarray


@dataclass(frozen=True)
class Body:
    """One arm or one reference ghost where the scene draws it.

    Attributes:
        label: Its name (the legend's, the label above it).
        color: ``"#rrggbb"``.
        opacity: 1 for an arm, :data:`REFERENCE_OPACITY` for a ghost.
        offset: (3,) its side-by-side offset [m].
        posed: Its geometries on the timeline (ghosts share the reference's).
        rank: Its place among the arms (0 for ghosts): overlaid arms' draw order.
    """

    label: str
    color: str
    opacity: float
    offset: np.ndarray
    posed: Posed
    rank: int


@dataclass(frozen=True)
class Scene:
    """A comparison laid out: what the page's spec and the video are both made of.

    Attributes:
        frames: (F,) frame times [s].
        posed: The arms' then the reference's :class:`Posed`, each once (keyframe order).
        bodies: The arms, then the ghosts.
        legend: Its rows (label, color, opacity, arms: indices into bodies, note).
        tags: The labels over the arms (text, color, arm, ``at`` a point [m], or for the
            reference ``node``: ``a<body>g<geometry>``).
        bbox: (2, 3) the box of every body over every frame, offsets applied [m].
        view: Unit vector from the scene towards the camera.
        overlay: The arms share one place.
    """

    frames: np.ndarray
    posed: list[Posed]
    bodies: list[Body]
    legend: list[dict]
    tags: list[dict]
    bbox: np.ndarray
    view: np.ndarray
    overlay: bool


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
          t: np.ndarray, q: np.ndarray, frames: np.ndarray, moving_only: bool) -> Posed:
    """Pose the drawable geometries of one arm at every frame."""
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
    moving = [frames.size > 1 and float(np.ptp(poses[:, k], axis=0).max()) > 1e-9
              for k in range(len(geoms))]
    box = swept_box(poses, np.array([lowered.box for _, lowered in geoms]))
    return Posed(geoms, poses, moving, box)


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


def _links(body: Body, tracks: list[int | None], materials: _Materials) -> list[dict]:
    import pinocchio as pin

    return [{"geometry": lowered.uuid,
             "material": materials.get(body.color, body.opacity, lowered.flat, body.rank),
             "matrix": _colmajor(lowered.intrinsic),
             "pose0": _colmajor(pin.XYZQUATToSE3(body.posed.poses[0, k]).homogeneous),
             "track": tracks[k]}
            for k, (_, lowered) in enumerate(body.posed.geoms)]


def _reference_entries(ref: Posed, offsets: list[np.ndarray], layout: Layout,
                       first: int) -> tuple[list[Body], dict, dict]:
    """The ghosts (one per arm side by side, one in overlay), their legend row and label."""
    at = offsets if layout == "side" else offsets[:1]
    ghosts = [Body(REFERENCE_LABEL, REFERENCE_COLOR, REFERENCE_OPACITY, off, ref, 0)
              for off in at]
    indices = list(range(first, first + len(ghosts)))
    where = " on every arm" if len(ghosts) > 1 else ""
    legend = {"label": REFERENCE_LABEL, "color": REFERENCE_COLOR, "opacity": REFERENCE_OPACITY,
              "arms": indices, "note": f"the desired pose, translucent{where}"}
    moving = [k for k, moves in enumerate(ref.moving) if moves]
    last = moving[-1] if moving else len(ref.geoms) - 1  # the outermost moving link
    tag = {"text": REFERENCE_LABEL, "reference": True, "arm": indices[0],
           "node": f"a{indices[0]}g{last}"}
    return ghosts, legend, tag


def compose_scene(model: pin.Model, visual_model: pin.GeometryModel, arms: Sequence[Arm], *,
                  reference: tuple[np.ndarray, np.ndarray] | None, cache: GeometryCache,
                  fps: float, layout: Layout = "side",
                  view: tuple[float, float] = (20.0, 15.0)) -> Scene:
    """The comparison laid out: every arm and ghost posed at every frame, placed side by
    side (or overlaid), with its legend, labels, box and view. Arguments as for
    :func:`build_scene`."""
    if not arms:
        raise ArgumentError("no arm to animate; expected at least one Arm")
    if layout not in _LAYOUTS:
        raise ArgumentError(f"layout={layout!r}; expected one of: {', '.join(_LAYOUTS)}")
    checked = [check_trace(model, arm.t, arm.q) for arm in arms]
    ref = None if reference is None else check_trace(model, *reference, name="q_d")
    spans = checked + ([ref] if ref is not None else [])
    frames = frame_times(min(t[0] for t, _ in spans), max(t[-1] for t, _ in spans), fps)
    posed = [_pose(model, visual_model, cache, t, q, frames, False) for t, q in checked]
    ghost = None if ref is None else _pose(model, visual_model, cache, *ref, frames, True)
    boxes = [p.box for p in posed] + ([ghost.box] if ghost is not None else [])
    offsets, row_axis = _offsets(boxes, len(arms), layout)
    colors = [arm.color or DEFAULT_COLORS[i % len(DEFAULT_COLORS)] for i, arm in enumerate(arms)]
    for color in colors:
        _rgb(color)
    bodies, legend, tags = [], [], []
    for i, (arm, p) in enumerate(zip(arms, posed, strict=True)):
        bodies.append(Body(arm.label, colors[i], 1.0, offsets[i], p, i))
        legend.append({"label": arm.label, "color": colors[i], "opacity": 1.0, "arms": [i],
                       "note": arm.note})
        box = p.box + offsets[i]
        if layout == "side" or len(arms) == 1:  # overlaid arms: the legend names them
            top = float(box[1, 2] + 0.03 * (box[1, 2] - box[0, 2]))
            tags.append({"text": arm.label, "color": colors[i], "arm": i,
                         "at": [*((box[0, :2] + box[1, :2]) / 2).tolist(), top]})
    if ghost is not None:
        ghosts, row, tag = _reference_entries(ghost, offsets, layout, len(bodies))
        bodies += ghosts
        legend.append(row)
        tags.append(tag)
    scene_boxes = [b.posed.box + b.offset for b in bodies]
    bbox = np.array([np.min([b[0] for b in scene_boxes], 0),
                     np.max([b[1] for b in scene_boxes], 0)])
    return Scene(frames, posed + ([ghost] if ghost is not None else []), bodies, legend, tags,
                 bbox, np.array(_view(bbox, row_axis, *view)), layout == "overlay")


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
    scene = compose_scene(model, visual_model, arms, reference=reference, cache=cache,
                          fps=fps, layout=layout, view=view)
    keys, materials = _Keys(), _Materials(scene.overlay)
    tracks = {id(p): [keys.add(p.poses[:, k]) if moves else None
                      for k, moves in enumerate(p.moving)] for p in scene.posed}
    specs = [{"label": b.label, "offset": b.offset.tolist(),
              "links": _links(b, tracks[id(b.posed)], materials)} for b in scene.bodies]
    used = {lowered.uuid: lowered.payload for p in scene.posed for _, lowered in p.geoms}
    spec = {"fps": fps, "n_frames": int(scene.frames.size), "geometries": sorted(used),
            "materials": materials.items, "arms": specs, "legend": scene.legend,
            "tags": scene.tags, "keys": keys.b64(),
            "camera": {"bbox": scene.bbox.tolist(), "view": scene.view.tolist(),
                       "fov": CAMERA_FOV, "margin": CAMERA_MARGIN}}
    return spec, used


def empty_scene() -> dict:
    """The spec of a page with nothing in it (Meshcat's grid and background only)."""
    box = [[-0.5, -0.5, 0.0], [0.5, 0.5, 1.0]]
    return {"fps": 30.0, "n_frames": 1, "geometries": [], "materials": [], "arms": [],
            "legend": [], "tags": [], "keys": "",
            "camera": {"bbox": box, "view": _view(np.array(box), 0, 20.0, 15.0),
                       "fov": CAMERA_FOV, "margin": CAMERA_MARGIN}}
