"""The sampled-data simulation loop: controller at control_dt, plant in between.

Like a real digital controller, the controller runs every ``control_dt`` (default
1 ms) on the measured state, and its torque is held until the next sample (zero-order
hold). Torques saturate at the plant's effort limits (recorded in the Trace). The plant
is integrated between samples by fixed-step RK4 with ``plant_dt`` dividing
``control_dt``, or by SciPy's adaptive ``solve_ivp`` (``integrator="scipy"``).

A run that produces NaN/inf, or whose state leaves the sane bound
(|q| ≤ ``max_position``, |q̇| ≤ ``max_velocity``), stops with
:class:`~gtctlc.errors.SimulationDiverged` naming time, joint and controller, carrying the
trace up to that point.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pinocchio as pin

from gtctlc.checks import joint_vector
from gtctlc.controllers.base import Controller
from gtctlc.errors import ArgumentError, ShapeError, SimulationDiverged
from gtctlc.robot import Robot
from gtctlc.sim.reference import Reference, RefSample
from gtctlc.sim.settings import SimulationSettings
from gtctlc.sim.trace import Trace

__all__ = ["simulate"]


def _check_state(name: str, value, n: int, names: list[str]) -> np.ndarray:
    return joint_vector(np.asarray(value, dtype=float).reshape(-1), n, name,
                        error=ArgumentError, shape_error=ShapeError, names=names,
                        broadcast=False)


def simulate(
    plant: Robot,
    controller: Controller,
    reference: Reference,
    settings: SimulationSettings | None = None,
    *,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    disturbance: np.ndarray | None = None,
    scenario: str = "step",
) -> Trace:
    """Run one closed-loop simulation.

    Args:
        plant: The arm being controlled (its dynamics integrate the motion; may be a
            perturbed copy of the controller's model).
        controller: The control law, called every control period.
        reference: The desired trajectory (evaluated once on the sample grid).
        settings: Time steps, integrator, saturation, bounds. Defaults as in
            :class:`SimulationSettings`.
        q0: Initial joint positions [rad]; defaults to the reference's start.
        v0: Initial joint velocities [rad/s]; defaults to zero.
        disturbance: Joint torque disturbance [N·m], shape (N+1, n), value k held over
            [t_k, t_{k+1}) and added to the applied (saturated) torque.
        scenario: Scenario name recorded in the Trace.

    Returns:
        The Trace of the run.

    Raises:
        ShapeError: inconsistent joint counts or a disturbance of the wrong shape.
        ArgumentError: a non-finite initial state.
        SimulationDiverged: NaN/inf or a state outside the sane bound.
    """
    s = settings or SimulationSettings()
    n = plant.nv
    names = plant.joint_names
    if controller.n != n or reference.n != n:
        raise ShapeError(
            f"controller {controller.name!r} has {controller.n} joints and the reference "
            f"{reference.n}; the plant {plant.name!r} has {n}"
        )
    q = _check_state("q0", reference.start if q0 is None else q0, n, names).copy()
    v = _check_state("v0", np.zeros(n) if v0 is None else v0, n, names).copy()
    N = s.n_steps
    t = s.times
    ref = reference.evaluate(t)
    dist = np.zeros((N + 1, n))
    if disturbance is not None:
        d = np.asarray(disturbance, dtype=float)
        if d.shape != (N + 1, n):
            raise ShapeError(
                f"disturbance has shape {d.shape}; expected ({N + 1}, {n}) for "
                f"{N} control periods of {n} joints"
            )
        dist[:] = d

    QV = np.empty((N + 1, 2 * n))  # [q, v] per sample
    TAU_CMD = np.empty((N + 1, n))
    TAU = np.empty((N + 1, n))
    limit = plant.effort_limits if s.saturate else np.full(n, np.inf)
    limit = np.where(limit > 0, limit, np.inf)  # a URDF without effort limits gives 0
    neg_limit = -limit
    refs = [RefSample(a, b, c) for a, b, c in zip(ref.q, ref.v, ref.a, strict=True)]
    controller.reset()

    def diverged(k: int, why: str, bad: np.ndarray) -> SimulationDiverged:
        j = int(np.flatnonzero(bad)[0]) if np.any(bad) else 0
        trace = _trace(t, QV, ref, TAU_CMD, TAU, dist, limit, controller, scenario,
                       names, s, plant, reference, k)
        trace.success = False
        trace.message = (f"{controller.name} diverged at t = {t[k]:.6g} s on joint "
                         f"{names[j]!r}: {why}")
        return SimulationDiverged(trace.message, time=float(t[k]), joint=names[j],
                                  controller=controller.name, trace=trace)

    def check(k0: int, k1: int) -> None:
        """Raise for the first sample in [k0, k1) whose state is bad."""
        block = QV[k0:k1]
        bad_rows = ~np.all(np.isfinite(block), axis=1)
        bad_rows |= np.any(np.abs(block[:, :n]) > s.max_position, axis=1)
        bad_rows |= np.any(np.abs(block[:, n:]) > s.max_velocity, axis=1)
        bad_tau = ~np.all(np.isfinite(TAU_CMD[k0:k1 - 1]), axis=1)
        if np.any(bad_tau) and (not np.any(bad_rows)
                                or np.argmax(bad_tau) < np.argmax(bad_rows)):
            k = k0 + int(np.argmax(bad_tau))
            raise diverged(k, f"controller torque is not finite ({TAU_CMD[k].tolist()})",
                           ~np.isfinite(TAU_CMD[k]))
        if not np.any(bad_rows):
            return
        k = k0 + int(np.argmax(bad_rows))
        qk, vk = QV[k, :n], QV[k, n:]
        if not (np.all(np.isfinite(qk)) and np.all(np.isfinite(vk))):
            raise diverged(k, f"state is not finite (q = {qk.tolist()}, v = {vk.tolist()})",
                           ~np.isfinite(qk) | ~np.isfinite(vk))
        raise diverged(k, f"state left the sane bound |q| ≤ {s.max_position} rad, "
                          f"|v| ≤ {s.max_velocity} rad/s (q = {qk.tolist()}, "
                          f"v = {vk.tolist()})",
                       (np.abs(qk) > s.max_position) | (np.abs(vk) > s.max_velocity))

    step = _plant_stepper(plant, s, np.concatenate([q, v]))
    X = step.state  # the plant state [q, v], advanced in place by step()
    q_view, v_view = X[:n].view(), X[n:].view()
    q_view.flags.writeable = False  # controllers read the state, never write it
    v_view.flags.writeable = False
    tau_in = np.empty(n)
    has_dist = disturbance is not None
    check_every = 64
    last_checked = 0
    torque = controller.torque
    minimum, maximum, add, copyto = np.minimum, np.maximum, np.add, np.copyto
    qv_rows, tau_rows, cmd_rows, dist_rows = list(QV), list(TAU), list(TAU_CMD), list(dist)
    times = t.tolist()
    for k in range(N + 1):
        copyto(qv_rows[k], X)
        if k - last_checked >= check_every:
            check(last_checked, k + 1)
            last_checked = k + 1
        tau_cmd = torque(times[k], q_view, v_view, refs[k])
        copyto(cmd_rows[k], tau_cmd)
        tau = tau_rows[k]
        minimum(tau_cmd, limit, out=tau)
        maximum(tau, neg_limit, out=tau)
        if k < N:
            if has_dist:
                add(tau, dist_rows[k], out=tau_in)
                step(tau_in)
            else:
                step(tau)
    check(last_checked, N + 2)
    return _trace(t, QV, ref, TAU_CMD, TAU, dist, limit, controller, scenario, names, s,
                  plant, reference, N + 1)


def _trace(t, QV, ref, TAU_CMD, TAU, dist, limit, controller, scenario, names, s, plant,
           reference, k) -> Trace:
    n = len(names)
    settings = {
        **asdict(s),
        "plant": plant.name,
        "controller_class": type(controller).__name__,
        "gains": controller.gains(),
        "reference": reference.describe(),
        "effort_limits": plant.effort_limits.tolist(),
        "velocity_limits": plant.velocity_limits.tolist(),
    }
    return Trace(
        t=t[:k].copy(), q=QV[:k, :n].copy(), v=QV[:k, n:].copy(), q_d=ref.q[:k].copy(),
        v_d=ref.v[:k].copy(), tau_cmd=TAU_CMD[:k].copy(), tau=TAU[:k].copy(),
        tau_dist=dist[:k].copy(), saturated=np.abs(TAU_CMD[:k]) > limit,
        controller=controller.name, scenario=scenario, joint_names=list(names),
        settings=settings,
    )


def _plant_stepper(plant: Robot, s: SimulationSettings, X: np.ndarray):
    """A function τ → None advancing the state [q, v] in place by one control period.

    The state lives in ``step.state`` (initialised from X), a (2n,) array updated in place.

    The torque is held over the period. Fixed-step RK4 keeps its four stages in one
    (4, 3n) buffer whose row i is [q_i, v_i, a_i]: the stage derivative [v_i, a_i] is then
    a contiguous slice of the same row, and the update X += h/6·(k1 + 2k2 + 2k3 + k4) is a
    single dot product. No array is allocated per step apart from ABA's result.
    """
    model = plant.model
    data = model.createData()
    n = plant.nv
    has_friction = bool(np.any(plant.viscous_friction) or np.any(plant.coulomb_friction))
    friction = plant.friction_torque
    aba = pin.aba

    if s.integrator == "scipy":
        from scipy.integrate import solve_ivp

        def f(_t, x, tau):
            v = x[n:]
            u = tau - friction(v) if has_friction else tau
            return np.concatenate([v, aba(model, data, x[:n], v, u)])

        def step_scipy(tau):
            sol = solve_ivp(f, (0.0, s.control_dt), X, method="DOP853", rtol=s.rtol,
                            atol=s.atol, args=(tau.copy(),))
            X[:] = sol.y[:, -1]

        step_scipy.state = X  # type: ignore[attr-defined]
        return step_scipy

    h = s.control_dt / s.substeps
    substeps = range(s.substeps)
    W = np.zeros((4, 3 * n))
    W[0, : 2 * n] = X
    X_state = W[0, : 2 * n]  # the state is stage 0's [q, v]
    Qs = [W[i, :n] for i in range(4)]
    Vs = [W[i, n : 2 * n] for i in range(4)]
    As = [W[i, 2 * n :] for i in range(4)]
    Z = [W[i, : 2 * n] for i in range(4)]
    # Z_i = X + c_i·D_{i−1} as one dot product: [1, c_i] · (2, 2n) strided view whose rows
    # are X (offset 0) and D_{i−1} = [v_{i−1}, a_{i−1}] (offset 3n(i−1) + n).
    item = W.itemsize
    pairs = [np.lib.stride_tricks.as_strided(W, shape=(2, 2 * n),
                                             strides=((3 * n * (i - 1) + n) * item, item),
                                             writeable=False) for i in (1, 2, 3)]
    coef = [np.array([1.0, 0.5 * h]), np.array([1.0, 0.5 * h]), np.array([1.0, h])]
    derivs = W[:, n:]
    weights = np.array([1.0, 2.0, 2.0, 1.0]) * (h / 6.0)
    incr = np.empty(2 * n)
    u = np.empty(n)
    dot, add, subtract = np.dot, np.add, np.subtract
    q0, v0, a0 = Qs[0], Vs[0], As[0]
    q1, v1, a1 = Qs[1], Vs[1], As[1]
    q2, v2, a2 = Qs[2], Vs[2], As[2]
    q3, v3, a3 = Qs[3], Vs[3], As[3]
    p1, p2, p3 = pairs
    c1, c2, c3 = coef
    z1, z2, z3 = Z[1], Z[2], Z[3]

    def step_rk4(tau):
        for _ in substeps:
            if has_friction:
                a0[:] = aba(model, data, q0, v0, subtract(tau, friction(v0), out=u))
                dot(c1, p1, out=z1)
                a1[:] = aba(model, data, q1, v1, subtract(tau, friction(v1), out=u))
                dot(c2, p2, out=z2)
                a2[:] = aba(model, data, q2, v2, subtract(tau, friction(v2), out=u))
                dot(c3, p3, out=z3)
                a3[:] = aba(model, data, q3, v3, subtract(tau, friction(v3), out=u))
            else:
                a0[:] = aba(model, data, q0, v0, tau)
                dot(c1, p1, out=z1)
                a1[:] = aba(model, data, q1, v1, tau)
                dot(c2, p2, out=z2)
                a2[:] = aba(model, data, q2, v2, tau)
                dot(c3, p3, out=z3)
                a3[:] = aba(model, data, q3, v3, tau)
            dot(weights, derivs, out=incr)
            add(X_state, incr, out=X_state)

    step_rk4.state = X_state  # type: ignore[attr-defined]
    return step_rk4
