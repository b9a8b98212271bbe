"""The integral term ``ki`` of the model-free laws: ż = e, with conditional integration.

A memoryless law of (e, ė) must leave a static offset under gravity
(:mod:`gtctlc.analysis.static_offset`): at rest its torque equals g only at some
e ≠ 0. An integral of the error removes it: FSMC and GTFSMC add k_i z to their surface
(S = ė + λe + k_i z, k_i [1/s²]), CTLC and GTCTLC K_i z inside L
(L = M̂(q̈_d + K_v ė + K_p e + K_i z), K_i [1/s³]), with z = ∫e dt [rad·s] per member
and joint. Near rest the law is then a PID whose integral pole sits near −k_i/λ (FSMC)
or −K_i/K_p (CTLC): the offset decays at that rate (the automatic rule,
:mod:`gtctlc.gains.beyond`, puts it at ω/4).

Conditional integration (Åström and Hägglund's two forms): z is held on a joint

* whose commanded torque is at or beyond its effort limit while its error would push it
  further (e·τ > 0: z raises S or L, which raises τ): anti-windup at saturation;
* whose error is outside the integration band, |e| > ``ki_band`` [rad] (default inf:
  no band): the integral then sums only the settling error, not the whole transient, whose
  ∫e dt would otherwise carry the step 20-34 % past its goal on the PUMA (B6's ki).

Elsewhere z ← z + control_dt·e once per call (explicit Euler); z is 0 at the first call
of a run.

``ki = None`` (the default) is the paper's law: no integral, the same torques bit for bit,
and no ``ki`` among the gains. A given ki (0 included) is listed in the gains with its
band; an all-0 ki computes nothing either.
"""

from __future__ import annotations

from collections.abc import Sequence
from operator import mul

import numpy as np

from gtctlc.controllers.base import Controller, gain_vector
from gtctlc.controllers.run_state import RunClock
from gtctlc.errors import ArgumentError, GainError

__all__ = ["IntegralLaw", "IntegralTerm", "band_vector", "with_common_ki"]


def band_vector(value, n: int, what: str) -> np.ndarray:
    """An integration band per joint [rad]: > 0, inf allowed (no band); (n,) or (B, n)."""
    try:
        arr = np.asarray(value, dtype=float)
        bad = np.asarray(value).dtype == bool or bool(np.any(~(arr > 0)))  # NaN too
    except (TypeError, ValueError):
        bad = True
    if bad:
        raise GainError(f"{what} = {value!r}: expected numbers > 0 (inf: no band), a "
                        f"scalar or {n} values")
    finite = gain_vector(np.where(np.isinf(arr), 1.0, arr), n, what)  # the shape check
    out = np.where(np.isinf(np.broadcast_to(arr, finite.shape)), np.inf, finite)
    out.setflags(write=False)
    return out


class IntegralTerm:
    """z = ∫e dt per member and joint, held where the torque saturates or |e| > band.

    Args:
        ki: The integral gain per joint (its unit is the law's), ≥ 0; (n,) or (B, n).
        n: Number of joints.
        effort_limits: τ_max per joint [N·m], > 0; None: no limit.
        control_dt: The period of the calls [s].
        what: The law's name, for messages.
        unit: ki's unit.
        band: The integration band [rad] per joint, > 0 (inf: none).
    """

    def __init__(self, ki, n: int, effort_limits, control_dt: float, what: str,
                 unit: str, band=np.inf) -> None:
        self.ki = gain_vector(ki, n, f"{what} ki [{unit}]", allow_zero=True)
        self.active = bool(np.any(self.ki))
        self.band = band_vector(band, n, f"{what} ki_band [rad]")
        self.effort_limits = (None if effort_limits is None else
                              gain_vector(effort_limits, n, f"{what} effort_limits [N·m]"))
        self._limits = np.full(n, np.inf) if self.effort_limits is None else self.effort_limits
        self.clock = RunClock(control_dt, what)
        self.control_dt = self.clock.dt
        # z: an array, or while a run of floats holds it, a list in C order of its shape
        self._z: np.ndarray = np.zeros((0, n))
        self._z_floats: list[float] | None = None
        self._z_shape: tuple[int, ...] = (0, n)
        self._set_floats(n)

    @property
    def z(self) -> np.ndarray:
        """The integral z = ∫e dt per member and joint [rad·s], (B, n) (empty before a
        run's first call)."""
        if self._z_floats is not None:  # from the float path: to an array, once
            self._z = np.array(self._z_floats).reshape(self._z_shape)
            self._z_floats = None
        return self._z

    @z.setter
    def z(self, value: np.ndarray) -> None:
        self._z, self._z_floats = value, None

    def _set_floats(self, n: int) -> None:
        """The float path's shape (ki's, the band's and the limits' together) and, per
        element in C order, ki and (band, limit) as Python floats (none when they do not
        broadcast)."""
        self._one_member: tuple[int, int] | None = None
        try:
            shape = np.broadcast_shapes(self.ki.shape, self.band.shape, self._limits.shape)
        except ValueError:  # members of different counts: the array path says so
            self._float_shapes: tuple[tuple[int, ...], ...] = ()
            return
        self._float_shapes = (shape, (1, *shape)) if len(shape) == 1 else (shape,)
        # a single run's shape, which update() takes on floats whatever the caller
        self._one_member = (1, n) if shape in ((n,), (1, n)) else None
        self._ki_floats = np.broadcast_to(self.ki, shape).ravel().tolist()
        self._bounds = list(zip(np.broadcast_to(self.band, shape).ravel().tolist(),
                                np.broadcast_to(self._limits, shape).ravel().tolist(),
                                strict=True))

    def on_floats(self, shape: tuple[int, ...]) -> bool:
        """Whether an error of this shape (B, n) runs on floats (:meth:`term_floats`,
        :meth:`update_floats`): as many elements as ki, the band and the limits."""
        return shape in self._float_shapes

    def reset(self) -> None:
        """Forget the run's integral."""
        self.clock.clear()
        self.z = np.zeros((0, self.ki.shape[-1]))

    def term(self, t: float, e: np.ndarray) -> np.ndarray:
        """k_i·z at time t [s] for the error e (B, n) [rad]: z = 0 at a run's first call."""
        if self.clock.starts(t, e.shape):
            self.z = np.zeros(e.shape)
        return self.ki * self.z

    def term_floats(self, t: float, shape: tuple[int, ...]) -> list[float]:
        """:meth:`term` for an error of ``shape`` (:meth:`on_floats`) as Python floats in
        C order: the same products. z stays a list of floats until it is read."""
        if self.clock.starts(t, shape):
            self._z_floats, self._z_shape = [0.0] * len(self._ki_floats), shape
        return list(map(mul, self._ki_floats, self._z_list()))

    def _z_list(self) -> list[float]:
        """z as floats in C order (its shape kept), converted from the array if need be."""
        if self._z_floats is None:
            self._z_floats, self._z_shape = self._z.ravel().tolist(), self._z.shape
        return self._z_floats

    def update(self, e: np.ndarray, tau: np.ndarray) -> None:
        """z ← z + control_dt·e, except where |e| > band, or |τ| ≥ τ_max and e·τ > 0
        (held).

        A single run, (1, n), is updated on Python floats (:meth:`update_floats`)."""
        if e.shape == self._one_member:
            self.update_floats(e.tolist()[0], tau.tolist()[0])
            return
        keep = (np.abs(e) <= self.band) & ((np.abs(tau) < self._limits) | (e * tau <= 0))
        self.z += keep * (self.control_dt * e)

    def update_floats(self, e: list[float], tau: list[float]) -> None:
        """:meth:`update` on Python floats, e [rad] and τ [N·m] in C order, as many as z
        holds (:meth:`on_floats`): the same comparisons and the same products
        (z + (dt·e)·keep, keep 0 or 1), so the same bits (tested), without NumPy's per-call
        cost on a few numbers (~10 array operations). z stays a list until it is read:
        term_floats and update_floats ~1.9 µs a call at B = 1 (3.1 with z an array)."""
        dt = self.control_dt
        self._z_floats = [  # (zip without strict=: a keyword call, 0.3 µs slower)
            z_j + dt * e_j * (abs(e_j) <= band and (abs(t_j) < limit or e_j * t_j <= 0.0))
            for z_j, e_j, t_j, (band, limit) in zip(  # noqa: B905 - as many each
                self._z_list(), e, tau, self._bounds)]


