"""Offline Meshcat HTML animations: file contents, encoding, headless-browser rendering.

The browser tests drive headless Chromium over the DevTools protocol on a pipe
(``--remote-debugging-pipe``, no extra packages). A page passes when, with the
network emulated offline, it raises no uncaught exception or unhandled rejection
(``Runtime.exceptionThrown``), logs no ``console.error``/``console.assert``
(``Runtime.consoleAPICalled``) nor browser error entry (``Log.entryAdded``), requests
nothing but ``file:``/``data:``/``blob:`` URLs (``Network.requestWillBeSent``), and its
screenshot differs from that of the empty Meshcat scene where the arm is drawn.
Without a chromium binary these tests skip, unless GTCTLC_REQUIRE_BROWSER=1.
"""

from __future__ import annotations

import base64
import importlib.metadata
import os
import re
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")
meshcat = pytest.importorskip("meshcat")

from gtctlc import viz  # noqa: E402
from gtctlc.errors import ArgumentError, GtctlcError, ShapeError, VizError  # noqa: E402

from browser import (  # noqa: E402
    ALLOWED_SCHEMES,
    MIN_CHANGED_FRACTION,
    Chromium,
)
from browser import changed_fraction as _changed_fraction  # noqa: E402
from browser import chromium_binary as _chromium_binary  # noqa: E402
from browser import decode_png as _decode_png  # noqa: E402
from browser import render as _render  # noqa: E402
from conftest import meshcat_servers, pid_alive  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
PUMA_URDF = REPO / "urdf" / "puma560_3dof.urdf"
SHOTS_DIR = Path(os.environ.get("GTCTLC_VIZ_SHOTS", tempfile.gettempdir())) / "gtctlc_viz_shots"


# ---------------------------------------------------------------------------- models
def _ur5_paths() -> tuple[Path, Path]:
    """(ur5_robot.urdf, package dir) inside the installed example-robot-data."""
    files = importlib.metadata.files("example-robot-data") or []
    for f in files:
        if str(f).endswith("robots/ur_description/urdf/ur5_robot.urdf"):
            urdf = Path(f.locate())
            # package://example-robot-data/robots/... resolves from the folder that holds
            # example-robot-data/, i.e. .../share.
            return urdf, urdf.parents[4]
    pytest.skip("example-robot-data ships no ur5_robot.urdf")


def _load(urdf: Path, package_dir: Path | None) -> tuple[Any, Any]:
    dirs = [str(package_dir)] if package_dir is not None else [str(urdf.parent)]
    model, visual = pin.buildModelsFromUrdf(
        str(urdf), package_dirs=dirs, geometry_types=pin.GeometryType.VISUAL
    )
    return model, visual


ROBOTS = [
    pytest.param("ur5", id="ur5"),
    pytest.param(
        "puma560_3dof",
        id="puma560_3dof",
        marks=pytest.mark.skipif(
            not PUMA_URDF.is_file(), reason=f"{PUMA_URDF} not written yet (another task)"
        ),
    ),
]


@pytest.fixture(scope="module")
def robots() -> dict[str, tuple[Any, Any]]:
    out = {}
    urdf, package_dir = _ur5_paths()
    out["ur5"] = _load(urdf, package_dir)
    if PUMA_URDF.is_file():
        out["puma560_3dof"] = _load(PUMA_URDF, None)
    return out


HOME = {  # a pose above the floor, elbow bent [rad]
    "ur5": np.array([0.3, -1.3, 1.5, -1.8, -1.57, 0.0]),
    "puma560_3dof": np.array([0.3, 0.6, -1.3]),
}


def _trace(model: Any, duration: float = 1.5, dt: float = 1e-3) -> tuple[np.ndarray, ...]:
    """A smooth trace (t [s], q [rad], q_ghost [rad]): sines about HOME, ghost 0.3 s ahead."""
    t = np.arange(0.0, duration + 1e-12, dt)
    home = HOME.get(model.name, np.zeros(model.nq))
    phase = np.arange(model.nq)
    q = home + 0.35 * np.sin(2.0 * np.pi * 0.5 * t[:, None] + phase)
    q_ghost = home + 0.35 * np.sin(2.0 * np.pi * 0.5 * (t[:, None] + 0.3) + phase)
    return t, q, q_ghost


