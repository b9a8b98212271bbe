"""A comparison's frames as images: the page's scene rendered offline, no browser.

:class:`FrameRenderer` draws a :class:`~gtctlc.viz.scene.Scene` (the same poses,
offsets, colours, legend and labels as the HTML page) with the NumPy rasterizer
(:mod:`gtctlc.viz.raster`) through the page's camera, over the backdrop of
:mod:`gtctlc.viz.overlay`. Each geometry's triangles come from its lowered three.js
geometry (:mod:`gtctlc.viz.meshes`); a detailed mesh is simplified once to a grid of
one pixel's size at the scene's distance, and a closed primitive's faces turned away
from the camera are skipped. A frame in which no geometry moved by more than a quarter
pixel since the last one drawn reuses that picture (a settled arm costs nothing).

Units: lengths [m], times [s], pixels [px].
"""

from __future__ import annotations

import numpy as np

from gtctlc.errors import ArgumentError
from gtctlc.viz.meshes import Triangles, simplify, triangles
from gtctlc.viz.overlay import backdrop, legend_height, stamp_time
from gtctlc.viz.raster import Layer, fit_camera, rasterize, shade
from gtctlc.viz.scene import CAMERA_FOV, CAMERA_MARGIN, Body, Scene
from gtctlc.viz.trajectory import box_corners, rotation_matrices

__all__ = ["FrameRenderer", "check_size"]

#: three.js primitives, closed surfaces: their back faces are never seen.
_CLOSED = ("BoxGeometry", "SphereGeometry", "CylinderGeometry")
#: A frame is drawn again once some geometry moved this far [px] since the last one.
_STILL_PX = 0.25


def check_size(width: int, height: int) -> tuple[int, int]:
    """(width, height) [px] as even integers in [64, 3840] (H.264 wants even sizes)."""
    out = []
    for name, value in (("width", width), ("height", height)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ArgumentError(f"{name}={value!r}; expected an integer number of pixels")
        if not (64 <= value <= 3840 and value % 2 == 0):
            raise ArgumentError(f"{name}={value} px; expected an even number from 64 to 3840")
        out.append(int(value))
    return out[0], out[1]


def _rgb(color: str) -> np.ndarray:
    return np.array([int(color[k:k + 2], 16) / 255 for k in (1, 3, 5)])


class FrameRenderer:
    """Frames of one scene.

    Args:
        scene: What :func:`~gtctlc.viz.scene.compose_scene` laid out.
        width, height: The frame [px] (even, 64 to 3840).
        title, subtitle: The legend's heading and the line beside it.
    """

    def __init__(self, scene: Scene, *, width: int = 1280, height: int = 720,
                 title: str = "", subtitle: str = "") -> None:
        width, height = check_size(width, height)
        self.scene = scene
        self.band = legend_height(scene.legend, width, height)
        self.camera = fit_camera(scene.bbox, scene.view, fov=CAMERA_FOV, margin=CAMERA_MARGIN,
                                 width=width, height=height, top_band=self.band / height)
        cell = self.camera.metres_per_pixel
        self._meshes: dict[str, tuple[Triangles, bool]] = {}
        for posed in scene.posed:
            for _, lowered in posed.geoms:
                if lowered.uuid not in self._meshes:
                    mesh = triangles(lowered)
                    closed = lowered.payload.get("type") in _CLOSED
                    self._meshes[lowered.uuid] = (
                        mesh if mesh.normals is not None else simplify(mesh, cell), closed)
        self.backdrop = backdrop(self.camera, legend=scene.legend, tags=scene.tags,
                                 title=title, subtitle=subtitle, band=self.band)
        self._corners = [box_corners(p.poses, np.array([lw.box for _, lw in p.geoms]))
                         for p in scene.posed]
        self._last: tuple[int, np.ndarray] | None = None
        self.drawn = 0  # frames rasterized (the others reused the last picture)

    @property
    def n_frames(self) -> int:
        """Frames on the timeline."""
        return int(self.scene.frames.size)

    def frame(self, k: int) -> np.ndarray:
        """Frame k (H, W, 3) uint8, with the time at the top right."""
        t = self.scene.frames
        text = f"t = {t[k] - t[0]:.2f} s / {t[-1] - t[0]:.2f} s"
        return stamp_time(self.picture(k), text)

    def picture(self, k: int) -> np.ndarray:
        """The scene at frame k (H, W, 3) uint8, without the time."""
        if not 0 <= k < self.n_frames:
            raise ArgumentError(f"frame {k}; expected 0 to {self.n_frames - 1}")
        if self._last is not None and self._moved(self._last[0], k) <= _STILL_PX:
            return self._last[1]
        layers = [self._layer(body, k) for body in self.scene.bodies]
        image = rasterize(self.camera, layers, self.backdrop)
        picture = (image * 255).round().astype(np.uint8)
        self._last = (k, picture)
        self.drawn += 1
        return picture

    def _moved(self, a: int, b: int) -> float:
        """The farthest any geometry's box corner moved between frames a and b [px]."""
        step = max(float(np.abs(c[b] - c[a]).max()) for c in self._corners)
        return step / self.camera.metres_per_pixel

    def _layer(self, body: Body, k: int) -> Layer:
        eye = self.camera.eye
        vertices, faces, light, base = [], [], [], 0
        for g, (_, lowered) in enumerate(body.posed.geoms):
            mesh, closed = self._meshes[lowered.uuid]
            pose = body.posed.poses[k, g]
            rot = rotation_matrices(pose[3:])
            v = mesh.vertices @ rot.T + pose[:3] + body.offset
            f = mesh.faces
            if mesh.normals is None:  # flat: one light per face, at its centroid
                tri = v[f]
                n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
                n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
                lit = np.repeat(shade(tri.mean(1), n, eye)[:, None], 3, axis=1)
            else:
                normals = mesh.normals @ rot.T
                lit = shade(v, normals, eye)[f]
                if closed:
                    facing = np.einsum("mi,mi->m", normals[f].mean(1), eye - v[f].mean(1)) > 0
                    f, lit = f[facing], lit[facing]
            vertices.append(v)
            faces.append(f + base)
            light.append(lit)
            base += v.shape[0]
        return Layer(np.concatenate(vertices), np.concatenate(faces), np.concatenate(light),
                     _rgb(body.color), body.opacity)

