"""The single-run code path before the batched engine, frozen: only for "before" ratios.

A copy of what ``simulate`` and the six controllers did per control step at commit
cb7ae60 (before issue 14, with the amended CTLC/GTCTLC law): the loop over one run with
its hand-strided RK4 (one ``as_strided`` stage buffer, BLAS dot products) and the
controllers' plain-Python float paths (``ScaledFuzzy`` and ``Saturation`` on joint
vectors). The benchmarks time it side by side with the engine, in the same process, so
that "today" and "after" are measured under the same load. Nothing in gtctlc uses it.

:func:`legacy_controller` rebuilds a controller of today's API from one of the engine's
(same gains, same fuzzy systems, same model).
"""

from __future__ import annotations

from operator import mul

import numpy as np
import pinocchio as pin

from gtctlc.controllers.registry import family

__all__ = ["legacy_controller", "legacy_simulate"]


class _Saturation:
    def __init__(self, phi) -> None:
        phi = np.asarray(phi, dtype=float)
        self.sign_only = bool(np.all(phi == 0))
        self.inv_phi = np.where(phi > 0, 1.0 / np.where(phi > 0, phi, 1.0), 0.0)
        self.inv_phi_list = self.inv_phi.tolist()

    def __call__(self, S):
        if self.sign_only:
            return np.sign(S)
        return np.array([s * p if -1.0 <= s * p <= 1.0 or s != s else
                         (1.0 if s * p > 1.0 else -1.0)
                         for s, p in zip(S.tolist(), self.inv_phi_list)])  # noqa: B905


class _ScaledFuzzy:
    def __init__(self, system, input_scale, output_scale) -> None:
        self.system = system
        inv_in = 1.0 / np.asarray(input_scale, dtype=float)
        self.output_scale = np.broadcast_to(np.asarray(output_scale, dtype=float), inv_in.shape)
        self.inv_in_list = inv_in.tolist()
        self.out_list = self.output_scale.tolist()

    def __call__(self, x):
        ys = self.system.evaluate_floats(list(map(mul, x.tolist(), self.inv_in_list)))
        return np.array(list(map(mul, ys, self.out_list)))


class _Legacy:
    """Today's per-step law of one family, on (n,) joint vectors."""

    def __init__(self, ctrl) -> None:
        gains = ctrl.gains()
        self.g_names = {k: v for k, v in gains.items() if k == "alpha_scales"}
        g = {k: np.asarray(v, dtype=float) for k, v in gains.items() if k != "alpha_scales"}
        self.kind, self.name, self.g = type(ctrl).__name__, ctrl.name, g
        if family(self.kind).uses_model:
            self.model, self.data = ctrl.model.model, ctrl.model.model.createData()
        if "phi" in g:
            self.sat = _Saturation(g["phi"])
        if "input_scale" in g:
            self.fuzzy = _ScaledFuzzy(ctrl.tau_fuzzy.system, g["input_scale"],
                                      g["output_scale"])
        if "alpha_input_scale" in g:
            self.alpha = _ScaledFuzzy(ctrl.alpha.system, g["alpha_input_scale"], 1.0)
        self.torque = getattr(self, f"_{self.kind.lower()}")

    def reset(self) -> None:
        pass

    def _ctc(self, t, q, v, ref):
        g = self.g
        return pin.rnea(self.model, self.data, q, v,
                        ref.a + g["kv"] * (ref.v - v) + g["kp"] * (ref.q - q))

    def _smc(self, t, q, v, ref):
        g = self.g
        de = ref.v - v
        S = de + g["lam"] * (ref.q - q)
        tau = pin.rnea(self.model, self.data, q, v, ref.a + g["lam"] * de)
        tau += g["k"] * self.sat(S)
        return tau

    def _fsmc(self, t, q, v, ref, alpha=None):
        g = self.g
        S = (ref.v - v) + g["lam"] * (ref.q - q)
        return self.fuzzy(S) + g["k"] * self.sat(S)

    def _gtfsmc(self, t, q, v, ref):
        g = self.g
        e, de = ref.q - q, ref.v - v
        a = self.alpha(de + g["lam"] * e)
        S = de + a * g["lam"] * e
        return self.fuzzy(S) + g["k"] * self.sat(S)

    def _linear_part(self, e, de, a_d, kp_factor=1.0, kv_factor=1.0):
        g = self.g
        return g["m_hat"] @ (a_d + kv_factor * g["kv"] * de + kp_factor * g["kp"] * e)

    def _ctlc(self, t, q, v, ref):
        L = self._linear_part(ref.q - q, ref.v - v, ref.a)
        return self.fuzzy(L) + L

    def _gtctlc(self, t, q, v, ref):
        e, de = ref.q - q, ref.v - v
        a = self.alpha(self._linear_part(e, de, ref.a))
        scales = self.g_names.get("alpha_scales", ["kp", "kv"])
        L = self._linear_part(e, de, ref.a, a if "kp" in scales else 1.0,
                              a if "kv" in scales else 1.0)
        return self.fuzzy(L) + L


