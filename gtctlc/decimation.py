"""Min–max decimation of a line to the pixel columns it is drawn on (visually lossless).

A long trace (10 s at 1 kHz is 10 001 samples) drawn on a panel a few hundred pixels
wide puts tens of samples in every pixel column. Within a column, a line through those
samples covers exactly the span from their minimum to their maximum, and it enters and
leaves the column at its first and last sample. Keeping, per column, the first and the
last sample and the minimum and the maximum (in time order, at their own times: the
"M4" aggregation of Jugel et al., VLDB 2014) therefore draws the same column spans as
the whole line. Each extreme is kept at its first and its last sample, so that a flat
run followed by a jump inside a column stays a flat run and a jump (not a diagonal):
six points per column at most; a column with fewer samples keeps them all. What can
still differ is sub-pixel: a stroke wider than a pixel, placed where dropped samples
sat inside a column (see tests/test_decimation.py for the rendered comparison).

:func:`pixel_columns` says which column each sample falls in, given the axes' x range
and where its pixels are; :func:`decimate` keeps those samples.
"""

from __future__ import annotations

import numpy as np

__all__ = ["decimate", "pixel_columns"]


def pixel_columns(t: np.ndarray, x_range: tuple[float, float], left_px: float,
                  width_px: float) -> np.ndarray:
    """The pixel column of each sample: floor of its x in pixels from the figure's edge.

    Args:
        t: The samples' x values (increasing), e.g. times [s].
        x_range: The axes' x limits (data at the left and right edges).
        left_px: The axes' left edge, in pixels from the figure's left edge.
        width_px: The axes' width [pixels].

    Returns:
        Integer columns, (t.size,), non-decreasing.
    """
    lo, hi = float(x_range[0]), float(x_range[1])
    x = left_px + (np.asarray(t, dtype=float) - lo) * (width_px / (hi - lo))
    return np.floor(x).astype(np.intp)


def decimate(t: np.ndarray, y: np.ndarray, columns: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray]:
    """The samples that draw like the whole line: per pixel column its first and last
    sample and the first and last sample at its minimum and at its maximum, in time order.

    Args:
        t: x values, (N,), increasing.
        y: y values, (N,) (NaN stays where it is: a column holding one keeps it, so the
            line breaks there as it would).
        columns: Each sample's pixel column (:func:`pixel_columns`), non-decreasing.

    Returns:
        (t, y) of the kept samples, or the inputs themselves when there are at most six
        samples per column.
    """
    n = t.size
    if n == 0:
        return t, y
    starts = np.flatnonzero(np.concatenate([[True], columns[1:] != columns[:-1]]))
    if 6 * starts.size >= n:
        return t, y
    group = np.repeat(np.arange(starts.size), np.diff(np.append(starts, n)))
    nan = np.isnan(y)
    kept = [starts, np.append(starts[1:], n) - 1]
    for extreme in (np.minimum, np.maximum):  # NaN is a column's extreme: kept
        value = extreme.reduceat(y, starts)[group]
        at = (y == value) | (nan & np.isnan(value))
        kept += [_first(at, starts, n), _last(at, starts)]
    keep = np.unique(np.concatenate(kept))
    return t[keep], y[keep]


def _first(at: np.ndarray, starts: np.ndarray, n: int) -> np.ndarray:
    """Per column (starting at ``starts``), the first index where ``at`` holds."""
    return np.minimum.reduceat(np.where(at, np.arange(n), n), starts)


def _last(at: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Per column, the last index where ``at`` holds."""
    return np.maximum.reduceat(np.where(at, np.arange(at.size), -1), starts)
