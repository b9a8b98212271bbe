"""Min–max decimation to pixel columns: each column keeps its first and last sample and
its lowest and highest at their first and last (checked column by column against the
whole line), the columns are matplotlib's own pixels, and a decimated line draws the
whole line's pixels."""

from __future__ import annotations

import io

import numpy as np
import pytest

from gtctlc.decimation import decimate, pixel_columns


def _signals(rng):
    t = np.linspace(0.0, 10.0, 10001)
    return t, {
        "chattering": np.sin(t) + 0.5 * (-1.0) ** np.arange(t.size),
        "noise": rng.normal(0.0, 1.0, t.size).cumsum(),
        "steps": np.floor(t * 3.7) % 3 - rng.normal(0.0, 1e-3, t.size),
        "ties": np.round(np.sin(5 * t), 1),  # many equal values per column
    }


@pytest.mark.parametrize("width_px", [37.0, 300.5, 441.0, 1500.0])
def test_every_column_keeps_its_first_lowest_highest_and_last_sample(rng, width_px):
    t, signals = _signals(rng)
    columns = pixel_columns(t, (-0.5, 10.5), 85.25, width_px)
    for name, y in signals.items():
        tt, yy = decimate(t, y, columns)
        assert tt.size < t.size and tt.size <= 6 * (columns[-1] - columns[0] + 1), name
        kept = np.searchsorted(t, tt)
        assert np.array_equal(t[kept], tt) and np.array_equal(y[kept], yy)  # real samples
        assert np.all(np.diff(kept) > 0)  # in time order, none twice
        by_column = np.split(np.arange(t.size), np.flatnonzero(np.diff(columns)) + 1)
        parts = np.split(yy, np.flatnonzero(np.diff(columns[kept])) + 1)
        assert len(parts) == len(by_column)  # every column keeps some of its samples
        for c, (index, part) in enumerate(zip(by_column, parts, strict=True)):
            whole = y[index]  # the reference: column by column, the whole line
            assert (part.min(), part.max()) == (whole.min(), whole.max()), (name, c)
            assert (part[0], part[-1]) == (whole[0], whole[-1]), (name, c)
            for extreme in (whole.min(), whole.max()):  # its first and last sample kept
                at = index[whole == extreme]
                assert {at[0], at[-1]} <= set(kept.tolist()), (name, c)


def test_a_short_line_or_few_samples_per_column_is_kept_whole():
    t = np.linspace(0.0, 1.0, 400)
    y = np.sin(t)
    for width in (66.7, 400.0):  # 6 and 1 samples per column
        tt, yy = decimate(t, y, pixel_columns(t, (0.0, 1.0), 0.0, width))
        assert tt is t and yy is y
    empty = np.array([])
    assert decimate(empty, empty, pixel_columns(empty, (0.0, 1.0), 0.0, 10.0))[0] is empty


def test_a_column_holding_nan_keeps_it():
    t = np.linspace(0.0, 1.0, 1001)
    y = np.cos(t)
    y[500] = np.nan
    columns = pixel_columns(t, (0.0, 1.0), 0.0, 50.0)
    tt, yy = decimate(t, y, columns)
    assert np.isnan(yy).sum() == 1 and tt[np.isnan(yy)][0] == t[500]
    assert np.nanmax(yy) == np.nanmax(y) and np.nanmin(yy) == np.nanmin(y)


def _axes(dpi=100):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.3, 2.4), dpi=dpi)
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.2, top=0.9)
    ax.set_xlim(-0.5, 10.5)
    ax.set_ylim(-2.5, 2.5)
    return fig, ax


def _columns_of(ax, t, dpi):
    fig, box = ax.figure, ax.get_position()
    return pixel_columns(t, ax.get_xlim(), box.x0 * fig.get_figwidth() * dpi,
                         box.width * fig.get_figwidth() * dpi)


def test_the_columns_are_matplotlibs_pixels():
    """Its own transform to display pixels (floor) gives the same column for every sample."""
    import matplotlib.pyplot as plt

    fig, ax = _axes()
    t = np.linspace(0.0, 10.0, 10001)
    display = ax.transData.transform(np.column_stack([t, np.zeros_like(t)]))[:, 0]
    got = _columns_of(ax, t, fig.dpi)
    assert np.array_equal(got, np.floor(display).astype(int)) or \
        np.max(np.abs(got - np.floor(display))) == 0
    plt.close(fig)


def _png(draw) -> np.ndarray:
    import matplotlib.pyplot as plt

    fig, ax = _axes()
    draw(ax)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    buf.seek(0)
    return plt.imread(buf)


def _near(mask: np.ndarray) -> np.ndarray:
    """The pixels within one pixel (a 3 × 3 neighbourhood) of the mask's."""
    out = mask.copy()
    out[:, 1:] |= mask[:, :-1]
    out[:, :-1] |= mask[:, 1:]
    near = out.copy()
    near[1:] |= out[:-1]
    near[:-1] |= out[1:]
    return near


@pytest.mark.parametrize("lw", [0.8, 1.1])  # the run folder's line widths [pt]
def test_a_decimated_line_draws_the_whole_lines_pixels(rng, lw):
    """Whole and decimated lines rendered by Agg at 100 dpi. Without antialiasing every
    inked pixel of one lies within a pixel of the other's ink (a stroke wider than a
    pixel column may shift by less than a pixel where the samples dropped inside a column
    sat); with antialiasing at most 5 % of the inked pixels differ by more than 0.3 (the
    envelope of 1000 points by sample count drawn before: up to 9 %)."""
    t, signals = _signals(rng)
    for name, y in signals.items():
        y = y / np.max(np.abs(y)) * 2.0
        for antialiased in (False, True):
            def draw(ax, decimated, y=y, antialiased=antialiased):
                x, v = decimate(t, y, _columns_of(ax, t, 100)) if decimated else (t, y)
                assert (x.size < t.size) == decimated
                ax.plot(x, v, lw=lw, antialiased=antialiased)

            whole, part = _png(lambda ax: draw(ax, False)), _png(lambda ax: draw(ax, True))
            ink_whole, ink_part = (img[..., :3].min(axis=-1) < 0.5 for img in (whole, part))
            if not antialiased:
                assert np.all(_near(ink_whole) | ~ink_part), name
                assert np.all(_near(ink_part) | ~ink_whole), name
            else:
                differs = np.abs(whole - part).max(axis=-1) > 0.3
                inked = whole[..., :3].min(axis=-1) < 0.99
                assert differs.sum() <= 0.05 * inked.sum(), (name, differs.sum())
