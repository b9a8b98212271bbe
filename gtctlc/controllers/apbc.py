"""Adaptive passivity-based control (Slotine–Li): PBC with its inertial parameters learnt.

q̇_r = q̇_d + Λe,  q̈_r = q̈_d + Λė,  s = ė + Λe
τ = Y(q, q̇, q̇_r, q̈_r)θ̂ + J_m q̈_r + K_D s,  θ̂̇ = ΓYᵀs,  θ̂(0) = θ of the nominal model

Y θ = M(q)q̈_r + C(q, q̇)q̇_r + g(q) without the armature J_m (the rotor inertias, known,
added as J_m q̈_r), for the 10 inertial parameters of every body
(:func:`~gtctlc.sim.passivity.inertial_parameters`); Y is the polarised regressor of
:class:`~gtctlc.sim.passivity.SlotineLiRegressor`. At t = 0 θ̂ = θ and the law is PBC's.
When the plant's parameters θ differ (an unknown payload), V = ½sᵀMs + ½θ̃ᵀΓ⁻¹θ̃
(θ̃ = θ̂ − θ) has V̇ = −sᵀK_D s ≤ 0: s → 0, and on an exciting trajectory θ̂ moves so
that Yθ̂ matches the plant's torques. Γ is diagonal, one rate per parameter (their
units differ: kg, kg·m, kg·m²); the automatic rule scales each by how strongly it moves
the torques (:mod:`gtctlc.gains.adaptation`).

θ̂ is per member, (B, p): the nominal θ at the first call of a run, then
θ̂ ← θ̂ + control_dt·ΓYᵀs once per call (explicit Euler, the torque of that call computed
with the θ̂ before the update), followed by the projection that keeps every body's mass
≥ 0 (its other parameters are left free).
"""

from __future__ import annotations

import numpy as np

from gtctlc.controllers.base import Controller
from gtctlc.controllers.pbc import DEFAULT_KD, DEFAULT_LAMBDA, reference_velocity
from gtctlc.controllers.registry import declared_default
from gtctlc.controllers.run_state import RunClock
from gtctlc.robot import Robot
from gtctlc.sim.passivity import PER_BODY, SlotineLiRegressor, inertial_parameters
from gtctlc.sim.reference import RefSample

__all__ = ["APBC"]

#: Default adaptation rate of every parameter (θ's units squared per joule).
DEFAULT_GAMMA = declared_default("APBC", "gamma")


