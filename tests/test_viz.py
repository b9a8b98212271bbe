"""Comparison animations: the page's files and scene, checked against Pinocchio and coal.

The pages' JavaScript is exercised in headless Chromium by tests/test_viz_browser.py;
here the Python side: what is written where (each viewer, player and mesh once), the
keyframes (against forward kinematics computed here), the layout and camera box
(against the meshes' own vertices), the reference ghost, standalone pages, bad input.
"""

from __future__ import annotations

import base64
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from gtctlc import viz  # noqa: E402
from gtctlc.errors import ArgumentError, RobotError, ShapeError  # noqa: E402
from gtctlc.viz import Arm, AssetStore, export_comparison  # noqa: E402
from gtctlc.viz.assets import viewer_file  # noqa: E402

from conftest import step_lags as lags  # noqa: E402
from conftest import ur5_models  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------------- models
@pytest.fixture(scope="module")
def ur5():
    return ur5_models()


def page_spec(page: Path) -> dict:
    """The JSON the page hands to GTCTLC_PLAYER.start."""
    found = re.search(r"GTCTLC_PLAYER\.start\((\{.*\})\);\nelse", page.read_text())
    assert found, "no GTCTLC_PLAYER.start(...) in the page"
    return json.loads(found.group(1))


def libraries(text: str) -> list[dict[str, dict]]:
    """The geometry libraries (uuid → three.js JSON) a script or page defines."""
    return [json.loads(body) for body in re.findall(
        r'\(window\.GTCTLC_LIB=window\.GTCTLC_LIB\|\|\{\}\)\["[^"]+"\]=(\{.*\});$', text,
        flags=re.M)]


def stored_copies(lib: dict[str, dict], mesh: str) -> int:
    """How many geometries of a library hold this mesh file's content."""
    return sum(g.get("data") == Path(mesh).read_text() for g in lib.values())


def keyframes(spec: dict) -> np.ndarray:
    """(tracks, F, 7) keyframes decoded from the page."""
    raw = np.frombuffer(base64.b64decode(spec["keys"]), dtype="<f4")
    F = spec["n_frames"]
    blocks = raw.reshape(-1, 7 * F)
    return np.concatenate([blocks[:, :3 * F].reshape(-1, F, 3),
                           blocks[:, 3 * F:].reshape(-1, F, 4)], axis=2)


def external_refs(page: str) -> list[str]:
    """http(s)/ws(s)/protocol-relative URLs a page could load."""
    return re.findall(r"""(?:src|href)\s*=\s*["']?\s*((?:https?:|wss?:)?//[^"'\s>]+)""",
                      page, flags=re.IGNORECASE)


@pytest.fixture(scope="module")
def ur5_pages(ur5, tmp_path_factory):
    """A six-arm comparison and a one-arm page sharing one assets folder."""
    model, visual = ur5
    folder = tmp_path_factory.mktemp("anim")
    t, q_d, qs = lags(model, 6)
    store = AssetStore(folder)
    arms = [Arm(f"C{i}", t, q, color=c) for i, (q, c) in
            enumerate(zip(qs, viz.scene.DEFAULT_COLORS, strict=False))]
    side = export_comparison(model, visual, arms, folder / "step.html", reference=(t, q_d),
                             title="ur5 <step> & co", store=store)
    one = export_comparison(model, visual, arms[:1], folder / "step-C0.html",
                            reference=(t, q_d), store=store)
    return {"folder": folder, "side": side, "one": one, "t": t, "q_d": q_d, "qs": qs}


# ---------------------------------------------------------------------------- files
def test_assets_are_stored_once_and_the_page_loads_only_them(ur5, ur5_pages):
    folder = ur5_pages["folder"]
    assets = sorted(p.name for p in (folder / "assets").iterdir())
    version, bundle = viewer_file()
    assert f"meshcat-{version}.min.js" in assets
    assert (folder / "assets" / f"meshcat-{version}.min.js").read_bytes() == bundle.read_bytes()
    assert len([a for a in assets if a.startswith("gtctlc-player-")]) == 1
    assert len([a for a in assets if a.startswith("geometry-")]) == 1  # both pages: one
    for page in (ur5_pages["side"], ur5_pages["one"]):
        text = page.read_text()
        srcs = re.findall(r'<script src="([^"]+)"', text)
        assert len(srcs) == 3 and all((folder / s).is_file() for s in srcs), srcs
        assert external_refs(text) == [] and "fetch(" not in text
    assert "<title>ur5 &lt;step&gt; &amp; co</title>" in ur5_pages["side"].read_text()


