"""Meshcat animations of a manipulator trace, saved as self-contained HTML files.

The HTML is made by Meshcat's own machinery. A :class:`meshcat.Visualizer` connected
to a Meshcat server (:mod:`gtctlc.viz.server`) receives one ``set_object`` per visual
geometry (:mod:`gtctlc.viz.geometry`), a static ``set_transform`` per node and one
``set_animation`` whose keyframes (position + quaternion per moving node, at ``fps``,
resampled from the trace) follow ``pin.forwardKinematics`` +
``pin.updateGeometryPlacements``; then :meth:`meshcat.Visualizer.static_html` returns
one page that inlines the viewer's JavaScript (``main.min.js``) and every scene command
as ``data:`` URLs. The file plays offline, by double-clicking it: it fetches nothing.
The ``set_animation`` command is packed with NumPy (:mod:`gtctlc.viz.encoding`);
``MeshcatExporter(fast_encoder=False)`` uses Meshcat's own path.

Many animations can be exported through one server::

    with MeshcatExporter() as exporter:
        for name, trace in traces.items():
            exporter.export(model, visual_model, trace.t, trace.q, f"out/{name}.html",
                            q_ghost=trace.q_d, title=name)

Cost, measured on the 2-core dev machine for a 10 s trace at 30 fps (301 frames) with
a ghost, warm server: PUMA 560 (3 dof, primitives) ~0.05 s and 1.3 MB per file; UR5
(Collada meshes) ~0.19 s and 18.8 MB with ``mesh_source="file"``, ~0.06 s and 4.3 MB
with ``mesh_source="triangles"``.

Units: times [s], joint positions [rad] (or [m] for prismatic joints), lengths [m].
meshcat, zmq and pinocchio are imported only inside the functions that need them.
"""

from __future__ import annotations

import html
import math
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gtctlc.errors import ArgumentError, RobotError
from gtctlc.viz.encoding import meshcat_animation, pack_set_animation
from gtctlc.viz.geometry import MeshSource, is_bvh_mesh, load_geometry, material, node_names
from gtctlc.viz.server import MeshcatServer
from gtctlc.viz.trajectory import Drawn, Layer, check_trace, keyframes

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pinocchio as pin

__all__ = ["DEFAULT_CAMERA_POSITION", "DEFAULT_CAMERA_TARGET", "DEFAULT_GHOST_COLOR",
           "MeshcatExporter", "empty_scene_html", "export_animation_html"]

DEFAULT_CAMERA_TARGET: tuple[float, float, float] = (0.0, 0.0, 0.4)
"""Point the default camera looks at, in the world frame [m]."""

DEFAULT_CAMERA_POSITION: tuple[float, float, float] = (1.5, 1.2, 1.05)
"""Default camera position in the world frame (z up) [m]: a 3/4 view of a ~1 m arm."""

DEFAULT_GHOST_COLOR: tuple[float, float, float, float] = (1.0, 0.55, 0.1, 0.3)
"""RGBA (each in [0, 1]) of the translucent ghost that shows the desired pose."""

ROBOT_NODE = "robot"
GHOST_NODE = "ghost"



