"""Making and saving matplotlib figures: pyplot only where it is in use.

:func:`new_figure` is pyplot's figure where pyplot is imported or a backend was chosen
(Jupyter's inline backend shows it there), else a Figure of its own on the Agg renderer:
the same pixels without importing pyplot (about 0.7 s). :func:`figure_bytes` draws a
figure once per format, :func:`save_figure` writes the files (and lets pyplot's go).
:mod:`gtctlc.plots` draws every figure of the package with them.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

__all__ = ["DPI", "figure_bytes", "new_figure", "pyplot", "pyplot_in_use", "save_figure"]

#: Dots per inch of saved figures; traces are decimated to the pixel columns of the
#: finer of this and the figure's own dpi.
DPI = 100


def pyplot_in_use() -> bool:
    """Whether pyplot is imported or a backend was chosen (MPLBACKEND, e.g. Jupyter's
    inline backend): a new figure then goes through pyplot, which shows it there."""
    import os
    import sys

    return "matplotlib.pyplot" in sys.modules or bool(os.environ.get("MPLBACKEND"))


def pyplot():
    """pyplot, on the Agg backend unless the user chose one (MPLBACKEND, e.g. Jupyter's
    inline backend, or pyplot already imported). Deciding this without asking matplotlib
    for its backend avoids its auto-detection, which imports GUI and IPython modules."""
    import matplotlib

    if not pyplot_in_use():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def new_figure(figsize: tuple[float, float]):
    """A new Figure of ``figsize`` [in]: pyplot's where pyplot is in use
    (:func:`pyplot_in_use`), else a Figure of its own (saved through the Agg renderer),
    the same pixels without importing pyplot and its backend machinery (about 0.7 s)."""
    if pyplot_in_use():
        return pyplot().figure(figsize=figsize)
    import matplotlib
    from matplotlib.figure import Figure

    # the backend named, so that reading every rcParam (boxplot does) does not make
    # matplotlib resolve its default backend by importing pyplot
    matplotlib.use("Agg")
    return Figure(figsize=figsize)


def figure_bytes(fig, formats: Sequence[str] = ("png", "svg")) -> dict[str, bytes]:
    """A figure's files as bytes, by format (each drawn once, at :data:`DPI`); SVG text
    stays text (``svg.fonttype = "none"``: smaller files, searchable labels)."""
    import io

    import matplotlib

    out = {}
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        for fmt in formats:
            buf = io.BytesIO()
            fig.savefig(buf, format=fmt, dpi=DPI)
            out[fmt] = buf.getvalue()
    return out


def save_figure(fig, folder: str | Path, stem: str, formats=("png", "svg")) -> list[Path]:
    """Save a figure as ``<stem>.<fmt>`` for each format (:func:`figure_bytes`) and close
    it."""
    import sys

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt, data in figure_bytes(fig, formats).items():
        paths.append(folder / f"{stem}.{fmt}")
        paths[-1].write_bytes(data)
    if "matplotlib.pyplot" in sys.modules:  # a figure of pyplot's: let it go
        sys.modules["matplotlib.pyplot"].close(fig)
    return paths
