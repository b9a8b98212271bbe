"""Meshcat animations of a manipulator trace, saved as self-contained HTML files.

The HTML is made by Meshcat's own machinery. A :class:`meshcat.Visualizer` connected
to a Meshcat server receives one ``set_object`` per visual geometry (the mesh file's
content, or a primitive), a static ``set_transform`` per node and one
``set_animation`` whose keyframes (position + quaternion per moving node, at ``fps``,
resampled from the trace) follow ``pin.forwardKinematics`` +
``pin.updateGeometryPlacements``; then :meth:`meshcat.Visualizer.static_html` returns
one page that inlines the viewer's JavaScript (``main.min.js``) and every scene command
as ``data:`` URLs. The file plays offline, by double-clicking it: it fetches nothing.
The ``set_animation`` command is the one :class:`meshcat.animation.Animation` and
``Visualizer.set_animation`` make, packed with NumPy because Meshcat's pure-Python
msgpack costs ~0.1 s per 10 s animation (``MeshcatExporter(fast_encoder=False)`` uses
Meshcat's own path; a test checks both send the same command).

The server is started once per :class:`MeshcatExporter` (~0.3-0.5 s), bound to the
loopback interface only (127.0.0.1, both its ZeroMQ and its HTTP port), and always
shut down when the exporter's ``with`` block ends, also on an exception or a
``KeyboardInterrupt``. Many animations can be exported through one server::

    with MeshcatExporter() as exporter:
        for name, trace in traces.items():
            exporter.export(model, visual_model, trace.t, trace.q, f"out/{name}.html",
                            q_ghost=trace.q_ref, title=name)

Cost, measured on the 2-core dev machine for a 10 s trace at 30 fps (301 frames) with
a ghost, warm server: PUMA 560 (3 dof, primitives) ~0.05 s and 1.3 MB per file; UR5
(Collada meshes) ~0.19 s and 18.8 MB with ``mesh_source="file"``, ~0.06 s and 4.3 MB
with ``mesh_source="triangles"``.

Units: times [s], joint positions [rad] (or [m] for prismatic joints), lengths [m].
meshcat, zmq and pinocchio are imported only inside the functions that need them.
"""

from __future__ import annotations

import atexit
import html
import math
import os
import signal
import subprocess
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from gtctlc.errors import ArgumentError, RobotError, ShapeError, VizError

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pinocchio as pin
    from IPython.display import HTML

__all__ = [
    "DEFAULT_CAMERA_POSITION",
    "DEFAULT_CAMERA_TARGET",
    "DEFAULT_GHOST_COLOR",
    "MeshcatExporter",
    "empty_scene_html",
    "export_animation_html",
    "html_iframe",
]

MeshSource = Literal["file", "triangles"]

DEFAULT_CAMERA_TARGET: tuple[float, float, float] = (0.0, 0.0, 0.4)
"""Point the default camera looks at, in the world frame [m]."""

DEFAULT_CAMERA_POSITION: tuple[float, float, float] = (1.5, 1.2, 1.05)
"""Default camera position in the world frame (z up) [m]: a 3/4 view of a ~1 m arm."""

DEFAULT_GHOST_COLOR: tuple[float, float, float, float] = (1.0, 0.55, 0.1, 0.3)
"""RGBA (each in [0, 1]) of the translucent ghost that shows the desired pose."""

ROBOT_NODE = "robot"
GHOST_NODE = "ghost"

_MESH_EXTENSIONS = (".stl", ".obj", ".dae")

# Run as the server subprocess. Meshcat's ZMQWebSocketBridge binds its ZMQ REP socket
# to tcp://127.0.0.1 (first free port from 6000), but its tornado file server calls
# Application.listen(port) with no address, i.e. on every interface: pin that one to
# 127.0.0.1 too (first free port from 7000). Nothing else is changed.
_SERVER_CODE = """
import sys
import tornado.web
_listen = tornado.web.Application.listen
def _loopback_listen(self, port, address=None, **kwargs):
    return _listen(self, port, address="127.0.0.1", **kwargs)
tornado.web.Application.listen = _loopback_listen
from meshcat.servers import zmqserver
sys.argv = ["meshcat-server"]
zmqserver.main()
"""


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    """Ask Linux to SIGTERM the server if the Python process that started it dies."""
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def _is_loopback(url: str) -> bool:
    """Whether a ``tcp://host:port`` or ``http://host:port/...`` URL is on 127.0.0.1."""
    from urllib.parse import urlsplit

    return urlsplit(url).hostname == "127.0.0.1"


