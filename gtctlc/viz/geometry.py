"""Meshcat geometry for a Pinocchio visual model: meshes, primitives, materials, names.

A ``pin.GeometryObject`` becomes a Meshcat geometry (:func:`load_geometry`: the mesh
file's content, coal's triangles, or a primitive), a material (:func:`material`, the
URDF colour or the ghost's) and a node name (:func:`node_names`).
meshcat, coal and pinocchio are imported only inside the functions that need them.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pinocchio as pin

__all__ = ["MeshSource", "is_bvh_mesh", "load_geometry", "material", "node_names"]

MeshSource = Literal["file", "triangles"]

_MESH_EXTENSIONS = (".stl", ".obj", ".dae")


def material(geom: Any, color: tuple[float, ...] | None, flat: bool = False) -> Any:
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


def load_geometry(geom: Any, mesh_source: MeshSource) -> tuple[Any, np.ndarray] | None:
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


def is_bvh_mesh(geometry: Any) -> bool:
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




def node_names(visual_model: pin.GeometryModel) -> list[str]:
    """Unique Meshcat node names (no '/') for the visual geometries."""
    names: list[str] = []
    seen: set[str] = set()
    for gid, geom in enumerate(visual_model.geometryObjects):
        base = (geom.name or f"geom{gid}").replace("/", "_").replace("<", "_").replace(">", "_")
        name = base if base not in seen else f"{base}_{gid}"
        seen.add(name)
        names.append(name)
    return names
