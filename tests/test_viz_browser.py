"""Comparison animations in headless Chromium, network off: they load, draw and play.

A page passes when, opened from ``file://`` with the network emulated offline, it
raises nothing, logs no error, asks only for files next to it, its player says ready,
its scene holds every arm and ghost with one geometry object per mesh, the control bar
seeks, plays, pauses and loops, and the camera frames the whole animation. Screenshots
(PUMA only: software WebGL draws the UR5's 1.25 M triangles slowly) must differ from
the empty scene and between two times, and a standalone page must draw the same pixels
as one that shares assets/. Without a chromium binary these tests skip, unless
GTCTLC_REQUIRE_BROWSER=1.
"""

from __future__ import annotations

import shutil

import pytest

pin = pytest.importorskip("pinocchio")

from gtctlc.viz import Arm, AssetStore, empty_scene_html, export_comparison  # noqa: E402

from browser import (  # noqa: E402
    ALLOWED_SCHEMES,
    MIN_CHANGED_FRACTION,
    Page,
    changed_fraction,
    decode_png,
    open_animation,
)
from conftest import step_lags as lags  # noqa: E402
from conftest import ur5_models  # noqa: E402

#: Where the camera would put the animation's box, in normalised device coordinates.
PROJECTED_BOX = """(() => {
  const [lo, hi] = window.gtctlcSpec.camera.bbox, cam = viewer.camera;
  cam.updateMatrixWorld();
  const xs = [], ys = [];
  for (const x of [lo[0], hi[0]]) for (const y of [lo[1], hi[1]]) for (const z of [lo[2], hi[2]]) {
    const v = new MeshCat.THREE.Vector3(x, z, -y).project(cam); xs.push(v.x); ys.push(v.y);
  }
  return [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
})()"""
SCENE = """(() => { let meshes = 0, transparent = 0; const geoms = new Set();
  viewer.scene.traverse(o => { if (o.isMesh && o.name.match(/^a\\d+g\\d+m$/)) { meshes++;
    geoms.add(o.geometry.uuid); if (o.material.transparent) transparent++; } });
  return {meshes, transparent, geometries: geoms.size,
          actions: viewer.animator.actions.length, duration: gtctlc.duration}; })()"""


@pytest.fixture(scope="module")
def puma_pages(puma, tmp_path_factory):
    folder = tmp_path_factory.mktemp("puma")
    t, q_d, qs = lags(puma.model, 6, duration=1.0)
    arms = [Arm(f"C{i}", t, q) for i, q in enumerate(qs)]
    store = AssetStore(folder)
    pages = {"side": export_comparison(puma.model, puma.visual_model, arms,
                                       folder / "step.html", reference=(t, q_d), store=store,
                                       title="PUMA: step"),
             "standalone": export_comparison(puma.model, puma.visual_model, arms,
                                             folder / "standalone.html", reference=(t, q_d),
                                             standalone=True, title="PUMA: step"),
             "one": export_comparison(puma.model, puma.visual_model, arms[:1],
                                      folder / "one.html", reference=(t, q_d), store=store),
             "empty": empty_scene_html(folder / "empty.html")}
    return folder, pages


def _spec_global(page: Page) -> None:
    """Keep the spec the page started with, for the projection check."""
    page.evaluate("window.gtctlcSpec = JSON.parse(document.scripts[document.scripts.length-1]"
                  ".textContent.match(/start\\((\\{.*\\})\\);\\nelse/s)[1])")


def _clean(page: Page, folder) -> None:
    assert page.errors() == []
    requests = page.requests()
    assert requests and all(u.startswith(ALLOWED_SCHEMES) for u in requests), requests
    assert all(u.startswith(folder.resolve().as_uri()) for u in requests
               if u.startswith("file:")), requests


def _seek_with_slider(page: Page, t: float) -> None:
    page.evaluate(f"""(() => {{ const s = document.getElementById('gtctlc-slider');
        s.value = String({t}); s.dispatchEvent(new Event('input'));
        s.dispatchEvent(new Event('change')); }})()""")


def _framed(page: Page, fill: float) -> None:
    x0, x1, y0, y1 = page.evaluate(PROJECTED_BOX)
    assert -1.0 <= x0 < x1 <= 1.0 and -1.0 <= y0 < y1 <= 1.0, (x0, x1, y0, y1)
    assert max(x1 - x0, y1 - y0) / 2 > fill, (x0, x1, y0, y1)  # fills the view