class IntegralLaw(Controller):
    """A model-free law with an optional integral term (FSMC, CTLC and their GT forms).

    Subclasses call :meth:`init_integral` in their constructor, list
    :meth:`integral_gains` among their gains and pass :meth:`integral_settings` on when
    they rebuild.
    """

    integral: IntegralTerm | None = None
    integrates: bool = False

    def init_integral(self, ki, band, effort_limits, control_dt: float, unit: str) -> None:
        """Set up the integral term (None for ``ki = None``, the paper's law)."""
        if ki is None:
            if band is not None:
                raise GainError(f"{self.name}: ki_band = {band!r} is given without ki; the "
                                "band is where the integral term integrates")
            return
        self.integral = IntegralTerm(ki, self.n, effort_limits, control_dt, self.name, unit,
                                     np.inf if band is None else band)
        self.integrates = self.integral.active

    def reset(self) -> None:
        if self.integral is not None:
            self.integral.reset()

    def integral_on_floats(self, shape: tuple[int, ...]) -> bool:
        """Whether a call on a state of ``shape`` (B, n) may take the law's float path as
        far as the integral goes: none, or one whose float path takes that shape."""
        return not self.integrates or self.integral.on_floats(shape)  # type: ignore[union-attr]

    def integral_gains(self) -> dict[str, list]:
        """``ki`` [the law's unit] and ``ki_band`` [rad] when ki was given, else nothing."""
        if self.integral is None:
            return {}
        return {"ki": self.integral.ki.tolist(), "ki_band": self.integral.band.tolist()}

    def integral_settings(self) -> dict:
        """What a rebuild passes on besides the gains: the effort limits and control_dt."""
        if self.integral is None:
            return {}
        limits = self.integral.effort_limits
        return {"effort_limits": None if limits is None else limits.tolist(),
                "control_dt": self.integral.control_dt}

    @classmethod
    def stack(cls, members: Sequence[Controller]) -> Controller:
        return super().stack(with_common_ki(members))


def with_common_ki(members: Sequence[Controller]) -> list[Controller]:
    """The members of a batch, each listing ki when any does (ki = 0 for the others), so
    that :meth:`Controller.stack` finds the same gain keys in every member.

    Raises:
        ArgumentError: members with an integral that differ in their effort limits or
            control_dt (a batch shares them).
    """
    members = list(members)
    settings = [m.integral_settings() if isinstance(m, IntegralLaw) else {} for m in members]
    given = [s for s in settings if s]
    if any(s != given[0] for s in given):
        raise ArgumentError("the members of a batch differ in their integral term's effort "
                            f"limits or control_dt ({given[0]} and others); a batch shares "
                            "them")
    if not given or len(given) == len(members):
        return members
    return [m if s else m.rebuild({**m.gains(), "ki": 0.0, **given[0]})
            for m, s in zip(members, settings, strict=True)]