def _stop_process(proc: subprocess.Popen[bytes], timeout: float = 5.0) -> None:
    """Terminate a server process and reap it (SIGKILL if SIGTERM is ignored)."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=timeout)
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()


class MeshcatExporter:
    """One loopback Meshcat server that exports many animations as offline HTML.

    Use it as a context manager; the server starts on ``__enter__`` and is always
    stopped (SIGTERM, then SIGKILL) and reaped on ``__exit__``, whatever ended the
    block (``start()``/``close()`` do the same by hand, and an ``atexit`` hook
    catches a forgotten ``close()``). On Linux the server also gets SIGTERM when the
    thread that started it ends, so a SIGKILLed Python leaves no orphan: start and use
    an exporter in one thread.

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
            raise ArgumentError(f"mesh_source={mesh_source!r}; expected one of: file, triangles")
        if not (timeout > 0 and math.isfinite(timeout)):
            raise ArgumentError(f"timeout={timeout!r} s; expected a finite number > 0")
        self.mesh_source: MeshSource = mesh_source
        self.fast_encoder = bool(fast_encoder)
        self.timeout = float(timeout)
        self.last_timings: dict[str, float] = {}
        self._proc: subprocess.Popen[bytes] | None = None
        self._atexit: Any = None
        self._vis: Any = None
        self._socket: Any = None
        self._geometry_cache: dict[tuple[Any, ...], tuple[Any, np.ndarray]] = {}
        self.zmq_url: str | None = None
        self.web_url: str | None = None

    # ------------------------------------------------------------------ lifecycle
    def __enter__(self) -> MeshcatExporter:
        self.start()
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def server_process(self) -> subprocess.Popen[bytes] | None:
        """The running server's process handle, or None before start / after close."""
        return self._proc

    @property
    def running(self) -> bool:
        """Whether the server process is alive and connected."""
        return self._proc is not None and self._proc.poll() is None and self._vis is not None

    def start(self) -> MeshcatExporter:
        """Start the loopback Meshcat server and connect to it (no-op if running).

        Returns:
            self.

        Raises:
            VizError: The server did not come up within ``timeout``.
        """
        if self.running:
            return self
        self.close()
        import meshcat
        import zmq
        from meshcat.visualizer import ViewerWindow

        env = dict(os.environ, PYTHONUNBUFFERED="1")
        proc = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_CODE],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
            start_new_session=True,  # a Ctrl-C in a notebook/terminal is ours to handle
            preexec_fn=_die_with_parent,
        )
        self._proc = proc
        self._atexit = lambda: _stop_process(proc)  # in case close() is never reached
        atexit.register(self._atexit)
        try:
            lines = self._read_server_urls(proc)
            self.zmq_url = lines["zmq_url"]
            self.web_url = lines["web_url"]
            if not all(_is_loopback(url) for url in (self.zmq_url, self.web_url)):
                raise VizError(
                    f"the Meshcat server is not on loopback: {self.zmq_url}, {self.web_url}"
                )
            socket: Any = zmq.Context.instance().socket(zmq.REQ)
            socket.setsockopt(zmq.LINGER, 0)
            socket.setsockopt(zmq.RCVTIMEO, int(self.timeout * 1000))
            socket.setsockopt(zmq.SNDTIMEO, int(self.timeout * 1000))
            socket.connect(self.zmq_url)
            self._socket = socket
            # Bypass ViewerWindow.__init__ (it prints and reconnects); send() only needs
            # the socket.
            window = ViewerWindow.__new__(ViewerWindow)
            window.server_proc = proc
            window.zmq_url = self.zmq_url
            window.web_url = self.web_url
            window.zmq_socket = socket
            self._vis = meshcat.Visualizer(window=window)
        except BaseException:
            self.close()
            raise
        return self

    def _read_server_urls(self, proc: subprocess.Popen[bytes]) -> dict[str, str]:
        """Read the ``zmq_url=`` and ``web_url=`` lines the server prints on start."""
        import selectors

        found: dict[str, str] = {}
        deadline = time.monotonic() + self.timeout
        assert proc.stdout is not None
        with selectors.DefaultSelector() as sel:
            sel.register(proc.stdout, selectors.EVENT_READ)
            buf = b""
            while len(found) < 2:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise VizError(f"the Meshcat server did not start within {self.timeout} s")
                if not sel.select(timeout=min(remaining, 0.5)):
                    if proc.poll() is not None:
                        break
                    continue
                chunk = os.read(proc.stdout.fileno(), 4096)
                if not chunk:
                    break
                buf += chunk
                *complete, buf = buf.split(b"\n")
                for line in complete:
                    key, sep, value = line.decode("utf-8", "replace").strip().partition("=")
                    if sep and key in ("zmq_url", "web_url"):
                        found[key] = value
        if len(found) < 2:
            raise VizError(
                f"the Meshcat server exited before it was ready (exit code {proc.poll()})"
            )
        return found

    def close(self) -> None:
        """Disconnect and stop the server; safe to call twice."""
        socket, self._socket, self._vis = self._socket, None, None
        if socket is not None:
            socket.close(linger=0)
        proc, self._proc = self._proc, None
        if proc is not None:
            _stop_process(proc)
        hook, self._atexit = self._atexit, None
        if hook is not None:
            atexit.unregister(hook)

    def _require_vis(self) -> Any:
        if not self.running:
            raise VizError(
                "the Meshcat exporter is not running; use `with MeshcatExporter() as ex:`"
            )
        return self._vis

    # ------------------------------------------------------------------ scenes
    def _clear(self) -> None:
        """Reset the server's whole scene tree (objects, transforms, animation, camera)."""
        from meshcat.commands import Delete
        from meshcat.path import Path as MeshcatPath

        self._send(Delete(MeshcatPath(())))

    def _send(self, command: Any) -> None:
        import zmq

        vis = self._require_vis()
        try:
            vis.window.send(command)
        except zmq.ZMQError as exc:
            self.close()
            raise VizError(f"the Meshcat server did not answer: {exc}") from exc

    def _send_raw(self, command: str, payload: bytes) -> None:
        """Send one pre-packed Meshcat command, exactly as ``ViewerWindow.send`` does."""
        import zmq

        vis = self._require_vis()
        socket = vis.window.zmq_socket
        try:
            socket.send_multipart([command.encode("utf-8"), b"", payload])
            reply = socket.recv()
        except zmq.ZMQError as exc:
            self.close()
            raise VizError(f"the Meshcat server did not answer: {exc}") from exc
        if reply != b"ok":
            raise VizError(f"the Meshcat server refused {command}: {reply!r}")

    def _static_html(self) -> str:
        import zmq

        vis = self._require_vis()
        try:
            return str(vis.static_html())
        except zmq.ZMQError as exc:
            self.close()
            raise VizError(f"the Meshcat server did not answer: {exc}") from exc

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
            self._send(SetTransform(shift, MeshcatPath((node,))))
        # The camera lives in Meshcat's y-up "rotated" frame: world (x, y, z) -> (x, z, -y).
        local = [float(offset[0]), float(offset[2]), float(-offset[1])]
        cam = MeshcatPath(("Cameras", "default", "rotated", "<object>"))
        self._send(SetProperty("position", local, cam))

    def _finish_html(self, title: str | None) -> str:
        page = self._static_html()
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
        self._require_vis()
        self._clear()
        self._set_camera(camera_target, camera_position)
        return _write(path, self._finish_html(title))

    def export(
        self,
        model: pin.Model,
        visual_model: pin.GeometryModel,
        t: np.ndarray,
        q: np.ndarray,
        path: str | os.PathLike[str],
        *,
        q_ghost: np.ndarray | None = None,
        fps: float = 30.0,
        title: str | None = None,
        play: bool = True,
        loop: bool = False,
        ghost_color: Sequence[float] = DEFAULT_GHOST_COLOR,
        camera_target: Sequence[float] = DEFAULT_CAMERA_TARGET,
        camera_position: Sequence[float] = DEFAULT_CAMERA_POSITION,
    ) -> Path:
        """Export one joint trajectory as a self-contained, offline Meshcat HTML file.

        The trace is resampled to ``fps`` frames per second (Pinocchio's
        ``interpolate`` between the two bracketing samples, so any joint type works);
        frame k shows time ``t[0] + k / fps``. The page opens at ``q[0]`` and, with
        ``play``, plays the animation once (``loop``: forever); Meshcat's control panel
        (top right) has play/pause/reset and a time scrubber.

        Args:
            model: Kinematic model of the arm.
            visual_model: Its visual geometry (meshes or primitives) from the URDF.
            t: Sample times, shape (N,), strictly increasing [s].
            q: Joint positions, shape (N, nq) [rad or m].
            path: Output ``.html`` file; parent folders are created.
            q_ghost: Desired joint positions, shape (N, nq) [rad or m], drawn as a
                translucent ghost arm (its links fixed to the world are left out: they
                would sit exactly on the arm's); None for no ghost.
            fps: Animation frame rate [frames/s].
            title: Page title and overlay label, or None.
            play: Start playing when the page opens.
            loop: Repeat forever instead of once.
            ghost_color: Ghost RGBA, each in [0, 1] (alpha ~0.3 is translucent).
            camera_target: Point the camera orbits, world frame [m].
            camera_position: Camera position, world frame [m].

        Returns:
            The written file's path.

        Raises:
            ShapeError: t, q or q_ghost of the wrong shape.
            ArgumentError: Non-finite or non-increasing times, bad fps/colour.
            RobotError: ``visual_model`` does not belong to ``model`` or has nothing
                that Meshcat can draw.
            VizError: The exporter is not running or the server stopped answering.
        """
        import pinocchio as pin

        vis = self._require_vis()
        timings: dict[str, float] = {}
        t_start = time.perf_counter()
        t_arr, q_arr, qg_arr = _check_trace(model, t, q, q_ghost)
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

        mark = _stopwatch(timings)
        self._clear()
        self._set_camera(camera_target, camera_position)
        mark("clear")

        # Objects: one node per geometry, for the arm and (optionally) the ghost.
        layers: list[tuple[str, np.ndarray, tuple[float, ...] | None]] = [
            (ROBOT_NODE, q_arr, None)
        ]
        if qg_arr is not None:
            layers.append((GHOST_NODE, qg_arr, tuple(float(c) for c in rgba)))
        drawn: list[tuple[int, str, str, np.ndarray]] = []  # (geom id, layer, node, scale)
        names = _node_names(visual_model)
        for gid, geom in enumerate(visual_model.geometryObjects):
            loaded = self._geometry(geom)
            if loaded is None:
                continue
            geometry, scale = loaded
            for layer, _, color in layers:
                if layer == GHOST_NODE and geom.parentJoint == 0:
                    continue  # fixed to the world: the ghost's copy would sit on the arm's
                drawn.append((gid, layer, names[gid], scale))
                material = _material(geom, color, flat=_is_bvh_mesh(geometry))
                vis[layer][names[gid]].set_object(geometry, material)
        if not drawn:
            raise RobotError(
                f"none of the {visual_model.ngeoms} visual geometries of model "
                f"{model.name!r} can be drawn by Meshcat"
            )
        mark("objects")

        # Frames: keyframes at fps, resampled from the trace. The static transform
        # (with the mesh scale) shows q[0]; the animation moves position + quaternion.
        n_frames = int(math.floor((t_arr[-1] - t_arr[0]) * fps + 1e-9)) + 1
        frame_times = t_arr[0] + np.arange(n_frames) / fps
        data = model.createData()
        gdata = pin.GeometryData(visual_model)
        tracks: list[tuple[Any, np.ndarray]] = []  # (meshcat node, xyz+quat (F, 7))
        for layer, traj, _ in layers:
            mine = [d for d in drawn if d[1] == layer]
            poses = _placements(model, data, visual_model, gdata, t_arr, traj, frame_times,
                                [gid for gid, _, _, _ in mine])
            for k_geom, (_, _, name, scale) in enumerate(mine):
                node = vis[layer][name]
                static = pin.XYZQUATToSE3(poses[0, k_geom]).homogeneous
                static[:3, :3] = static[:3, :3] @ np.diag(scale)
                node.set_transform(static)
                if n_frames > 1 and np.ptp(poses[:, k_geom], axis=0).max() > 1e-9:
                    tracks.append((node, poses[:, k_geom]))
        mark("frames")
        if tracks:
            repetitions = math.inf if loop else 1  # msgpack carries inf as JS Infinity
            if self.fast_encoder:
                self._send_raw(
                    "set_animation", _pack_set_animation(tracks, fps, play, repetitions)
                )
            else:
                anim = _meshcat_animation(tracks, fps)
                vis.set_animation(anim, play=play, repetitions=repetitions)
        mark("send")
        page = self._finish_html(title)
        mark("static_html")
        out = _write(path, page)
        mark("write")
        timings["total"] = time.perf_counter() - t_start
        self.last_timings = timings
        return out

    def _geometry(self, geom: Any) -> tuple[Any, np.ndarray] | None:
        """Meshcat geometry of one pin.GeometryObject and the scale to apply [-].

        Meshes read from a file are cached by file, scale and shape type, so a suite
        that exports the same arm many times reads each mesh once; primitives are cheap
        and built anew.
        """
        mesh_path = str(geom.meshPath or "")
        if not os.path.isfile(mesh_path):
            return _load_geometry(geom, self.mesh_source)
        key = (mesh_path, os.path.getmtime(mesh_path), tuple(np.asarray(geom.meshScale, float)),
               type(geom.geometry).__name__, self.mesh_source)
        if key not in self._geometry_cache:
            loaded = _load_geometry(geom, self.mesh_source)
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


