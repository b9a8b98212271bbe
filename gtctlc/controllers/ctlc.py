"""Computed-torque-like control (the paper's eqs. 25-30): no model at run time.

L = M̂(q̈_d + K_v ė + K_p e)        (eq. 26: a torque [N·m])
τ = τ_fuzzy(L) + L

L is CTC's law with the model replaced by a constant inertia estimate M̂ (by default the
diagonal of M at the home pose, computed once by the experiment builder) and without
N(q, q̇); the fuzzy term τ_fuzzy(L), whose input is L itself scaled per joint by an
input scale in N·m, stands in for N and the model error. The controller never sees the
robot.

With an integral gain ``ki`` (K_i [1/s³]; default None, the paper's law),
L = M̂(q̈_d + K_v ė + K_p e + K_i z), ż = e, held while the torque saturates or |e|
exceeds the band ``ki_band`` (:mod:`gtctlc.controllers.integral`): the static offset
under gravity is removed.
"""

from __future__ import annotations

from operator import add
from typing import ClassVar

import numpy as np

from gtctlc.controllers.base import gain_vector
from gtctlc.controllers.fuzzy_common import (
    FLOAT_LAW_SIZE,
    FloatGains,
    FuzzyMap,
    ScaledFuzzy,
    errors_on_floats,
)
from gtctlc.controllers.integral import IntegralLaw
from gtctlc.controllers.registry import declared_defaults
from gtctlc.errors import GainError
from gtctlc.sim.reference import RefSample

__all__ = ["CTLC", "InertiaProduct", "inertia_estimate"]


def inertia_estimate(m_hat, n: int, what: str = "m_hat") -> np.ndarray:
    """Validate M̂ [kg·m²]: an (n,) diagonal or (n, n) symmetric positive-definite matrix
    (or (B, n, n), one per member of a batch).

    Returns:
        The (n, n) (or (B, n, n)) matrix, read-only.
    """
    try:
        arr = np.asarray(m_hat, dtype=float)
    except (TypeError, ValueError) as exc:
        raise GainError(f"{what} = {m_hat!r} is not a vector or a square matrix of numbers "
                        f"[kg·m²]") from exc
    if arr.ndim == 3:  # one per member
        arr = np.array([inertia_estimate(m, n, what) for m in arr])
        arr.setflags(write=False)
        return arr
    if arr.ndim <= 1:
        diag = gain_vector(arr, n, f"{what} [kg·m²]")
        arr = np.diag(diag)
    if arr.shape != (n, n):
        raise GainError(f"{what} has shape {arr.shape}; expected ({n},) or ({n}, {n})")
    if not np.all(np.isfinite(arr)) or not np.allclose(arr, arr.T):
        raise GainError(f"{what} = {arr.tolist()} must be finite and symmetric")
    if np.min(np.linalg.eigvalsh(arr)) <= 0:
        raise GainError(f"{what} = {arr.tolist()} must be positive definite")
    arr = arr.copy()
    arr.setflags(write=False)
    return arr


class InertiaProduct:
    """x ↦ M̂x for x (n,) or (B, n) [rad/s²] → [N·m], M̂ (n, n) or (B, n, n) per member.

    A diagonal M̂ (the default, diag M(home)) is an element-wise product. A full one is
    summed by ``einsum``, not a matrix product: BLAS may sum in an order that depends on
    B, which would make a member of a batch differ in its last bits from the run alone.
    """

    def __init__(self, m_hat: np.ndarray) -> None:
        self.m_hat = m_hat
        diag = np.diagonal(m_hat, axis1=-2, axis2=-1)
        is_diagonal = np.array_equal(m_hat, diag[..., :, None] * np.eye(m_hat.shape[-1]))
        #: M̂'s diagonal, (n,) or (B, n), when M̂ is diagonal; else None.
        self.diagonal = np.ascontiguousarray(diag) if is_diagonal else None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self.diagonal is not None:
            return self.diagonal * x
        return np.einsum("...ij,...j->...i", self.m_hat, x)