class MeshcatExporter(MeshcatServer):
    """One loopback Meshcat server that exports many animations as offline HTML.

    Use it as a context manager (see :class:`~gtctlc.viz.server.MeshcatServer`: the
    server is always stopped and reaped when the block ends).

    Args:
        mesh_source: How meshes are embedded. ``"file"`` (default): the mesh file
            itself (``.stl``/``.obj``/``.dae``), as Meshcat sends it, parsed by
            three.js in the browser: faithful. ``"triangles"``: the vertices and faces
            coal loaded for Pinocchio, as binary float32/uint16 arrays, flat-shaded:
            ~4x smaller than Collada text, but only as right as coal's import (on
            example-robot-data's UR5, wrist1/wrist2.dae come out with scrambled
            faces). Either way, a geometry that lacks one source uses the other.
        fast_encoder: Pack the ``set_animation`` command with NumPy (a few ms) instead
            of building a :class:`meshcat.animation.Animation` frame by frame with
            ``at_frame(...).set_transform`` and packing it with Meshcat's pure-Python
            msgpack in :meth:`meshcat.Visualizer.set_animation` (~0.35 s for 10 s at
            30 fps and 12 moving links). Same command, same viewer behaviour; key
            values are float32 instead of float64 (well below 1 um on a 1 m arm).
        timeout: How long to wait for the server to start or answer one request [s].

    Attributes:
        last_timings: Wall-clock seconds spent in each phase of the last export
            (``clear``, ``objects``, ``frames``, ``send``, ``static_html``, ``write``,
            ``total``).
    """

    def __init__(self, *, mesh_source: MeshSource = "file", fast_encoder: bool = True,
                 timeout: float = 30.0) -> None:
        if mesh_source not in ("file", "triangles"):
            raise ArgumentError(f"mesh_source={mesh_source!r}; expected one of: file, "
                                "triangles")
        super().__init__(timeout=timeout)
        self.mesh_source: MeshSource = mesh_source
        self.fast_encoder = bool(fast_encoder)
        self.last_timings: dict[str, float] = {}
        self._geometry_cache: dict[tuple[Any, ...], tuple[Any, np.ndarray]] = {}

    # ------------------------------------------------------------------ scenes
    def _clear(self) -> None:
        """Reset the server's whole scene tree (objects, transforms, animation, camera)."""
        from meshcat.commands import Delete
        from meshcat.path import Path as MeshcatPath

        self.send(Delete(MeshcatPath(())))

    def _set_camera(self, target: Sequence[float], position: Sequence[float]) -> None:
        """Aim the default camera at ``target`` from ``position`` (world frame, z up) [m].

        Meshcat 0.3's orbit controls always look at, and orbit around, the viewer's
        origin. So the visible scene (``/meshcat``, the grid and the axes) is shifted by
        ``-target`` and the camera is put at ``position - target``: the picture is the
        requested one, and dragging the mouse orbits ``target``.
        """
        from meshcat.commands import SetProperty, SetTransform
        from meshcat.path import Path as MeshcatPath

        target_arr = np.asarray(target, dtype=float).reshape(3)
        offset = np.asarray(position, dtype=float).reshape(3) - target_arr
        if not np.all(np.isfinite(offset)) or np.linalg.norm(offset) < 1e-6:
            raise ArgumentError(
                f"camera_position={tuple(position)} m must differ from camera_target="
                f"{tuple(target)} m and be finite"
            )
        shift = np.eye(4)
        shift[:3, 3] = -target_arr
        for node in ("meshcat", "Grid", "Axes"):
            self.send(SetTransform(shift, MeshcatPath((node,))))
        # The camera lives in Meshcat's y-up "rotated" frame: world (x, y, z) -> (x, z, -y).
        local = [float(offset[0]), float(offset[2]), float(-offset[1])]
        cam = MeshcatPath(("Cameras", "default", "rotated", "<object>"))
        self.send(SetProperty("position", local, cam))

    def _finish_html(self, title: str | None) -> str:
        page = self.static_html()
        label = "MeshCat" if title is None else title
        page = page.replace("<title>MeshCat</title>", f"<title>{html.escape(label)}</title>", 1)
        if title is not None:
            overlay = (
                '<div id="gtctlc-title" style="position:absolute;top:8px;left:12px;'
                "font:600 15px/1.3 sans-serif;color:#fff;text-shadow:0 1px 3px #000;"
                f'pointer-events:none">{html.escape(title)}</div>'
            )
            head, sep, tail = page.rpartition("</body>")
            page = head + overlay + sep + tail if sep else page + overlay
        return page

    def empty_scene(self, path: str | os.PathLike[str], *, title: str | None = None,
                    camera_target: Sequence[float] = DEFAULT_CAMERA_TARGET,
                    camera_position: Sequence[float] = DEFAULT_CAMERA_POSITION) -> Path:
        """Write an empty Meshcat scene (grid, axes, background) as offline HTML.

        Args:
            path: Output ``.html`` file; parent folders are created.
            title: Page title (and overlay label), or None for none.
            camera_target: Point the camera orbits, world frame [m].
            camera_position: Camera position, world frame [m].

        Returns:
            The written file's path.
        """
        self.require_running()
        self._clear()
        self._set_camera(camera_target, camera_position)
        return _write(path, self._finish_html(title))

    def export(self, model: pin.Model, visual_model: pin.GeometryModel, t: np.ndarray,
               q: np.ndarray, path: str | os.PathLike[str], *,
               q_ghost: np.ndarray | None = None, fps: float = 30.0, title: str | None = None,
               play: bool = True, loop: bool = False,
               ghost_color: Sequence[float] = DEFAULT_GHOST_COLOR,
               camera_target: Sequence[float] = DEFAULT_CAMERA_TARGET,
               camera_position: Sequence[float] = DEFAULT_CAMERA_POSITION) -> Path:
        """Export one joint trajectory as a self-contained, offline Meshcat HTML file.

        The trace is resampled to ``fps`` frames per second (``pin.interpolate`` between
        the two bracketing samples, so any joint type works); frame k shows time
        ``t[0] + k / fps``. The page opens at ``q[0]`` and, with ``play``, plays once
        (``loop``: forever); Meshcat's control panel has play/pause/reset and a scrubber.

        Args:
            model, visual_model: Kinematic model of the arm and its visual geometry.
            t: Sample times, shape (N,), strictly increasing [s].
            q: Joint positions, shape (N, nq) [rad or m].
            path: Output ``.html`` file; parent folders are created.
            q_ghost: Desired joint positions (N, nq) [rad or m], drawn as a translucent
                ghost arm (its links fixed to the world left out); None for no ghost.
            fps: Animation frame rate [frames/s].
            title: Page title and overlay label, or None.
            play, loop: Start playing when the page opens; repeat forever, not once.
            ghost_color: Ghost RGBA, each in [0, 1] (alpha ~0.3 is translucent).
            camera_target, camera_position: Where the camera looks and is, world [m].

        Returns:
            The written file's path.

        Raises:
            ShapeError, ArgumentError: bad shapes; non-finite or unordered times, fps, colour.
            RobotError: the visual model is not the model's, or has nothing drawable.
            VizError: The exporter is not running or the server stopped answering.
        """
        vis = self.require_running()
        timings: dict[str, float] = {}
        t_start = time.perf_counter()
        t_arr, q_arr, qg_arr = check_trace(model, t, q, q_ghost)
        fps, rgba = _check_options(model, visual_model, fps, ghost_color)
        mark = _stopwatch(timings)
        self._clear()
        self._set_camera(camera_target, camera_position)
        mark("clear")
        layers: list[Layer] = [(ROBOT_NODE, q_arr, None)]
        if qg_arr is not None:
            layers.append((GHOST_NODE, qg_arr, rgba))
        drawn = self._objects(vis, model, visual_model, layers)
        mark("objects")
        tracks = keyframes(vis, model, visual_model, t_arr, layers, drawn, fps)
        mark("frames")
        self._animate(vis, tracks, fps, play, loop)
        mark("send")
        page = self._finish_html(title)
        mark("static_html")
        out = _write(path, page)
        mark("write")
        timings["total"] = time.perf_counter() - t_start
        self.last_timings = timings
        return out

    def _objects(self, vis: Any, model: pin.Model, visual_model: pin.GeometryModel,
                 layers: list[Layer]) -> list[Drawn]:
        """One Meshcat node per visual geometry, for the arm and (optionally) the ghost."""
        drawn: list[Drawn] = []
        names = node_names(visual_model)
        for gid, geom in enumerate(visual_model.geometryObjects):
            loaded = self._geometry(geom)
            if loaded is None:
                continue
            geometry, scale = loaded
            for layer, _, color in layers:
                if layer == GHOST_NODE and geom.parentJoint == 0:
                    continue  # fixed to the world: the ghost's copy would sit on the arm's
                drawn.append((gid, layer, names[gid], scale))
                vis[layer][names[gid]].set_object(
                    geometry, material(geom, color, flat=is_bvh_mesh(geometry)))
        if not drawn:
            raise RobotError(
                f"none of the {visual_model.ngeoms} visual geometries of model "
                f"{model.name!r} can be drawn by Meshcat"
            )
        return drawn

    def _animate(self, vis: Any, tracks: list[tuple[Any, np.ndarray]], fps: float,
                 play: bool, loop: bool) -> None:
        """Send the ``set_animation`` command of the tracks (none: a still scene)."""
        if not tracks:
            return
        repetitions = math.inf if loop else 1  # msgpack carries inf as JS Infinity
        if self.fast_encoder:
            self.send_raw("set_animation", pack_set_animation(tracks, fps, play, repetitions))
        else:
            vis.set_animation(meshcat_animation(tracks, fps), play=play, repetitions=repetitions)

    def _geometry(self, geom: Any) -> tuple[Any, np.ndarray] | None:
        """Meshcat geometry of one pin.GeometryObject and the scale to apply [-].

        Meshes read from a file are cached by file, scale and shape type, so a suite
        that exports the same arm many times reads each mesh once; primitives are cheap
        and built anew.
        """
        mesh_path = str(geom.meshPath or "")
        if not os.path.isfile(mesh_path):
            return load_geometry(geom, self.mesh_source)
        key = (mesh_path, os.path.getmtime(mesh_path), tuple(np.asarray(geom.meshScale, float)),
               type(geom.geometry).__name__, self.mesh_source)
        if key not in self._geometry_cache:
            loaded = load_geometry(geom, self.mesh_source)
            if loaded is None:
                return None
            self._geometry_cache[key] = loaded
        return self._geometry_cache[key]


