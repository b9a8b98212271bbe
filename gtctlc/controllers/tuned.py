"""The gain-tuned fuzzy controllers GTFSMC and GTCTLC (the paper's section 6, eqs. 31-32).

A second Mamdani system, the supervisor A(·), maps the distance to the sliding surface
S₀ to a gain factor α ∈ (0, 1] (near 1 close to the surface, smaller far from it):

* GTFSMC: S₀ = ė + λe; α = A(S₀); S = ė + αλe (+ k_i z with ``ki``); then the FSMC law
  on S.
* GTCTLC: S₀ = L = M̂(q̈_d + K_v ė + K_p e) with the base gains [N·m]; α = A(S₀);
  K_p ← αK_p and K_v ← αK_v inside L (eqs. 31-32; ``alpha_scales`` says which of the
  two α multiplies, both by default; with ``ki``, + M̂K_i z in L); then the CTLC law
  τ = τ_fuzzy(L) + L on that L. α changes both the fuzzy input and the linear part.

The integral term (``ki``, default None) is not part of S₀: α judges the distance to the
memoryless surface (:mod:`gtctlc.controllers.integral`).

With α ≡ 1 each equals its base controller sample for sample.
"""

from __future__ import annotations

from collections.abc import Sequence
from operator import mul
from typing import ClassVar

import numpy as np

from gtctlc.controllers.ctlc import CTLC
from gtctlc.controllers.fsmc import FSMC
from gtctlc.controllers.fuzzy_common import FuzzyMap, ScaledFuzzy, errors_on_floats
from gtctlc.controllers.registry import declared_defaults
from gtctlc.errors import GainError
from gtctlc.sim.reference import RefSample

__all__ = ["ALPHA_SCALES", "GTCTLC", "GTFSMC", "check_alpha_scales"]

#: The declared gain defaults of GTFSMC and GTCTLC (their registry rows).
GTFSMC_DEFAULTS = declared_defaults("GTFSMC")
GTCTLC_DEFAULTS = declared_defaults("GTCTLC")


def _supervisor(alpha: FuzzyMap | None, n: int, scale, name: str) -> ScaledFuzzy:
    if alpha is None:
        from gtctlc.fuzzy import default_alpha_supervisor

        alpha = default_alpha_supervisor()
    return ScaledFuzzy(alpha, n, scale, 1.0, f"{name} alpha")


class GTFSMC(FSMC):
    """FSMC whose surface slope is tuned online: S = ė + A(S₀)·λe.

    Args:
        n: Number of joints.
        tau_fuzzy: As for :class:`~gtctlc.controllers.fsmc.FSMC`.
        alpha: The supervisor A on a normalised input (default:
            :func:`gtctlc.fuzzy.default_alpha_supervisor`).
        alpha_input_scale: |S₀| [rad/s] mapped to the edge of A's input universe
            (default 10 rad/s: |S₀(0)| = λ·1 rad for a unit step with FSMC's default λ).
        **gains: lam, k, phi, input_scale, output_scale (and ki, ki_band,
            effort_limits, control_dt) as for FSMC.
    """

    #: Two fuzzy systems a call: floats pay up to ~12 inputs (GTCTLC at 9: 18.3 against
    #: 20.2 µs on arrays; at 12 even).
    floats_up_to: ClassVar[int] = 12

    def __init__(self, n: int, tau_fuzzy: FuzzyMap | None = None,
                 alpha: FuzzyMap | None = None, *,
                 alpha_input_scale=GTFSMC_DEFAULTS["alpha_input_scale"],
                 name: str = "GTFSMC", **gains) -> None:
        super().__init__(n, tau_fuzzy, name=name, **gains)
        self.alpha = _supervisor(alpha, n, alpha_input_scale, name)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        if self.on_floats(q, ref):
            return self._torque_on_floats(t, q, v, ref)
        e = ref.q - q
        de = ref.v - v
        a = self.alpha(de + self.lam * e)
        if self.integrates:
            return self.integrated(t, e, de + a * self.lam * e)
        return self.law(de + a * self.lam * e)

    def on_floats(self, q: np.ndarray, ref: RefSample) -> bool:
        """FSMC's float path, with A evaluating as many floats."""
        return super().on_floats(q, ref) and self.alpha.float_size == q.size

    def _torque_on_floats(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample
                          ) -> np.ndarray:
        """:meth:`torque`'s operations on Python floats (a few members), the same bits."""
        e, de = errors_on_floats(q, v, ref)
        lam = self._floats[1]  # type: ignore[index]
        a = self.alpha.floats([d + m * x for d, m, x in zip(de, lam, e)])  # noqa: B905
        return self.law_on_floats(t, e, [d + (f * m) * x for d, f, m, x in zip(  # noqa: B905
            de, a, lam, e)], q.shape)

    def gain_factor(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample
                    ) -> np.ndarray:
        """α = A(S₀), S₀ = ė + λe, per joint (dimensionless), as :meth:`torque` uses it."""
        return self.alpha(ref.v - v + self.lam * (ref.q - q))

    def gains(self) -> dict[str, list]:
        return {**super().gains(), "alpha_input_scale": self.alpha.input_scale.tolist()}

    def shared(self) -> tuple:
        return (self.tau_fuzzy.system, self.alpha.system)

    def rebuild(self, gains: dict) -> GTFSMC:
        return GTFSMC(self.n, self.tau_fuzzy.system, self.alpha.system, name=self.name,
                      **{**self.integral_settings(), **gains})


