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
    """A copy of ``model`` whose bodies have the inertial parameters θ (10 per body)."""
    out = pin.Model(model)
    for body in range(model.njoints - 1):
        out.inertias[body + 1] = pin.Inertia.FromDynamicParameters(
            np.asarray(theta[10 * body:10 * body + 10], dtype=float))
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
    from gtctlc.errors import PhysicalInertiaWarning
    from gtctlc.fuzzy import default_alpha_supervisor, paper_tau_fuzzy
    from gtctlc.gains.derive import Context
    from gtctlc.gains.facts import arm_facts
    from gtctlc.gains.rules import GainRules
    from gtctlc.robot import Robot

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicalInertiaWarning)
        robot = Robot.puma560()
    home = np.array([-0.5, -0.5, -1.0])
    facts = arm_facts(robot, home, home + 1.0, 1e-3)
    m_hat = np.diag(facts.inertia_home)
    return Context(facts, GainRules(), paper_tau_fuzzy(), default_alpha_supervisor(),
                   m_hat), robot
