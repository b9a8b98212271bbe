"""Joint friction in the plant: asymmetric Coulomb, Stribeck and viscous, per member.

The friction torque on joint j is τ_f = −r(q̇), the resistance

    r(q̇) = [F_c± + (F_s − F_c±)·exp(−(|q̇|/v_s)^δ)]·tanh(q̇/v_ε) + F_v·q̇

(F_c+ where q̇ ≥ 0, F_c− where q̇ < 0), so that near rest (v_ε ≪ |q̇| ≪ v_s) it is
F_s·sign q̇ + F_v q̇ and fast (|q̇| ≫ v_s) F_c± sign q̇ + F_v q̇. The Robot's own options
(viscous B, Coulomb T_c smoothed as T_c·tanh(q̇/0.01)) are the special case F_v = B,
F_c± = F_s = T_c, v_ε = 0.01 rad/s, computed with the same operations (the same bits).

:func:`joint_friction` resolves each member's parameters from its
:class:`~gtctlc.sim.realism.Friction` table, the URDF's ``<dynamics damping friction>``
(Pinocchio's URDF parser reads them into ``model.damping`` and the dry-friction limits)
and its Robot's options; :class:`JointFriction` evaluates r element-wise on (B, n) arrays.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from gtctlc.errors import ConfigError
from gtctlc.robot import Robot
from gtctlc.robot.model import COULOMB_SMOOTHING
from gtctlc.sim.realism import Friction, per_joint

__all__ = ["JointFriction", "joint_friction", "urdf_friction"]


def urdf_friction(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The URDF's ``<dynamics damping friction>`` of the kept joints: (F_v [N·m·s/rad],
    F_c+ [N·m], F_c− [N·m]), 0 where the URDF gives none (Pinocchio reads ``friction``
    into the upper dry-friction limit and its negative into the lower)."""
    m = robot.model
    if hasattr(m, "upperDryFrictionLimit"):
        upper, lower = np.array(m.upperDryFrictionLimit), -np.array(m.lowerDryFrictionLimit)
    else:  # pragma: no cover - Pinocchio before 3.4: one friction for both directions
        upper = lower = np.array(m.friction)
    return np.array(m.damping, dtype=float), upper.astype(float), lower.astype(float)


@dataclass
class JointFriction:
    """Friction parameters of B members, each (B, n) (see the module's formula).

    Attributes:
        coulomb_positive, coulomb_negative: F_c+ and F_c− [N·m].
        static_positive, static_negative: F_s on either side [N·m] (the table's one F_s,
            or F_c± where it gives none: no Stribeck effect).
        stribeck_velocity: v_s [rad/s].
        stribeck_exponent: δ.
        viscous: F_v [N·m·s/rad].
        smoothing: v_ε [rad/s].
    """

    coulomb_positive: np.ndarray
    coulomb_negative: np.ndarray
    static_positive: np.ndarray
    static_negative: np.ndarray
    stribeck_velocity: np.ndarray
    stribeck_exponent: np.ndarray
    viscous: np.ndarray
    smoothing: np.ndarray

    @property
    def any(self) -> bool:
        """Whether any member has friction."""
        return any(bool(np.any(a)) for a in (self.coulomb_positive, self.coulomb_negative,
                                              self.static_positive, self.static_negative,
                                              self.viscous))

    @property
    def asymmetric(self) -> bool:
        """Whether friction differs between the two directions anywhere."""
        return not (np.array_equal(self.coulomb_positive, self.coulomb_negative)
                    and np.array_equal(self.static_positive, self.static_negative))

    @property
    def stribeck(self) -> bool:
        """Whether F_s ≠ F_c± anywhere (else the Stribeck term is 0 and not computed)."""
        return not (np.array_equal(self.static_positive, self.coulomb_positive)
                    and np.array_equal(self.static_negative, self.coulomb_negative))

    def resistance(self, v: np.ndarray) -> np.ndarray:
        """r(q̇) [N·m] at velocities v (B, n) [rad/s]; the friction torque is −r."""
        shape = np.broadcast_shapes(np.shape(v), self.viscous.shape)
        out = np.empty(shape)
        wide = JointFriction(*(np.broadcast_to(getattr(self, f.name), shape).copy()
                               for f in dataclasses.fields(self)))
        wide.bind(np.ascontiguousarray(np.broadcast_to(v, shape)), out)()
        return out

    def bind(self, v: np.ndarray, out: np.ndarray) -> Callable[[], None]:
        """A call with no arguments writing r(v) into ``out`` (both (B, n), fixed
        buffers); the Stribeck and asymmetry terms only where some member has them."""
        fc_pos, fc_neg, fs_pos, fs_neg, vs, delta, fv, eps = (
            self.coulomb_positive, self.coulomb_negative, self.static_positive,
            self.static_negative, self.stribeck_velocity, self.stribeck_exponent,
            self.viscous, self.smoothing)
        t, s = np.empty_like(out), np.empty_like(out)
        fc, fs = fc_pos.copy(), fs_pos.copy()
        pos = np.empty(out.shape, dtype=bool)
        asymmetric, stribeck = self.asymmetric, self.stribeck
        zero = np.zeros(())
        divide, multiply, add, copyto = np.divide, np.multiply, np.add, np.copyto

        def resistance() -> None:
            divide(v, eps, t)
            np.tanh(t, t)                                  # tanh(q̇/v_ε)
            if asymmetric:
                np.greater_equal(v, zero, pos)
                copyto(fc, fc_neg)
                copyto(fc, fc_pos, where=pos)              # F_c± by the sign of q̇
            if stribeck:
                if asymmetric:
                    copyto(fs, fs_neg)
                    copyto(fs, fs_pos, where=pos)
                np.abs(v, s)
                divide(s, vs, s)
                np.power(s, delta, s)
                np.negative(s, s)
                np.exp(s, s)                               # exp(−(|q̇|/v_s)^δ)
                np.subtract(fs, fc, out)
                multiply(out, s, s)
                add(fc, s, s)                              # F_c± + (F_s − F_c±)·exp(…)
                multiply(s, t, t)
            else:
                multiply(fc, t, t)
            multiply(fv, v, out)
            add(out, t, out)                               # … + F_v·q̇

        return resistance