def _check_trace(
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


def _node_names(visual_model: pin.GeometryModel) -> list[str]:
    """Unique Meshcat node names (no '/') for the visual geometries."""
    names: list[str] = []
    seen: set[str] = set()
    for gid, geom in enumerate(visual_model.geometryObjects):
        base = (geom.name or f"geom{gid}").replace("/", "_").replace("<", "_").replace(">", "_")
        name = base if base not in seen else f"{base}_{gid}"
        seen.add(name)
        names.append(name)
    return names


def _placements(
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


def _meshcat_animation(tracks: list[tuple[Any, np.ndarray]], fps: float) -> Any:
    """The reference path: a meshcat Animation filled with ``at_frame(...).set_transform``.

    Args:
        tracks: (meshcat node, poses (F, 7) as in :func:`_placements`) per moving node.
        fps: Frame rate [frames/s].
    """
    import pinocchio as pin
    from meshcat.animation import Animation

    anim = Animation(default_framerate=fps)
    for node, poses in tracks:
        for k, pose in enumerate(poses):
            with anim.at_frame(node, k) as frame:
                frame.set_transform(pin.XYZQUATToSE3(pose).homogeneous)
    return anim


def _msgpack(obj: Any, out: list[bytes]) -> None:
    """Append the msgpack encoding of a small JSON-like value (and key arrays) to out."""
    import struct

    if isinstance(obj, _Keys):
        out.append(obj.encode())
    elif obj is None:
        out.append(b"\xc0")
    elif obj is True or obj is False:
        out.append(b"\xc3" if obj else b"\xc2")
    elif isinstance(obj, int):
        if 0 <= obj < 128:
            out.append(struct.pack(">B", obj))
        elif 0 <= obj < 1 << 32:
            out.append(struct.pack(">BI", 0xCE, obj))
        else:
            out.append(struct.pack(">Bq", 0xD3, obj))
    elif isinstance(obj, float):
        out.append(struct.pack(">Bd", 0xCB, obj))
    elif isinstance(obj, str):
        raw = obj.encode("utf-8")
        n = len(raw)
        out.append(struct.pack(">B", 0xA0 | n) if n < 32 else struct.pack(">BI", 0xDB, n))
        out.append(raw)
    elif isinstance(obj, list | tuple):
        n = len(obj)
        out.append(struct.pack(">B", 0x90 | n) if n < 16 else struct.pack(">BI", 0xDD, n))
        for item in obj:
            _msgpack(item, out)
    elif isinstance(obj, dict):
        n = len(obj)
        out.append(struct.pack(">B", 0x80 | n) if n < 16 else struct.pack(">BI", 0xDF, n))
        for key, value in obj.items():
            _msgpack(key, out)
            _msgpack(value, out)
    else:
        raise TypeError(f"cannot pack {type(obj).__name__}")


class _Keys:
    """Keyframes ``[{"time": k, "value": values[k]}, ...]`` packed at NumPy speed."""

    __slots__ = ("values",)

    def __init__(self, values: np.ndarray) -> None:
        self.values = np.asarray(values, dtype=np.float64)

    def encode(self) -> bytes:
        """msgpack bytes: array of maps with uint32 ``time`` (frame) and float32 values."""
        import struct

        n, d = self.values.shape
        fields: list[tuple[str, str]] = [
            ("map", "u1"), ("tkey", "S5"), ("tcode", "u1"), ("time", ">u4"),
            ("vkey", "S6"), ("vhdr", "u1"),
        ]
        for i in range(d):
            fields += [(f"c{i}", "u1"), (f"v{i}", ">f4")]
        rec = np.empty(n, dtype=np.dtype(fields))
        rec["map"] = 0x82
        rec["tkey"] = b"\xa4time"
        rec["tcode"] = 0xCE
        rec["time"] = np.arange(n, dtype=np.uint32)
        rec["vkey"] = b"\xa5value"
        rec["vhdr"] = 0x90 | d
        for i in range(d):
            rec[f"c{i}"] = 0xCA
            rec[f"v{i}"] = self.values[:, i]
        header = struct.pack(">B", 0x90 | n) if n < 16 else struct.pack(">BI", 0xDD, n)
        return header + rec.tobytes()


def _pack_set_animation(tracks: list[tuple[Any, np.ndarray]], fps: float, play: bool,
                        repetitions: float) -> bytes:
    """msgpack of the ``SetAnimation(Animation(...)).lower()`` dict Meshcat would send.

    Args:
        tracks: (meshcat node, poses (F, 7)) per moving node, as in :func:`_placements`.
        fps: Frame rate [frames/s].
        play: Start playing on load.
        repetitions: Number of plays (``math.inf``: forever).
    """
    animations = [
        {
            "path": node.path.lower(),
            "clip": {
                "fps": fps,
                "name": "default",
                "tracks": [
                    {"name": ".position", "type": "vector3", "keys": _Keys(poses[:, :3])},
                    {"name": ".quaternion", "type": "quaternion", "keys": _Keys(poses[:, 3:])},
                ],
            },
        }
        for node, poses in tracks
    ]
    command = {
        "type": "set_animation",
        "animations": animations,
        "options": {"play": bool(play), "repetitions": repetitions},
        "path": "",
    }
    out: list[bytes] = []
    _msgpack(command, out)
    return b"".join(out)


def _material(geom: Any, color: tuple[float, ...] | None, flat: bool = False) -> Any:
    """A Phong material in the URDF colour, or in ``color`` (RGBA) for the ghost.

    Args:
        geom: The pin.GeometryObject (for its URDF colour).
        color: RGBA override, each in [0, 1], or None.
        flat: Shade each face with its own normal (for meshes sent without normals).
    """
    import meshcat.geometry as mg

    rgba = np.asarray(geom.meshColor if color is None else color, dtype=float)
    r, g, b = (int(round(255 * float(np.clip(c, 0, 1)))) for c in rgba[:3])
    alpha = float(rgba[3]) if rgba.size > 3 else 1.0
    extra: dict[str, Any] = {"flatShading": True} if flat else {}
    if alpha < 1.0:  # translucent: no depth writes, so the arm shows through the ghost
        extra.update(transparent=True, opacity=alpha, depthWrite=False)
    return mg.MeshPhongMaterial(color=(r << 16) | (g << 8) | b, **extra)


def _load_geometry(geom: Any, mesh_source: MeshSource) -> tuple[Any, np.ndarray] | None:
    """Meshcat geometry for one pin.GeometryObject, with the scale left to apply.

    Returns:
        (geometry, scale) where ``scale`` (3,) [-] multiplies the placement; or None
        (with a warning) when Meshcat cannot draw it.
    """

    scale = np.asarray(geom.meshScale, dtype=float).reshape(3)
    mesh_path = str(geom.meshPath or "")
    ext = Path(mesh_path).suffix.lower()
    shape = geom.geometry
    try:
        import coal
    except ImportError:  # pinocchio built without coal: only mesh files
        coal = None

    if coal is not None and isinstance(shape, coal.ShapeBase):
        obj = _primitive(shape, coal)
        if obj is None:
            warnings.warn(
                f"gtctlc.viz: skipping visual geometry {geom.name!r}: Meshcat cannot draw "
                f"a {type(shape).__name__}",
                stacklevel=3,
            )
            return None
        return obj, scale

    has_file = ext in _MESH_EXTENSIONS and os.path.isfile(mesh_path)
    is_bvh = coal is not None and isinstance(shape, coal.BVHModelBase) and shape.num_tris > 0
    if is_bvh and (mesh_source == "triangles" or not has_file):
        # coal has already applied meshScale to these vertices: no scale left to apply.
        mesh = _compact_mesh(*_bvh_arrays(shape, mesh_path, scale))
        mesh.from_bvh = True  # assimp merged its vertices across edges: shade flat
        return mesh, np.ones(3)
    if has_file:
        return _mesh_file(mesh_path, ext), scale
    warnings.warn(
        f"gtctlc.viz: skipping visual geometry {geom.name!r}: no drawable shape "
        f"(mesh file {mesh_path!r} missing or not .stl/.obj/.dae)",
        stacklevel=3,
    )
    return None


def _mesh_file(mesh_path: str, ext: str) -> Any:
    """A meshcat MeshGeometry holding a mesh file's content, typed ``_meshfile_geometry``.

    Meshcat 0.3.2's Python side still sends the deprecated type ``_meshfile`` (the
    viewer then logs a deprecation warning per mesh); the content is the same.
    """
    import meshcat.geometry as mg

    class MeshFileGeometry(mg.MeshGeometry):
        def lower(self, object_data: Any) -> dict[str, Any]:
            data: dict[str, Any] = super().lower(object_data)
            data["type"] = "_meshfile_geometry"
            return data

    if ext == ".stl":  # binary or ASCII: sent as bytes, as StlMeshGeometry.from_file does
        loaded = mg.StlMeshGeometry.from_file(mesh_path)
    elif ext == ".obj":
        loaded = mg.ObjMeshGeometry.from_file(mesh_path)
    else:
        loaded = mg.DaeMeshGeometry.from_file(mesh_path)
    return MeshFileGeometry(loaded.contents, loaded.mesh_format)


def _primitive(shape: Any, coal: Any) -> Any:
    """Meshcat geometry of a coal primitive (coal's z axis is the axis of revolution)."""
    import meshcat.geometry as mg

    if isinstance(shape, coal.Box):
        return mg.Box([float(x) for x in 2.0 * np.asarray(shape.halfSide)])
    if isinstance(shape, coal.Sphere):
        return mg.Sphere(float(shape.radius))
    if isinstance(shape, coal.Ellipsoid):
        return mg.Ellipsoid([float(x) for x in np.asarray(shape.radii)])
    if isinstance(shape, coal.Cylinder | coal.Cone):
        height = 2.0 * float(shape.halfLength)
        radius = float(shape.radius)
        top = radius if isinstance(shape, coal.Cylinder) else 0.0  # cone: apex at +z
        return _z_cylinder(height, radius, top)
    if isinstance(shape, coal.Capsule):
        return _compact_mesh(*_capsule_mesh(float(shape.radius), float(shape.halfLength)))
    return None


def _z_cylinder(height: float, radius_bottom: float, radius_top: float) -> Any:
    """A meshcat Cylinder (three.js: along y) turned to lie along z, as coal's are."""
    import meshcat.geometry as mg

    class ZCylinder(mg.Cylinder):
        def intrinsic_transform(self) -> np.ndarray:
            return np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])

    return ZCylinder(height, radius_bottom, radiusTop=radius_top, radiusBottom=radius_bottom)


