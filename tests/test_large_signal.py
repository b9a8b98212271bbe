"""What the comparison's whys stand on, each against an independent computation: the loop
linearised at rest (closed forms), its white-noise response (a discrete-time Lyapunov
solve with the noise held as the scenario holds it), the decoupled large-signal model of a
law through the step (the engine on the arm reduced to one joint), the supervisor's α,
and the gain search (the closed form where it is exact)."""

from __future__ import annotations

import dataclasses
import math
import tomllib
import warnings

import numpy as np
import pytest

from gtctlc.analysis.decoupled_step import decoupled_overshoot, decoupled_step
from gtctlc.analysis.noise_response import stationary_rms
from gtctlc.analysis.static_offset import rest_damping_ratio, rest_linearisation
from gtctlc.config import parse_config, shipped_config
from gtctlc.controllers.ctc import damping_for_overshoot
from gtctlc.sim.reference import RefSample
from gtctlc.study.experiment import build_experiment

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")
PAPER = tomllib.loads(shipped_config("paper").read_text())


def _experiment(duration: float, **robot):
    data = {**PAPER, "simulation": {**PAPER["simulation"], "duration": duration},
            "robot": {**PAPER["robot"], **robot}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_experiment(parse_config(data, source=shipped_config("paper")))


@pytest.fixture(scope="module")
def exp():
    return _experiment(3.0)


def test_ctcs_linearisation_is_m_times_its_gains(exp):
    """CTC: τ − g = M(q)(K_p e + K_v ė) at rest, so P = M·diag K_p and D = M·diag K_v
    (the full M: the coupling is in them), and ζ = K_v/(2√K_p)."""
    ctrl = exp.controller("CTC")
    q_d = exp.reference.sample(1.0).q
    m, p, d = rest_linearisation(ctrl, q_d, np.zeros(3), exp.robot)
    g = {k: np.asarray(v) for k, v in ctrl.gains().items()}
    np.testing.assert_allclose(m, exp.robot.mass_matrix(q_d), rtol=1e-15)
    np.testing.assert_allclose(p, m * g["kp"][None, :], rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(d, m * g["kv"][None, :], rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(rest_damping_ratio(ctrl, q_d, np.zeros(3), exp.robot),
                               g["kv"] / (2 * np.sqrt(g["kp"])), rtol=1e-6)


def test_the_white_noise_response_of_one_joint_is_the_closed_form():
    """m ë + d ė + p e = −w, w white of intensity W: var e = W/(2dp) (∫|H|² dω/2π)."""
    for m, p, d, w in ((2.0, 50.0, 6.0, 3.0), (0.7, 900.0, 1.0, 0.01)):
        (rms,) = stationary_rms(np.array([[m]]), np.array([[p]]), np.array([[d]]), [w])
        assert rms == pytest.approx(math.sqrt(w / (2 * d * p)), rel=1e-10)
    unstable = stationary_rms(np.eye(2), -np.eye(2), np.eye(2), [1.0, 1.0])
    assert np.all(np.isnan(unstable))


def test_the_white_noise_response_against_held_noise_in_discrete_time(exp):
    """The PUMA's CTC loop at the goal, coupled through M, driven as the disturbance
    scenario drives it: samples of variance power/T_s held for T_s = 10 ms. The exact
    stationary covariance of that sampled process (a discrete Lyapunov equation over one
    hold, the state propagated by the matrix exponential) is within 2 % of the white-noise
    prediction: the loop's poles (5-13 rad/s) are far below 1/T_s."""
    from scipy.linalg import expm, solve_discrete_lyapunov

    ctrl = exp.controller("CTC")
    q_d = exp.reference.sample(1.0).q
    m, p, d = rest_linearisation(ctrl, q_d, np.zeros(3), exp.robot)
    power = np.array([0.214, 3.28, 0.101])  # [N²·m²·s], the paper's order of magnitude
    predicted = stationary_rms(m, p, d, power)
    n, ts = 3, 0.01
    m_inv = np.linalg.inv(m)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ p, -m_inv @ d]])
    b = np.vstack([np.zeros((n, n)), -m_inv])
    big = expm(np.block([[a, b], [np.zeros((n, 2 * n + n))]]) * ts)  # [Φ Γ; 0 I]
    phi, gamma = big[:2 * n, :2 * n], big[:2 * n, 2 * n:]
    x = solve_discrete_lyapunov(phi, gamma @ np.diag(power / ts) @ gamma.T)
    held = np.sqrt(np.diag(x)[:n])  # at the hold instants; the response is smooth within
    np.testing.assert_allclose(held, predicted, rtol=0.02)
    alone = np.sqrt(power / (2 * np.diag(d) * np.diag(p)))  # each joint's closed form
    assert np.all(np.abs(predicted / alone - 1) < 0.15)  # M's coupling: a few per cent
    assert np.max(np.abs(predicted / alone - 1)) > 1e-3  # but not none


