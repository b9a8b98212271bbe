"""What the fuzzy controllers share: a scaled τ_fuzzy and a scaled α supervisor.

τ_fuzzy(S) = output_scale · F(S / input_scale), where F is a Mamdani system on a
normalised input (the paper's Table 1 maps [−1, 1] to [−85, 85] N·m); the input scale
[rad/s] sets which |S| saturates the rule base, the output scale (dimensionless, per
joint) stretches the torque range. α(S₀) = A(S₀ / alpha_input_scale) ∈ (0, 1].
"""

from __future__ import annotations

from collections.abc import Callable
from operator import mul

import numpy as np

from gtctlc.controllers.base import gain_vector
from gtctlc.fuzzy.centroid import TINY

__all__ = ["FuzzyMap", "ScaledFuzzy"]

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
        size = self.input_scale.size
        self._floats = None if floats is None or size != self.output_scale.size or \
            size > TINY else (floats, None if self._inv_in is None else inv_in.ravel().tolist(),
                              None if self._out is None else self._out.ravel().tolist())

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self._floats is not None and type(x) is np.ndarray and x.size == \
                self.input_scale.size and x.shape[-1] == self.input_scale.shape[-1]:
            return self._on_floats(x)
        y = self.system(x if self._inv_in is None else x * self._inv_in)
        return y if self._out is None else self._out * y

    def _on_floats(self, x: np.ndarray) -> np.ndarray:
        """The same products as the array path, element by element on Python floats."""
        floats, inv_in, out = self._floats  # type: ignore[misc]
        xs = x.ravel().tolist()
        ys = floats(xs if inv_in is None else list(map(mul, xs, inv_in)))
        return np.array(ys if out is None else list(map(mul, out, ys))).reshape(x.shape)
