"""Fuzzy sets: triangular membership functions and linguistic variables.

A :class:`TriangularSet` is a triangle (or, on a universe's edge, a half triangle: a
shoulder) in the units of its universe; a :class:`FuzzyVariable` is a universe and
triangular sets with strictly increasing peaks over it. Both are frozen and checked at
construction (:class:`~gtctlc.errors.FuzzyError`); membership is vectorised over any
array shape.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gtctlc.errors import FuzzyError, did_you_mean

__all__ = ["FuzzyVariable", "TriangularSet", "check_table", "evenly_spaced_sets",
           "inverse_widths", "merge_points", "triangle", "universe_of"]

Array = NDArray[np.float64]
_VAR_KEYS = ("name", "universe", "sets", "evenly_spaced")


def universe_of(universe: Any, what: str) -> tuple[float, float]:
    """``(lo, hi)`` of a universe given as two numbers; FuzzyError naming ``what``."""
    try:
        lo, hi = (float(v) for v in universe)
    except (TypeError, ValueError):
        raise FuzzyError(f"{what}: universe {universe!r} must be two numbers [lo, hi]") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise FuzzyError(f"{what}: universe [{lo!r}, {hi!r}] is empty or not finite; "
                         "expected finite lo < hi")
    return lo, hi


def inverse_widths(left: Any, peak: Any, right: Any) -> tuple[Array, Array]:
    """1 / (peak − left) and 1 / (right − peak), infinite on a vertical edge."""
    with np.errstate(divide="ignore"):  # a vertical edge has an infinite inverse width
        return 1.0 / (np.asarray(peak) - left), 1.0 / (np.asarray(right) - peak)


def triangle(y: Array, left: Any, inv_rise: Any, right: Any, inv_fall: Any) -> Array:
    """Triangular membership, broadcasting; handles vertical edges (infinite inverse)."""
    with np.errstate(invalid="ignore"):  # 0 * inf on a vertical edge: fmin skips the NaN
        rise = (y - left) * inv_rise
        fall = (right - y) * inv_fall
    return np.clip(np.fmin(rise, fall), 0.0, 1.0)


def check_table(d: Any, keys: Sequence[str], what: str) -> None:
    """FuzzyError unless ``d`` is a mapping whose keys are all among ``keys``."""
    if not isinstance(d, Mapping):
        raise FuzzyError(f"{what}: expected a table, got {d!r}")
    for key in d:
        if key not in keys:
            raise FuzzyError(f"{what}: unknown key {key!r}{did_you_mean(str(key), keys)}")


def merge_points(points: Array, lo: float, hi: float) -> Array:
    """Sorted points from lo to hi, each kept more than 1e-12 of the range above the last."""
    tol = 1e-12 * (hi - lo)
    kept = [lo]
    for p in np.unique(np.clip(np.append(points, hi), lo, hi)):
        if p - kept[-1] > tol:
            kept.append(float(p))
    kept[-1] = hi
    return np.array(kept)


@dataclass(frozen=True)
class TriangularSet:
    """A triangular fuzzy set, in the units of its universe.

    ``left == peak`` (or ``peak == right``) is a half triangle, a shoulder: allowed only on
    the universe's edge (checked by :class:`FuzzyVariable`).

    Attributes:
        name: Set name, e.g. ``"NB"``.
        left: Left foot (membership 0).
        peak: Peak (membership 1).
        right: Right foot (membership 0).
    """

    name: str
    left: float
    peak: float
    right: float

    def __post_init__(self) -> None:
        try:
            v = tuple(float(x) for x in (self.left, self.peak, self.right))
        except (TypeError, ValueError):
            raise FuzzyError(f"set {self.name!r}: ({self.left!r}, {self.peak!r}, "
                             f"{self.right!r}) must be three numbers") from None
        if not (isinstance(self.name, str) and all(map(math.isfinite, v))
                and v[0] <= v[1] <= v[2] and v[0] < v[2]):
            raise FuzzyError(f"set {self.name!r}: {v!r} is not a triangle; expected a str name "
                             "and finite left <= peak <= right with left < right")
        for attr, x in zip(("left", "peak", "right"), v, strict=True):
            object.__setattr__(self, attr, x)

    def membership(self, y: ArrayLike) -> Array:
        """Membership degree in [0, 1] of every value of ``y`` (any shape)."""
        ir, if_ = inverse_widths(self.left, self.peak, self.right)
        return triangle(np.asarray(y, dtype=np.float64), self.left, ir, self.right, if_)


def evenly_spaced_sets(names: Sequence[str],
                       universe: tuple[float, float]) -> tuple[TriangularSet, ...]:
    """``len(names)`` triangular sets with evenly spaced peaks from lo to hi.

    Each set's feet are its neighbours' peaks; the first and last sets are shoulders. Peaks
    sit symmetrically about the middle, so a symmetric universe gives antisymmetric sets.

    Args:
        names: At least two set names, in increasing order of peak.
        universe: ``(lo, hi)`` with lo < hi, in the variable's units.
    """
    names = [str(n) for n in names]
    lo, hi = universe_of(universe, f"evenly spaced sets {names!r}")
    n = len(names)
    if n < 2:
        raise FuzzyError(f"evenly spaced sets {names!r}: need at least two names")
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    pk = [lo] + [mid + half * (2 * i - (n - 1)) / (n - 1) for i in range(1, n - 1)] + [hi]
    return tuple(TriangularSet(nm, pk[max(i - 1, 0)], pk[i], pk[min(i + 1, n - 1)])
                 for i, nm in enumerate(names))


@dataclass(frozen=True)
class FuzzyVariable:
    """A linguistic variable: a universe and triangular sets over it.

    Attributes:
        name: Variable name, e.g. ``"S"`` (used in messages).
        universe: ``(lo, hi)`` with lo < hi, in the variable's units.
        sets: Triangular sets with strictly increasing peaks, in that order, each inside
            the universe; half triangles only as the first (left == peak == lo) or last
            (peak == right == hi) set.
        left, peak, right: The sets' feet and peaks as read-only arrays.

    Raises:
        FuzzyError: Empty universe, unordered peaks, a set outside the universe, a
            vertical edge inside it, or duplicate names.
    """

    name: str
    universe: tuple[float, float]
    sets: tuple[TriangularSet, ...]
    left: Array = field(init=False, repr=False, compare=False)
    peak: Array = field(init=False, repr=False, compare=False)
    right: Array = field(init=False, repr=False, compare=False)
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        what = f"variable {self.name!r}"
        lo, hi = universe_of(self.universe, what)
        sets = tuple(self.sets)
        if not sets or not all(isinstance(s, TriangularSet) for s in sets):
            raise FuzzyError(f"{what}: expected a non-empty sequence of TriangularSet, "
                             f"got {sets!r}")
        names = [s.name for s in sets]
        if len(set(names)) != len(names):
            raise FuzzyError(f"{what}: duplicate set names in {names!r}")
        for s in sets:
            triple = f"{s.name!r} ({s.left!r}, {s.peak!r}, {s.right!r})"
            if s.left < lo or s.right > hi:
                raise FuzzyError(f"{what}: set {triple} leaves the universe [{lo!r}, {hi!r}]")
            if (s.left == s.peak != lo) or (s.peak == s.right != hi):
                raise FuzzyError(f"{what}: set {triple} has a vertical edge inside the "
                                 f"universe [{lo!r}, {hi!r}]; half triangles only on its edges")
        for a, b in zip(sets, sets[1:], strict=False):
            if not a.peak < b.peak:
                raise FuzzyError(f"{what}: set peaks must increase strictly in the order "
                                 f"given, but {a.name!r} (peak {a.peak!r}) comes before "
                                 f"{b.name!r} (peak {b.peak!r})")
        geo = {a: np.array([getattr(s, a) for s in sets]) for a in ("left", "peak", "right")}
        for arr in geo.values():
            arr.setflags(write=False)
        for key, val in (("name", str(self.name)), ("universe", (lo, hi)), ("sets", sets),
                         ("_index", {n: i for i, n in enumerate(names)}), *geo.items()):
            object.__setattr__(self, key, val)

    @property
    def names(self) -> tuple[str, ...]:
        """Set names, in order of peak."""
        return tuple(self._index)

    def __len__(self) -> int:
        return len(self.sets)

    def __iter__(self) -> Iterator[TriangularSet]:
        return iter(self.sets)

    def index(self, name: str) -> int:
        """Position of set ``name``; FuzzyError listing the valid names if unknown."""
        try:
            return self._index[name]
        except (KeyError, TypeError):
            raise FuzzyError(f"variable {self.name!r}: unknown set {name!r}"
                             f"{did_you_mean(str(name), self._index)}") from None

    def __getitem__(self, name: str) -> TriangularSet:
        return self.sets[self.index(name)]

    def membership(self, x: ArrayLike) -> Array:
        """Membership of ``x`` (any shape) in every set, shape ``(len(self), *x.shape)``."""
        xa = np.asarray(x, dtype=np.float64)
        col = (len(self),) + (1,) * xa.ndim
        ir, if_ = inverse_widths(self.left, self.peak, self.right)
        return triangle(xa[None], self.left.reshape(col), ir.reshape(col),
                         self.right.reshape(col), if_.reshape(col))

    def to_dict(self) -> dict[str, Any]:
        """TOML-friendly ``{"name": .., "universe": [lo, hi], "sets": {name: [l, p, r]}}``."""
        return {"name": self.name, "universe": list(self.universe),
                "sets": {s.name: [s.left, s.peak, s.right] for s in self.sets}}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], name: str = "x") -> FuzzyVariable:
        """Build from :meth:`to_dict`'s layout, or with ``"evenly_spaced": [names]``.

        Args:
            d: ``{"universe": [lo, hi], "sets": {name: [l, p, r], ...}}`` or
                ``{"universe": [lo, hi], "evenly_spaced": [name, ...]}``, optional "name".
            name: The name when ``d`` has none.
        """
        check_table(d, _VAR_KEYS, f"variable {name!r}")
        name = str(d.get("name", name))
        if "universe" not in d or ("sets" in d) == ("evenly_spaced" in d):
            raise FuzzyError(f"variable {name!r}: expected 'universe' and exactly one of "
                             f"'sets', 'evenly_spaced'; got keys {sorted(d)!r}")
        universe = universe_of(d["universe"], f"variable {name!r}")
        if "evenly_spaced" in d:
            return cls(name, universe, evenly_spaced_sets(list(d["evenly_spaced"]), universe))
        raw = d["sets"]
        if not isinstance(raw, Mapping):
            raise FuzzyError(f"variable {name!r}: 'sets' must map names to [left, peak, "
                             f"right], got {raw!r}")
        sets = []
        for set_name, v in raw.items():
            if isinstance(v, str | bytes) or not isinstance(v, Sequence) or len(v) != 3:
                raise FuzzyError(f"variable {name!r}: set {set_name!r} = {v!r}; expected "
                                 "[left, peak, right]")
            sets.append(TriangularSet(str(set_name), *v))
        return cls(name, universe, tuple(sets))