def _n_ghost(visual: Any) -> int:
    """Ghost geometries: those not fixed to the world."""
    return sum(g.parentJoint != 0 for g in visual.geometryObjects)


@pytest.fixture(scope="module")
def exported(robots, tmp_path_factory) -> dict[str, Any]:
    """Every HTML file the module's tests look at, made through ONE exporter."""
    out_dir = tmp_path_factory.mktemp("viz")
    files: dict[str, Any] = {}
    with viz.MeshcatExporter() as exporter:
        files["server_pid"] = exporter.server_process.pid
        files["empty"] = exporter.empty_scene(out_dir / "empty.html")
        for name, (model, visual) in robots.items():
            t, q, q_ghost = _trace(model)
            files[name] = exporter.export(model, visual, t, q, out_dir / f"{name}.html",
                                          q_ghost=q_ghost, fps=30.0)
            files[f"{name}_timings"] = dict(exporter.last_timings)
            files[f"{name}_titled"] = exporter.export(
                model, visual, t, q, out_dir / f"{name}_titled.html", q_ghost=q_ghost,
                title="CTC <tracking> & ghost",
            )
        files["server_alive_at_end_of_block"] = exporter.server_process.poll() is None
    files["server_proc_after"] = exporter.server_process
    return files


# ---------------------------------------------------------------------------- HTML checks
def _data_commands(page: str) -> list[dict[str, Any]]:
    """Decode every Meshcat command inlined as fetch("data:...;base64,...")."""
    import umsgpack

    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)',
                       page)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _external_refs(page: str) -> list[str]:
    """http(s)/ws(s)/protocol-relative URLs in attributes or CSS/JS loaders of the page."""
    patterns = [
        r"""<(?:script|link|img|iframe|source|video|audio|embed|object)\b[^>]*?"""
        r"""\b(?:src|href|data)\s*=\s*["']?\s*((?:https?:|wss?:)?//[^"'\s>]+)""",
        r"""@import\s+(?:url\()?\s*["']?((?:https?:)?//[^"')\s]+)""",
        r"""url\(\s*["']?((?:https?:)?//[^"')\s]+)""",
        r"""\bimportScripts\(\s*["']((?:https?:)?//[^"']+)""",
        r"""\bimport\(\s*["']((?:https?:)?//[^"']+)""",
        r"""\bfetch\(\s*["']((?:https?:|wss?:)?//[^"']+)""",
    ]
    hits: list[str] = []
    for pattern in patterns:
        hits += re.findall(pattern, page, flags=re.IGNORECASE)
    return hits


@pytest.mark.parametrize("name", ROBOTS)
def test_html_is_self_contained(exported, robots, name):
    path = exported[name]
    assert path.is_file()
    page = path.read_text(encoding="utf-8")
    # Meshcat's whole viewer bundle (main.min.js) is inlined, not loaded.
    bundle = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
    assert bundle[:2000] in page and bundle[-2000:] in page
    assert "new MeshCat.Viewer(" in page
    assert not re.search(r"<script[^>]*\bsrc\s*=", page, flags=re.IGNORECASE)
    assert _external_refs(page) == []

    commands = _data_commands(page)
    kinds = [c["type"] for c in commands]
    model, visual = robots[name]
    assert kinds.count("set_object") == visual.ngeoms + _n_ghost(visual)  # meshes inlined
    assert kinds.count("set_animation") == 1
    anim = next(c for c in commands if c["type"] == "set_animation")
    n_frames = int(np.floor(1.5 * 30.0 + 1e-9)) + 1
    assert anim["options"] == {"play": True, "repetitions": 1}
    paths = {a["path"] for a in anim["animations"]}
    assert any(p.startswith("/meshcat/robot/") for p in paths)
    assert any(p.startswith("/meshcat/ghost/") for p in paths)
    for a in anim["animations"]:
        assert a["clip"]["fps"] == 30.0
        names = [tr["name"] for tr in a["clip"]["tracks"]]
        assert names == [".position", ".quaternion"]
        for tr in a["clip"]["tracks"]:
            assert [k["time"] for k in tr["keys"]] == list(range(n_frames))
    ghost_objs = [c for c in commands if c["type"] == "set_object"
                  and c["path"].startswith("/meshcat/ghost/")]
    for c in ghost_objs:
        material = c["object"]["materials"][0]
        assert material["transparent"] is True and 0.2 <= material["opacity"] <= 0.4