#: The gains GTCTLC's α may multiply inside L (config ``alpha_scales``).
ALPHA_SCALES = GTCTLC_DEFAULTS["alpha_scales"]


def check_alpha_scales(value, what: str) -> tuple[str, ...]:
    """Validate ``alpha_scales``: a non-empty list of distinct names from ALPHA_SCALES."""
    if (not isinstance(value, list | tuple) or not value or len(set(value)) != len(value)
            or not all(isinstance(x, str) and x in ALPHA_SCALES for x in value)):
        raise GainError(f"{what} = {value!r}: expected a non-empty list of distinct names "
                        f"from {list(ALPHA_SCALES)}")
    return tuple(x for x in ALPHA_SCALES if x in value)


class GTCTLC(CTLC):
    """CTLC whose gains are tuned online: α = A(L₀), K_p ← αK_p, K_v ← αK_v inside L.

    Args:
        n: Number of joints.
        m_hat: Constant inertia estimate [kg·m²].
        tau_fuzzy: As for :class:`~gtctlc.controllers.ctlc.CTLC`.
        alpha: The supervisor A on a normalised input (default supervisor).
        alpha_input_scale: |S₀| = |L| with the base gains [N·m] mapped to the edge of A's
            input universe (default 50 N·m, CTLC's default input scale).
        alpha_scales: Which gains α multiplies: ``["kp", "kv"]`` (default, eqs. 31-32:
            the PD as a whole) or one of them (``["kp"]`` raises the damping far from
            the surface, the analogue of GTFSMC's αλ).
        **gains: kp, kv, input_scale [N·m], output_scale (and ki, ki_band,
            effort_limits, control_dt) as for CTLC.
    """

    #: Two fuzzy systems a call: floats pay up to ~12 inputs (GTCTLC at 9: 18.3 against
    #: 20.2 µs on arrays; at 12 even).
    floats_up_to: ClassVar[int] = 12

    def __init__(self, n: int, m_hat, tau_fuzzy: FuzzyMap | None = None,
                 alpha: FuzzyMap | None = None, *,
                 alpha_input_scale=GTCTLC_DEFAULTS["alpha_input_scale"],
                 alpha_scales: Sequence[str] = ALPHA_SCALES, name: str = "GTCTLC",
                 **gains) -> None:
        super().__init__(n, m_hat, tau_fuzzy, name=name, **gains)
        self.alpha = _supervisor(alpha, n, alpha_input_scale, name)
        self.alpha_scales = check_alpha_scales(alpha_scales, f"{name} alpha_scales")
        self._scales_kp, self._scales_kv = "kp" in self.alpha_scales, "kv" in self.alpha_scales

    def on_floats(self, q: np.ndarray, ref: RefSample) -> bool:
        """CTLC's float path, with A evaluating as many floats."""
        return super().on_floats(q, ref) and self.alpha.float_size == q.size

    def _torque_on_floats(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample
                          ) -> np.ndarray:
        """:meth:`torque`'s operations on Python floats (a few members), the same bits."""
        e, de = errors_on_floats(q, v, ref)
        a_d = ref.a.ravel().tolist()
        _, kp, kv, _ = self._floats  # type: ignore[misc]
        a = self.alpha.floats(self.linear_on_floats(e, de, a_d, kp, kv))
        return self.law_on_floats(e, self.linear_on_floats(
            e, de, self.acceleration_on_floats(t, a_d, q.shape),
            list(map(mul, a, kp)) if self._scales_kp else kp,
            list(map(mul, a, kv)) if self._scales_kv else kv), q.shape)

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        if self.on_floats(q, ref):
            return self._torque_on_floats(t, q, v, ref)
        e = ref.q - q
        de = ref.v - v
        a = self.alpha(self.linear_part(e, de, ref.a))
        a_d = self.integral_acceleration(t, e, ref.a) if self.integrates else ref.a
        L = self.linear_part(e, de, a_d, a if self._scales_kp else None,
                             a if self._scales_kv else None)
        return self.law_integrated(e, L) if self.integrates else self.law(L)

    def gain_factor(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample
                    ) -> np.ndarray:
        """α = A(S₀), S₀ = L with the base gains [N·m], per joint (dimensionless), as
        :meth:`torque` uses it."""
        return self.alpha(self.linear_part(ref.q - q, ref.v - v, ref.a))

    def gains(self) -> dict[str, list]:
        return {**super().gains(), "alpha_input_scale": self.alpha.input_scale.tolist(),
                "alpha_scales": list(self.alpha_scales)}

    def shared(self) -> tuple:
        return (self.tau_fuzzy.system, self.alpha.system)

    def rebuild(self, gains: dict) -> GTCTLC:
        return GTCTLC(self.n, tau_fuzzy=self.tau_fuzzy.system, alpha=self.alpha.system,
                      name=self.name, **{**self.integral_settings(), **gains})
