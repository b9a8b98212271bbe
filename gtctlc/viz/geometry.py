"""three.js geometry for a Pinocchio visual model, written without a Meshcat server.

:func:`lower_geometry` turns one ``pin.GeometryObject`` into a :class:`Lowered`: the
three.js JSON of its shape (a primitive, a mesh file's content for Meshcat's own
``_meshfile_geometry`` loader, or coal's triangles), the static 4×4 matrix the mesh
needs (mesh scale and the shape's own turn), its local bounding box and whether to
shade it flat. The geometry's uuid is a hash of that JSON, so identical shapes are
stored once however many arms or links use them. :class:`GeometryCache` reads each
mesh file once per process.

Units: lengths [m]. coal and pinocchio are imported only inside the functions that
need them; meshcat is never imported (its viewer JS is read as a file, see
:mod:`gtctlc.viz.assets`).
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from gtctlc.errors import ArgumentError, GtctlcWarning

__all__ = ["GeometryCache", "Lowered", "MeshSource", "lower_geometry", "typed_array"]

MeshSource = Literal["file", "triangles"]

_MESH_EXTENSIONS = (".stl", ".obj", ".dae")
#: three.js cylinders run along y; coal's (and URDF's) along z.
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
_TYPED_NAMES = {np.dtype("float32"): "Float32Array", np.dtype("uint16"): "Uint16Array",
                np.dtype("uint32"): "Uint32Array", np.dtype("uint8"): "Uint8Array"}


@dataclass(frozen=True)
class Lowered:
    """One visual geometry ready for the page.

    Attributes:
        uuid: ``g-<hash of payload>``: equal shapes share it.
        payload: three.js geometry JSON (with ``uuid``), typed arrays as
            :func:`typed_array` writes them.
        intrinsic: 4×4 matrix between the geometry's frame and the mesh (mesh scale,
            and the y→z turn of cylinders) [m].
        box: Local axis-aligned bounding box (2, 3), min then max, intrinsic applied [m].
        flat: Shade each face with its own normal (coal triangles carry no normals).
    """

    uuid: str
    payload: dict
    intrinsic: np.ndarray
    box: np.ndarray
    flat: bool


def typed_array(arr: np.ndarray) -> dict:
    """``{"$typed": "Float32Array", "b64": …}``: a little-endian typed array for the page."""
    arr = np.ascontiguousarray(arr)
    if arr.dtype not in _TYPED_NAMES:
        raise ArgumentError(f"dtype {arr.dtype} has no JavaScript typed array here; "
                            f"expected one of {sorted(str(d) for d in _TYPED_NAMES)}")
    raw = arr.astype(arr.dtype.newbyteorder("<"), copy=False).tobytes()
    return {"$typed": _TYPED_NAMES[arr.dtype], "b64": base64.b64encode(raw).decode("ascii")}


def lower_geometry(geom: Any, mesh_source: MeshSource = "file") -> Lowered | None:
    """The page's geometry for one pin.GeometryObject, or None (with a warning).

    Args:
        geom: The pin.GeometryObject.
        mesh_source: ``"file"``: a mesh file's content, parsed by three.js' own loaders
            in the browser (faithful). ``"triangles"``: the vertices and faces coal
            loaded, as binary arrays (only as right as coal's import). Either way a
            geometry that lacks one source uses the other.
    """
    if mesh_source not in ("file", "triangles"):
        raise ArgumentError(f"mesh_source={mesh_source!r}; expected one of: file, triangles")
    import coal

    scale = np.diag([*np.asarray(geom.meshScale, dtype=float).reshape(3), 1.0])
    shape = geom.geometry
    if isinstance(shape, coal.ShapeBase):
        found = _primitive(shape, coal)
        if found is None:
            _skip(geom, f"Meshcat cannot draw a {type(shape).__name__}")
            return None
        payload, turn, flat = found
        return _finish(payload, scale @ turn, flat, _primitive_box(shape, np.diag(scale)[:3]))
    mesh_path = str(geom.meshPath or "")
    ext = Path(mesh_path).suffix.lower()
    has_file = ext in _MESH_EXTENSIONS and os.path.isfile(mesh_path)
    is_bvh = isinstance(shape, coal.BVHModelBase) and shape.num_tris > 0
    if is_bvh and (mesh_source == "triangles" or not has_file):
        # coal has applied meshScale to these vertices already: nothing left to scale.
        vertices, faces = _bvh_arrays(shape)
        return _finish(_triangles(vertices, faces), np.eye(4), True, _points_box(vertices))
    if has_file:
        box = _bvh_box(shape) if is_bvh else None  # coal's vertices are scaled already
        return _finish(_mesh_file(mesh_path, ext), scale, False, box)
    _skip(geom, f"no drawable shape (mesh file {mesh_path!r} missing or not "
                f"{'/'.join(_MESH_EXTENSIONS)})")
    return None


class GeometryCache:
    """Lowered geometries, each mesh file read and hashed once.

    Mesh files are keyed by file, modification time, mesh scale, shape type and mesh
    source; primitives are cheap and lowered anew (never key on ``id(geom.geometry)``:
    pybind hands out a fresh wrapper on each access, and ids are recycled).

    Args:
        mesh_source: See :func:`lower_geometry`.
    """

    def __init__(self, mesh_source: MeshSource = "file") -> None:
        if mesh_source not in ("file", "triangles"):
            raise ArgumentError(f"mesh_source={mesh_source!r}; expected one of: file, "
                                "triangles")
        self.mesh_source: MeshSource = mesh_source
        self._cache: dict[tuple, Lowered | None] = {}

    def get(self, geom: Any) -> Lowered | None:
        """The lowered geometry of a pin.GeometryObject (None: not drawable)."""
        mesh_path = str(geom.meshPath or "")
        if not os.path.isfile(mesh_path):
            return lower_geometry(geom, self.mesh_source)
        key = (mesh_path, os.path.getmtime(mesh_path),
               tuple(np.asarray(geom.meshScale, dtype=float).reshape(3)),
               type(geom.geometry).__name__, self.mesh_source)
        if key not in self._cache:
            self._cache[key] = lower_geometry(geom, self.mesh_source)
        return self._cache[key]


def _skip(geom: Any, why: str) -> None:
    warnings.warn(f"gtctlc.viz: skipping visual geometry {geom.name!r}: {why}",
                  GtctlcWarning, stacklevel=4)


def _finish(payload: dict, intrinsic: np.ndarray, flat: bool,
            box: np.ndarray | None) -> Lowered:
    digest = hashlib.sha1(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]
    uuid = f"g-{digest}"
    if box is None:  # a mesh file coal did not load: no box, a point at the origin
        box = np.zeros((2, 3))
    return Lowered(uuid, {**payload, "uuid": uuid}, intrinsic, box, flat)


def _primitive(shape: Any, coal: Any) -> tuple[dict, np.ndarray, bool] | None:
    """(three.js JSON, intrinsic turn, flat) of a coal primitive; None if not drawable."""
    if isinstance(shape, coal.Box):
        w, h, d = (float(x) for x in 2.0 * np.asarray(shape.halfSide))
        return {"type": "BoxGeometry", "width": w, "height": h, "depth": d}, np.eye(4), False
    if isinstance(shape, coal.Sphere):
        return ({"type": "SphereGeometry", "radius": float(shape.radius),
                 "widthSegments": 32, "heightSegments": 16}, np.eye(4), False)
    if isinstance(shape, coal.Ellipsoid):
        return ({"type": "SphereGeometry", "radius": 1.0, "widthSegments": 32,
                 "heightSegments": 16}, np.diag([*np.asarray(shape.radii, float), 1.0]), False)
    if isinstance(shape, coal.Cylinder | coal.Cone):
        radius = float(shape.radius)
        top = radius if isinstance(shape, coal.Cylinder) else 0.0  # cone: apex at +z
        return ({"type": "CylinderGeometry", "radiusTop": top, "radiusBottom": radius,
                 "height": 2.0 * float(shape.halfLength), "radialSegments": 48},
                _Y_TO_Z, False)
    if isinstance(shape, coal.Capsule):
        vertices, faces = capsule_mesh(float(shape.radius), float(shape.halfLength))
        return _triangles(vertices, faces), np.eye(4), True
    return None


def _primitive_box(shape: Any, scale: np.ndarray) -> np.ndarray:
    """coal's local box of a primitive (z along its axis), mesh scale applied [m]."""
    shape.computeLocalAABB()
    box = np.array([shape.aabb_local.min_, shape.aabb_local.max_], dtype=float)
    return np.sort(box * scale, axis=0)


def _points_box(points: np.ndarray) -> np.ndarray:
    return np.array([points.min(axis=0), points.max(axis=0)], dtype=float)


def _bvh_box(shape: Any) -> np.ndarray:
    shape.computeLocalAABB()
    return np.array([shape.aabb_local.min_, shape.aabb_local.max_], dtype=float)


def _mesh_file(mesh_path: str, ext: str) -> dict:
    """Meshcat's ``_meshfile_geometry``: STL as bytes, Collada/OBJ as plain text."""
    if ext == ".stl":  # binary or ASCII alike: three.js' STLLoader takes the bytes
        data: Any = typed_array(np.frombuffer(Path(mesh_path).read_bytes(), dtype=np.uint8))
    else:
        data = Path(mesh_path).read_text(encoding="utf-8", errors="replace")
    return {"type": "_meshfile_geometry", "format": ext[1:], "data": data}


def _triangles(vertices: np.ndarray, faces: np.ndarray) -> dict:
    """A three.js BufferGeometry; face indices as Uint16 when they fit (a third smaller)."""
    small = faces.size and int(faces.max()) < 1 << 16
    index = faces.astype(np.uint16 if small else np.uint32).reshape(-1)
    position = {"itemSize": 3, "normalized": False,
                **typed_array(np.asarray(vertices, dtype=np.float32).reshape(-1))}
    return {"type": "BufferGeometry",
            "data": {"attributes": {"position": position}, "index": typed_array(index)}}


def capsule_mesh(radius: float, half_length: float, n_around: int = 24,
                 n_cap: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) float32 [m] and faces (M, 3) uint32 of a capsule along z."""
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


def _bvh_arrays(shape: Any) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) float32 [m] and faces (M, 3) uint32 of a coal BVH.

    coal exposes faces one by one (~5 µs each, ~0.5 s for the UR5's 96k faces); callers
    go through :class:`GeometryCache`, which does this once per mesh file.
    """
    vertices = np.asarray(shape.vertices(), dtype=np.float32)
    faces = np.empty((shape.num_tris, 3), dtype=np.uint32)
    for k in range(shape.num_tris):
        tri = shape.tri_indices(k)
        faces[k] = (tri[0], tri[1], tri[2])
    return vertices, faces