def test_each_mesh_file_is_stored_once_for_every_arm_and_ghost(ur5, ur5_pages):
    model, visual = ur5
    lib_file = next((ur5_pages["folder"] / "assets").glob("geometry-*.js")).read_text()
    (lib,) = libraries(lib_file)
    meshes = {g.meshPath for g in visual.geometryObjects}
    for mesh in meshes:
        assert stored_copies(lib, mesh) == 1, mesh
    total = sum(Path(m).stat().st_size for m in meshes)
    assert total <= len(lib_file) < 1.05 * total  # the meshes and little else
    spec = page_spec(ur5_pages["side"])
    uuids = {uuid for _, uuid in spec["geometries"]}
    used = {lk["geometry"] for arm in spec["arms"] for lk in arm["links"]}
    assert used == uuids and len(uuids) == len(meshes)
    assert len(spec["arms"]) == 12  # six arms, six ghosts (side by side)


def test_standalone_page_inlines_everything(ur5, tmp_path):
    model, visual = ur5
    t, q_d, qs = lags(model, 2, duration=0.2)
    page = export_comparison(model, visual, [Arm("a", t, qs[0]), Arm("b", t, qs[1])],
                             tmp_path / "one.html", reference=(t, q_d), standalone=True)
    text = page.read_text()
    assert not re.search(r"<script[^>]*\bsrc\s*=", text) and external_refs(text) == []
    bundle = viewer_file()[1].read_text()
    assert bundle[:2000] in text and bundle[-2000:] in text
    assert not (tmp_path / "assets").exists()
    (lib,) = libraries(text)
    for geom in visual.geometryObjects:
        assert stored_copies(lib, geom.meshPath) == 1


# ---------------------------------------------------------------------------- scene
def test_keyframes_follow_forward_kinematics(ur5, ur5_pages):
    """Each moving node's keys are its geometry's world pose at the frame times, with q
    interpolated linearly here and posed by oMi · placement (not the exporter's path)."""
    model, visual = ur5
    spec, keys = page_spec(ur5_pages["side"]), keyframes(page_spec(ur5_pages["side"]))
    t, q = ur5_pages["t"], ur5_pages["qs"][2]
    frames = np.arange(spec["n_frames"]) / spec["fps"]
    assert spec["n_frames"] == int(np.floor(t[-1] * 30.0 + 1e-9)) + 1 == 31
    data = model.createData()
    links = spec["arms"][2]["links"]
    assert len(links) == visual.ngeoms
    static = [k for k, lk in enumerate(links) if lk["track"] is None]
    assert [visual.geometryObjects[k].parentJoint for k in static] == [0]  # the base only
    for f in (0, 7, 30):
        qf = np.array([np.interp(frames[f], t, q[:, j]) for j in range(model.nq)])
        pin.forwardKinematics(model, data, qf)
        for k, lk in enumerate(links):
            if lk["track"] is None:
                continue
            geom = visual.geometryObjects[k]
            want = data.oMi[geom.parentJoint] * geom.placement
            got = keys[lk["track"], f].astype(float)
            np.testing.assert_allclose(got[:3], want.translation, atol=2e-6)
            rot = pin.Quaternion(*(float(x) for x in got[[6, 3, 4, 5]])).normalized().matrix()
            np.testing.assert_allclose(rot, want.rotation, atol=2e-6)


def _world_vertices(model, visual, q) -> np.ndarray:
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    points = []
    for geom in visual.geometryObjects:
        pose = data.oMi[geom.parentJoint] * geom.placement
        v = np.asarray(geom.geometry.vertices())
        points.append(v @ pose.rotation.T + pose.translation)
    return np.concatenate(points)


