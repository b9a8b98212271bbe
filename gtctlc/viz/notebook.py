"""Showing a saved animation inline in Jupyter."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from gtctlc.errors import VizError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from IPython.display import HTML

__all__ = ["html_iframe"]


def html_iframe(path: str | os.PathLike[str], *, height: int = 480) -> HTML:
    """An ``IPython.display.HTML`` showing a saved animation inline in Jupyter.

    The file's content goes into an ``<iframe srcdoc=...>``, so the notebook keeps
    working offline and after the file is moved.

    Args:
        path: An HTML file written by this module.
        height: Height of the inline view [px].

    Returns:
        The ``IPython.display.HTML`` object (the last expression of a cell displays it).

    Raises:
        VizError: IPython is not installed.
    """
    try:
        from IPython.display import HTML
    except ImportError as exc:  # pragma: no cover - IPython ships with meshcat
        raise VizError("html_iframe needs IPython (pip install ipython)") from exc
    page = Path(path).read_text(encoding="utf-8")
    srcdoc = page.replace("&", "&amp;").replace('"', "&quot;")
    return HTML(
        f'<div style="height:{int(height)}px;width:100%;overflow:hidden;resize:both">'
        f'<iframe srcdoc="{srcdoc}" style="width:100%;height:100%;border:none"></iframe>'
        "</div>"
    )
