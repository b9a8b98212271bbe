"""Single-input single-output Mamdani inference, vectorised, with an exact centroid.

The paper's fuzzy layer (Table 1, eqs. 16-24) is a SISO Mamdani system: triangular sets,
min implication, max aggregation, centroid (COG) defuzzification. A :class:`MamdaniSystem`
is a pure function of arrays, ``tau = system(S)``: any shape in, the same shape out, no
Python loop over elements or rules. Here the rule table fires: each rule's strength is
its input set's membership, each output set is clipped at the strongest rule naming it,
and those clip heights are linear in x between input breakpoints
(:class:`~gtctlc.fuzzy.centroid.Segments`); the centroid of their aggregate is
:class:`~gtctlc.fuzzy.centroid.ExactCentroid`.

Conventions, the only behaviour:
    * inputs outside the input universe saturate at its edge;
    * NaN in gives NaN out (unchecked, so that a call stays a pure, fast function);
    * a rule table leaving some input of the universe without a firing rule is rejected
      at construction with :class:`~gtctlc.errors.FuzzyError`, never at evaluation.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from gtctlc.errors import FuzzyError, did_you_mean
from gtctlc.fuzzy.centroid import TINY, ExactCentroid, Segments
from gtctlc.fuzzy.sets import Array, FuzzyVariable, check_table, inverse_widths, merge_points

__all__ = ["IMPLICATIONS", "MamdaniSystem"]

IMPLICATIONS = ("min", "product")
_SYSTEM_KEYS = ("input", "output", "rules", "implication")


class MamdaniSystem:
    """Single-input single-output Mamdani system with an exact centroid.

    Calling it maps inputs (any shape) to crisp outputs (same shape, float64): rule
    strength ``w_r = mu_{A_r}(x)``, min (default) or product implication, max aggregation,
    centroid over the output universe. Inputs outside the input universe saturate at its
    edge; NaN gives NaN.

    Args:
        input_var: The input variable (e.g. S scaled into [-1, 1]).
        output_var: The output variable (e.g. tau, in [N·m]).
        rules: Rule table ``{input set name: output set name}``; several input sets may
            share an output set; every input in the universe must fire some rule.
        implication: ``"min"`` (the paper's) or ``"product"``.

    Raises:
        FuzzyError: Unknown set name or implication, or an input that fires no rule.
    """

    def __init__(self, input_var: FuzzyVariable, output_var: FuzzyVariable,
                 rules: Mapping[str, str], implication: str = "min") -> None:
        if not (isinstance(input_var, FuzzyVariable) and isinstance(output_var, FuzzyVariable)):
            raise FuzzyError(f"expected two FuzzyVariable, got {input_var!r}, {output_var!r}")
        if implication not in IMPLICATIONS:
            raise FuzzyError(f"unknown implication {implication!r}"
                             f"{did_you_mean(str(implication), IMPLICATIONS)}")
        if not isinstance(rules, Mapping) or not rules:
            raise FuzzyError(f"rules must be a non-empty table {{input set: output set}}, "
                             f"got {rules!r}")
        for key, val in rules.items():
            if key not in input_var.names:
                raise FuzzyError(f"rule {key!r} -> {val!r}: unknown input set {key!r}"
                                 f"{did_you_mean(str(key), input_var.names)}")
            if val not in output_var.names:
                raise FuzzyError(f"rule {key!r} -> {val!r}: unknown output set {val!r}"
                                 f"{did_you_mean(str(val), output_var.names)}")
        self._input, self._output, self._implication = input_var, output_var, implication
        self._rules = {n: str(rules[n]) for n in input_var.names if n in rules}
        self._lo, self._hi = np.array(input_var.universe[0]), np.array(input_var.universe[1])
        self._check_coverage()
        self._centroid = ExactCentroid(input_var.universe, output_var, implication,
                                       self._build_segments())

    @property
    def input(self) -> FuzzyVariable:
        """The input variable."""
        return self._input

    @property
    def output(self) -> FuzzyVariable:
        """The output variable."""
        return self._output

    @property
    def rules(self) -> dict[str, str]:
        """A copy of the rule table, in the input sets' order."""
        return dict(self._rules)

    @property
    def implication(self) -> str:
        """``"min"`` or ``"product"``."""
        return self._implication

    @property
    def max_active_rules(self) -> int:
        """k: the most rules firing at once anywhere on the input universe."""
        return self._k

    @property
    def n_pieces(self) -> int:
        """Polynomial pieces of the compiled centroid table (0 for product implication)."""
        return self._centroid.n_pieces

    # --- evaluation --------------------------------------------------------------------
    def __call__(self, x: ArrayLike) -> Array:
        """Crisp output for input(s) ``x``.

        Args:
            x: Normalised input(s), in the input variable's units; any shape (0-d, joints,
                joints x samples x scenarios, empty). Outside the universe: saturated at
                its edge. NaN gives NaN.

        Returns:
            float64 array of ``x``'s shape, in the output's units (e.g. [N·m], or α [-]).
        """
        xa = np.asarray(x, dtype=np.float64)
        if xa.size <= TINY:  # the joints of one run: Python floats, the same bits
            return np.array(self._centroid.floats(xa.ravel().tolist())).reshape(xa.shape)
        return self._centroid(xa.reshape(-1)).reshape(xa.shape)

    def evaluate_floats(self, xs: list[float]) -> list[float]:
        """The system on a list of Python floats (the few joints of one control step).

        Bit-identical to a call on the same values, without NumPy's per-call overhead
        (see :meth:`ExactCentroid.floats <gtctlc.fuzzy.centroid.ExactCentroid.floats>`).
        Saturation and NaN behave as in :meth:`__call__`.
        """
        return self._centroid.floats(xs)

    def aggregate(self, x: ArrayLike, y: ArrayLike) -> Array:
        """Aggregated output membership ``mu(y | x)``, shape ``x.shape + y.shape`` (plots).

        Args:
            x: Input value(s), any shape (saturated as in a call).
            y: Output value(s) [output units], any shape.
        """
        xa = np.clip(np.asarray(x, dtype=np.float64), self._lo, self._hi)
        ya = np.asarray(y, dtype=np.float64)
        h = self._heights(xa.reshape(-1)).reshape((-1,) + xa.shape + (1,) * ya.ndim)
        t = self._output.membership(ya).reshape((-1,) + (1,) * xa.ndim + ya.shape)
        return (np.minimum(h, t) if self._implication == "min" else h * t).max(axis=0)


    # --- construction ------------------------------------------------------------------
    def _check_coverage(self) -> None:
        lo, hi = self._input.universe
        ruled = sorted((self._input[n] for n in self._rules), key=lambda s: s.left)
        bad: float | None = None
        if not any(s.peak == lo for s in ruled):
            bad = lo
        else:
            reach = lo  # every input in [lo, reach) fires a rule
            for s in ruled:
                if s.left > reach or s.left == reach > lo:
                    bad = reach
                    break
                reach = max(reach, s.right)
            # a set peaking at hi also reaches it: no such set covers reach < hi as well
            if bad is None and not any(s.peak == hi for s in ruled):
                bad = reach
        if bad is not None:
            missing = [n for n in self._input.names if n not in self._rules]
            why = (f"input sets without a rule: {', '.join(missing)}" if missing
                   else "the sets leave a gap there")
            raise FuzzyError(f"input {self._input.name!r} = {bad!r} fires no rule ({why}); "
                             f"every input in [{lo!r}, {hi!r}] must lie inside a ruled set")

    def _heights(self, x: Array) -> Array:
        """Clip height of every output set, ``(n_out, N)``, at saturated inputs ``x``."""
        w = self._input.membership(x)[[self._input.index(n) for n in self._rules]]
        h = np.zeros((len(self._output), x.size))
        np.maximum.at(h, [self._output.index(v) for v in self._rules.values()], w)
        return h

    def _build_segments(self) -> Segments:
        """Input breakpoints between which every clip height is linear: h = a x + b."""
        inp = self._input
        lo, hi = inp.universe
        ir, if_ = inverse_widths(inp.left, inp.peak, inp.right)
        m, x0 = np.concatenate([ir, -if_]), np.concatenate([inp.left, inp.right])
        m, x0 = m[np.isfinite(m)], x0[np.isfinite(m)]
        i, j = np.triu_indices(m.size, 1)
        with np.errstate(divide="ignore"):  # parallel edges: an infinite x, dropped
            cross = (m[i] * x0[i] - m[j] * x0[j]) / (m[i] - m[j])  # two input edges meet
        pts = np.concatenate([inp.left, inp.peak, inp.right, cross])
        edges = merge_points(pts[np.isfinite(pts)], lo, hi)
        x1, x2 = edges[:-1] + np.diff(edges) / 3.0, edges[:-1] + 2.0 * np.diff(edges) / 3.0
        h1, h2 = self._heights(x1), self._heights(x2)
        a = (h2 - h1) / (x2 - x1)
        b = h1 - a * x1
        active = h1 > 0  # (n_out, S): a set firing in a segment is > 0 at every inner point
        w1 = inp.membership(x1)[[inp.index(n) for n in self._rules]]
        self._k = int((w1 > 0).sum(axis=0).max())
        n_seg, kk = edges.size - 1, int(active.sum(axis=0).max())
        seg_idx = np.zeros((n_seg, kk), dtype=np.intp)
        seg_a, seg_b = np.zeros((n_seg, kk)), np.zeros((n_seg, kk))
        for s in range(n_seg):  # construction only; padding repeats a set with h = 0
            js = np.flatnonzero(active[:, s])
            seg_idx[s] = js[0]
            seg_idx[s, :js.size] = js
            seg_a[s, :js.size], seg_b[s, :js.size] = a[js, s], b[js, s]
        return Segments(edges, seg_idx, seg_a, seg_b)

    # --- data in / out -----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """TOML-friendly ``{"input": .., "output": .., "rules": {..}, "implication": ..}``."""
        return {"input": self._input.to_dict(), "output": self._output.to_dict(),
                "rules": dict(self._rules), "implication": self._implication}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> MamdaniSystem:
        """Build from :meth:`to_dict`'s layout ("implication" optional, default "min")."""
        check_table(d, _SYSTEM_KEYS, "fuzzy system")
        missing = [k for k in ("input", "output", "rules") if k not in d]
        if missing:
            raise FuzzyError(f"fuzzy system: missing key(s) {missing!r}; got {sorted(d)!r}")
        return cls(FuzzyVariable.from_dict(d["input"], "input"),
                   FuzzyVariable.from_dict(d["output"], "output"),
                   d["rules"], d.get("implication", "min"))

    def __repr__(self) -> str:
        return (f"MamdaniSystem({self._input.name!r} -> {self._output.name!r}, "
                f"{len(self._rules)} rules, {self._implication!r})")