def test_side_by_side_offsets_and_camera_box_hold_every_vertex(ur5, ur5_pages):
    """Arms in a row, one box width apart; the camera's box holds every mesh vertex of
    every arm and ghost at every tenth frame, and is not much larger than they are."""
    model, visual = ur5
    spec = page_spec(ur5_pages["side"])
    offsets = np.array([arm["offset"] for arm in spec["arms"][:6]])
    axis = int(np.argmax(np.ptp(offsets, axis=0)))
    steps = np.diff(offsets[:, axis])
    assert np.allclose(steps, steps[0]) and steps[0] > 0.3  # a UR5 is ~0.8 m wide
    assert np.allclose(np.delete(offsets, axis, axis=1), 0.0)
    np.testing.assert_allclose(offsets.mean(axis=0), 0.0, atol=1e-12)  # centred
    box = np.array(spec["camera"]["bbox"])
    qs, q_d = ur5_pages["qs"], ur5_pages["q_d"]
    seen = []
    for f in range(0, 31, 10):
        k = int(round(f / 30 / 1e-3))
        for arm, q in zip(spec["arms"][:6], qs, strict=True):
            seen.append(_world_vertices(model, visual, q[k]) + arm["offset"])
        seen.append(_world_vertices(model, visual, q_d[k]) + spec["arms"][6]["offset"])
    pts = np.concatenate(seen)
    assert np.all(pts >= box[0] - 1e-6) and np.all(pts <= box[1] + 1e-6)
    assert np.all(box[1] - box[0] <= 1.3 * np.ptp(pts, axis=0) + 0.05)


def test_the_reference_is_a_translucent_ghost_with_a_label(ur5, ur5_pages):
    model, visual = ur5
    spec = page_spec(ur5_pages["side"])
    ghosts = [a for a in spec["arms"] if a["label"] == viz.REFERENCE_LABEL]
    assert len(ghosts) == 6 and [g["offset"] for g in ghosts] == [
        a["offset"] for a in spec["arms"][:6]]
    moving = sum(g.parentJoint != 0 for g in visual.geometryObjects)
    materials = {m["uuid"]: m for m in spec["materials"]}
    for ghost in ghosts:
        assert len(ghost["links"]) == moving  # links fixed to the world left out
        for lk in ghost["links"]:
            m = materials[lk["material"]]
            assert m["transparent"] and 0.2 <= m["opacity"] <= 0.5 and not m["depthWrite"]
    colours = {materials[a["links"][0]["material"]]["color"] for a in spec["arms"][:6]}
    assert len(colours) == 6 and int(viz.scene.REFERENCE_COLOR[1:], 16) not in colours
    legend = [row["label"] for row in spec["legend"]]
    assert legend == ["C0", "C1", "C2", "C3", "C4", "C5", viz.REFERENCE_LABEL]
    assert [tag["text"] for tag in spec["tags"]][-1] == viz.REFERENCE_LABEL
    # overlay: one ghost, and the arms at one place
    t, q_d, qs = lags(model, 3, duration=0.1)
    page = export_comparison(model, visual, [Arm(str(i), t, q) for i, q in enumerate(qs)],
                             ur5_pages["folder"] / "overlay.html", reference=(t, q_d),
                             layout="overlay")
    overlay = page_spec(page)
    assert [a["offset"] for a in overlay["arms"]] == [[0.0, 0.0, 0.0]] * 4
    assert sum(a["label"] == viz.REFERENCE_LABEL for a in overlay["arms"]) == 1


def test_a_run_that_stopped_early_holds_its_last_pose(ur5, tmp_path):
    model, visual = ur5
    t, q_d, qs = lags(model, 2, duration=1.0)
    short = Arm("diverged", t[:400], qs[1][:400], note="diverged at 0.4 s")
    page = export_comparison(model, visual, [Arm("ok", t, qs[0]), short], tmp_path / "a.html",
                             reference=(t, q_d))
    spec = page_spec(page)
    keys = keyframes(spec)
    assert spec["n_frames"] == 31  # the longest run's timeline
    track = spec["arms"][1]["links"][3]["track"]
    last = int(np.floor(0.399 * 30))
    np.testing.assert_array_equal(keys[track, last + 1:], np.repeat(keys[track, -1:],
                                                                  30 - last, axis=0))
    assert spec["legend"][1]["note"] == "diverged at 0.4 s"