def _capsule_mesh(radius: float, half_length: float, n_around: int = 24,
                  n_cap: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) [m] and faces (M, 3) of a capsule along z (lat-long rings)."""
    phis = np.linspace(0.0, 0.5 * np.pi, n_cap + 1)
    rings = [(radius * np.cos(p), half_length + radius * np.sin(p)) for p in phis[::-1]]
    rings += [(radius * np.cos(p), -half_length - radius * np.sin(p)) for p in phis]
    angles = np.linspace(0.0, 2.0 * np.pi, n_around, endpoint=False)
    vertices = np.array([(r * np.cos(a), r * np.sin(a), z) for r, z in rings for a in angles])
    faces = []
    for i in range(len(rings) - 1):
        for j in range(n_around):
            a, b = i * n_around + j, i * n_around + (j + 1) % n_around
            c, d = a + n_around, b + n_around
            faces += [(a, c, b), (b, c, d)]
    return vertices.astype(np.float32), np.array(faces, dtype=np.uint32)


_BVH_CACHE: dict[tuple[Any, ...], tuple[np.ndarray, np.ndarray]] = {}


def _bvh_arrays(shape: Any, mesh_path: str, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) float32 [m] and faces (M, 3) uint32 of a coal BVH, cached.

    coal exposes faces one by one (~5 us each, ~0.5 s for the 96k faces of the UR5
    visual meshes), hence the process-wide cache keyed by mesh file, scale and size.
    """
    key = (mesh_path, tuple(scale), int(shape.num_vertices), int(shape.num_tris))
    if not mesh_path or key not in _BVH_CACHE:
        vertices = np.asarray(shape.vertices(), dtype=np.float32)
        faces = np.empty((shape.num_tris, 3), dtype=np.uint32)
        for k in range(shape.num_tris):
            tri = shape.tri_indices(k)
            faces[k] = (tri[0], tri[1], tri[2])
        if not mesh_path:
            return vertices, faces
        _BVH_CACHE[key] = (vertices, faces)
    return _BVH_CACHE[key]


