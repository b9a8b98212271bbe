"""Meshcat, offline: animations of a trace as self-contained HTML, and their display.

* :mod:`~gtctlc.viz.server`: the loopback Meshcat server process (:class:`MeshcatServer`).
* :mod:`~gtctlc.viz.geometry`: visual geometries, materials, poses along a trajectory.
* :mod:`~gtctlc.viz.encoding`: the ``set_animation`` command packed at NumPy speed.
* :mod:`~gtctlc.viz.exporter`: :class:`MeshcatExporter`, :func:`export_animation_html`,
  :func:`empty_scene_html`.
* :mod:`~gtctlc.viz.notebook`: :func:`html_iframe`, an animation inline in Jupyter.

Importing this package imports neither meshcat, zmq, pinocchio nor IPython: the
functions that need them do.
"""

from gtctlc.viz.exporter import (
    DEFAULT_CAMERA_POSITION,
    DEFAULT_CAMERA_TARGET,
    DEFAULT_GHOST_COLOR,
    MeshcatExporter,
    empty_scene_html,
    export_animation_html,
)
from gtctlc.viz.notebook import html_iframe
from gtctlc.viz.server import MeshcatServer

__all__ = ["DEFAULT_CAMERA_POSITION", "DEFAULT_CAMERA_TARGET", "DEFAULT_GHOST_COLOR",
           "MeshcatExporter", "MeshcatServer", "empty_scene_html", "export_animation_html",
           "html_iframe"]