def _stopwatch(timings: dict[str, float]) -> Any:
    """A ``mark(name)`` that records the seconds since the previous mark [s]."""
    last = [time.perf_counter()]

    def mark(name: str) -> None:
        now = time.perf_counter()
        timings[name] = now - last[0]
        last[0] = now

    return mark


def _write(path: str | os.PathLike[str], page: str) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page, encoding="utf-8")
    return out


def _check_options(model: pin.Model, visual_model: pin.GeometryModel, fps: float,
                   ghost_color: Sequence[float]) -> tuple[float, tuple[float, ...]]:
    """(fps, ghost RGBA) checked, and the visual model checked against the model."""
    fps = float(fps)
    if not (math.isfinite(fps) and fps > 0):
        raise ArgumentError(f"fps={fps!r} frames/s; expected a finite number > 0")
    rgba = np.asarray(ghost_color, dtype=float)
    if rgba.shape != (4,) or not np.all((rgba >= 0) & (rgba <= 1)):
        raise ArgumentError(f"ghost_color={tuple(ghost_color)}; expected RGBA, each in [0, 1]")
    for geom in visual_model.geometryObjects:
        if geom.parentJoint >= model.njoints:
            raise RobotError(
                f"visual geometry {geom.name!r} hangs on joint {geom.parentJoint}, but "
                f"model {model.name!r} has only {model.njoints} joints"
            )
    return fps, tuple(float(c) for c in rgba)