def joint_friction(tables: Sequence[Friction | None], robots: Sequence[Robot]) -> JointFriction:
    """The friction of B members, (B, n) each: member b's table (its keys given, else the
    URDF's ``<dynamics>`` when the table reads it, else 0), times its ``scale``, plus its
    Robot's viscous and Coulomb options; a member without a table has its Robot's options
    alone (the same numbers the ideal loop subtracts).

    Raises:
        ConfigError: a per-joint value of the wrong length (naming the joints), a static
            friction below the Coulomb friction.
    """
    rows = [_member(table, robot) for table, robot in zip(tables, robots, strict=True)]
    return JointFriction(*(np.array([row[i] for row in rows]) for i in range(8)))


def _member(table: Friction | None, robot: Robot) -> tuple[np.ndarray, ...]:
    """One member's (F_c+, F_c−, F_s+, F_s−, v_s, δ, F_v, v_ε), each (n,)."""
    n = robot.nv
    tc, b = robot.coulomb_friction, robot.viscous_friction
    if table is None:
        return (tc, tc, tc, tc, np.ones(n), np.full(n, 2.0), b, np.full(n, COULOMB_SMOOTHING))
    pos, neg, static, viscous = _given(table, robot)
    k = table.scale
    pos_k, neg_k = k * pos + tc, k * neg + tc
    fs_pos, fs_neg = (pos_k, neg_k) if static is None else (k * static + tc,) * 2
    names = robot.joint_names
    vs = per_joint(table.stribeck_velocity, n, "realism friction.stribeck_velocity", names,
                   "positive")
    delta = per_joint(table.stribeck_exponent, n, "realism friction.stribeck_exponent", names,
                      "positive")
    return (pos_k, neg_k, fs_pos, fs_neg, vs, delta, k * viscous + b,
            np.full(n, table.smoothing))


def _given(table: Friction, robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray | None,
                                                   np.ndarray]:
    """F_c+, F_c−, F_s (or None) and F_v of a table on this arm, the URDF's where the table
    reads it and gives none."""
    n, names = robot.nv, robot.joint_names

    def vector(key: str) -> np.ndarray | None:
        value = getattr(table, key)
        return None if value is None else per_joint(value, n, f"realism friction.{key}",
                                                    names, "nonnegative")

    damping, urdf_pos, urdf_neg = urdf_friction(robot) if table.urdf else (np.zeros(n),) * 3
    both, pos, neg = vector("coulomb"), vector("coulomb_positive"), vector("coulomb_negative")
    pos = pos if pos is not None else both if both is not None else urdf_pos
    neg = neg if neg is not None else both if both is not None else urdf_neg
    viscous = vector("viscous")
    static = vector("static")
    if static is not None and np.any(static < np.maximum(pos, neg)):
        j = int(np.argmax(static < np.maximum(pos, neg)))
        raise ConfigError(f"realism friction.static on joint {names[j]!r} = {static[j]:g} "
                          f"N·m: expected at least the Coulomb friction "
                          f"{max(pos[j], neg[j]):g} N·m (the breakaway torque)")
    return pos, neg, static, damping if viscous is None else viscous