def _one_joint(exp, name: str, j: int):
    """The arm reduced to joint j by Pinocchio (the others locked at the step's goal), and
    the law built for that one joint with joint j's gains (M̂ its diagonal entry)."""
    from types import SimpleNamespace

    from gtctlc.config import ControllerConfig
    from gtctlc.robot import Robot, shipped_urdf
    from gtctlc.sim.reference import Step
    from gtctlc.study.experiment import make_controller

    goal = exp.reference.start + exp.reference.amplitude
    names = exp.robot.joint_names
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        arm = Robot.from_urdf(shipped_urdf(PAPER["robot"]["urdf"]), joints=[names[j]],
                              locked={n: float(goal[k]) for k, n in enumerate(names) if k != j},
                              armature=[PAPER["robot"]["armature"][j]])
    full = exp.controller(name)
    gains = {k: (v if k == "alpha_scales" else [np.broadcast_to(v, (3,))[j]])
             for k, v in full.gains().items() if k != "m_hat"}
    parts = SimpleNamespace(auto_gains={}, tau_fuzzy=exp.tau_fuzzy, alpha=exp.alpha,
                            m_hat=exp.m_hat[j:j + 1], config=exp.config)  # its control_dt
    one = make_controller(ControllerConfig(name, exp.config.controller(name).type, gains),
                          arm, parts)
    step = Step(exp.home[j:j + 1], exp.reference.amplitude[j:j + 1], exp.reference.t0)
    return arm, one, step


@pytest.mark.parametrize("name", ["GTCTLC", "GTFSMC", "SMC"])
def test_the_decoupled_model_is_the_arm_reduced_to_one_joint(exp, name):
    """Each joint alone (others held at the goal) is the arm reduced to that joint by
    Pinocchio (buildReducedModel, ABA) with joint j's law: the same trajectory to 1e-9
    rad, though one integrates M_jj and a fitted sinusoid of gravity and the other the
    reduced model's dynamics."""
    from gtctlc.sim.engine import simulate

    t, q = decoupled_step(exp.controller(name), exp.robot, exp.reference, exp.settings,
                          exp.home)
    for j in range(3):
        arm, one, step = _one_joint(exp, name, j)
        tr = simulate(arm, one, step, exp.settings, q0=exp.home[j:j + 1])
        np.testing.assert_allclose(tr.t, t)
        np.testing.assert_allclose(tr.q[:, 0], q[:, j], rtol=0, atol=1e-9)
        assert np.ptp(q[:, j]) > 0.9  # it made the step


def test_the_decoupled_ctc_is_the_linear_second_order_step(exp):
    """With its exact model CTC's lone joint is ë + K_v ė + K_p e = 0 sampled at 1 ms: its
    overshoot is the closed form's (6.44 %), within the sampling's 0.02 points."""
    os_ = decoupled_overshoot(exp.controller("CTC"), exp.robot, exp.reference, exp.settings,
                              exp.home)
    np.testing.assert_allclose(os_, 6.44, atol=0.03)