def test_html_title_is_escaped(exported):
    page = exported["ur5_titled"].read_text(encoding="utf-8")
    assert "<title>CTC &lt;tracking&gt; &amp; ghost</title>" in page
    assert 'id="gtctlc-title"' in page and "CTC &lt;tracking&gt; &amp; ghost</div>" in page
    assert "<title>MeshCat</title>" in exported["empty"].read_text(encoding="utf-8")


def test_mesh_files_are_embedded(exported, robots):
    """Every UR5 visual mesh file (.dae) travels inside the HTML, as Meshcat sends it."""
    model, visual = robots["ur5"]
    commands = _data_commands(exported["ur5"].read_text(encoding="utf-8"))
    arm = {c["path"]: c["object"]["geometries"][0] for c in commands
           if c["type"] == "set_object" and c["path"].startswith("/meshcat/robot/")}
    assert len(arm) == visual.ngeoms
    for geom in visual.geometryObjects:
        sent = arm[f"/meshcat/robot/{geom.name}"]
        assert sent["type"] == "_meshfile_geometry" and sent["format"] == "dae"
        assert sent["data"] == Path(geom.meshPath).read_text()


def test_triangles_mesh_source_sends_coal_triangles(robots, tmp_path):
    """mesh_source="triangles" sends coal's vertices and faces as binary arrays."""
    model, visual = robots["ur5"]
    t, q, _ = _trace(model, duration=0.2)
    with viz.MeshcatExporter(mesh_source="triangles") as exporter:
        path = exporter.export(model, visual, t, q, tmp_path / "triangles.html")
    commands = _data_commands(path.read_text(encoding="utf-8"))
    total_faces = total_vertices = 0
    for c in commands:
        if c["type"] != "set_object":
            continue
        geometry = c["object"]["geometries"][0]
        assert geometry["type"] == "BufferGeometry"
        assert c["object"]["materials"][0]["flatShading"] is True
        index = geometry["data"]["index"]
        assert index["type"] == "Uint16Array"  # every UR5 mesh has < 65536 vertices
        total_faces += len(index["array"].data) // (3 * 2)
        total_vertices += len(geometry["data"]["attributes"]["position"]["array"].data) // 12
    assert total_faces == sum(g.geometry.num_tris for g in visual.geometryObjects)
    assert total_vertices == sum(g.geometry.num_vertices for g in visual.geometryObjects)


def test_fast_encoder_matches_meshcat_animation(robots):
    """The NumPy packer sends what meshcat.Animation + Visualizer.set_animation would."""
    import umsgpack
    from meshcat.commands import SetAnimation
    from meshcat.path import Path as MeshcatPath

    class Node:  # the only attribute Animation.at_frame reads
        def __init__(self, path: tuple[str, ...]) -> None:
            self.path = MeshcatPath(path)

    rng = np.random.default_rng(0)
    tracks = []
    for i in range(3):
        xyz = rng.normal(size=(17, 3))
        quat = rng.normal(size=(17, 4))
        quat /= np.linalg.norm(quat, axis=1, keepdims=True)
        quat[:, 3] = np.abs(quat[:, 3])  # w >= 0, as meshcat's matrix->quaternion gives
        tracks.append((Node(("meshcat", "robot", f"link{i}")), np.hstack([xyz, quat])))
    for play, reps in ((True, 1), (False, float("inf"))):
        ours = umsgpack.unpackb(viz.encoding.pack_set_animation(tracks, 30.0, play, reps))
        reference = SetAnimation(viz.encoding.meshcat_animation(tracks, 30.0), play=play,
                                 repetitions=reps).lower()
        assert ours.keys() == reference.keys()
        assert ours["options"] == reference["options"] and ours["path"] == reference["path"]
        for a, b in zip(ours["animations"], reference["animations"], strict=True):
            assert a["path"] == b["path"]
            assert a["clip"]["fps"] == b["clip"]["fps"] and a["clip"]["name"] == b["clip"]["name"]
            for ta, tb in zip(a["clip"]["tracks"], b["clip"]["tracks"], strict=True):
                assert (ta["name"], ta["type"]) == (tb["name"], tb["type"])
                assert [k["time"] for k in ta["keys"]] == [k["time"] for k in tb["keys"]]
                va = np.array([k["value"] for k in ta["keys"]])
                vb = np.array([k["value"] for k in tb["keys"]])
                np.testing.assert_allclose(va, vb, atol=1e-6)