def _is_bvh_mesh(geometry: Any) -> bool:
    """Whether a geometry is a triangle mesh taken from a coal BVH (no normals)."""
    return bool(getattr(geometry, "from_bvh", False))


def _compact_mesh(vertices: np.ndarray, faces: np.ndarray) -> Any:
    """A meshcat TriangularMeshGeometry whose face indices are sent as Uint16 if they fit.

    Meshcat always sends faces as Uint32Array; three.js and Meshcat's msgpack codec
    (ext type 0x14) take Uint16Array as well, which saves a third of a mesh's bytes.
    """
    import meshcat.geometry as mg
    import umsgpack

    class CompactTriangularMeshGeometry(mg.TriangularMeshGeometry):
        def lower(self, object_data: Any) -> dict[str, Any]:
            data: dict[str, Any] = super().lower(object_data)
            if self.faces.size and int(self.faces.max()) < 1 << 16:
                index = np.ascontiguousarray(self.faces, dtype=np.uint16)
                data["data"]["index"] = {
                    "itemSize": 3,
                    "type": "Uint16Array",
                    "array": umsgpack.Ext(0x14, index.tobytes()),
                    "normalized": False,
                }
            return data

    return CompactTriangularMeshGeometry(vertices, faces)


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


def html_iframe(path: str | os.PathLike[str], *, height: int = 480) -> HTML:
    """An ``IPython.display.HTML`` showing a saved animation inline in Jupyter.

    The file's content goes into an ``<iframe srcdoc=...>``, so the notebook keeps
    working offline and after the file is moved.

    Args:
        path: An HTML file written by this module.
        height: Height of the inline view [px].

    Returns:
        The ``IPython.display.HTML`` object (the last expression of a cell displays it).

    Raises:
        VizError: IPython is not installed.
    """
    try:
        from IPython.display import HTML
    except ImportError as exc:  # pragma: no cover - IPython ships with meshcat
        raise VizError("html_iframe needs IPython (pip install ipython)") from exc
    page = Path(path).read_text(encoding="utf-8")
    srcdoc = page.replace("&", "&amp;").replace('"', "&quot;")
    return HTML(
        f'<div style="height:{int(height)}px;width:100%;overflow:hidden;resize:both">'
        f'<iframe srcdoc="{srcdoc}" style="width:100%;height:100%;border:none"></iframe>'
        "</div>"
    )