def test_the_supervisors_alpha_is_what_the_law_uses(exp):
    """α = A(S₀) of gain_factor, put back into the law by hand, gives the torque; far from
    the target (the step's start) it is at its floor 0.3, at the goal A(0) = 0.95."""
    rng = np.random.default_rng(3)
    q_d = exp.reference.sample(1.0).q
    q = q_d - rng.uniform(-1.0, 1.0, (50, 3))
    v = rng.uniform(-2.0, 2.0, (50, 3))
    ref = RefSample(q_d[None, :], np.zeros((1, 3)), np.zeros((1, 3)))
    gtctlc, gtfsmc = exp.controller("GTCTLC"), exp.controller("GTFSMC")
    a = gtctlc.gain_factor(0.0, q, v, ref)
    e, de = q_d - q, -v
    np.testing.assert_array_equal(gtctlc.law(gtctlc.linear_part(e, de, ref.a, a, a)),
                                  gtctlc.torque(0.0, q, v, ref))
    b = gtfsmc.gain_factor(0.0, q, v, ref)
    np.testing.assert_array_equal(gtfsmc.law(de + b * gtfsmc.lam * e),
                                  gtfsmc.torque(0.0, q, v, ref))
    start = exp.home[None, :]
    for ctrl in (gtctlc, gtfsmc):
        # (GTCTLC's joint 1 starts at |L₀| = 78.0802 N·m, its scale 78.080: a hair inside)
        np.testing.assert_allclose(ctrl.gain_factor(0.0, start, 0 * start, ref), 0.3,
                                   atol=1e-5)
        np.testing.assert_allclose(ctrl.gain_factor(0.0, q_d[None, :], 0 * start, ref), 0.95,
                                   atol=1e-9)


def test_the_gain_search_finds_ctcs_closed_form(exp):
    """For CTC the K_v of a 6.44 % overshoot is 2ζ√K_p exactly (its model linearises the
    arm): the search over simulated steps finds it within 0.3 %, and what it returns is
    what it simulated (within its 0.05-point tolerance of the target)."""
    from gtctlc.study.gain_search import gain_for_overshoot

    ctrl = exp.controller("CTC")
    short = dataclasses.replace(exp, settings=dataclasses.replace(exp.settings, duration=2.5))
    kv, got = gain_for_overshoot(short, ctrl.with_gains(kv=[3.0, 12.0, 20.0]), 6.44)
    kp = np.asarray(ctrl.gains()["kp"])
    np.testing.assert_allclose(kv, 2 * damping_for_overshoot(6.44) * np.sqrt(kp), rtol=3e-3)
    np.testing.assert_allclose(got, 6.44, atol=0.05)
    never, got = gain_for_overshoot(short, ctrl, -1.0)  # no overshoot is ever below 0
    assert np.all(np.isnan(never)) and np.all(np.isnan(got))