def legacy_controller(ctrl) -> _Legacy:
    """Today's per-step version of an engine controller (same gains and systems)."""
    return _Legacy(ctrl)


def legacy_simulate(plant, controller, reference, settings, q0, disturbance=None,
                    scenario: str = "step"):
    """Today's single-run loop (RK4): the run's Trace (no divergence handling)."""
    from gtctlc.sim.reference import RefSample
    from gtctlc.sim.trace import Trace

    s, n = settings, plant.nv
    N = s.n_steps
    ref = reference.evaluate(s.times)
    dist = np.zeros((N + 1, n)) if disturbance is None else np.asarray(disturbance, float)
    QV, TAU_CMD, TAU = np.empty((N + 1, 2 * n)), np.empty((N + 1, n)), np.empty((N + 1, n))
    limit = np.where(plant.effort_limits > 0, plant.effort_limits, np.inf)
    neg_limit = -limit
    refs = [RefSample(a, b, c) for a, b, c in zip(ref.q, ref.v, ref.a, strict=True)]
    step = _plant_stepper(plant, s, np.concatenate([q0, np.zeros(n)]))
    X = step.state
    q_view, v_view = X[:n].view(), X[n:].view()
    q_view.flags.writeable = v_view.flags.writeable = False
    torque, minimum, maximum, copyto = controller.torque, np.minimum, np.maximum, np.copyto
    qv_rows, tau_rows, cmd_rows, dist_rows = list(QV), list(TAU), list(TAU_CMD), list(dist)
    tau_in = np.empty(n)
    times = s.times.tolist()
    last = 0
    for k in range(N + 1):
        copyto(qv_rows[k], X)
        if k - last >= 64:
            if not np.all(np.isfinite(QV[last:k + 1])):
                raise RuntimeError("diverged")
            last = k + 1
        tau_cmd = torque(times[k], q_view, v_view, refs[k])
        copyto(cmd_rows[k], tau_cmd)
        tau = tau_rows[k]
        minimum(tau_cmd, limit, out=tau)
        maximum(tau, neg_limit, out=tau)
        if k < N:
            if disturbance is not None:
                np.add(tau, dist_rows[k], out=tau_in)
                step(tau_in)
            else:
                step(tau)
    return Trace(t=s.times, q=QV[:, :n].copy(), v=QV[:, n:].copy(), q_d=ref.q, v_d=ref.v,
                 tau_cmd=TAU_CMD, tau=TAU, tau_dist=dist, saturated=np.abs(TAU_CMD) > limit,
                 controller=controller.name, scenario=scenario,
                 joint_names=list(plant.joint_names),
                 settings={"velocity_limits": plant.velocity_limits.tolist()})


def _plant_stepper(plant, s, X):
    model, data, n = plant.model, plant.model.createData(), plant.nv
    aba = pin.aba
    h = s.control_dt / s.substeps
    substeps = range(s.substeps)
    W = np.zeros((4, 3 * n))
    W[0, : 2 * n] = X
    X_state = W[0, : 2 * n]
    Qs, Vs, As = ([W[i, a:b] for i in range(4)] for a, b in ((0, n), (n, 2 * n), (2 * n, 3 * n)))
    Z = [W[i, : 2 * n] for i in range(4)]
    item = W.itemsize
    pairs = [np.lib.stride_tricks.as_strided(W, shape=(2, 2 * n),
                                             strides=((3 * n * (i - 1) + n) * item, item),
                                             writeable=False) for i in (1, 2, 3)]
    coef = [np.array([1.0, 0.5 * h]), np.array([1.0, 0.5 * h]), np.array([1.0, h])]
    derivs = W[:, n:]
    weights = np.array([1.0, 2.0, 2.0, 1.0]) * (h / 6.0)
    incr = np.empty(2 * n)
    dot, add = np.dot, np.add
    q0, v0, a0 = Qs[0], Vs[0], As[0]
    q1, v1, a1 = Qs[1], Vs[1], As[1]
    q2, v2, a2 = Qs[2], Vs[2], As[2]
    q3, v3, a3 = Qs[3], Vs[3], As[3]
    p1, p2, p3 = pairs
    c1, c2, c3 = coef
    z1, z2, z3 = Z[1], Z[2], Z[3]

    def step_rk4(tau):
        for _ in substeps:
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
