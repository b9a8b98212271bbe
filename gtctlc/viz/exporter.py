"""Comparison animations as HTML pages that play offline, written without a server.

:func:`export_comparison` writes one page animating several arms (one per controller)
on one timeline, with the reference pose as a translucent ghost, a legend (colour,
show/hide), labels, and a control bar (play/pause, slider, time readout, loop, speed,
fit view) that is always visible. The page holds only its scene (:mod:`gtctlc.viz.scene`:
keyframes and a small JSON spec); Meshcat's viewer, the player and the meshes are shared
scripts in ``assets/`` next to it (:mod:`gtctlc.viz.assets`), or inlined with
``standalone=True`` (one file, e.g. for notebooks). Either way the page plays from
``file://`` by double-clicking it and fetches nothing.

Many pages of one folder share one :class:`~gtctlc.viz.assets.AssetStore`::

    store = AssetStore("run/animations")
    for scenario, arms in by_scenario.items():
        export_comparison(model, visual_model, arms, f"run/animations/{scenario}.html",
                          reference=(t, q_d), title=scenario, store=store)

Units: times [s], joint positions [rad] (or [m] for prismatic joints), lengths [m].
"""

from __future__ import annotations

import html
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.errors import VizError
from gtctlc.viz.assets import AssetStore, inline_scripts, player_css, script_json
from gtctlc.viz.scene import Arm, Layout, build_scene, empty_scene
from gtctlc.viz.trajectory import check_fps

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pinocchio as pin

__all__ = ["empty_scene_html", "export_animation_html", "export_comparison"]

_MISSING = ("The animation's scripts did not load: keep the assets/ folder next to this "
            "file.")


def export_comparison(model: pin.Model, visual_model: pin.GeometryModel, arms: Sequence[Arm],
                      path: str | os.PathLike[str], *,
                      reference: tuple[np.ndarray, np.ndarray] | None = None,
                      title: str = "", subtitle: str = "", layout: Layout = "side",
                      fps: float = 30.0, loop: bool = True, autoplay: bool = True,
                      standalone: bool = False, store: AssetStore | None = None,
                      view: tuple[float, float] = (20.0, 15.0)) -> Path:
    """Write one HTML page animating several arms of one robot on one timeline.

    Args:
        model, visual_model: The robot (kinematics, visual geometry) every arm is.
        arms: One :class:`~gtctlc.viz.scene.Arm` per controller (label, t, q, colour).
        path: The page to write; parent folders are created.
        reference: (t (N,) [s], q_d (N, nq)) shown as a translucent ghost labelled
            "reference (q_d)" (on every arm side by side, once in overlay), or None.
        title, subtitle: The legend's heading and the line under it.
        layout: ``"side"`` (a row of arms) or ``"overlay"`` (all in one place).
        fps: Frames per second of the keyframes [frames/s].
        loop, autoplay: Repeat forever; start playing when the page opens.
        standalone: Inline the viewer, the player and the meshes (one file, ~1 MB for
            the PUMA, ~8 MB for the UR5) instead of sharing ``assets/`` next to it.
        store: The folder's shared assets (default: a new store for the page's folder).
        view: Camera azimuth off the row's normal and elevation [deg]; the distance is
            fitted to the animation's bounding box in the browser.

    Returns:
        The written page.

    Raises:
        ShapeError, ArgumentError: bad shapes, non-finite or unordered times, bad fps,
            layout or colour, no arm.
        RobotError: nothing in the visual model can be drawn.
        VizError: meshcat (the viewer script's carrier) is not installed.
    """
    out = Path(path)
    fps = check_fps(fps)
    store = store if store is not None else AssetStore(out.parent)
    spec, geometries = build_scene(model, visual_model, arms, reference=reference,
                                   cache=store.geometry, fps=fps, layout=layout, view=view)
    spec.update(title=title, subtitle=subtitle, loop=bool(loop), autoplay=bool(autoplay))
    return _write_page(out, spec, model.name, geometries, store, standalone)


def empty_scene_html(path: str | os.PathLike[str], *, title: str = "",
                     standalone: bool = False) -> Path:
    """Write a page made like the animations with nothing in it (grid and background).

    Args:
        path: The page to write.
        title: Its legend heading and page title.
        standalone: Inline the scripts (see :func:`export_comparison`).
    """
    out = Path(path)
    spec = {**empty_scene(), "title": title, "subtitle": "", "loop": True, "autoplay": False}
    return _write_page(out, spec, "empty", {}, AssetStore(out.parent), standalone)


def export_animation_html(model: pin.Model, visual_model: pin.GeometryModel, t: np.ndarray,
                          q: np.ndarray, path: str | os.PathLike[str], *,
                          q_ghost: np.ndarray | None = None, fps: float = 30.0,
                          title: str = "", label: str = "arm", standalone: bool = True,
                          loop: bool = True) -> Path:
    """Write one joint trajectory as a page (standalone by default): one arm, one ghost.

    Args:
        model, visual_model: The arm's kinematics and visual geometry.
        t: Sample times (N,) [s].
        q: Joint positions (N, nq) [rad or m].
        path: The page to write.
        q_ghost: Desired joint positions (N, nq), drawn as the reference ghost, or None.
        fps: Frames per second [frames/s].
        title: The legend's heading and the page title.
        label: The arm's name in the legend.
        standalone: One self-contained file (True) or shared ``assets/`` next to it.
        loop: Repeat forever.

    Returns:
        The written page.
    """
    reference = None if q_ghost is None else (t, q_ghost)
    return export_comparison(model, visual_model, [Arm(label, t, q)], path,
                             reference=reference, title=title, fps=fps, loop=loop,
                             standalone=standalone)


def _write_page(out: Path, spec: dict, robot: str, geometries: dict[str, dict],
                store: AssetStore, standalone: bool) -> Path:
    if standalone:
        texts, lib = inline_scripts(robot, geometries)
        if any("</script" in text.lower() for text in texts):
            raise VizError("a script to inline contains '</script'; write the page with "
                           "standalone=False")
        scripts = "".join(f"<script>{text}</script>\n" for text in texts)
    else:
        srcs, lib = store.scripts(robot, geometries)
        scripts = "".join(f'<script src="{html.escape(src)}"></script>\n' for src in srcs)
    spec["geometries"] = [[lib, uuid] for uuid in spec["geometries"]]
    missing = html.escape(_MISSING).replace("'", "\\'")
    page = (
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
        f"<title>{html.escape(spec['title'] or 'gtctlc animation')}</title>\n"
        f"<style>{player_css()}</style></head><body>\n"
        "<div id=\"meshcat-pane\"></div>\n"
        "<noscript>This animation needs JavaScript.</noscript>\n"
        f"{scripts}"
        "<script>\nif (window.GTCTLC_PLAYER) GTCTLC_PLAYER.start("
        f"{script_json(spec)});\nelse document.body.insertAdjacentHTML('beforeend', "
        f"'<p id=\"gtctlc-missing\">{missing}</p>');\n</script>\n</body></html>\n"
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page, encoding="utf-8")
    return out
