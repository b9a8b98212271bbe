"""A small z-buffer rasterizer in NumPy: triangles seen through a pinhole camera.

:class:`Camera` is the player's camera (``static/player.js``, ``cameraFitter``): a
perspective view along a direction, its distance fitted to a bounding box, world z up.
:func:`rasterize` draws opaque layers with a depth buffer, then translucent ones
blended over them the way three.js draws the reference ghost (no depth write, pushed
back in depth so that an arm on its target is drawn cleanly, each layer blended).
Every triangle becomes the pixel centres it covers at once (its rows, then each row's
span), so a frame is a few array operations whatever the mesh: no Python loop over
triangles. :func:`shade` is Lambert under Meshcat's lights (ambient, two point lights
above, a fill light), both faces lit; the light is interpolated across a triangle
(Gouraud), depth as 1/z (perspective-correct).

Units: lengths [m], angles [deg] where named, pixels [px].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Camera", "Layer", "fit_camera", "rasterize", "shade"]


@dataclass(frozen=True)
class Camera:
    """A perspective camera, world z up.

    Attributes:
        eye: Its position (3,) [m].
        back: Unit vector from the target to the eye (3,).
        fov: Vertical field of view [deg].
        width, height: The image [px].
        target: The point it looks at (3,) [m].
    """

    eye: np.ndarray
    back: np.ndarray
    fov: float
    width: int
    height: int
    target: np.ndarray

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, back) unit vectors of the image plane and the view."""
        right = np.cross([0.0, 0.0, 1.0], self.back)
        right /= np.linalg.norm(right)
        return right, np.cross(self.back, right), self.back

    @property
    def metres_per_pixel(self) -> float:
        """The size of a pixel at the target's distance [m/px]."""
        dist = float(np.linalg.norm(self.eye - self.target))
        return 2 * dist * math.tan(math.radians(self.fov) / 2) / self.height

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixel coordinates x, y [px] (y down; pixel k's centre at k + 0.5) and depth
        [m] (in front of the eye, along the view) of points (..., 3)."""
        right, up, back = self.axes
        d = points - self.eye
        depth = -(d @ back)
        tan_v = math.tan(math.radians(self.fov) / 2)
        safe = np.where(depth > 1e-9, depth, 1e-9)
        x = (1 + (d @ right) / (safe * tan_v * self.width / self.height)) * self.width / 2
        y = (1 - (d @ up) / (safe * tan_v)) * self.height / 2
        return x, y, depth


def fit_camera(bbox: np.ndarray, view: np.ndarray, *, fov: float, margin: float,
               width: int, height: int, top_band: float = 0.0) -> Camera:
    """The player's camera on a box (2, 3) [m] seen from ``view`` (towards the eye):
    the nearest distance at which every corner is in the image, times ``margin``;
    ``top_band`` is the share of the image's height kept free at the top (the legend)."""
    back = np.asarray(view, dtype=float)
    back = back / np.linalg.norm(back)
    right, up, _ = Camera(back, back, fov, width, height, np.zeros(3)).axes
    centre = np.asarray(bbox, dtype=float).mean(axis=0)
    usable = max(0.5, 1.0 - top_band)
    tan_v = math.tan(math.radians(fov) / 2)
    tv, th = tan_v * usable, tan_v * width / height
    corners = np.array([[x, y, z] for x in bbox[:, 0] for y in bbox[:, 1]
                        for z in bbox[:, 2]]) - centre
    along = corners @ back
    dist = max(float(np.max(along + np.abs(corners @ right) / th)),
               float(np.max(along + np.abs(corners @ up) / tv)), 1e-3) * margin
    target = centre + up * (1.0 - usable) * dist * tan_v  # the box sits below the band
    return Camera(target + back * dist, back, fov, width, height, target)


#: Meshcat's lights: ambient 0.6, point lights 0.4 at (±1.5, ±1.5, 2) m, fill 0.4 from
#: (-10, -10, 0) (three.js' distance falloff left out: the scenes are a few metres).
_AMBIENT = 0.6
_POINTS = ((np.array([1.5, 1.5, 2.0]), 0.4), (np.array([-1.5, -1.5, 2.0]), 0.4))
_FILL = (np.array([-1.0, -1.0, 0.0]) / math.sqrt(2.0), 0.4)
#: How far a translucent layer is pushed back in depth (three.js' polygonOffset) [1].
_GHOST_OFFSET = 2e-3


def shade(points: np.ndarray, normals: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """Light intensity (...,) at points (..., 3) [m] with unit normals (..., 3), the
    normal turned towards the eye (both faces lit, as three.js' DoubleSide)."""
    facing = np.einsum("...i,...i->...", normals, eye - points)
    n = normals * np.where(facing < 0, -1.0, 1.0)[..., None]
    light = np.full(points.shape[:-1], _AMBIENT)
    for pos, power in _POINTS:
        d = pos - points
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        light += power * np.clip(np.einsum("...i,...i->...", n, d), 0, None)
    return light + _FILL[1] * np.clip(n @ _FILL[0], 0, None)


@dataclass(frozen=True)
class Layer:
    """Triangles drawn in one colour.

    Attributes:
        vertices: (V, 3) world positions [m].
        faces: (M, 3) vertex indices.
        light: (M, 3) light intensity at each face's corners (:func:`shade`).
        color: (3,) RGB in [0, 1].
        opacity: 1: opaque; below: blended over the opaque layers, no depth write.
    """

    vertices: np.ndarray
    faces: np.ndarray
    light: np.ndarray
    color: np.ndarray
    opacity: float = 1.0


def _spans(x: np.ndarray, y: np.ndarray, height: int) -> tuple[np.ndarray, np.ndarray,
                                                               np.ndarray, np.ndarray]:
    """Each triangle's pixel rows and, on each row, the first and last covered pixel
    centre: (triangle, row, x_first, x_last), with x_first > x_last on an empty row."""
    y0 = np.clip(np.ceil(y.min(1) - 0.5), 0, height).astype(np.int64)
    y1 = np.clip(np.floor(y.max(1) - 0.5), -1, height - 1).astype(np.int64)
    rows = np.maximum(y1 - y0 + 1, 0)
    tri = np.repeat(np.arange(x.shape[0]), rows)
    row = y0[tri] + np.arange(tri.size) - np.repeat(np.cumsum(rows) - rows, rows)
    yc = row + 0.5
    lo = np.full(tri.size, np.inf)
    hi = np.full(tri.size, -np.inf)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        ya, yb, xa, xb = y[tri, i], y[tri, j], x[tri, i], x[tri, j]
        crosses = (np.minimum(ya, yb) <= yc) & (yc <= np.maximum(ya, yb)) & (ya != yb)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = np.where(crosses, xa + (yc - ya) * (xb - xa) / (yb - ya), np.nan)
        lo = np.fmin(lo, xc)
        hi = np.fmax(hi, xc)
    return tri, row, np.ceil(lo - 0.5), np.floor(hi - 0.5)


def _fragments(cam: Camera, layer: Layer) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every covered pixel centre of every triangle: (flat pixel index, 1/depth [1/m],
    light)."""
    xv, yv, zv = cam.project(layer.vertices)
    faces = layer.faces[np.all(zv[layer.faces] > 1e-3, axis=1)]  # nothing is behind the eye
    light = layer.light[np.all(zv[layer.faces] > 1e-3, axis=1)]
    x, y, inv_z = xv[faces], yv[faces], 1.0 / zv[faces]
    tri, row, first, last = _spans(x, y, cam.height)
    first = np.clip(first, 0, cam.width).astype(np.int64)
    last = np.clip(last, -1, cam.width - 1).astype(np.int64)
    counts = np.maximum(last - first + 1, 0)
    span = np.repeat(np.arange(tri.size), counts)
    px = first[span] + np.arange(span.size) - np.repeat(np.cumsum(counts) - counts, counts)
    tri, py = tri[span], row[span]
    cx, cy = px + 0.5, py + 0.5
    xs, ys = x[tri], y[tri]
    area = ((xs[:, 1] - xs[:, 0]) * (ys[:, 2] - ys[:, 0])
            - (xs[:, 2] - xs[:, 0]) * (ys[:, 1] - ys[:, 0]))
    with np.errstate(divide="ignore", invalid="ignore"):
        b0 = ((xs[:, 1] - cx) * (ys[:, 2] - cy) - (xs[:, 2] - cx) * (ys[:, 1] - cy)) / area
        b1 = ((xs[:, 2] - cx) * (ys[:, 0] - cy) - (xs[:, 0] - cx) * (ys[:, 2] - cy)) / area
    bary = np.clip(np.nan_to_num(np.stack([b0, b1, 1.0 - b0 - b1], -1), nan=1 / 3), 0, 1)
    bary /= bary.sum(1, keepdims=True)
    return (py * cam.width + px, np.einsum("fi,fi->f", bary, inv_z[tri]),
            np.einsum("fi,fi->f", bary, light[tri]))


def rasterize(cam: Camera, layers: list[Layer], background: np.ndarray) -> np.ndarray:
    """Draw the layers over a background (H, W, 3) float in [0, 1]; a new image.

    Opaque layers first, with a depth buffer; then the translucent ones, each of their
    fragments in front of the opaque surface blended over it (``1 - (1 - opacity)^k``
    for k layers on a pixel, as three.js blends overlapping transparent faces).
    """
    n_pix = cam.width * cam.height
    image = background.reshape(n_pix, 3).copy()
    depth = np.zeros(n_pix)  # 1/depth: 0 is infinitely far
    opaque = [(_fragments(cam, layer), layer.color) for layer in layers if layer.opacity >= 1]
    for (pix, inv_z, _), _color in opaque:
        np.maximum.at(depth, pix, inv_z)
    for (pix, inv_z, light), color in opaque:
        win = inv_z >= depth[pix]
        image[pix[win]] = np.clip(light[win, None] * color, 0, 1)
    for layer in (layer for layer in layers if layer.opacity < 1):
        pix, inv_z, light = _fragments(cam, layer)
        seen = inv_z * (1 - _GHOST_OFFSET) > depth[pix]
        pix, light = pix[seen], light[seen]
        count = np.bincount(pix, minlength=n_pix)
        total = np.bincount(pix, weights=light, minlength=n_pix)
        hit = np.flatnonzero(count)
        alpha = (1.0 - (1.0 - layer.opacity) ** count[hit])[:, None]
        color = np.clip((total[hit] / count[hit])[:, None] * layer.color, 0, 1)
        image[hit] = (1 - alpha) * image[hit] + alpha * color
    return image.reshape(cam.height, cam.width, 3)
