"""The NumPy rasterizer and the page's geometries as triangles, against references
written here: pixel-centre coverage tested point by point, depth order, the ghost's
blend, three.js' tessellation counts and radii, vertex clustering."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.viz.geometry import Lowered
from gtctlc.viz.meshes import Triangles, simplify, triangles
from gtctlc.viz.raster import Camera, Layer, fit_camera, rasterize


def _front_camera(width: int = 40, height: int = 30) -> Camera:
    """Looking down -x at the origin from x = 10 m: image right is +y, up is +z."""
    return Camera(np.array([10.0, 0, 0]), np.array([1.0, 0, 0]), 30.0, width, height,
                  np.zeros(3))


def _layer(vertices, faces, color, opacity=1.0) -> Layer:
    faces = np.asarray(faces)
    return Layer(np.asarray(vertices, float), faces, np.ones(faces.shape), np.asarray(color),
                 opacity)


def _inside(p, a, b, c) -> bool:
    """Point in triangle by the signs of three cross products (a reference)."""
    def cross(o, u, v):
        return (u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0])
    d = [cross(a, b, p), cross(b, c, p), cross(c, a, p)]
    return all(x >= 0 for x in d) or all(x <= 0 for x in d)


def test_a_triangle_covers_the_pixel_centres_inside_it():
    cam = _front_camera()
    tri = np.array([[0.0, -1.1, -0.9], [0.0, 1.3, -0.4], [0.0, -0.2, 1.0]])
    bg = np.zeros((cam.height, cam.width, 3))
    image = rasterize(cam, [_layer(tri, [[0, 1, 2]], [1.0, 1.0, 1.0])], bg)
    x, y, _ = cam.project(tri)
    corners = list(zip(x, y, strict=True))
    expected = np.array([[_inside((i + 0.5, j + 0.5), *corners) for i in range(cam.width)]
                         for j in range(cam.height)])
    got = image[..., 0] > 0.5
    # pixel centres exactly on an edge may go either way; none is here
    assert expected.sum() > 50
    assert np.array_equal(got, expected)


def test_the_nearer_surface_wins_whatever_the_order():
    cam = _front_camera()
    square = np.array([[0, -1, -1], [0, 1, -1], [0, 1, 1], [0, -1, 1]], float)
    faces = [[0, 1, 2], [0, 2, 3]]
    near, far = square + [1.0, 0.3, 0.0], square
    bg = np.zeros((cam.height, cam.width, 3))
    for layers in ([_layer(near, faces, [1, 0, 0]), _layer(far, faces, [0, 0, 1])],
                   [_layer(far, faces, [0, 0, 1]), _layer(near, faces, [1, 0, 0])]):
        image = rasterize(cam, layers, bg)
        centre = image[cam.height // 2, cam.width // 2]
        assert np.allclose(centre, [1, 0, 0])
        assert np.any(np.all(np.isclose(image, [0, 0, 1]), axis=-1))  # far shows beside


def test_a_translucent_layer_blends_over_what_is_in_front_of_it_only():
    cam = _front_camera()
    square = np.array([[0, -1, -1], [0, 1, -1], [0, 1, 1], [0, -1, 1]], float)
    faces = [[0, 1, 2], [0, 2, 3]]
    bg = np.full((cam.height, cam.width, 3), 0.2)
    ghost = _layer(square, faces, [1.0, 0.8, 0.0], 0.35)
    alone = rasterize(cam, [ghost], bg)[cam.height // 2, cam.width // 2]
    assert np.allclose(alone, 0.65 * 0.2 + 0.35 * np.array([1.0, 0.8, 0.0]))
    twice = _layer(np.concatenate([square, square + [0.5, 0, 0]]),
                   faces + [[4, 5, 6], [4, 6, 7]], [1.0, 0.8, 0.0], 0.35)
    a = 1 - 0.65 ** 2  # two layers on the pixel
    got = rasterize(cam, [twice], bg)[cam.height // 2, cam.width // 2]
    assert np.allclose(got, (1 - a) * 0.2 + a * np.array([1.0, 0.8, 0.0]))
    wall = _layer(square + [1.0, 0, 0], faces, [0, 1, 0])  # an opaque wall in front
    hidden = rasterize(cam, [ghost, wall], bg)[cam.height // 2, cam.width // 2]
    assert np.allclose(hidden, [0, 1, 0])


def test_fit_camera_sees_every_corner_of_the_box():
    box = np.array([[-1.0, -3.0, 0.0], [1.0, 3.0, 1.5]])
    view = np.array([math.cos(0.3), 0.2, math.sin(0.3)])
    cam = fit_camera(box, view / np.linalg.norm(view), fov=30.0, margin=1.04, width=320,
                     height=180, top_band=0.2)
    corners = np.array([[x, y, z] for x in box[:, 0] for y in box[:, 1] for z in box[:, 2]])
    x, y, depth = cam.project(corners)
    assert np.all(depth > 0)
    assert np.all((x >= 0) & (x <= 320)) and np.all((y >= 0.2 * 180 - 1) & (y <= 180))
    assert max(x.max() - x.min(), y.max() - y.min()) > 0.8 * 180  # and it is not tiny


def _lowered(payload: dict, intrinsic=None, flat: bool = False) -> Lowered:
    return Lowered("g-test", payload, np.eye(4) if intrinsic is None else intrinsic,
                   np.zeros((2, 3)), flat)


@pytest.mark.parametrize("payload, n_vertices, n_faces", [
    # three.js: (w+1)(h+1) vertices and 2wh faces (ours keeps the degenerate pole faces)
    ({"type": "SphereGeometry", "radius": 0.3, "widthSegments": 32, "heightSegments": 16},
     33 * 17, 2 * 32 * 16),
    ({"type": "BoxGeometry", "width": 0.4, "height": 0.2, "depth": 0.1}, 24, 12),
    ({"type": "CylinderGeometry", "radiusTop": 0.1, "radiusBottom": 0.1, "height": 0.5,
      "radialSegments": 48}, 2 * 49 + 2 * 50, 2 * 48 + 2 * 48),
])
def test_primitives_are_tessellated_as_threejs_counts_them(payload, n_vertices, n_faces):
    mesh = triangles(_lowered(payload))
    assert mesh.vertices.shape == (n_vertices, 3)
    assert mesh.faces.shape == (n_faces, 3)
    assert mesh.normals is not None
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0)


def test_a_sphere_and_a_cylinder_lie_on_their_surfaces():
    sphere = triangles(_lowered({"type": "SphereGeometry", "radius": 0.3,
                                 "widthSegments": 12, "heightSegments": 6}))
    assert np.allclose(np.linalg.norm(sphere.vertices, axis=1), 0.3)
    turn = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])
    cyl = triangles(_lowered({"type": "CylinderGeometry", "radiusTop": 0.0, "radiusBottom":
                              0.2, "height": 0.6, "radialSegments": 8}, turn))
    # a cone along y turned to z by the intrinsic matrix: apex at +z
    assert np.isclose(cyl.vertices[:, 2].max(), 0.3) and np.isclose(cyl.vertices[:, 2].min(),
                                                                     -0.3)
    base = cyl.vertices[np.isclose(cyl.vertices[:, 2], -0.3)]
    rim = np.linalg.norm(base[:, :2], axis=1)
    assert np.allclose(rim[rim > 1e-12], 0.2)


def test_simplify_merges_vertices_within_a_cell_and_keeps_the_shape():
    rng = np.random.default_rng(3)
    vertices = rng.uniform(-1, 1, (400, 3))
    faces = rng.integers(0, 400, (900, 3))
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
                  & (faces[:, 0] != faces[:, 2])]
    mesh = Triangles(vertices, faces, None)
    fine = simplify(mesh, 1e-6)
    assert fine.faces.shape[0] == np.unique(np.sort(faces, axis=1), axis=0).shape[0]
    coarse = simplify(mesh, 0.5)
    assert coarse.faces.shape[0] < fine.faces.shape[0]
    # each merged vertex is the mean of the vertices in its cell: within the cell
    keys = np.floor(vertices / 0.5)
    for k, v in enumerate(coarse.vertices):
        members = vertices[np.all(np.floor(v / 0.5) == keys, axis=1)]
        assert members.size and np.allclose(v, members.mean(axis=0)), k