def test_primitives_keep_their_own_shapes(puma, tmp_path):
    """The PUMA's links are boxes and cylinders: each lowered to its own dimensions
    (geometries cached by id() once all came out as the base box)."""
    import coal

    visual = puma.visual_model
    cache = viz.geometry.GeometryCache()
    for geom in visual.geometryObjects:
        lowered = cache.get(geom)
        shape = geom.geometry
        if isinstance(shape, coal.Box):
            want = 2 * np.asarray(shape.halfSide)
            got = [lowered.payload[k] for k in ("width", "height", "depth")]
            np.testing.assert_allclose(got, want)
        elif isinstance(shape, coal.Sphere):
            assert lowered.payload["radius"] == pytest.approx(shape.radius)
        elif isinstance(shape, coal.Cylinder):
            assert lowered.payload["radiusTop"] == pytest.approx(shape.radius)
            assert lowered.payload["height"] == pytest.approx(2 * shape.halfLength)
            # three.js cylinders run along y: the matrix turns y onto z
            np.testing.assert_allclose(lowered.intrinsic[:3, 1], [0, 0, 1], atol=1e-12)
        np.testing.assert_allclose(lowered.box[1] - lowered.box[0],
                                   2 * np.abs(np.asarray(_half_extent(shape))), rtol=1e-9)
    uuids = [cache.get(g).uuid for g in visual.geometryObjects]
    payloads = {cache.get(g).uuid: json.dumps(cache.get(g).payload, sort_keys=True)
                for g in visual.geometryObjects}
    assert len(set(payloads.values())) == len(set(uuids))  # equal shapes, equal uuids


def _half_extent(shape) -> np.ndarray:
    import coal

    if isinstance(shape, coal.Box):
        return np.asarray(shape.halfSide)
    if isinstance(shape, coal.Sphere):
        return np.full(3, shape.radius)
    return np.array([shape.radius, shape.radius, shape.halfLength])


@pytest.mark.parametrize(("change", "error", "match"), [
    ({"q": "narrow"}, ShapeError, "q has shape"),
    ({"t": "reversed"}, ArgumentError, "strictly increasing"),
    ({"q": "nan"}, ArgumentError, "NaN"),
    ({"fps": 0.0}, ArgumentError, "fps"),
    ({"layout": "grid"}, ArgumentError, "layout='grid'"),
    ({"color": "blue"}, ArgumentError, "color='blue'"),
    ({"arms": []}, ArgumentError, "no arm"),
    ({"reference": "short"}, ShapeError, "q_d has shape"),
])
def test_bad_input_is_rejected(puma, tmp_path, change, error, match):
    model, visual = puma.model, puma.visual_model
    t, q_d, (q,) = lags(model, 1, duration=0.1)
    q = {"narrow": q[:, :2], "nan": np.where(t[:, None] > 0.05, np.nan, q)}.get(
        change.get("q"), q)
    t_arm = t[::-1] if change.get("t") == "reversed" else t
    arms = change.get("arms", [Arm("a", t_arm, q, color=change.get("color"))])
    reference = (t, q_d[:-1]) if change.get("reference") == "short" else (t, q_d)
    with pytest.raises(error, match=match):
        export_comparison(model, visual, arms, tmp_path / "x.html", reference=reference,
                          fps=change.get("fps", 30.0), layout=change.get("layout", "side"))
    assert not (tmp_path / "x.html").exists()


def test_a_visual_model_with_nothing_drawable_is_a_robot_error(puma, tmp_path):
    t, q_d, (q,) = lags(puma.model, 1, duration=0.1)
    with pytest.raises(RobotError, match="can be drawn"):
        export_comparison(puma.model, pin.GeometryModel(), [Arm("a", t, q)],
                          tmp_path / "x.html")


def test_html_iframe_escapes_the_page(ur5_pages):
    pytest.importorskip("IPython")
    shown = viz.html_iframe(ur5_pages["one"], height=300)
    assert shown.data.startswith('<div style="height:300px')
    srcdoc = shown.data.split('srcdoc="', 1)[1].split('" style=', 1)[0]
    assert '"' not in srcdoc and "&quot;" in srcdoc


def test_import_is_lazy():
    code = ("import sys, gtctlc.viz; "
            "bad = [m for m in ('meshcat', 'pinocchio', 'zmq', 'IPython') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr


def test_no_meshcat_import(tmp_path):
    """Writing a page never imports meshcat (its viewer JS is only read as a file)."""
    code = ("import sys, numpy as np, pinocchio as pin, gtctlc.viz as v; "
            "m = pin.buildSampleModelManipulator(); "
            "g = pin.buildSampleGeometryModelManipulator(m); "
            "t = np.linspace(0, 1, 11); q = np.zeros((11, m.nq)); "
            f"v.export_comparison(m, g, [v.Arm('a', t, q)], {str(tmp_path / 'a.html')!r}); "
            "sys.exit(1 if 'meshcat' in sys.modules else 0)")
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert (tmp_path / "a.html").is_file()
