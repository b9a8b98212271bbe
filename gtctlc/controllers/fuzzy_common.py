"""What the fuzzy controllers share: a scaled τ_fuzzy and a scaled α supervisor.

τ_fuzzy(S) = output_scale · F(S / input_scale), where F is a Mamdani system on a
normalised input (the paper's Table 1 maps [−1, 1] to [−85, 85] N·m); the input scale
[rad/s] sets which |S| saturates the rule base, the output scale (dimensionless, per
joint) stretches the torque range. α(S₀) = A(S₀ / alpha_input_scale) ∈ (0, 1].
"""

from __future__ import annotations

from collections.abc import Callable
from operator import mul, sub

import numpy as np

from gtctlc.controllers.base import gain_vector
from gtctlc.fuzzy.centroid import TINY
from gtctlc.sim.reference import RefSample

__all__ = ["FLOAT_LAW_SIZE", "FloatGains", "FuzzyMap", "ScaledFuzzy", "errors_on_floats"]

#: The most inputs (members × joints) for which a fuzzy law runs on Python floats: NumPy's
#: per-call cost (~0.4 µs a ufunc) outweighs Python's per-element cost (~0.05 µs an
#: operation) up to about here (FSMC at 3 inputs: 6.6 against 8.5 µs; at 9: even).
FLOAT_LAW_SIZE = 8

#: A fuzzy law's float path: its shape (the gains') and three gains as Python floats (C
#: order).
FloatGains = tuple[tuple[int, ...], list[float], list[float], list[float]]

#: A fuzzy system: an array of normalised inputs → an array of outputs of the same shape.
FuzzyMap = Callable[[np.ndarray], np.ndarray]


class ScaledFuzzy:
    """y = output_scale · F(x · (1 / input_scale)), per joint.

    Args:
        system: The fuzzy system F (normalised input); None for the paper's τ_fuzzy.
        n: Number of joints.
        input_scale: |x| that maps to the edge of F's input universe, per joint, > 0
            ((n,), or (B, n) for a batch).
        output_scale: Factor on F's output, per joint, > 0.
        what: Name used in error messages.

    Called on x of the scales' shape, or on any (..., n) array for (n,) scales (the
    controllers pass S or L, shaped like the state). A scale of 1 on every joint is
    skipped (multiplying by 1 is exact). On as many inputs as scales, at most
    :data:`~gtctlc.fuzzy.centroid.TINY` (the joints of a single run), a system that
    evaluates Python floats (``evaluate_floats``, as :class:`~gtctlc.fuzzy.MamdaniSystem`
    does) is called on floats, the scalings too: the same products, so the same bits,
    without NumPy's per-call cost on a few numbers (~1 µs of ~3.7 per call).
    """

    def __init__(self, system: FuzzyMap | None, n: int, input_scale=1.0, output_scale=1.0,
                 what: str = "fuzzy") -> None:
        if system is None:  # the paper's Table 1
            from gtctlc.fuzzy import paper_tau_fuzzy

            system = paper_tau_fuzzy()
        self.system = system
        self.input_scale = gain_vector(input_scale, n, f"{what} input_scale")
        self.output_scale = gain_vector(output_scale, n, f"{what} output_scale")
        inv_in = 1.0 / self.input_scale
        self._inv_in = None if np.all(inv_in == 1.0) else inv_in
        self._out = None if np.all(self.output_scale == 1.0) else self.output_scale
        floats = getattr(system, "evaluate_floats", None)
        size = self.input_scale.size  # an output scale of 1 (skipped) may have any shape
        fits = self._out is None or self._out.size == size
        self._floats = None if floats is None or not fits or size > TINY else (
            floats, None if self._inv_in is None else inv_in.ravel().tolist(),
            None if self._out is None else self._out.ravel().tolist())
        #: How many inputs :meth:`floats` takes (its scales' size), 0 without a float path.
        self.float_size = 0 if self._floats is None else size

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self._floats is not None and type(x) is np.ndarray and x.size == \
                self.input_scale.size and x.shape[-1] == self.input_scale.shape[-1]:
            return self._on_floats(x)
        y = self.system(x if self._inv_in is None else x * self._inv_in)
        return y if self._out is None else self._out * y

    def _on_floats(self, x: np.ndarray) -> np.ndarray:
        return np.array(self.floats(x.ravel().tolist())).reshape(x.shape)

    def floats(self, xs: list[float]) -> list[float]:
        """The map on :attr:`float_size` Python floats, one per scale (in the scales' C
        order): the same products as the array path, element by element, so the same
        bits."""
        floats, inv_in, out = self._floats  # type: ignore[misc]
        ys = floats(xs if inv_in is None else list(map(mul, xs, inv_in)))
        return ys if out is None else list(map(mul, out, ys))


def errors_on_floats(q: np.ndarray, v: np.ndarray, ref: RefSample
                     ) -> tuple[list[float], list[float]]:
    """e = q_d − q [rad] and ė = q̇_d − q̇ [rad/s] as Python floats in C order (the float
    paths of the fuzzy laws; arrays of one shape)."""
    return (list(map(sub, ref.q.ravel().tolist(), q.ravel().tolist())),
            list(map(sub, ref.v.ravel().tolist(), v.ravel().tolist())))
