"""Independent dynamics for the tests of the laws beyond the paper: the Christoffel C from
central differences of CRBA's M, element by element, and the PUMA's gain-rule context.

Nothing here calls gtctlc's polarised RNEA or regressor: the tests compare those with
these.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pinocchio as pin

__all__ = ["STEP", "christoffel", "explicit_term", "mass_derivatives", "model_with",
           "puma_context", "slotine_li_reference"]

#: Central-difference step of ∂M/∂q [rad]: truncation ~1e-12, rounding ~1e-10 N·m.
STEP = 1e-6


def mass_derivatives(mass_matrix, q: np.ndarray) -> list[np.ndarray]:
    """∂M/∂q_k for every k, by central differences of M."""
    out = []
    for k in range(q.size):
        h = np.zeros_like(q)
        h[k] = STEP
        out.append((mass_matrix(q + h) - mass_matrix(q - h)) / (2 * STEP))
    return out


def christoffel(mass_matrix, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C(q, v)_ij = Σ_k ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)·v_k, element by element."""
    dM = mass_derivatives(mass_matrix, q)
    n = q.size
    C = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            for k in range(n):
                C[i, j] += 0.5 * (dM[k][i, j] + dM[j][i, k] - dM[i][j, k]) * v[k]
    return C


def slotine_li_reference(robot, q, v, r, a) -> np.ndarray:
    """M(q)a + C(q, v)r + g(q) of a Robot with the explicit Christoffel C [N·m]."""
    return (robot.mass_matrix(q) @ a + christoffel(robot.mass_matrix, q, v) @ r
            + robot.gravity(q))


def model_with(model: pin.Model, theta: np.ndarray) -> pin.Model:
    """A copy of ``model`` whose bodies have the inertial parameters θ (10 per body; a
    massless body with no first moment keeps its rotational inertia, which Pinocchio's
    ``FromDynamicParameters`` would make NaN dividing 0 by 0)."""
    out = pin.Model(model)
    for body in range(model.njoints - 1):
        params = np.asarray(theta[10 * body:10 * body + 10], dtype=float)
        if params[0] == 0 and not np.any(params[1:4]):
            xx, xy, yy, xz, yz, zz = params[4:]
            rotational = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
            out.inertias[body + 1] = pin.Inertia(0.0, np.zeros(3), rotational)
        else:
            out.inertias[body + 1] = pin.Inertia.FromDynamicParameters(params)
    return out


def explicit_term(model: pin.Model, q, v, r, a) -> np.ndarray:
    """M(q)a + C(q, v)r + g(q) of a ``pin.Model`` (armature in M), explicit C [N·m]."""
    data = model.createData()

    def mass_matrix(x):
        M = pin.crba(model, data, x)
        return np.triu(M) + np.triu(M, 1).T

    return (mass_matrix(q) @ a + christoffel(mass_matrix, q, v) @ r
            + pin.computeGeneralizedGravity(model, data, q))


@functools.cache
def puma_context():
    """The rules' Context of the paper's PUMA step (home −0.5, −0.5, −1.0 rad, a 1 rad step,
    1 ms), and its Robot."""
    from gtctlc.config.gain_rules import GainRules
    from gtctlc.errors import PhysicalInertiaWarning
    from gtctlc.fuzzy import default_alpha_supervisor, paper_tau_fuzzy
    from gtctlc.gains.derive import Context
    from gtctlc.gains.facts import arm_facts
    from gtctlc.robot import Robot

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicalInertiaWarning)
        robot = Robot.puma560()
    home = np.array([-0.5, -0.5, -1.0])
    facts = arm_facts(robot, home, home + 1.0, 1e-3)
    m_hat = np.diag(facts.inertia_home)
    return Context(facts, GainRules(), paper_tau_fuzzy(), default_alpha_supervisor(),
                   m_hat), robot


def assert_calls_match(law, elements, rng, state: str | None = None, calls: int = 40,
                       dt: float = 1e-3) -> None:
    """Drive a batch law and one per-element implementation per member through the same
    random states and references, call after call, and compare their torques (1e-9 N·m)
    and, when named, their states (1e-10)."""
    from gtctlc.sim.reference import RefSample

    B, n = len(elements), law.n
    q, v = rng.uniform(-1, 1, (2, B, n))
    for k in range(calls):
        qd, vd, ad = rng.uniform(-1, 1, (3, B, n))
        tau = law.torque(k * dt, q, v, RefSample(qd, vd, ad))
        for b, element in enumerate(elements):
            np.testing.assert_allclose(tau[b], element.torque(q[b], v[b], qd[b], vd[b], ad[b]),
                                       rtol=0, atol=1e-9, err_msg=f"member {b}, call {k}")
            if state is not None:
                np.testing.assert_allclose(getattr(law, state)[b], getattr(element, state),
                                           rtol=0, atol=1e-10)
        q, v = q + dt * v, v + rng.normal(0, 0.05, (B, n))


def assert_batch_equals_alone(robot, members, duration: float = 0.3,
                              which=None) -> None:
    """A batch of ``members`` on a 0.5 rad PUMA step: each member (or those ``which``
    lists) commands the same torques, bit for bit, as its run alone, and a second run
    alone repeats the first (the law's state is reset between runs)."""
    from gtctlc.sim import SimulationSettings, Step, simulate, simulate_batch

    ref, s = Step(np.array([-0.5, -0.5, -1.0]), 0.5), SimulationSettings(duration=duration)
    batch = simulate_batch(robot, members, ref, s)
    for b in range(len(members)) if which is None else which:
        alone = simulate(robot, members[b], ref, s)
        assert np.array_equal(batch.trace(b).tau_cmd, alone.tau_cmd), f"member {b}"
        assert np.array_equal(batch.trace(b).q, alone.q), f"member {b}"
        assert np.array_equal(simulate(robot, members[b], ref, s).tau_cmd, alone.tau_cmd)