def test_meshcat_encoder_path_gives_the_same_animation(robots, tmp_path):
    """fast_encoder=False (meshcat's Animation + set_animation) exports the same keys."""
    model, visual = robots["ur5"]
    t, q, q_ghost = _trace(model, duration=0.5)
    anims = {}
    for fast in (True, False):
        with viz.MeshcatExporter(fast_encoder=fast) as exporter:
            path = exporter.export(model, visual, t, q, tmp_path / f"{fast}.html",
                                   q_ghost=q_ghost, loop=True, play=False)
        commands = _data_commands(path.read_text(encoding="utf-8"))
        anims[fast] = next(c for c in commands if c["type"] == "set_animation")
    assert anims[True]["options"] == anims[False]["options"] == {
        "play": False, "repetitions": float("inf")}
    assert [a["path"] for a in anims[True]["animations"]] == [
        a["path"] for a in anims[False]["animations"]]
    for a, b in zip(anims[True]["animations"], anims[False]["animations"], strict=True):
        for ta, tb in zip(a["clip"]["tracks"], b["clip"]["tracks"], strict=True):
            va = np.array([k["value"] for k in ta["keys"]])
            vb = np.array([k["value"] for k in tb["keys"]])
            if ta["name"] == ".quaternion":  # q and -q: same rotation (ours keeps signs
                dots = np.abs(np.einsum("ij,ij->i", va, vb))  # continuous, meshcat w >= 0)
                np.testing.assert_allclose(dots, 1.0, atol=1e-6)
            else:
                np.testing.assert_allclose(va, vb, atol=1e-6)


def test_resampling_and_static_links(robots, tmp_path):
    """Frames at fps over [t0, tN]; links that never move get no animation track."""
    model, visual = robots["ur5"]
    t = np.linspace(2.0, 3.0, 7)  # coarse, non-zero start: resampled to 31 frames
    q = np.zeros((t.size, model.nq))
    q[:, 0] = np.linspace(0.0, 1.0, t.size)
    with viz.MeshcatExporter() as exporter:
        path = exporter.export(model, visual, t, q, tmp_path / "a.html", fps=30.0)
    anim = next(c for c in _data_commands(path.read_text()) if c["type"] == "set_animation")
    paths = {a["path"] for a in anim["animations"]}
    assert "/meshcat/robot/base_link_0" not in paths  # fixed to the world
    assert len(paths) == visual.ngeoms - 1
    keys = anim["animations"][0]["clip"]["tracks"][0]["keys"]
    assert len(keys) == 31


def test_bad_input_is_rejected(robots, tmp_path):
    model, visual = robots["ur5"]
    t, q, _ = _trace(model, duration=0.1)
    with viz.MeshcatExporter() as exporter:
        with pytest.raises(ShapeError, match="q has shape"):
            exporter.export(model, visual, t, q[:, :2], tmp_path / "x.html")
        with pytest.raises(ArgumentError, match="strictly increasing"):
            exporter.export(model, visual, t[::-1], q, tmp_path / "x.html")
        with pytest.raises(ShapeError, match="q_ghost has shape"):
            exporter.export(model, visual, t, q, tmp_path / "x.html", q_ghost=q[:-1])
        with pytest.raises(ArgumentError, match="fps"):
            exporter.export(model, visual, t, q, tmp_path / "x.html", fps=0.0)
        # ...and the exporter still works after refusing bad input.
        assert exporter.export(model, visual, t, q, tmp_path / "ok.html").is_file()
    with pytest.raises(VizError, match="not running"):
        exporter.export(model, visual, t, q, tmp_path / "y.html")
    with pytest.raises(ArgumentError, match="mesh_source"):
        viz.MeshcatExporter(mesh_source="bogus")  # type: ignore[arg-type]
    assert issubclass(VizError, GtctlcError)


def test_export_animation_html_one_call(robots, tmp_path):
    model, visual = robots["ur5"]
    t, q, q_ghost = _trace(model, duration=0.5)
    path = viz.export_animation_html(model, visual, t, q, tmp_path / "one.html",
                                     q_ghost=q_ghost, title="one call")
    assert path.is_file() and "<title>one call</title>" in path.read_text(encoding="utf-8")
    assert meshcat_servers() == []


