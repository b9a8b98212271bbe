"""The exact centroid of a SISO Mamdani aggregate, compiled into a table.

For one input x the aggregate ``mu(y) = max_j imp(h_j(x), T_j(y))`` is piecewise linear
in y, with kinks only where two of its lines meet (set edges, clip levels h_j, zero), so
its area A(x) and first moment M(x) integrate exactly piece by piece (2-point Gauss
between kinks). With min implication the kinks move linearly with x between the input
breakpoints, hence A is a quadratic and M a cubic in x on every interval where no two
kinks meet. Construction finds those intervals (input set vertices, crossings of input
edges, the x at which two kink positions coincide), fits A and M from exact values at
four nodes each and checks every piece at three more points. A call is then a table
look-up, two short polynomials and ``y = M / A``: exact to rounding (~1e-13 of the output
range). Product implication moves the kinks non-linearly; it uses the direct exact
integration instead (~100x slower, ~2e5 evaluations/s).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from gtctlc.fuzzy.sets import Array, FuzzyVariable, inverse_widths, merge_points, triangle

__all__ = ["TINY", "ExactCentroid", "Segments"]

_SMALL = 1024  # batches up to this size find their piece by bisection (less overhead)
#: Inputs up to this size (the joints of a few runs) are evaluated on Python floats
#: (:meth:`ExactCentroid.floats`, ~0.6 µs per element): below it NumPy's per-call
#: overhead (~20 µs for the look-up and Horner steps) costs more.
TINY = 32
_CHUNK = 1 << 15  # elements per block of the large-batch path (temporaries stay in cache)
_DIRECT_CHUNK = 4096  # elements per block of the direct exact integration
_GAUSS = np.array([0.5 - 0.5 / math.sqrt(3.0), 0.5 + 0.5 / math.sqrt(3.0)])  # on [0, 1]
_CHEB = 0.5 - 0.5 * np.cos((2.0 * np.arange(4) + 1.0) * np.pi / 8.0)  # fit nodes on [0, 1]
_CHECK = np.array([0.0, 0.5, 1.0])  # where every fitted piece is checked


class Segments(NamedTuple):
    """Input breakpoints between which every clip height is linear, h = a x + b.

    Attributes:
        edges: Breakpoints from lo to hi, (S + 1,).
        idx: Output sets that may fire on each segment, (S, K) (padding repeats one).
        a: Slope of each of those sets' clip height on each segment, (S, K).
        b: Intercept, (S, K).
    """

    edges: Array
    idx: NDArray[np.intp]
    a: Array
    b: Array


class ExactCentroid:
    """y(x) = M(x) / A(x), the centroid of the aggregate at saturated inputs x.

    Args:
        universe: The input universe (lo, hi).
        output: The output variable.
        implication: ``"min"`` (compiled into a table) or ``"product"`` (direct).
        segments: The clip heights per input segment (from the rule table).
    """

    def __init__(self, universe: tuple[float, float], output: FuzzyVariable,
                 implication: str, segments: Segments) -> None:
        self._universe, self._output, self._implication = universe, output, implication
        self._seg_edges, self._seg_idx, self._seg_a, self._seg_b = segments
        self._lo, self._hi = np.array(universe[0]), np.array(universe[1])
        self._table: Array | None = None
        self._tiny: tuple[list[float], list[tuple[float, ...]], float, float] | None = None
        if implication == "min":
            self._build_table()

    @property
    def n_pieces(self) -> int:
        """Polynomial pieces of the compiled table (0 for product implication)."""
        return 0 if self._table is None else self._table.shape[1]

    def __call__(self, flat: Array) -> Array:
        """The centroid at every element of the 1-D array ``flat`` (saturated, NaN kept)."""
        if self._table is None:
            return self._call_direct(flat)
        if flat.size <= _SMALL:
            return self._horner(*self._bisect(flat))
        y = np.empty(flat.size)
        for start in range(0, flat.size, _CHUNK):  # blocks of elements, for the cache
            y[start:start + _CHUNK] = self._horner(*self._cells(flat[start:start + _CHUNK]))
        return y

    def floats(self, xs: list[float]) -> list[float]:
        """The centroid on a list of Python floats (the few joints of one control step).

        Runs the table look-up and Horner steps of the vectorised path on Python floats:
        the same operations in the same order, so the result is bit-identical, without
        NumPy's per-call overhead. Saturation and NaN behave as in :meth:`__call__`.
        """
        if self._table is None:  # product implication: no table, use the direct path
            return self._call_direct(np.asarray(xs, dtype=np.float64)).tolist()
        if self._tiny is None:
            self._tiny = (self._inner.tolist(), [tuple(col) for col in self._table.T.tolist()],
                          float(self._lo), float(self._hi))
        inner, rows, lo, hi = self._tiny
        out = []
        for x in xs:
            if x != x:  # NaN in, NaN out
                out.append(x)
                continue
            x = lo if x < lo else hi if x > hi else x
            x0, a0, a1, a2, m0, m1, m2, m3 = rows[bisect_right(inner, x)]
            u = x - x0
            out.append((((m3 * u + m2) * u + m1) * u + m0) / ((a2 * u + a1) * u + a0))
        return out

    def _bisect(self, flat: Array) -> tuple[Array, NDArray[np.intp]]:
        xs = np.minimum(np.maximum(flat, self._lo), self._hi)  # saturate, keep NaN
        return xs, self._inner.searchsorted(xs, side="right")

    def _cells(self, flat: Array) -> tuple[Array, NDArray[np.intp]]:
        xs = np.minimum(np.maximum(flat, self._lo), self._hi)
        t = xs - self._lo
        t *= self._scale  # position in cells
        cell = np.fmax(t, 0.0).astype(np.intp)  # fmax sends NaN to cell 0 (NaN out anyway)
        piece = self._cell_start.take(cell)
        for row in self._cell_next:  # at most a few breakpoints inside one cell
            piece += xs >= row.take(cell)
        return xs, piece

    def _horner(self, xs: Array, piece: NDArray[np.intp]) -> Array:
        assert self._table is not None
        c = self._table.take(piece, axis=1)  # (8, n): origin; A's u^0..u^2; M's u^0..u^3
        u = xs - c[0]
        a = c[3] * u
        a += c[2]
        a *= u
        a += c[1]
        m = c[7] * u
        m += c[6]
        m *= u
        m += c[5]
        m *= u
        m += c[4]
        m /= a
        return m

    def _call_direct(self, flat: Array) -> Array:
        xs = np.minimum(np.maximum(flat, self._lo), self._hi)
        nan = np.isnan(xs)
        area, moment = self._exact_area_moment(np.where(nan, self._lo, xs))
        y = moment / area
        y[nan] = np.nan
        return y

    # --- exact direct integration ------------------------------------------------------
    def _exact_area_moment(self, x: Array) -> tuple[Array, Array]:
        """Exact area [out] and first moment [out²] of the aggregate, saturated ``x``."""
        area, moment = np.empty(x.size), np.empty(x.size)
        for start in range(0, x.size, _DIRECT_CHUNK):
            sl = slice(start, start + _DIRECT_CHUNK)
            area[sl], moment[sl] = self._exact_block(x[sl])
        return area, moment

    def _exact_block(self, x: Array) -> tuple[Array, Array]:
        out, n = self._output, x.size
        olo, ohi = out.universe
        s = self._seg_edges[1:-1].searchsorted(x, side="right")
        idx = self._seg_idx[s]  # (N, K) output sets that may fire on x's segment
        h = np.clip(self._seg_a[s] * x[:, None] + self._seg_b[s], 0.0, 1.0)
        ir, if_ = inverse_widths(out.left[idx], out.peak[idx], out.right[idx])
        left, right = out.left[idx], out.right[idx]
        with np.errstate(all="ignore"):  # parallel or vertical lines: non-finite, dropped
            if self._implication == "min":
                m = np.concatenate([ir, -if_], axis=1)  # sloped lines y -> m (y - y0)
                flats = np.concatenate([np.zeros((n, 1)), h], axis=1)
            else:
                m = np.concatenate([ir * h, -if_ * h], axis=1)
                flats = np.zeros((n, 1))
            y0 = np.concatenate([left, right], axis=1)
            i, j = np.triu_indices(m.shape[1], 1)
            kinks = np.concatenate([  # every place two lines meet, plus the universe edges
                np.full((n, 1), olo), np.full((n, 1), ohi),
                (m[:, i] * y0[:, i] - m[:, j] * y0[:, j]) / (m[:, i] - m[:, j]),
                (y0[:, :, None] + flats[:, None, :] / m[:, :, None]).reshape(n, -1)], axis=1)
        kinks = np.clip(np.where(np.isfinite(kinks), kinks, olo), olo, ohi)
        kinks.sort(axis=1)
        d = np.diff(kinks, axis=1)
        g = kinks[:, :-1, None] + d[:, :, None] * _GAUSS  # (N, C - 1, 2) Gauss points
        geo = (slice(None), None, None, slice(None))
        t = triangle(g[..., None], left[geo], ir[geo], right[geo], if_[geo])
        mu = (np.minimum(t, h[geo]) if self._implication == "min" else t * h[geo]).max(-1)
        return 0.5 * (d * mu.sum(-1)).sum(-1), 0.5 * (d * (g * mu).sum(-1)).sum(-1)

    # --- the table ----------------------------------------------------------------------
    def _events(self) -> Array:
        """Inputs at which two kinks of the aggregate meet (min implication).

        A kink moves where a sloped edge of an output set meets a clip level a x + b. Two
        kinks on one level meet where the level passes the crossing of their two lines;
        kinks on different levels are at different heights, except where the levels are
        equal: an input breakpoint (two input edges cross), as are the levels 0 and 1 at
        which a kink reaches a foot or a peak. Kinks never leave the universe.
        """
        out = self._output
        ir, if_ = inverse_widths(out.left, out.peak, out.right)
        events = [self._seg_edges]
        with np.errstate(divide="ignore"):  # parallel lines: an infinite x, dropped
            for s in range(self._seg_edges.size - 1):
                js = np.unique(self._seg_idx[s])
                a, b = self._seg_a[s, :js.size], self._seg_b[s, :js.size]
                m, y0 = np.concatenate([ir[js], -if_[js]]), np.concatenate([out.left[js],
                                                                            out.right[js]])
                m, y0 = m[np.isfinite(m)], y0[np.isfinite(m)]
                # kink y = alpha + beta x where a sloped line meets a clip level a x + b
                alpha, beta = y0[:, None] + b / m[:, None], a / m[:, None]  # (line, level)
                p, q = np.triu_indices(m.size, 1)  # two lines, the same level
                xs = ((alpha[q] - alpha[p]) / (beta[p] - beta[q])).ravel()
                x0, x1 = self._seg_edges[s], self._seg_edges[s + 1]
                events.append(xs[np.isfinite(xs) & (xs > x0) & (xs < x1)])
        return merge_points(np.concatenate(events), *self._universe)

    def _build_table(self) -> None:
        """Fit A(x) and M(x) on every piece; split a piece that fails its check."""
        lo, hi = self._universe
        edges = self._events()
        powers = _CHEB[:, None] ** np.arange(4)
        fit_a, fit_m = np.linalg.pinv(powers[:, :3]), np.linalg.inv(powers)
        check = _CHECK[:, None] ** np.arange(4)
        y_scale = np.array([1.0, max(map(abs, self._output.universe))])
        cap = 8 * edges.size + 1024  # a check failing everywhere must not double for ever
        while edges.size <= cap:
            x0, w = edges[:-1], np.diff(edges)
            p = x0.size
            pts = np.concatenate([(x0[:, None] + w[:, None] * _CHEB).ravel(),
                                  (x0[:, None] + w[:, None] * _CHECK[:-1]).ravel(), edges[1:]])
            area, moment = self._exact_area_moment(pts)
            coef = np.zeros((p, 4, 2))  # (piece, power of s = (x - x0) / w, [A, M])
            coef[:, :3, 0] = area[:4 * p].reshape(p, 4) @ fit_a.T  # A is a quadratic
            coef[:, :, 1] = moment[:4 * p].reshape(p, 4) @ fit_m.T  # M is a cubic
            exact = np.stack([np.column_stack([v[4 * p:6 * p].reshape(p, 2), v[6 * p:]])
                              for v in (area, moment)], axis=-1)  # (P, 3, 2)
            bad = (np.abs(check @ coef - exact) > 1e-11 * area.max() * y_scale).any(axis=(1, 2))
            if not bad.any():
                break
            edges = np.sort(np.concatenate([edges, x0[bad] + 0.5 * w[bad]]))
        else:  # the piecewise-polynomial analysis would be wrong
            raise RuntimeError("gtctlc.fuzzy: could not compile the centroid table")
        coef /= w[:, None, None] ** np.arange(4)[None, :, None]  # powers of u = x - x0
        self._table = np.ascontiguousarray(np.vstack([x0, coef[:, :3, 0].T, coef[:, :, 1].T]))
        self._inner = np.ascontiguousarray(edges[1:-1])
        # uniform cells: piece = start[cell] + number of the cell's breakpoints <= x, those
        # compared in x as bisection does; t = (x - lo) * scale is monotone in x, so every
        # breakpoint of an earlier cell is < x: the same piece as bisection, to the bit
        g = 64
        while True:
            t_b = (self._inner - lo) * (g / (hi - lo))
            cell = np.floor(t_b).astype(np.intp)
            most = int(np.bincount(cell, minlength=1).max())
            if (g >= 2 * edges.size and most <= 1) or g >= 1 << 16:
                break
            g *= 2
        self._scale = g / (hi - lo)
        self._cell_start = np.searchsorted(t_b, np.arange(g + 1.0), side="left")
        rank = np.arange(cell.size) - np.searchsorted(cell, cell, side="left")  # sorted
        self._cell_next = np.full((most, g + 1), np.inf)
        self._cell_next[rank, cell] = self._inner