#: CTLC's declared gain defaults (its registry row).
DEFAULTS = declared_defaults("CTLC")


class CTLC(IntegralLaw):
    """Computed-torque-like controller: τ = τ_fuzzy(L) + L, L = M̂(q̈_d + K_v ė + K_p e).

    Args:
        n: Number of joints.
        m_hat: Constant inertia estimate M̂ [kg·m²], (n,) diagonal or (n, n).
        tau_fuzzy: Fuzzy system on a normalised input (default: the paper's Table 1).
        kp: K_p [1/s²], > 0.
        kv: K_v [1/s], > 0.
        input_scale: |L| [N·m] mapped to the edge of the fuzzy input universe.
        output_scale: Factor on the fuzzy output torque (dimensionless).
        ki: Integral gain K_i [1/s³], ≥ 0; None (default): no integral (the paper's law).
        effort_limits: τ_max per joint [N·m] at which ki's integral is held (None: never).
        ki_band: The integration band [rad]: z integrates only where |e| ≤ ki_band, > 0
            (default inf: everywhere; given only with ki).
        control_dt: The period of the calls, which integrates z [s] (with ki only).
        name: Label.

    The defaults are generic (CTC's ω = 10 rad/s, ζ = 0.6575; a fuzzy universe of
    ±50 N·m); paper.toml gives the PUMA 560's per-joint gains and the rule behind them.
    """

    uses_model = False
    #: The most inputs (members × joints) of its float path (:data:`FLOAT_LAW_SIZE`).
    floats_up_to: ClassVar[int] = FLOAT_LAW_SIZE

    def __init__(self, n: int, m_hat, tau_fuzzy: FuzzyMap | None = None, *,
                 kp=DEFAULTS["kp"], kv=DEFAULTS["kv"], input_scale=DEFAULTS["input_scale"],
                 output_scale=DEFAULTS["output_scale"], ki=None, ki_band=None,
                 effort_limits=None, control_dt: float = 1e-3, name: str = "CTLC") -> None:
        super().__init__(n, name)
        self.m_hat = inertia_estimate(m_hat, n, f"{name} m_hat")
        self.kp = self.declared("kp", kp)
        self.kv = self.declared("kv", kv)
        self.tau_fuzzy = ScaledFuzzy(tau_fuzzy, n, input_scale, output_scale, name)
        self._m_hat = InertiaProduct(self.m_hat)
        self.init_integral(ki, ki_band, effort_limits, control_dt, "1/s³")
        self._floats = self._float_gains()

    def _float_gains(self) -> FloatGains | None:
        """The float path's shape and K_p, K_v, diag M̂ as Python floats (one per member and
        joint): for a law of at most FLOAT_LAW_SIZE inputs whose τ_fuzzy evaluates
        floats, M̂ diagonal; else None."""
        diag = self._m_hat.diagonal
        size = self.tau_fuzzy.float_size
        if not 0 < size <= self.floats_up_to or diag is None or \
                any(g.size != size for g in (self.kp, self.kv, diag)):
            return None
        return (self.kp.shape, self.kp.ravel().tolist(), self.kv.ravel().tolist(),
                diag.ravel().tolist())

    def linear_part(self, e: np.ndarray, de: np.ndarray, a_d: np.ndarray,
                    kp_factor: np.ndarray | None = None,
                    kv_factor: np.ndarray | None = None) -> np.ndarray:
        """L = M̂(q̈_d + f_v·K_v ė + f_p·K_p e) [N·m], the gains times factors f (eq. 26;
        None: 1)."""
        kv = self.kv if kv_factor is None else kv_factor * self.kv
        kp = self.kp if kp_factor is None else kp_factor * self.kp
        return self._m_hat(a_d + kv * de + kp * e)

    def law(self, L: np.ndarray) -> np.ndarray:
        """τ = τ_fuzzy(L) + L [N·m]."""
        return self.tau_fuzzy(L) + L

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        if self.on_floats(q, ref):
            e, de = errors_on_floats(q, v, ref)
            _, kp, kv, _ = self._floats  # type: ignore[misc]
            a_d = self.acceleration_on_floats(t, ref.a.ravel().tolist(), q.shape)
            return self.law_on_floats(e, self.linear_on_floats(e, de, a_d, kp, kv), q.shape)
        if self.integrates:
            e = ref.q - q
            L = self.linear_part(e, ref.v - v, self.integral_acceleration(t, e, ref.a))
            return self.law_integrated(e, L)
        return self.law(self.linear_part(ref.q - q, ref.v - v, ref.a))

    def on_floats(self, q: np.ndarray, ref: RefSample) -> bool:
        """Whether this call takes the float path: a state and reference of the gains'
        shape (a few members), an integral term (with ki) of that shape too. Its
        operations are the array path's, element by element in the same order: the same
        bits, without NumPy's per-call cost on a few numbers."""
        return self._floats is not None and q.shape == ref.q.shape == ref.v.shape == \
            ref.a.shape == self._floats[0] and self.integral_on_floats(q.shape)

    def linear_on_floats(self, e: list[float], de: list[float], a_d: list[float],
                         kp: list[float], kv: list[float]) -> list[float]:
        """:meth:`linear_part` on Python floats, L = M̂(q̈_d + K_v ė + K_p e) [N·m] with M̂
        diagonal, the gains given (C order)."""
        diag = self._floats[3]  # type: ignore[index]
        return [m * ((a + v * d) + p * x)
                for m, a, v, d, p, x in zip(diag, a_d, kv, de, kp, e)]  # noqa: B905

    def acceleration_on_floats(self, t: float, a_d: list[float], shape: tuple[int, ...]
                               ) -> list[float]:
        """:meth:`integral_acceleration` on Python floats (C order) for a state of
        ``shape``: q̈_d + K_i z with ki, else q̈_d [rad/s²]."""
        if not self.integrates:
            return a_d
        return list(map(add, a_d, self.integral.term_floats(t, shape)))  # type: ignore[union-attr]

    def law_on_floats(self, e: list[float], L: list[float], shape: tuple[int, ...]
                      ) -> np.ndarray:
        """:meth:`law` on Python floats (e [rad], L [N·m] in C order), as an array of
        ``shape`` [N·m]; with ki, z then updated once (:meth:`law_integrated`)."""
        tau = list(map(add, self.tau_fuzzy.floats(L), L))
        if self.integrates:
            self.integral.update_floats(e, tau)  # type: ignore[union-attr]
        return np.array(tau).reshape(shape)

    def integral_acceleration(self, t: float, e: np.ndarray, a_d: np.ndarray) -> np.ndarray:
        """q̈_d + K_i z [rad/s²], the integral's place in L (z = 0 at a run's start)."""
        assert self.integral is not None
        return a_d + self.integral.term(t, e)

    def law_integrated(self, e: np.ndarray, L: np.ndarray) -> np.ndarray:
        """τ = τ_fuzzy(L) + L [N·m], then z updated once (held where τ saturates)."""
        assert self.integral is not None
        tau = self.law(L)
        self.integral.update(e, tau)
        return tau

    def gains(self) -> dict[str, list]:
        return {"kp": self.kp.tolist(), "kv": self.kv.tolist(),
                "input_scale": self.tau_fuzzy.input_scale.tolist(),
                "output_scale": self.tau_fuzzy.output_scale.tolist(),
                "m_hat": self.m_hat.tolist(), **self.integral_gains()}

    def shared(self) -> tuple:
        return (self.tau_fuzzy.system,)

    def rebuild(self, gains: dict) -> CTLC:
        return CTLC(self.n, tau_fuzzy=self.tau_fuzzy.system, name=self.name,
                    **{**self.integral_settings(), **gains})