@pytest.mark.parametrize(("mesh_source", "max_mb"), [("file", 25.0), ("triangles", 6.0)])
def test_export_size(robots, tmp_path, mesh_source, max_mb):
    """A 10 s, 30 fps UR5 animation with ghost stays within its size budget.

    (Its export time is measured in benchmarks/bench_suite.py, not asserted here.)
    """
    model, visual = robots["ur5"]
    t, q, q_ghost = _trace(model, duration=10.0)
    with viz.MeshcatExporter(mesh_source=mesh_source) as exporter:
        path = exporter.export(model, visual, t, q, tmp_path / "10s.html", q_ghost=q_ghost)
    size_mb = path.stat().st_size / 1e6
    assert size_mb < max_mb


def test_html_iframe(exported):
    pytest.importorskip("IPython")
    shown = viz.html_iframe(exported["empty"], height=300)
    assert shown.data.startswith('<div style="height:300px')
    assert "<iframe srcdoc=" in shown.data and "&lt;" not in shown.data[:200]
    assert '"' not in shown.data.split('srcdoc="', 1)[1].split('" style=', 1)[0]


def test_server_stops_after_with_block(exported):
    assert exported["server_alive_at_end_of_block"] is True  # it did serve the whole block...
    assert exported["server_proc_after"] is None  # ...and the exporter let go of it
    assert not pid_alive(exported["server_pid"])
    assert meshcat_servers() == []


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    binary = _chromium_binary()
    chromium = Chromium(binary, tmp_path_factory.mktemp("chromium-profile"))
    try:
        chromium.send("Browser.getVersion", timeout=60)
        yield chromium
    finally:
        chromium.close()


@pytest.fixture(scope="module")
def empty_render(browser, exported):
    result = _render(browser, exported["empty"])
    assert result.errors == []
    return result


def _save(name: str, png: bytes) -> Path:
    SHOTS_DIR.mkdir(parents=True, exist_ok=True)
    out = SHOTS_DIR / name
    out.write_bytes(png)
    return out


@pytest.mark.parametrize("name", ROBOTS)
def test_browser_draws_the_arm_offline(browser, exported, empty_render, robots, name):
    result = _render(browser, exported[name])
    _save(f"{name}.png", result.png)
    _save("empty.png", empty_render.png)
    assert result.errors == [], result.errors
    assert all(url.startswith(ALLOWED_SCHEMES) for url in result.requests), result.requests
    assert any(url.startswith("file:") for url in result.requests)

    model, visual = robots[name]
    assert result.probe["meshes"] == visual.ngeoms + _n_ghost(visual)  # all parsed
    assert result.probe["transparent"] == _n_ghost(visual)  # the ghost
    assert result.probe["actions"] > 0
    assert result.probe["duration"] == pytest.approx(1.5, abs=1.0 / 30.0)

    changed = _changed_fraction(_decode_png(result.png), _decode_png(empty_render.png))
    assert changed > MIN_CHANGED_FRACTION, f"only {changed:.2%} of the pixels changed"


def test_browser_empty_scene_is_just_meshcat(empty_render):
    assert empty_render.probe["meshes"] == 0 and empty_render.probe["actions"] == 0
    assert all(url.startswith(ALLOWED_SCHEMES) for url in empty_render.requests)


def test_error_detection_is_not_blind(browser, tmp_path):
    """The checks above would see a thrown error, a console.error and a network fetch."""
    page = tmp_path / "bad.html"
    page.write_text(
        "<!DOCTYPE html><html><body><script>"
        "console.error('meant to be caught');"
        "fetch('http://127.0.0.1:9/x.js').catch(() => {});"  # loopback discard port
        "setTimeout(() => { throw new Error('boom'); }, 10);"
        "</script><script src='http://127.0.0.1:9/lib.js'></script></body></html>"
    )
    result = _render(browser, page)
    assert any("boom" in e for e in result.errors), result.errors
    assert any("meant to be caught" in e for e in result.errors), result.errors
    assert any(url.startswith("http") for url in result.requests), result.requests
    assert _external_refs(page.read_text()) != []
