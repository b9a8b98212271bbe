"""The model-free laws at rest and near the surface: what the scale rules solve with.

At rest (ė = 0, q̈_d = 0) a model-free law is a memoryless function of the error,
τ_law(e; s), s its fuzzy input scale; it must supply the gravity torque there, so it
settles at the static offset e solving τ_law(e; s) = g (:mod:`gtctlc.gains.offsets`).
Near the surface its torque changes with ė at the slope k(s) [N·m·s/rad], which sets the
sampled fast pole 1 − k·control_dt·(M⁻¹)_jj (:mod:`gtctlc.gains.fast_mode`).

With F the τ_fuzzy system on its normalised input and os the output scale:

* :class:`SlidingLaw` (FSMC, GTFSMC): S₀ = λe, S = α·S₀ with α = A(S₀/ais) (GTFSMC; 1
  for FSMC), τ = os·F(S/s) + K·sat(S/φ) (φ = s when φ follows the scale);
  k = os·F'(0)/s + K/φ.
* :class:`LinearLaw` (CTLC, GTCTLC): L₀ = M̂_jj·K_p·e, L = α·L₀ with α = A(L₀/ais)
  (GTCTLC, α scales K_p under either ``alpha_scales``; 1 for CTLC), τ = os·F(L/s) + L;
  k = (1 + os·F'(0)/s)·M̂_jj·K_v.

:class:`FuzzyShape` holds F's facts (plateau, slope at 0) and checks that F is odd and
non-decreasing, which the rules need.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gtctlc.errors import FuzzyError

__all__ = ["FuzzyShape", "Law", "LinearLaw", "SlidingLaw", "scalar"]

#: Finite-difference step of F'(0) on the normalised input.
SLOPE_STEP = 1e-7


def scalar(system: Callable[[np.ndarray], np.ndarray]) -> Callable[[float], float]:
    """A fuzzy system as a function of one float (its float path where it has one)."""
    floats = getattr(system, "evaluate_floats", None)
    if floats is not None:
        return lambda u: float(floats([u])[0])
    return lambda u: float(np.asarray(system(np.array([u])))[0])


class FuzzyShape:
    """A fuzzy system F on a normalised input, as the rules use it.

    Args:
        system: The τ_fuzzy system (a :class:`~gtctlc.fuzzy.MamdaniSystem` or any odd,
            non-decreasing array function).
        what: Its name in messages.

    Attributes:
        edge: The input at which F saturates (its universe's upper edge; 1 for Table 1).
        plateau: F(edge) [N·m] (Table 1: 75.56 N·m).
        slope0: F'(0) [N·m per unit input] (Table 1: 127.5).

    Raises:
        FuzzyError: F is not odd and non-decreasing on its universe.
    """

    def __init__(self, system: Callable[[np.ndarray], np.ndarray], what: str = "fuzzy.tau"):
        self.system = system
        self._scalar = scalar(system)
        universe = getattr(getattr(system, "input", None), "universe", (-1.0, 1.0))
        self.edge = float(universe[1])
        u = np.linspace(0.0, self.edge, 401)
        f_pos, f_neg = np.asarray(system(u)), np.asarray(system(-u))
        scale = max(float(np.max(np.abs(f_pos))), 1e-300)
        if (np.max(np.abs(f_pos + f_neg)) > 1e-9 * scale or np.any(np.diff(f_pos) < -1e-12 * scale)
                or not f_pos[-1] > 0):
            raise FuzzyError(
                f"{what}: the automatic gains need an odd, increasing τ_fuzzy (F(−u) = −F(u), "
                "F(edge) > 0); give the fuzzy controllers' input_scale and output_scale "
                "explicitly for this rule table")
        self.plateau = float(f_pos[-1])
        self.slope0 = float(self(SLOPE_STEP) / SLOPE_STEP)

    def __call__(self, u: float) -> float:
        """F(u) for one normalised input."""
        return self._scalar(u)


def _alpha(alpha: Callable[[float], float] | None, scale: float | None, x: float) -> float:
    return 1.0 if alpha is None or scale is None else alpha(x / scale)


@dataclass(frozen=True)
class SlidingLaw:
    """FSMC / GTFSMC of one joint at rest (see the module docstring).

    Attributes:
        shape: F.
        lam: λ [1/s].
        k: Switching gain K [N·m].
        output_scale: os [-].
        phi: Boundary layer φ [rad/s]; None: φ equals the input scale.
        alpha: A on a normalised input (GTFSMC), or None (FSMC).
        alpha_input_scale: ais [rad/s] (GTFSMC).
    """

    shape: FuzzyShape
    lam: float
    k: float
    output_scale: float
    phi: float | None = None
    alpha: Callable[[float], float] | None = None
    alpha_input_scale: float | None = None

    unit = "rad/s"

    def torque(self, e: float, s: float) -> float:
        """τ_law(e; s) [N·m] for an offset e [rad] and input scale s [rad/s]."""
        s0 = self.lam * e
        surface = _alpha(self.alpha, self.alpha_input_scale, s0) * s0
        phi = s if self.phi is None else self.phi
        switch = math.copysign(1.0, surface) if phi == 0 else max(-1.0, min(1.0, surface / phi))
        return self.output_scale * self.shape(surface / s) + self.k * switch

    def stiffness(self, s: float) -> float:
        """k(s) = os·F'(0)/s + K/φ [N·m·s/rad]: the slope in ė near the surface."""
        phi = s if self.phi is None else self.phi
        return self.output_scale * self.shape.slope0 / s + (math.inf if phi == 0
                                                             else self.k / phi)

    def scale_for_stiffness(self, k: float) -> float:
        """The s with k(s) = k [rad/s]; inf when the boundary layer alone is stiffer."""
        if self.phi is None:
            return (self.output_scale * self.shape.slope0 + self.k) / k
        rest = k - (math.inf if self.phi == 0 else self.k / self.phi)
        return self.output_scale * self.shape.slope0 / rest if rest > 0 else math.inf


@dataclass(frozen=True)
class LinearLaw:
    """CTLC / GTCTLC of one joint at rest (see the module docstring).

    Attributes:
        shape: F.
        mkp: M̂_jj·K_p [N·m/rad].
        mkv: M̂_jj·K_v [N·m·s/rad].
        output_scale: os [-].
        alpha: A on a normalised input (GTCTLC), or None (CTLC).
        alpha_input_scale: ais [N·m] (GTCTLC).
    """

    shape: FuzzyShape
    mkp: float
    mkv: float
    output_scale: float
    alpha: Callable[[float], float] | None = None
    alpha_input_scale: float | None = None

    unit = "N·m"

    def torque(self, e: float, s: float) -> float:
        """τ_law(e; s) [N·m] for an offset e [rad] and input scale s [N·m]."""
        l0 = self.mkp * e
        lin = _alpha(self.alpha, self.alpha_input_scale, l0) * l0
        return self.output_scale * self.shape(lin / s) + lin

    def stiffness(self, s: float) -> float:
        """k(s) = (1 + os·F'(0)/s)·M̂_jj·K_v [N·m·s/rad]."""
        return (1.0 + self.output_scale * self.shape.slope0 / s) * self.mkv

    def scale_for_stiffness(self, k: float) -> float:
        """The s with k(s) = k [N·m]; inf when M̂_jj·K_v alone is stiffer."""
        rest = k / self.mkv - 1.0
        return self.output_scale * self.shape.slope0 / rest if rest > 0 else math.inf


#: A model-free law of one joint at rest: ``torque(e, s)``, ``stiffness(s)``,
#: ``scale_for_stiffness(k)`` and its input scale's ``unit``.
Law = SlidingLaw | LinearLaw
