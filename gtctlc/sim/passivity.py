"""The Slotine–Li term and its regressor, batched: M(q)a + C(q, q̇)r + g(q) for B members.

Passivity-based laws need C(q, q̇)q̇_r, the Coriolis matrix at the *measured* velocity
times the *reference* velocity; ``rnea(q, q̇_r, q̈_r)`` would give C(q, q̇_r)q̇_r, which
is wrong. With the Christoffel C, C(q, u)w = Σ_jk Γ_ijk u_j w_k is a symmetric bilinear
form in (u, w) (Γ_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i) is symmetric in j, k),
and its quadratic form is what RNEA computes: C(q, u)u = rnea(q, u, 0) − g(q). So, by
polarisation, with u = ½(q̇ + r) and w = ½(q̇ − r),

    M(q)a + C(q, q̇)r + g(q) = rnea(q, u, a) − rnea₀(q, w, 0)

where rnea₀ is RNEA on the same model with gravity off: C(q, u)u − C(q, w)w = C(q, q̇)r.
That is two RNEA passes, one ``pin.rneaInParallel`` call each over the batch
(:class:`SlotineLiTerm`). Ṁ − 2C is skew-symmetric for this C, which is what makes
V = ½sᵀMs a Lyapunov function of the Slotine–Li law.

The same polarisation of ``pin.computeJointTorqueRegressor`` gives the regressor
Y(q, q̇, r, a) with Y θ = M(q)a + C(q, q̇)r + g(q) for the inertial parameters θ (10 per
body, Pinocchio's order m, m·c, I about the joint frame's origin:
:func:`inertial_parameters`) (:class:`SlotineLiRegressor`). The regressor does not hold
the armature (reflected rotor inertia): RNEA adds armature·a to the torque, the
regressor does not, so M(q)a above is Y's part plus armature·a, which the caller adds.
Pinocchio has no batched regressor: members are stacked, :data:`REGRESSOR_CHUNK` at a
time, as independent copies of the arm in one model (:func:`~gtctlc.sim.dynamics.
stack_models`), whose regressor is block-diagonal; each member's block is computed from
its own subtree alone, so a member gets the same bits in any batch.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from gtctlc.sim.dynamics import DEFAULT_THREADS, SharedModel, stack_models

__all__ = ["PER_BODY", "REGRESSOR_CHUNK", "SlotineLiRegressor", "SlotineLiTerm", "gravity_free",
           "inertial_parameters", "mass_columns"]

#: Members per stacked model in the regressor (its dense (c·n) × (c·10·n) matrix is
#: cleared at every call: a larger chunk costs more per member, a smaller one more calls;
#: measured on the PUMA at B = 64, interleaved: 4, 6 and 8 within 4 % of each other, 11
#: +15 %, 16 +32 %, 2 +25 %).
REGRESSOR_CHUNK = 8
#: Inertial parameters per body.
PER_BODY = 10


def gravity_free(model: pin.Model) -> pin.Model:
    """A copy of ``model`` with gravity off (its RNEA at a = 0 is C(q, u)u alone)."""
    free = pin.Model(model)
    free.gravity = pin.Motion.Zero()
    return free


def inertial_parameters(model: pin.Model) -> np.ndarray:
    """θ of the model's bodies, (10·(njoints − 1),): per body [m, m·c_x, m·c_y, m·c_z,
    I_xx, I_xy, I_yy, I_xz, I_yz, I_zz] [kg, kg·m, kg·m²], I about the joint frame's
    origin (Pinocchio's ``toDynamicParameters``)."""
    return np.concatenate([model.inertias[j].toDynamicParameters()
                           for j in range(1, model.njoints)])


def mass_columns(model: pin.Model) -> np.ndarray:
    """The indices of the bodies' masses in θ."""
    return np.arange(model.njoints - 1) * PER_BODY


def _halves(v: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """u = ½(v + r) and w = ½(v − r) (halving is exact: only the sums round)."""
    u, w = v + r, v - r
    u *= 0.5
    w *= 0.5
    return u, w


class SlotineLiTerm:
    """τ = M(q)a + C(q, q̇)r + g(q) [N·m] for B members sharing one model (armature in M).

    Args:
        model: The ``pin.Model`` the law believes in.
        threads: OpenMP threads per Pinocchio call.

    Called as ``term(q, v, r, a)`` on (B, n) arrays (q [rad], q̇ [rad/s], r [rad/s],
    a [rad/s²]), it returns a new (B, n) array: two ``rneaInParallel`` calls.
    """

    def __init__(self, model: pin.Model, threads: int = DEFAULT_THREADS) -> None:
        self.model = model
        self._with_gravity = SharedModel(model, threads)
        self._without_gravity = SharedModel(gravity_free(model), threads)
        self._zeros = np.zeros((0, model.nv))

    def __call__(self, q: np.ndarray, v: np.ndarray, r: np.ndarray,
                 a: np.ndarray) -> np.ndarray:
        u, w = _halves(v, r)
        if self._zeros.shape != q.shape:
            self._zeros = np.zeros(q.shape)
        out = np.empty(q.shape)
        cross = np.empty(q.shape)
        self._with_gravity.rnea(q, u, np.ascontiguousarray(a), out)
        self._without_gravity.rnea(q, w, self._zeros, cross)
        out -= cross
        return out


class SlotineLiRegressor:
    """Y(q, q̇, r, a), (B, n, 10·bodies), with Y θ = M(q)a + C(q, q̇)r + g(q) − armature·a.

    Args:
        model: The ``pin.Model`` whose parameter structure the law adapts.
        chunk: Members per stacked model.

    Called as ``regressor(q, v, r, a)`` on (B, n) arrays, it returns a new (B, n, p)
    array: two regressor calls per chunk of members.
    """

    def __init__(self, model: pin.Model, chunk: int = REGRESSOR_CHUNK) -> None:
        self.model = model
        self.n = int(model.nv)
        self.p = PER_BODY * (model.njoints - 1)
        self.chunk = int(chunk)
        self._stacks: dict[int, tuple] = {}
        self._plans: dict[int, list[tuple]] = {}
        self._one = self._stack(1)[:5]  # a member alone: the arm's model, its gravity-free
        # copy, their Data and the zero acceleration

    def _stack(self, c: int) -> tuple:
        """The stacked models of c members (with and without gravity), their Data, and the
        flat indices of the c diagonal (n, p) blocks in the stacked (c·n, c·p) regressor
        (each member's own: the regressor of a stacked model is block-diagonal)."""
        if c not in self._stacks:
            with_g = stack_models([self.model] * c)
            free = gravity_free(with_g)
            member, row, col = np.ogrid[:c, :self.n, :self.p]
            blocks = member * (self.n * c * self.p + self.p) + row * (c * self.p) + col
            self._stacks[c] = (with_g, with_g.createData(), free, free.createData(),
                               np.zeros(c * self.n), blocks)
        return self._stacks[c]

    def __call__(self, q: np.ndarray, v: np.ndarray, r: np.ndarray,
                 a: np.ndarray) -> np.ndarray:
        B = q.shape[0]
        u, w = _halves(v, r)
        if a.shape != q.shape:
            a = np.broadcast_to(a, q.shape)
        if B == 1:  # one member: its rows as they are
            return self.member(q[0], u[0], w[0], a[0])[None]
        regressor = pin.computeJointTorqueRegressor  # a new C-ordered array per call
        out = np.empty((B, self.n, self.p))
        qf, uf, wf, af = (np.ascontiguousarray(x).reshape(-1) for x in (q, u, w, a))
        for rows, members, model, data, free, free_data, zeros, blocks in self._plan(B):
            with_g = regressor(model, data, qf[rows], uf[rows], af[rows]).take(blocks, mode="clip")
            np.subtract(with_g, regressor(free, free_data, qf[rows], wf[rows], zeros).take(
                blocks, mode="clip"), out=out[members])  # the diagonal blocks (clip: unbuffered)
        return out

    def member(self, q: np.ndarray, u: np.ndarray, w: np.ndarray, a: np.ndarray) -> np.ndarray:
        """One member's Y, a new (n, p) array, from its (n,) joint vectors q [rad],
        u = ½(q̇ + r) and w = ½(q̇ − r) [rad/s] (halved by the caller), a [rad/s²]: the two
        regressor calls on the arm's own model."""
        model, data, free, free_data, zeros = self._one
        y = pin.computeJointTorqueRegressor(model, data, q, u, a)
        y -= pin.computeJointTorqueRegressor(free, free_data, q, w, zeros)
        return y if y.ndim == 2 else y.reshape(self.n, self.p)  # one joint: Pinocchio's vector

    def _plan(self, B: int) -> list[tuple]:
        """The chunks of a batch of B members: their rows in the flattened (B·n,) joint
        vectors, their members, and their stacked models (:meth:`_stack`)."""
        if B not in self._plans:
            self._plans[B] = [(slice(s0 * self.n, s1 * self.n), slice(s0, s1),
                               *self._stack(s1 - s0))
                              for s0 in range(0, B, self.chunk)
                              for s1 in [min(s0 + self.chunk, B)]]
        return self._plans[B]
