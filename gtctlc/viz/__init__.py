"""Animations that compare controllers: offline HTML pages built on Meshcat's viewer.

* :mod:`~gtctlc.viz.exporter`: :func:`export_comparison` (one page, several arms on one
  timeline), :func:`export_animation_html` (one trajectory), :func:`empty_scene_html`.
* :mod:`~gtctlc.viz.scene`: :class:`Arm`, and the page's scene (layout, camera, legend).
* :mod:`~gtctlc.viz.assets`: :class:`AssetStore`, the viewer, player and meshes stored
  once per folder.
* :mod:`~gtctlc.viz.geometry`: visual geometries as three.js JSON.
* :mod:`~gtctlc.viz.trajectory`: traces checked, resampled and posed link by link.
* :mod:`~gtctlc.viz.notebook`: :func:`html_iframe`, a page inline in Jupyter.

No Meshcat server is involved: pages are written directly, and the meshcat package is
only where Meshcat's viewer script (``viewer/dist/main.min.js``) is read from. Importing
this package imports neither meshcat, pinocchio nor IPython: the functions that need
them do.
"""

from gtctlc.viz.assets import AssetStore
from gtctlc.viz.exporter import empty_scene_html, export_animation_html, export_comparison
from gtctlc.viz.notebook import html_iframe
from gtctlc.viz.scene import REFERENCE_LABEL, Arm

__all__ = ["REFERENCE_LABEL", "Arm", "AssetStore", "empty_scene_html", "export_animation_html",
           "export_comparison", "html_iframe"]
