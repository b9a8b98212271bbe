"""The scripts a comparison page loads, each stored once per animations/ folder.

A page loads three classic scripts (``<script src>`` works from ``file://``, unlike
fetch, XHR or ES modules) from ``assets/`` next to it::

    assets/meshcat-<version>.min.js       Meshcat's viewer, verbatim (and its LICENSE)
    assets/gtctlc-player-<hash>.js        builds the scene, the legend and the controls
    assets/geometry-<robot>-<hash>.js     every mesh and primitive the pages use, once

Names carry a version or a content hash, so a file is never rewritten and a page always
finds the asset it was written with. A standalone page inlines the same three texts.
The viewer is read from the installed meshcat package without importing it.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import importlib.resources
import importlib.util
import json
import re
import shutil
from collections.abc import Callable
from functools import cache
from pathlib import Path

from gtctlc.errors import VizError
from gtctlc.viz.geometry import GeometryCache, MeshSource

__all__ = ["AssetStore", "PLAYER_CSS", "library_script", "player_css", "player_js",
           "viewer_file"]

ASSETS = "assets"
PLAYER_CSS = "player.css"


@cache
def viewer_file() -> tuple[str, Path]:
    """(meshcat's version, the path of its viewer bundle ``main.min.js``)."""
    spec = importlib.util.find_spec("meshcat")  # finds the package without importing it
    if spec is None or not spec.submodule_search_locations:
        raise VizError("the meshcat package is not installed (pip install meshcat); its "
                       "viewer script is needed for animations")
    bundle = Path(next(iter(spec.submodule_search_locations))) / "viewer" / "dist" / "main.min.js"
    if not bundle.is_file():
        raise VizError(f"meshcat's viewer script is missing: {str(bundle)!r}")
    return importlib.metadata.version("meshcat"), bundle


def _static(name: str) -> str:
    return (importlib.resources.files("gtctlc.viz") / "static" / name).read_text(
        encoding="utf-8")


@cache
def player_js() -> str:
    """The player's JavaScript (package data ``gtctlc/viz/static/player.js``)."""
    return _static("player.js")


@cache
def player_css() -> str:
    """The legend's, labels' and control bar's style (``static/player.css``)."""
    return _static(PLAYER_CSS)


def script_json(obj: object) -> str:
    """JSON that is safe inside ``<script>``: no ``</`` and no U+2028/U+2029."""
    text = json.dumps(obj, separators=(",", ":"), allow_nan=False)
    return text.replace("</", "<\\/").replace("\u2028", "\\u2028").replace("\u2029", "\\u2029")


def library_script(library_id: str, geometries: dict[str, dict]) -> str:
    """The JS that adds a geometry library (uuid → three.js JSON) to ``GTCTLC_LIB``."""
    return (f"(window.GTCTLC_LIB=window.GTCTLC_LIB||{{}})[{json.dumps(library_id)}]="
            f"{script_json(geometries)};\n")


def library_id(robot: str, uuids: list[str]) -> str:
    """``geometry-<robot>-<hash of the uuids>``: one library per set of geometries."""
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", robot) or "robot"
    digest = hashlib.sha1(" ".join(sorted(uuids)).encode()).hexdigest()[:10]
    return f"geometry-{safe}-{digest}"


class AssetStore:
    """The shared scripts of one animations/ folder; each written at most once.

    Args:
        folder: The folder holding the pages; scripts go to ``folder/assets``.
        mesh_source: How meshes are stored (see :func:`gtctlc.viz.geometry.lower_geometry`).

    Attributes:
        geometry: The lowered geometries, each mesh file read once for all pages.
    """

    def __init__(self, folder: str | Path, mesh_source: MeshSource = "file") -> None:
        self.folder = Path(folder)
        self.geometry = GeometryCache(mesh_source)
        self._written: set[str] = set()

    def scripts(self, robot: str, geometries: dict[str, dict]) -> tuple[list[str], str]:
        """Write (once) the viewer, the player and the page's geometry library.

        Returns:
            (the scripts' paths relative to the folder, in load order; the library id).
        """
        version, bundle = viewer_file()
        viewer = f"meshcat-{version}.min.js"
        self._copy(bundle, viewer)
        license_file = bundle.with_name("main.min.js.LICENSE.txt")
        if license_file.is_file():
            self._copy(license_file, f"{viewer}.LICENSE.txt")
        player = player_js()
        player_name = f"gtctlc-player-{hashlib.sha1(player.encode()).hexdigest()[:10]}.js"
        self._write(player_name, lambda: player)
        lib = library_id(robot, list(geometries))
        self._write(f"{lib}.js", lambda: library_script(lib, geometries))
        return [f"{ASSETS}/{name}" for name in (viewer, player_name, f"{lib}.js")], lib

    def _copy(self, src: Path, name: str) -> None:
        dest = self.folder / ASSETS / name
        if name not in self._written and not (
                dest.is_file() and dest.stat().st_size == src.stat().st_size):
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, dest)
        self._written.add(name)

    def _write(self, name: str, text: Callable[[], str]) -> None:
        dest = self.folder / ASSETS / name
        if name not in self._written and not dest.is_file():  # content-addressed names
            dest.parent.mkdir(parents=True, exist_ok=True)
            dest.write_text(text(), encoding="utf-8")
        self._written.add(name)


def inline_scripts(robot: str, geometries: dict[str, dict]) -> tuple[list[str], str]:
    """The texts of the three scripts, for a standalone page, and the library id."""
    lib = library_id(robot, list(geometries))
    _, bundle = viewer_file()
    return [bundle.read_text(encoding="utf-8"), player_js(),
            library_script(lib, geometries)], lib