def export_animation_html(
    model: pin.Model,
    visual_model: pin.GeometryModel,
    t: np.ndarray,
    q: np.ndarray,
    path: str | os.PathLike[str],
    *,
    q_ghost: np.ndarray | None = None,
    fps: float = 30.0,
    title: str | None = None,
    **kwargs: Any,
) -> Path:
    """Export one trajectory as offline Meshcat HTML (starts and stops its own server).

    For many files, use one :class:`MeshcatExporter` instead: the server start
    (~0.5 s) is paid once. Arguments are those of :meth:`MeshcatExporter.export`
    (``play``, ``loop``, ``ghost_color``, ``camera_target``, ``camera_position`` may
    be passed as keywords; ``mesh_source`` goes to the exporter).

    Args:
        model: Kinematic model of the arm.
        visual_model: Its visual geometry.
        t: Sample times, shape (N,) [s].
        q: Joint positions, shape (N, nq) [rad or m].
        path: Output ``.html`` file.
        q_ghost: Desired joint positions (N, nq) [rad or m] shown as a translucent ghost.
        fps: Animation frame rate [frames/s].
        title: Page title and overlay label.
        **kwargs: Further keywords of :meth:`MeshcatExporter.export`, and ``mesh_source``.

    Returns:
        The written file's path.
    """
    mesh_source = kwargs.pop("mesh_source", "file")
    with MeshcatExporter(mesh_source=mesh_source) as exporter:
        return exporter.export(model, visual_model, t, q, path, q_ghost=q_ghost, fps=fps,
                               title=title, **kwargs)


def empty_scene_html(path: str | os.PathLike[str], *, title: str | None = None) -> Path:
    """Write an empty Meshcat scene as offline HTML, made exactly like the animations.

    Args:
        path: Output ``.html`` file; parent folders are created.
        title: Page title and overlay label, or None.

    Returns:
        The written file's path.
    """
    with MeshcatExporter() as exporter:
        return exporter.empty_scene(path, title=title)