def _decoupled_step_as_it_was(ctrl, robot, reference, settings, q0):
    """The reference: the model's loop before it batched laws (one law, B = n members),
    as it was written, its gravity fit included."""
    n, h = robot.nv, settings.control_dt / settings.substeps
    probes = np.linspace(-1.5, 1.5, 7)

    def fit(pose):
        coef = np.empty((3, n))
        for j in range(n):
            q = np.tile(np.asarray(pose, dtype=float), (probes.size, 1))
            q[:, j] += probes
            g = [robot.gravity(row)[j] for row in q]
            basis = np.column_stack([np.cos(q[:, j]), np.sin(q[:, j]), np.ones(probes.size)])
            coef[:, j] = np.linalg.lstsq(basis, g, rcond=None)[0]
        return lambda x: coef[0] * np.cos(x) + coef[1] * np.sin(x) + coef[2]

    poses = [np.asarray(reference.start, float), reference.start + reference.amplitude]
    gravity = [fit(p) for p in poses]
    m_jj = [np.diag(robot.mass_matrix(p)).copy() for p in poses]
    limit = robot.effort_limits if settings.saturate else np.full(n, np.inf)
    friction = bool(np.any(robot.viscous_friction) or np.any(robot.coulomb_friction))
    t = settings.times
    q_d, v_d, a_d = reference.evaluate(t)
    out = np.empty((t.size, n))
    own = (np.arange(n), np.arange(n))
    x, v = np.asarray(q0, dtype=float).copy(), np.zeros(n)
    Q, V = np.empty((n, n)), np.empty((n, n))
    ctrl.reset()
    for k, tk in enumerate(t):
        out[k] = x
        Q[:], V[:] = q_d[k], v_d[k]
        Q[own], V[own] = x, v
        ref = RefSample(q_d[k][None, :], v_d[k][None, :], a_d[k][None, :])
        tau = np.minimum(np.maximum(ctrl.torque(float(tk), Q, V, ref)[own], -limit), limit)
        after = int(tk >= reference.t0)
        g, m = gravity[after], m_jj[after]

        def accel(pos, vel, g=g, m=m, tau=tau):
            drive = tau - g(pos)
            return (drive - robot.friction_torque(vel) if friction else drive) / m

        for _ in range(settings.substeps):
            a1 = accel(x, v)
            a2 = accel(x + h / 2 * v, v + h / 2 * a1)
            a3 = accel(x + h / 2 * (v + h / 2 * a1), v + h / 2 * a2)
            a4 = accel(x + h * (v + h / 2 * a2), v + h * a3)
            x = x + h * v + h * h / 6 * (a1 + a2 + a3)
            v = v + h / 6 * (a1 + 2 * (a2 + a3) + a4)
    return t, out


@pytest.mark.parametrize("friction", [False, True])
def test_the_laws_batched_are_each_law_alone_bit_for_bit(friction):
    """decoupled_steps over GTFSMC, GTCTLC and SMC at once: each law's columns are the
    one-law loop's (the reference as it was written), to the last bit, with and without
    friction (and 2 RK4 steps per control period with it); the step starts at 0.2 s."""
    from gtctlc.analysis.decoupled_step import decoupled_overshoots, decoupled_steps
    from gtctlc.sim.reference import Step

    robot = dict(viscous_friction=[3.0, 5.0, 1.0], coulomb_friction=[2.0, 4.0, 1.5]) \
        if friction else {}
    e = _experiment(1.5, **robot)
    settings = dataclasses.replace(e.settings, plant_dt=5e-4) if friction else e.settings
    step = Step(e.reference.start, e.reference.amplitude, 0.2)
    names = ["GTFSMC", "GTCTLC", "SMC"]
    t, q = decoupled_steps([e.controller(n) for n in names], e.robot, step, settings, e.home)
    assert q.shape == (t.size, 3, 3)
    for i, name in enumerate(names):
        t_ref, q_ref = _decoupled_step_as_it_was(e.controller(name), e.robot, step, settings,
                                                 e.home)
        np.testing.assert_array_equal(t, t_ref)
        np.testing.assert_array_equal(q[:, i], q_ref)
        np.testing.assert_array_equal(decoupled_step(e.controller(name), e.robot, step,
                                                     settings, e.home)[1], q_ref)
        assert np.ptp(q_ref) > 0.5  # it moved
    os_ = decoupled_overshoots([e.controller(n) for n in names], e.robot, step, settings,
                               e.home)
    np.testing.assert_array_equal(os_[1], decoupled_overshoot(e.controller("GTCTLC"), e.robot,
                                                              step, settings, e.home))


def test_a_law_given_twice_is_refused(exp):
    from gtctlc.analysis.decoupled_step import decoupled_steps
    from gtctlc.errors import ArgumentError

    ctrl = exp.controller("GTCTLC")
    with pytest.raises(ArgumentError, match="a law given twice among 2"):
        decoupled_steps([ctrl, ctrl], exp.robot, exp.reference, exp.settings, exp.home)
