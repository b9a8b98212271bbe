"""The page's geometries as triangles: what the video renderer draws.

:func:`triangles` turns a :class:`~gtctlc.viz.geometry.Lowered` geometry (the three.js
JSON the page draws) into vertices and faces in the geometry's frame, its intrinsic
matrix applied: three.js' ``BoxGeometry``, ``SphereGeometry`` and ``CylinderGeometry``
tessellated as three.js does (the same segment counts, along y before the intrinsic
turn), and a ``BufferGeometry`` (coal's triangles of a mesh file, a capsule) decoded
from its typed arrays. A mesh file stored for the browser's loaders
(``_meshfile_geometry``) is not parsed here: lower the geometries with
``GeometryCache("triangles")``, which gives coal's triangles of the same file.

Units: lengths [m].
"""

from __future__ import annotations

import base64
from dataclasses import dataclass

import numpy as np

from gtctlc.errors import VizError
from gtctlc.viz.geometry import Lowered

__all__ = ["Triangles", "triangles"]

_DTYPES = {"Float32Array": "<f4", "Uint16Array": "<u2", "Uint32Array": "<u4",
           "Uint8Array": "u1"}


@dataclass(frozen=True)
class Triangles:
    """A triangle mesh in its geometry's frame.

    Attributes:
        vertices: (V, 3) positions [m], the intrinsic matrix applied.
        faces: (M, 3) vertex indices.
        normals: (V, 3) unit vertex normals for smooth shading, or None: shade each face
            with its own normal (``Lowered.flat``, or a mesh without normals).
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None


def triangles(lowered: Lowered) -> Triangles:
    """The triangles of one lowered geometry (see the module docstring).

    Raises:
        VizError: a geometry this module cannot tessellate (a mesh file for the
            browser's loaders, or an unknown three.js type).
    """
    payload = lowered.payload
    kind = payload.get("type")
    if kind == "BoxGeometry":
        v, f, n = _box(payload["width"], payload["height"], payload["depth"])
    elif kind == "SphereGeometry":
        v, f, n = _sphere(payload["radius"], payload["widthSegments"],
                          payload["heightSegments"])
    elif kind == "CylinderGeometry":
        v, f, n = _cylinder(payload["radiusTop"], payload["radiusBottom"], payload["height"],
                            payload["radialSegments"])
    elif kind == "BufferGeometry":
        data = payload["data"]
        v = _typed(data["attributes"]["position"]).reshape(-1, 3).astype(float)
        f = _typed(data["index"]).reshape(-1, 3).astype(np.int64)
        n = None
    else:
        raise VizError(f"geometry {lowered.uuid!r} of type {kind!r} has no triangles here; "
                       "expected a primitive or a BufferGeometry (lower meshes with "
                       "GeometryCache('triangles'))")
    m = np.asarray(lowered.intrinsic, dtype=float)
    vertices = v @ m[:3, :3].T + m[:3, 3]
    normals = None
    if n is not None and not lowered.flat:
        # normals transform by the inverse transpose (a scaled sphere is an ellipsoid)
        normals = n @ np.linalg.inv(m[:3, :3])
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return Triangles(vertices, f, normals)


def _typed(arr: dict) -> np.ndarray:
    return np.frombuffer(base64.b64decode(arr["b64"]), dtype=_DTYPES[arr["$typed"]])


def _grid_faces(rows: int, cols: int, start: int = 0) -> np.ndarray:
    """Two triangles per cell of a (rows+1) × (cols+1) vertex grid, row-major."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = start + r * (cols + 1) + c
    b, d = a + cols + 1, a + 1
    quads = np.stack([a, b, d, b, b + 1, d], -1).reshape(-1, 3)
    return quads.astype(np.int64)


def _box(width: float, height: float, depth: float):
    """Six faces, four vertices each (flat normals, as three.js builds it)."""
    half = np.array([width, height, depth], dtype=float) / 2
    vertices: list[np.ndarray] = []
    normals: list[np.ndarray] = []
    faces: list[tuple[int, int, int]] = []
    for axis in range(3):
        for sign in (1.0, -1.0):
            u, w = [k for k in range(3) if k != axis]
            corners = np.zeros((4, 3))
            corners[:, axis] = sign * half[axis]
            corners[:, u] = np.array([-1, 1, -1, 1]) * half[u]
            corners[:, w] = np.array([-1, -1, 1, 1]) * half[w]
            start = 4 * len(faces) // 2
            faces += [(start, start + 1, start + 2), (start + 1, start + 3, start + 2)]
            vertices.append(corners)
            normal = np.zeros(3)
            normal[axis] = sign
            normals.append(np.tile(normal, (4, 1)))
    return np.concatenate(vertices), np.array(faces, dtype=np.int64), np.concatenate(normals)


def _sphere(radius: float, width_segments: int, height_segments: int):
    """three.js' SphereGeometry: rings from +y (theta = 0) down to -y."""
    phi = np.linspace(0.0, 2 * np.pi, width_segments + 1)
    theta = np.linspace(0.0, np.pi, height_segments + 1)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    unit = np.stack([-np.cos(ph) * np.sin(th), np.cos(th), np.sin(ph) * np.sin(th)], -1)
    unit = unit.reshape(-1, 3)
    return radius * unit, _grid_faces(height_segments, width_segments), unit


def _cylinder(radius_top: float, radius_bottom: float, height: float, segments: int):
    """three.js' CylinderGeometry along y (top at +y), with both caps."""
    angle = np.linspace(0.0, 2 * np.pi, segments + 1)
    y = np.array([height / 2, -height / 2])
    radius = np.array([radius_top, radius_bottom])
    ring = np.stack([np.sin(angle), np.zeros_like(angle), np.cos(angle)], -1)
    side = (ring[None] * radius[:, None, None]).copy()
    side[..., 1] = y[:, None]
    slope = (radius_bottom - radius_top) / height if height else 0.0
    side_normals = ring.copy()
    side_normals[:, 1] = slope
    side_normals /= np.linalg.norm(side_normals, axis=1, keepdims=True)
    vertices = [side.reshape(-1, 3)]
    normals = [np.tile(side_normals, (2, 1))]
    faces = [_grid_faces(1, segments)]
    start = 2 * (segments + 1)
    for k, sign in ((0, 1.0), (1, -1.0)):
        if radius[k] <= 0:
            continue  # a cone's apex has no cap
        centre = np.array([[0.0, y[k], 0.0]])
        vertices.append(np.concatenate([centre, side[k]]))
        normals.append(np.tile([0.0, sign, 0.0], (segments + 2, 1)))
        rim = start + 1 + np.arange(segments)
        faces.append(np.stack([np.full(segments, start), rim, rim + 1], -1))
        start += segments + 2
    return np.concatenate(vertices), np.concatenate(faces), np.concatenate(normals)


def simplify(mesh: Triangles, cell: float) -> Triangles:
    """The mesh with its vertices merged on a grid of ``cell`` [m] (vertex clustering):
    each occupied cell's vertices become their mean, and faces that collapse are
    dropped. With a cell under a pixel's size the picture barely changes, and a
    detailed mesh (the UR5's ~96k faces per arm) shrinks to what the image can show.
    Smooth normals are dropped (the faces are shaded flat)."""
    if cell <= 0 or mesh.faces.shape[0] == 0:
        return mesh
    keys = np.floor(mesh.vertices / cell).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    counts = np.bincount(inverse, minlength=first.size)[:, None]
    merged = np.stack([np.bincount(inverse, weights=mesh.vertices[:, k], minlength=first.size)
                       for k in range(3)], -1) / counts
    faces = inverse[mesh.faces]
    keep = ((faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
            & (faces[:, 2] != faces[:, 0]))
    faces = np.unique(np.sort(faces[keep], axis=1), axis=0)  # the same face once
    return Triangles(merged, faces, None)