def test_puma_comparison_draws_plays_seeks_and_loops(browser, puma, puma_pages):
    folder, pages = puma_pages
    empty = Page(browser, pages["empty"])
    empty.wait_for("window.gtctlc && window.gtctlc.ready")
    empty_png = decode_png(empty.screenshot())
    assert empty.errors() == []
    empty.close()
    page = open_animation(browser, pages["side"])
    # it plays on its own; paused, each call below need not wait for a frame to be drawn
    assert page.evaluate("gtctlc.playing() && (gtctlc.pause(), true)")
    _spec_global(page)
    scene = page.evaluate(SCENE)
    n_geoms = puma.visual_model.ngeoms
    moving = sum(g.parentJoint != 0 for g in puma.visual_model.geometryObjects)
    assert scene["meshes"] == 6 * (n_geoms + moving) and scene["transparent"] == 6 * moving
    assert scene["geometries"] <= n_geoms  # one geometry object per shape, shared by all
    assert scene["actions"] == 1 and scene["duration"] == pytest.approx(1.0, abs=1e-6)
    assert page.evaluate("document.getElementById('gtctlc-bar').getBoundingClientRect()"
                         ".bottom") <= 600  # the controls are on screen, not in a menu
    _framed(page, 0.6)
    page.evaluate("gtctlc.pause(); gtctlc.seek(0)")
    at_0 = decode_png(page.screenshot())
    assert changed_fraction(at_0, empty_png) > MIN_CHANGED_FRACTION  # the arms are drawn
    _seek_with_slider(page, 0.5)
    assert page.evaluate("gtctlc.time()") == pytest.approx(0.5, abs=1e-6)
    assert page.evaluate("document.getElementById('gtctlc-time').textContent") == \
        "t = 0.50 s / 1.00 s"
    assert changed_fraction(decode_png(page.screenshot()), at_0) > MIN_CHANGED_FRACTION
    page.evaluate("document.getElementById('gtctlc-play').click()")
    start = page.evaluate("gtctlc.time()")
    page.wait_for(f"gtctlc.playing() && gtctlc.time() !== {start}", timeout=30)
    page.evaluate("document.getElementById('gtctlc-play').click()")
    held = page.evaluate("gtctlc.time()")
    browser.pump(0.4)
    assert page.evaluate("gtctlc.time()") == held and not page.evaluate("gtctlc.playing()")
    page.evaluate("gtctlc.seek(0.9); gtctlc.play()")  # past the end, it starts again
    page.wait_for("gtctlc.playing() && gtctlc.time() < 0.9", timeout=30)
    legend = page.evaluate("document.getElementById('gtctlc-legend').innerText")
    assert all(f"C{i}" in legend for i in range(6)) and "reference (q_d)" in legend
    _clean(page, folder)
    page.close()


def test_standalone_page_draws_the_same_pixels(browser, puma_pages):
    folder, pages = puma_pages
    shots = []
    for name in ("side", "standalone"):
        page = open_animation(browser, pages[name], paused=True)
        page.evaluate("gtctlc.seek(0.3)")
        shots.append(decode_png(page.screenshot()))
        _clean(page, folder)
        page.close()
    assert changed_fraction(*shots) == 0.0


def test_one_arm_is_drawn_framed_and_scrubs(browser, puma, puma_pages):
    """A page of a single run (--per-run-animations): one arm, its ghost, its legend."""
    folder, pages = puma_pages
    page = open_animation(browser, pages["one"], paused=True)
    _spec_global(page)
    scene = page.evaluate(SCENE)
    moving = sum(g.parentJoint != 0 for g in puma.visual_model.geometryObjects)
    assert scene["meshes"] == puma.visual_model.ngeoms + moving
    assert scene["transparent"] == moving  # the reference's ghost
    legend = page.evaluate("document.getElementById('gtctlc-legend').innerText")
    assert "C0" in legend and "C1" not in legend and "reference (q_d)" in legend
    _framed(page, 0.6)
    _seek_with_slider(page, 0.3)
    assert page.evaluate("gtctlc.time()") == pytest.approx(0.3, abs=1e-6)
    _clean(page, folder)
    page.close()


def test_a_page_without_its_assets_says_so(browser, puma_pages, tmp_path):
    _, pages = puma_pages
    alone = tmp_path / "step.html"
    shutil.copy(pages["side"], alone)
    page = Page(browser, alone)
    text = page.wait_for("document.readyState === 'complete' && "
                         "document.getElementById('gtctlc-missing') && "
                         "document.getElementById('gtctlc-missing').innerText")
    assert "keep the assets/ folder next to this file" in text
    page.close()


def test_ur5_is_framed_and_scrubs(browser, tmp_path):
    """The UR5 (small in the old pages): its box fills the view; JS state only (one arm
    on a page: the PUMA's test_one_arm_is_drawn_framed_and_scrubs)."""
    model, visual = ur5_models()
    t, q_d, qs = lags(model, 2, duration=1.0)
    store = AssetStore(tmp_path)
    arms = [Arm("CTC", t, qs[0]), Arm("SMC", t, qs[1])]
    export_comparison(model, visual, arms, tmp_path / "two.html", reference=(t, q_d),
                      store=store)
    page = open_animation(browser, tmp_path / "two.html", width=400, height=300, timeout=300,
                          paused=True)
    _spec_global(page)
    scene = page.evaluate(SCENE)
    assert scene["geometries"] == len({g.meshPath for g in visual.geometryObjects})
    moving = sum(g.parentJoint != 0 for g in visual.geometryObjects)
    assert scene["meshes"] == len(arms) * (visual.ngeoms + moving)
    _framed(page, 0.6)
    assert not page.evaluate("gtctlc.playing()")
    _seek_with_slider(page, 0.3)  # on the slider's 1/30 s steps
    assert page.evaluate("gtctlc.time()") == pytest.approx(0.3, abs=1e-6)
    _clean(page, tmp_path)
    page.close()


def test_error_detection_is_not_blind(browser, tmp_path):
    """The checks above would see a thrown error, a console.error and a network fetch."""
    bad = tmp_path / "bad.html"
    bad.write_text(
        "<!DOCTYPE html><html><body><script>"
        "console.error('meant to be caught');"
        "fetch('http://127.0.0.1:9/x.js').catch(() => {});"  # loopback discard port
        "setTimeout(() => { throw new Error('boom'); }, 10);"
        "</script><script src='http://127.0.0.1:9/lib.js'></script></body></html>"
    )
    page = Page(browser, bad)
    page.wait_for("document.readyState === 'complete'")
    browser.pump(0.5)
    errors = page.errors()
    assert any("boom" in e for e in errors) and any("meant to be caught" in e for e in errors)
    assert any(u.startswith("http") for u in page.requests())
    page.close()