class APBC(Controller):
    """Adaptive Slotine–Li controller on a (nominal) model's parameter structure.

    Args:
        model: The robot model the controller starts from (its θ is θ̂(0); its armature
            is taken as known).
        lam: Λ per joint [1/s], > 0.
        kd: Damping K_D per joint [N·m·s/rad], > 0.
        gamma: Γ's diagonal, one rate per inertial parameter (10 per body, in θ's order)
            [kg²/J for a mass, (kg·m)²/J for a first moment, (kg·m²)²/J for an inertia],
            ≥ 0 (0: that parameter is not adapted); a scalar is every parameter's.
        control_dt: The period of the calls, which integrates θ̂ [s].
        name: Label in tables and plots.

    Attributes:
        theta0: θ of the nominal model, (p,).
        theta: θ̂ of the current run, (B, p) (empty before its first call).
    """

    uses_model = True

    def __init__(self, model: Robot, lam=DEFAULT_LAMBDA, kd=DEFAULT_KD, gamma=DEFAULT_GAMMA,
                 *, control_dt: float = 1e-3, name: str = "APBC") -> None:
        super().__init__(model.nv, name)
        self.model = model
        self.lam = self.declared("lam", lam)
        self.kd = self.declared("kd", kd)
        self.theta0 = inertial_parameters(model.model)
        self.theta0.setflags(write=False)
        self.p = self.theta0.size
        self.gamma = self.declared("gamma", gamma, n=self.p, allow_zero=True)
        self.clock = RunClock(control_dt, name)
        self.control_dt = self.clock.dt
        self._regressor = SlotineLiRegressor(model.model)
        self._armature = np.array(model.model.armature, dtype=float)
        self._rate = self.control_dt * self.gamma  # control_dt·Γ
        # a single run's shape (none when the gains are per member), its gains as floats and
        # its rate
        one = self.lam.size == self.kd.size == self.n and self._rate.size == self.p
        self._single = (1, self.n) if one else None
        self._one_member = (self.lam.ravel().tolist(), self.kd.ravel().tolist(),
                            self._armature.tolist(), self._rate.reshape(-1))
        self._vectors: tuple[np.ndarray, ...] = ()  # a single run's, from its start on
        # the projection's lower bounds: 0 for every body's mass, −inf for the rest
        self._mass_floor = np.where(np.arange(self.p) % PER_BODY == 0, 0.0, -np.inf)
        self.reset()

    def reset(self) -> None:
        self.clock.clear()
        self._start(0)  # θ̂ is set at the first call of a run

    def _start(self, members: int) -> None:
        """θ̂ = θ of the nominal model for every member; for a single run, the (n,) rows
        its q, u, w, q̈_r, s, J_m q̈_r and K_D s are written into at once (views of one
        array, made at the start of a run: a copy of the law between runs has its own)."""
        self.theta = np.tile(self.theta0, (members, 1))
        if members == 1:
            vectors = np.empty((7, self.n))
            self._vectors = (vectors.reshape(-1), *vectors)  # the whole, and its rows

    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        if q.ndim == 1:  # one member as a joint vector
            rows = RefSample(*(np.reshape(x, (1, -1)) for x in ref))
            return self.torque(t, q[None, :], v[None, :], rows)[0]
        if q.shape == ref.q.shape == ref.v.shape == ref.a.shape == self._single:
            return self._torque_one_member(t, q, v, ref)
        v_r, a_r, s = reference_velocity(self.lam, q, v, ref)
        if self.clock.starts(t, s.shape):
            self._start(s.shape[0])
        theta = self.theta
        Y = self._regressor(q, v, v_r, a_r)  # (B, n, p)
        tau = np.matmul(Y, theta[:, :, None])[:, :, 0]  # Y θ̂, a matrix-vector product each
        tau += self._armature * a_r
        tau += self.kd * s
        theta += self._rate * np.matmul(s[:, None, :], Y)[:, 0]  # + control_dt·Γ Yᵀ s
        np.maximum(theta, self._mass_floor, out=theta)  # masses ≥ 0 (the others ≥ −inf)
        return tau

    def _torque_one_member(self, t: float, q: np.ndarray, v: np.ndarray,
                           ref: RefSample) -> np.ndarray:
        """:meth:`torque` of a single run, (1, n): q̇_r, q̈_r, s, the regressor's halved
        velocities, J_m q̈_r and K_D s on Python floats, written into (n,) arrays at once,
        the products with Y on (n, p) and the update on (p,) arrays: the array form's
        operations in its order, so the same bits (tested), with a third of its NumPy calls
        (~0.5 µs apiece on a few numbers, most of the law's cost at B = 1)."""
        lam, kd, armature, rate = self._one_member
        if self.clock.starts(t, q.shape):
            self._start(1)
        a_r, s, u, w, armature_a, damping = [], [], [], [], [], []
        joints = q.tolist()[0]
        for q_d, v_d, a_d, q_j, v_j, lam_j, kd_j, arm_j in zip(  # noqa: B905 - (1, n) rows
                ref.q.tolist()[0], ref.v.tolist()[0], ref.a.tolist()[0], joints,
                v.tolist()[0], lam, kd, armature):  # (strict=: a keyword call of zip, +0.3 µs)
            e, de = q_d - q_j, v_d - v_j
            lam_e = lam_j * e
            v_r, a_rj, s_j = v_d + lam_e, a_d + lam_j * de, de + lam_e  # reference_velocity
            a_r.append(a_rj)
            s.append(s_j)
            u.append((v_j + v_r) * 0.5)  # the regressor's halves
            w.append((v_j - v_r) * 0.5)
            armature_a.append(arm_j * a_rj)
            damping.append(kd_j * s_j)
        vectors, q_row, u_row, w_row, a_row, s_row, armature_row, damping_row = self._vectors
        vectors[:] = joints + u + w + a_r + s + armature_a + damping  # one call for 7 (n,)
        Y = self._regressor.member(q_row, u_row, w_row, a_row)  # (n, p)
        theta = self.theta[0]
        tau = Y.dot(theta)  # Y θ̂
        tau += armature_row
        tau += damping_row
        step = s_row.dot(Y)  # Yᵀ s
        step *= rate
        theta += step
        np.maximum(theta, self._mass_floor, out=theta)
        return tau[None]

    def gains(self) -> dict[str, list]:
        return {"lam": self.lam.tolist(), "kd": self.kd.tolist(),
                "gamma": self.gamma.tolist()}

    def shared(self) -> tuple[Robot]:
        return (self.model,)

    def rebuild(self, gains: dict) -> APBC:
        return APBC(self.model, control_dt=self.control_dt, name=self.name, **gains)
