"""The sampled-data engine: energy, zero-order hold, saturation, divergence, the textbook
loop, and batches: every member equals its run alone, a diverging member stops alone."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gtctlc.controllers import CTC, CTLC, FSMC, GTCTLC, GTFSMC, SMC, Controller
from gtctlc.errors import ArgumentError, ShapeError, SimulationDiverged
from gtctlc.robot import Payload
from gtctlc.sim import SimulationSettings, simulate, simulate_batch
from gtctlc.sim.reference import Quintic, Sine, Step

from conftest import PUMA_HOME


class Constant(Controller):
    """τ = a constant vector on every member (a test double, no model, no gains)."""

    def __init__(self, tau, name="const"):
        super().__init__(len(tau), name)
        self.tau = np.asarray(tau, dtype=float)

    def torque(self, t, q, v, ref):
        return np.broadcast_to(self.tau, q.shape).copy()


class Recorder(Controller):
    """τ = 0; keeps every (t, q_d, q̇_d, q̈_d) it was handed, as (B, n) rows."""

    def __init__(self, n, name="recorder"):
        super().__init__(n, name)
        self.seen = []

    def torque(self, t, q, v, ref):
        rows = [np.broadcast_to(x, q.shape).copy() for x in ref]
        self.seen.append((t, *rows))
        return np.zeros(q.shape)


class Clock(Controller):
    """τ = t on every joint: shows when the controller ran."""

    def torque(self, t, q, v, ref):
        return np.full(q.shape, t)


def _energy(robot, q, v):
    return robot.kinetic_energy(q, v) + robot.potential_energy(q)


def test_rk4_conserves_energy_with_zero_torque(puma_bare):
    """τ = 0, no friction, no limits: total energy constant to 1e-6 relative over 2 s."""
    q0 = np.array([0.3, -0.2, -0.8])
    s = SimulationSettings(duration=2.0, saturate=False)  # default plant_dt = control_dt
    tr = simulate(puma_bare, Constant(np.zeros(3)), Step(q0, 0.0), s)
    E = np.array([_energy(puma_bare, q, v) for q, v in zip(tr.q, tr.v, strict=True)])
    scale = np.max(np.abs([puma_bare.kinetic_energy(q, v) for q, v in zip(tr.q, tr.v,
                                                                            strict=True)]))
    assert scale > 10.0  # the arm really falls: a meaningful test
    assert np.max(np.abs(E - E[0])) / scale <= 1e-6


def test_rk4_matches_adaptive_scipy(puma):
    """Fixed-step RK4 and DOP853 at tight tolerance agree on the same closed loop."""
    ref = Step(PUMA_HOME, 1.0)
    a = simulate(puma, CTC(puma), ref, SimulationSettings(duration=0.5, plant_dt=2.5e-4))
    b = simulate(puma, CTC(puma), ref, SimulationSettings(duration=0.5, integrator="scipy"))
    np.testing.assert_allclose(a.q, b.q, atol=1e-8)


def test_zero_order_hold_and_sample_grid(planar2):
    """The controller runs at t_k = k·control_dt; its torque is held in between."""
    s = SimulationSettings(duration=0.05, control_dt=0.01, plant_dt=0.001, saturate=False)
    tr = simulate(planar2, Clock(2, "clock"), Step(np.zeros(2), 0.0), s)
    np.testing.assert_allclose(tr.t, np.arange(6) * 0.01, atol=1e-15)
    np.testing.assert_allclose(tr.tau[:, 0], tr.t, atol=1e-15)
    # Held torque: integrate one period with a constant τ = t_0 = 0 from rest and compare
    # with a 10x finer RK4 of the same held torque.
    fine = SimulationSettings(duration=0.01, control_dt=0.01, plant_dt=0.0001,
                              saturate=False)
    tr2 = simulate(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0), fine)
    np.testing.assert_allclose(tr.q[1], tr2.q[1], atol=1e-10)


def test_saturation_clips_and_is_reported(puma):
    big = Constant([1e4, -1e4, 10.0])
    tr = simulate(puma, big, Step(PUMA_HOME, 0.0), SimulationSettings(duration=0.01))
    lim = puma.effort_limits
    np.testing.assert_allclose(tr.tau[0], [lim[0], -lim[1], 10.0])
    np.testing.assert_array_equal(tr.saturated[0], [True, True, False])
    np.testing.assert_allclose(tr.tau_cmd[0], [1e4, -1e4, 10.0])


def test_disturbance_is_added_to_the_applied_torque(planar2):
    s = SimulationSettings(duration=0.02, control_dt=0.01, saturate=False)
    d = np.array([[1.0, 2.0], [0.0, 0.0], [0.0, 0.0]])
    a = simulate(planar2, Constant([1.0, 2.0]), Step(np.zeros(2), 0.0), s)
    b = simulate(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0), s, disturbance=d)
    np.testing.assert_allclose(a.q[1], b.q[1], atol=1e-14)
    np.testing.assert_array_equal(b.tau_dist, d)


def test_divergence_names_time_joint_controller_and_keeps_trace(planar2):
    s = SimulationSettings(duration=5.0, saturate=False, max_velocity=50.0)
    with pytest.raises(SimulationDiverged, match=r"runaway diverged at t = .* joint") as info:
        simulate(planar2, Constant([0.0, 500.0], "runaway"), Step(np.zeros(2), 0.0), s)
    exc = info.value
    assert exc.controller == "runaway" and exc.joint == "joint2"
    assert 0 < exc.time < 5.0
    assert exc.trace.t[-1] < exc.time and not exc.trace.success
    assert np.all(np.abs(exc.trace.v) <= 50.0)


def test_nan_torque_is_divergence(planar2):
    with pytest.raises(SimulationDiverged, match="not finite"):
        simulate(planar2, Constant([np.nan, 0.0]), Step(np.zeros(2), 0.0),
                 SimulationSettings(duration=0.01))


def test_nan_in_q0_is_rejected(planar2):
    with pytest.raises(ArgumentError, match=r"q0 = \[nan, 0.0\]"):
        simulate(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0),
                 SimulationSettings(duration=0.01), q0=[np.nan, 0.0])


def _plain_simulation(plant, controller, reference, s, q0, disturbance, v0=None):
    """The straightforward sampled-data loop: ZOH, saturation, textbook RK4 substeps; the
    controller at t_k gets the reference sampled at t_k alone."""
    t = s.times
    q = np.array(q0, float)
    v = np.zeros(plant.nv) if v0 is None else np.array(v0, float)
    lim = plant.effort_limits
    h = s.control_dt / s.substeps
    qs, taus = [], []
    for k in range(t.size):
        qs.append(q.copy())
        tau = np.clip(controller.torque(t[k], q.copy(), v.copy(), reference.sample(t[k])),
                      -lim, lim)
        taus.append(tau)
        u = tau + disturbance[k]
        for _ in range(s.substeps):
            q, v = _rk4_step(plant, q, v, u, h)
    return np.array(qs), np.array(taus)


def _rk4_step(robot, q, v, u, h):
    """One textbook RK4 step of h on one arm's q̈ = forward_dynamics(q, q̇, u), u held."""
    def f(q_, v_):
        return v_, robot.forward_dynamics(q_, v_, u)
    k1q, k1v = f(q, v)
    k2q, k2v = f(q + h / 2 * k1q, v + h / 2 * k1v)
    k3q, k3v = f(q + h / 2 * k2q, v + h / 2 * k2v)
    k4q, k4v = f(q + h * k3q, v + h * k3v)
    return (q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q),
            v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v))


REFERENCES = {
    "step": lambda: Step(PUMA_HOME, 1.0),
    "sine": lambda: Sine(PUMA_HOME, amplitude=0.4, frequency=[1.5, 2.0, 2.5]),
    "quintic": lambda: Quintic(PUMA_HOME, PUMA_HOME + [0.6, -0.4, 0.5], duration=0.25),
}


@pytest.mark.parametrize("reference", REFERENCES.values(), ids=REFERENCES.keys())
@pytest.mark.parametrize("friction", [False, True], ids=["no friction", "friction"])
def test_the_engine_equals_the_plain_loop_sample_for_sample(puma, friction, reference):
    """The batched engine, run alone, gives the samples of a textbook loop of one run, on
    a step and on moving references (where a reference sample off by one shows)."""
    plant = puma.perturbed(viscous_friction=[2.0, 3.0, 1.0],
                           coulomb_friction=[1.0, 2.0, 0.5]) if friction else puma
    s = SimulationSettings(duration=0.3, control_dt=2e-3, plant_dt=1e-3)
    rng = np.random.default_rng(5)
    dist = rng.normal(0, 20.0, (s.n_steps + 1, 3))
    ref = reference()
    for ctrl in (CTC(puma), GTFSMC(3, lam=10.0, k=50.0, phi=0.5, input_scale=1.0)):
        tr = simulate(plant, ctrl, ref, s, disturbance=dist)
        q_plain, tau_plain = _plain_simulation(plant, ctrl, ref, s, PUMA_HOME, dist)
        assert np.any(tr.saturated)  # the comparison covers saturation
        np.testing.assert_allclose(tr.q, q_plain, atol=1e-11, rtol=0)
        np.testing.assert_allclose(tr.tau, tau_plain, atol=1e-8, rtol=0)


def test_the_controller_at_t_k_sees_the_reference_at_t_k(planar2):
    """Every call gets t_k = k·control_dt and q_d(t_k), q̇_d(t_k), q̈_d(t_k) from the
    reference's own formula, alone and as each member of a batch with its own reference."""
    s = SimulationSettings(duration=0.05, control_dt=5e-3, plant_dt=5e-3, saturate=False)
    refs = [Sine(np.zeros(2), amplitude=[0.3, 0.5], frequency=[3.0, 7.0], phase=[0.0, 1.0]),
            Quintic(np.zeros(2), [0.4, -0.2], duration=0.04, t0=0.005)]
    k = np.arange(s.n_steps + 1)
    for ref in refs:
        rec = Recorder(2)
        simulate(planar2, rec, ref, s)
        times = np.array([r[0] for r in rec.seen])
        np.testing.assert_allclose(times, k * 5e-3, rtol=0, atol=1e-15)
        for i in range(3):
            by_formula = np.array([ref.sample(t)[i] for t in times])
            np.testing.assert_allclose(np.array([r[1 + i][0] for r in rec.seen]),
                                       by_formula, rtol=1e-13, atol=1e-15)
    rec = Recorder(2)
    simulate_batch(planar2, rec, refs, s)
    assert len(rec.seen) == s.n_steps + 1
    for b, ref in enumerate(refs):
        for t, *rows in rec.seen:
            want = ref.sample(t)
            for i in range(3):
                np.testing.assert_allclose(rows[i][b], want[i], rtol=1e-13, atol=1e-15)


# ---------------------------------------------------------------------- batches
def _six_controllers(puma):
    """One controller of each family on the PUMA (paper gains; a full M̂ for CTLC)."""
    m_full = puma.mass_matrix(PUMA_HOME)  # not diagonal: the einsum path
    m_diag = np.diag(m_full).copy()
    fsmc = dict(lam=10.0, k=50.0, phi=0.5, input_scale=1.0)
    ctlc = dict(kp=100.0, kv=13.15, input_scale=50.0)
    return [CTC(puma), SMC(puma, lam=10.0, k=30.0, phi=1.0), FSMC(3, **fsmc),
            CTLC(3, m_full, **ctlc), GTFSMC(3, alpha_input_scale=10.0, **fsmc),
            GTCTLC(3, m_diag, alpha_input_scale=7.6, **ctlc)]


def _mixed_plants(puma, rng):
    """8 plants: 3 sharing one (friction), 3 of their own (stacked), 2 sharing a payload."""
    fric = puma.perturbed(viscous_friction=[4.0, 6.0, 2.0], coulomb_friction=[1.0, 2.0, 0.5])
    own = [puma.perturbed(mass_scale=s, viscous_friction=[1.0, 2.0, 3.0])
           for s in rng.uniform(0.8, 1.3, (3, 3))]
    heavy = puma.perturbed(mass_scale=1.2, payload=Payload(2.0, "wrist_centre"))
    return [fric] * 3 + own + [heavy] * 2


def _max_difference(a, b) -> float:
    assert a.t.size == b.t.size and a.message == b.message
    return max(float(np.max(np.abs(getattr(a, f).astype(float) - getattr(b, f))))
               for f in ("q", "v", "tau_cmd", "tau", "saturated", "q_d", "tau_dist"))


@pytest.mark.parametrize("family", range(6), ids=["CTC", "SMC", "FSMC", "CTLC", "GTFSMC",
                                                   "GTCTLC"])
def test_every_member_equals_its_run_alone_and_a_diverging_one_stops_alone(puma, family):
    """All six laws: per-member gains, q0, plants (shared, stacked, perturbed, friction),
    disturbances and saturation; member 4 is driven to diverge and stops alone."""
    rng = np.random.default_rng(14 + family)
    plants = _mixed_plants(puma, rng)
    B = len(plants)
    base = _six_controllers(puma)[family]
    scaled = [k for k in base.gains() if k not in ("m_hat", "alpha_scales")]
    ctrls = [base.with_gains(**{**base.gains(), **{
        k: np.asarray(base.gains()[k]) * rng.uniform(0.8, 1.25, 3) for k in scaled}})
        for _ in range(B)]
    s = SimulationSettings(duration=0.6, plant_dt=5e-4)
    N = s.n_steps
    q0 = PUMA_HOME + rng.uniform(-0.05, 0.05, (B, 3))
    dist = list(rng.normal(0.0, 5.0, (B, N + 1, 3)))
    dist[4][N // 3:, 1] += 5e4  # member 4 leaves the sane bound after a third of the run
    ref = Step(PUMA_HOME, 1.0)
    batch = simulate_batch(plants, ctrls, ref, s, q0=q0, disturbance=dist)
    assert sorted(batch.diverged) == [4]
    worst = 0.0
    for b in range(B):
        alone = simulate_batch(plants[b], ctrls[b], ref, s, q0=q0[b], disturbance=[dist[b]])
        worst = max(worst, _max_difference(batch.trace(b), alone.trace(0)))
        if b == 4:
            assert (batch.diverged[4].k, batch.diverged[4].joint) == (
                alone.diverged[0].k, alone.diverged[0].joint)
            assert N // 3 < batch.diverged[4].k < N and "sane bound" in batch.diverged[4].why
        else:
            assert batch.trace(b).success and batch.trace(b).t.size == N + 1
    assert worst <= 1e-12
    assert any(batch.trace(b).saturated.any() for b in range(B))  # saturation is covered


def _same_trace(a, b) -> None:
    """Every field of two traces bit for bit (and the same end, message and success)."""
    assert (a.t.size, a.message, a.success, a.controller, a.scenario) == (
        b.t.size, b.message, b.success, b.controller, b.scenario)
    for f in ("t", "q", "v", "q_d", "v_d", "tau_cmd", "tau", "tau_dist", "saturated"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert a.settings == b.settings


def _mixed_members(puma, rng):
    """Three members of each of the six families, on the plants of _mixed_plants and more:
    per-member gains, a second CTC model (a copy: a group of its own)."""
    plants = _mixed_plants(puma, rng)  # 8: shared with friction, stacked, payload
    plants += [puma, puma, puma.perturbed(mass_scale=0.9), puma.copy()]
    ctrls = []
    for base in _six_controllers(puma):
        scaled = [k for k in base.gains() if k not in ("m_hat", "alpha_scales")]
        ctrls += [base.with_gains(**{k: np.asarray(base.gains()[k]) * rng.uniform(0.8, 1.25, 3)
                                     for k in scaled}) for _ in range(2)]
    ctrls += [CTC(puma.copy(), kp=80.0), GTCTLC(3, np.diag(puma.mass_matrix(PUMA_HOME)),
                                               alpha_scales=["kp"], kp=90.0, kv=12.0,
                                               input_scale=50.0), Constant([1.0, -2.0, 0.5]),
              Constant([0.0, 3.0, -1.0])]
    return plants * 2, ctrls  # 16 plants, 16 controllers


@pytest.mark.parametrize("order", ["families together", "interleaved"])
def test_a_batch_of_every_family_equals_each_run_alone_bit_for_bit(puma, order):
    """The six families (two members each, own gains), a CTC on a model of its own, a
    GTCTLC with other alpha_scales and two distinct test doubles in one batch, with
    saturation, disturbance, friction, shared, stacked and perturbed plants, and one
    member driven to diverge: each member's trace is its run alone, bit for bit."""
    rng = np.random.default_rng(26)
    plants, ctrls = _mixed_members(puma, rng)
    B = len(ctrls)
    order_ = np.arange(B) if order == "families together" else rng.permutation(B)
    plants, ctrls = [plants[i] for i in order_], [ctrls[i] for i in order_]
    s = SimulationSettings(duration=0.4, plant_dt=5e-4)
    N = s.n_steps
    q0 = PUMA_HOME + rng.uniform(-0.05, 0.05, (B, 3))
    dist = list(rng.normal(0.0, 5.0, (B, N + 1, 3)))
    dist[5] = None
    bad = 7  # this member leaves the sane bound after a third of the run
    dist[bad] = rng.normal(0.0, 5.0, (N + 1, 3))
    dist[bad][N // 3:, 1] += 5e4
    refs = [Step(PUMA_HOME, 1.0)] * (B - 2) + [Sine(PUMA_HOME, 0.2, 1.0), Step(PUMA_HOME, -0.5)]
    batch = simulate_batch(plants, ctrls, refs, s, q0=q0, disturbance=dist,
                           scenario=[f"s{b}" for b in range(B)])
    assert sorted(batch.diverged) == [bad]
    for b in range(B):
        alone = simulate_batch(plants[b], ctrls[b], refs[b], s, q0=q0[b],
                               disturbance=[dist[b]], scenario=f"s{b}")
        _same_trace(batch.trace(b), alone.trace(0))
        if b == bad:
            assert batch.diverged[bad] == dataclasses.replace(alone.diverged[0], member=bad)
    assert sum(batch.trace(b).saturated.any() for b in range(B)) >= 4  # saturation covered


def test_a_trace_of_a_batch_is_what_simulate_returns(puma):
    """Same fields and values as the single run, including the gains of each member."""
    s = SimulationSettings(duration=0.2)
    ref = Step(PUMA_HOME, 1.0)
    ctrls = [CTC(puma, kp=k, name=f"CTC{k}") for k in (50.0, 100.0)]
    batch = simulate_batch(puma, ctrls, ref, s, scenario=["a", "b"])
    for b, ctrl in enumerate(ctrls):
        alone = simulate(puma, ctrl, ref, s, scenario="ab"[b])
        got = batch.trace(b)
        assert got.settings == alone.settings and got.settings["gains"]["kp"] == [ctrl.kp[0]] * 3
        assert (got.controller, got.scenario, got.joint_names) == (alone.controller,
                                                                   alone.scenario,
                                                                   alone.joint_names)
        assert _max_difference(got, alone) == 0.0


def test_members_may_follow_their_own_references(puma):
    from gtctlc.sim.reference import Sine

    s = SimulationSettings(duration=0.3)
    refs = [Step(PUMA_HOME, 0.5), Sine(PUMA_HOME, 0.2, 1.0)]
    batch = simulate_batch(puma, CTC(puma), refs, s)
    for b, ref in enumerate(refs):
        assert _max_difference(batch.trace(b), simulate(puma, CTC(puma), ref, s)) <= 1e-12
        np.testing.assert_array_equal(batch.trace(b).q_d, ref.evaluate(s.times).q)


def test_the_adaptive_integrator_runs_members_alone_too(puma):
    s = SimulationSettings(duration=0.05, integrator="scipy")
    ref = Step(PUMA_HOME, 1.0)
    plants = [puma, puma.perturbed(mass_scale=1.3)]
    batch = simulate_batch(plants, CTC(puma), ref, s)
    for b, plant in enumerate(plants):
        assert _max_difference(batch.trace(b), simulate(plant, CTC(puma), ref, s)) == 0.0


@pytest.mark.parametrize("call, error, match", [
    (lambda p, c, r, s: simulate_batch(p, [c, c], r, s, q0=np.zeros((3, 3))), ShapeError,
     "members per argument differ: controllers 2, q0 3"),
    (lambda p, c, r, s: simulate_batch(p, c, r, s, disturbance=np.zeros((5, 3))),
     ShapeError, r"disturbance has shape \(5, 3\); expected \(11, 3\)"),
    (lambda p, c, r, s: simulate(p, c, r, s, q0=np.zeros((2, 3))), ShapeError,
     "a single run takes one value per joint"),
    (lambda p, c, r, s: simulate(p, c, r, s, q0=np.zeros((2, 3))), ShapeError,
     r"^q0 has shape \(2, 3\); a single run"),
    (lambda p, c, r, s: simulate(p, c, r, s, v0=np.zeros((4, 3))), ShapeError,
     r"^v0 has shape \(4, 3\); a single run takes one value per joint"),
    (lambda p, c, r, s: simulate_batch(p, [], r, s), ShapeError, "at least one member"),
    (lambda p, c, r, s: simulate_batch(p, [], r, s), ShapeError,
     "^a batch needs at least one member; got empty sequences$"),
    (lambda p, c, r, s: simulate(p, c, Step(np.zeros(2), 0.0), s), ShapeError,
     r"^controller 'CTC' has 3 joints and the reference 2; the plant 'puma560_3dof' has 3$"),
    (lambda p, c, r, s: simulate(p, Constant([0.0] * 2), r, s), ShapeError,
     r"^controller 'const' has 2 joints and the reference 3; the plant 'puma560_3dof' has 3$"),
])
def test_bad_batches_are_errors_that_say_what_was_expected(puma, call, error, match):
    with pytest.raises(error, match=match):
        call(puma, CTC(puma), Step(PUMA_HOME, 0.0), SimulationSettings(duration=0.01))


def test_a_single_run_starts_from_the_given_velocity_and_names_the_step_scenario(puma):
    """simulate's v0 is the first recorded q̇ and the plain loop from (q0, v0) gives the
    same samples; an unnamed run is recorded as scenario "step"."""
    s = SimulationSettings(duration=0.02, control_dt=2e-3, plant_dt=1e-3)
    v0 = np.array([0.7, -1.1, 2.0])
    ctrl, ref = CTC(puma), Step(PUMA_HOME, 1.0)
    tr = simulate(puma, ctrl, ref, s, v0=v0)
    assert tr.scenario == "step"
    np.testing.assert_array_equal(tr.v[0], v0)
    q_plain, tau_plain = _plain_simulation(puma, ctrl, ref, s, PUMA_HOME,
                                           np.zeros((s.n_steps + 1, 3)), v0=v0)
    np.testing.assert_allclose(tr.q, q_plain, atol=1e-12, rtol=0)
    np.testing.assert_allclose(tr.tau, tau_plain, atol=1e-9, rtol=0)


def test_traces_and_iteration_give_every_member_in_batch_order(puma):
    """BatchResult.traces() and iterating the result both give member b's run alone, in
    order, one Trace per member."""
    s = SimulationSettings(duration=0.02)
    ref = Step(PUMA_HOME, 1.0)
    ctrls = [CTC(puma, kp=k, name=f"CTC{k:g}") for k in (40.0, 90.0, 160.0)]
    batch = simulate_batch(puma, ctrls, ref, s)
    alone = [simulate(puma, c, ref, s) for c in ctrls]
    for got in (batch.traces(), list(batch)):
        assert [tr.controller for tr in got] == ["CTC40", "CTC90", "CTC160"]
        for tr, want in zip(got, alone, strict=True):
            assert _max_difference(tr, want) == 0.0


def _dop853_member(robot, x, u, s):
    """One control period of one member by SciPy's DOP853 at the settings' tolerances."""
    from scipy.integrate import solve_ivp

    n = robot.nv

    def f(_t, y):
        return np.concatenate([y[n:], robot.forward_dynamics(y[:n], y[n:], u)])

    sol = solve_ivp(f, (0.0, s.control_dt), np.concatenate(x), method="DOP853",
                    rtol=s.rtol, atol=s.atol)
    return sol.y[:n, -1], sol.y[n:, -1]


def _rk4_member(robot, x, u, T, steps):
    """T seconds of the textbook RK4 on one member, torque u held."""
    q, v = (np.array(a, float) for a in x)
    h = T / steps
    for _ in range(steps):
        q, v = _rk4_step(robot, q, v, u, h)
    return q, v


def test_the_adaptive_integrator_is_dop853_at_the_settings_tolerances(puma):
    """One period of AdaptiveDOP853 on two plants is, member by member, SciPy's DOP853
    from 0 to control_dt at the settings' rtol/atol (not SciPy's default method or
    tolerances), and agrees with a fine RK4 of the held torque."""
    from gtctlc.sim.integrator import AdaptiveDOP853
    from gtctlc.sim.plant import BatchPlant

    plants = [puma, puma.perturbed(mass_scale=1.3, viscous_friction=[2.0, 1.0, 0.5])]
    # a long period at tight tolerances: the steps (and so the result, to ~1e-8) depend
    # on both rtol and atol here, unlike on one short 1 ms period
    s = SimulationSettings(duration=0.2, control_dt=0.2, integrator="scipy",
                           rtol=1e-9, atol=1e-12)
    u = np.array([[5.0, -20.0, 3.0], [-4.0, 10.0, 1.0]])
    x0 = np.array([[PUMA_HOME, PUMA_HOME + 0.2], [[0.5, -1.0, 2.0], [-0.3, 0.0, 1.0]]])
    integ = AdaptiveDOP853(BatchPlant(plants), u, s)
    integ.x[:] = x0
    integ.advance()
    for b, robot in enumerate(plants):
        want = _dop853_member(robot, x0[:, b], u[b], s)
        np.testing.assert_allclose(integ.x[:, b], want, rtol=0, atol=1e-13)
        fine = _rk4_member(robot, x0[:, b], u[b], s.control_dt, 400)
        np.testing.assert_allclose(integ.x[:, b], fine, rtol=0, atol=1e-9)
        assert np.max(np.abs(integ.x[:, b] - x0[:, b])) > 0.01  # the arm really moved


def test_the_adaptive_integrator_leaves_a_non_finite_member_and_steps_the_others(puma):
    """A member whose state is no longer finite is left as it is; the members after it
    are still stepped (each as DOP853 alone)."""
    from gtctlc.sim.integrator import AdaptiveDOP853
    from gtctlc.sim.plant import BatchPlant

    plants = [puma, puma, puma.perturbed(mass_scale=0.8)]
    s = SimulationSettings(duration=0.01, control_dt=0.01, integrator="scipy")
    u = np.zeros((3, 3))
    x0 = np.array([[PUMA_HOME] * 3, [[0.1, 0.2, 0.3]] * 3])
    x0[1, 0, 2] = np.nan
    integ = AdaptiveDOP853(BatchPlant(plants), u, s)
    integ.x[:] = x0
    integ.advance()
    np.testing.assert_array_equal(integ.x[:, 0], x0[:, 0])
    for b in (1, 2):
        want = _dop853_member(plants[b], x0[:, b], u[b], s)
        np.testing.assert_allclose(integ.x[:, b], want, rtol=0, atol=1e-13)
        assert np.max(np.abs(integ.x[:, b] - x0[:, b])) > 1e-4


def test_a_trace_records_the_plant_controller_class_reference_and_limits(puma):
    """Trace.settings names what the member ran: the settings' fields, the plant, the
    controller's class and gains, the reference's description and the plant's limits."""
    from dataclasses import asdict

    s = SimulationSettings(duration=0.01)
    heavy = puma.perturbed(mass_scale=1.2)
    refs = [Step(PUMA_HOME, 0.5), Sine(PUMA_HOME, amplitude=0.2, frequency=1.0)]
    ctrls = [CTC(puma, kp=60.0), SMC(puma, lam=10.0, k=30.0, phi=1.0)]
    for plant, ctrl, ref in zip([puma, heavy], ctrls, refs, strict=True):
        got = simulate(plant, ctrl, ref, s).settings
        assert {k: got[k] for k in asdict(s)} == asdict(s)
        assert got["plant"] == plant.name
        assert got["controller_class"] == type(ctrl).__name__
        assert got["reference"] == ref.describe()
        assert got["effort_limits"] == list(plant.effort_limits)
        assert got["velocity_limits"] == list(plant.velocity_limits)
    assert [simulate(puma, c, refs[0], s).settings["controller_class"] for c in ctrls] == [
        "CTC", "SMC"]


def test_a_command_exactly_at_the_limit_is_applied_and_not_saturated(puma):
    """saturated flags |τ_cmd| > limit only: a command equal to ± the limit passes
    unchanged and is not flagged."""
    lim = puma.effort_limits
    cmd = [lim[0], -lim[1], lim[2] * (1 + 1e-9)]
    tr = simulate(puma, Constant(cmd), Step(PUMA_HOME, 0.0), SimulationSettings(duration=0.01))
    np.testing.assert_array_equal(tr.tau[0], [lim[0], -lim[1], lim[2]])
    np.testing.assert_array_equal(tr.saturated, np.tile([False, False, True], (11, 1)))


def test_a_diverged_member_reports_success_false_alone(planar2):
    """The diverged member's Trace has success False (the bool) and its message; the
    other member's has True and no message."""
    s = SimulationSettings(duration=0.2, saturate=False, max_velocity=50.0)
    push = np.tile([0.0, 5e3], (s.n_steps + 1, 1))
    batch = simulate_batch(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0), s,
                           disturbance=[None, push])
    calm, wild = batch.traces()
    assert calm.success is True and calm.message == ""
    assert wild.success is False and "diverged at t = " in wild.message


def test_integrator_scipy_is_adaptive_not_one_rk4_step_per_period(puma):
    """integrator="scipy" integrates each held period accurately (a 400-step RK4 per
    period agrees to 1e-9), where one RK4 step of a 50 ms period is off by far more."""
    s = SimulationSettings(duration=0.1, control_dt=0.05, integrator="scipy",
                           rtol=1e-10, atol=1e-12, saturate=False)
    u = np.array([5.0, -20.0, 3.0])
    tr = simulate(puma, Constant(u), Step(PUMA_HOME, 0.0), s)
    x = (PUMA_HOME, np.zeros(3))
    coarse = x
    for k in range(1, 3):
        x = _rk4_member(puma, x, u, s.control_dt, 400)
        coarse = _rk4_member(puma, coarse, u, s.control_dt, 1)
        np.testing.assert_allclose(tr.q[k], x[0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(tr.v[k], x[1], rtol=0, atol=1e-9)
    assert np.max(np.abs(coarse[1] - x[1])) > 1e-6  # one RK4 step would show


def test_rk4_takes_one_textbook_step_per_advance_by_default(puma):
    """RK4(plant, u, h) advances each member by one classical RK4 step of h; with
    substeps=3, by three."""
    from gtctlc.sim.integrator import RK4
    from gtctlc.sim.plant import BatchPlant

    plants = [puma, puma.perturbed(mass_scale=1.2)]
    u = np.array([[5.0, -20.0, 3.0], [-4.0, 10.0, 1.0]])
    x0 = np.array([[PUMA_HOME, PUMA_HOME + 0.2], [[0.5, -1.0, 2.0], [-0.3, 0.0, 1.0]]])
    for kwargs, steps in (({}, 1), ({"substeps": 3}, 3)):
        rk4 = RK4(BatchPlant(plants), u, 0.01, **kwargs)
        rk4.x[:] = x0
        rk4.advance()
        for b, robot in enumerate(plants):
            want = _rk4_member(robot, x0[:, b], u[b], 0.01 * steps, steps)
            np.testing.assert_allclose(rk4.x[:, b], want, rtol=0, atol=1e-13)


def test_a_run_alone_steps_with_lone_rk4_the_same_bits_as_rk4(puma):
    """make_integrator gives a run alone (one member, no friction) LoneRK4, whose in-line
    Pinocchio calls advance it to exactly RK4's bits (at 1 and 3 substeps, from states the
    arm reaches under a held torque); a batch of two, or a member with friction, gets RK4."""
    from gtctlc.sim.integrator import RK4, LoneRK4, make_integrator
    from gtctlc.sim.plant import BatchPlant

    rough = puma.perturbed(viscous_friction=[2.0, 3.0, 1.0])
    for plants, kind in (([puma], LoneRK4), ([puma, puma], RK4), ([rough], RK4)):
        u = np.zeros((len(plants), 3))
        assert type(make_integrator(BatchPlant(plants), u, SimulationSettings())) is kind
    u = np.array([[5.0, -20.0, 3.0]])
    for substeps in (1, 3):
        lone, plain = (cls(BatchPlant([puma]), u, 0.01, substeps) for cls in (LoneRK4, RK4))
        for rk4 in (lone, plain):
            rk4.x[:] = [[PUMA_HOME], [[0.5, -1.0, 2.0]]]
        for _ in range(50):
            lone.advance()
            plain.advance()
            np.testing.assert_array_equal(lone.x, plain.x)
    with pytest.raises(ArgumentError, match="one member without friction"):
        LoneRK4(BatchPlant([rough]), u, 0.01)


def test_an_integer_disturbance_is_taken_as_float_newton_metres(planar2):
    """A disturbance given as whole N·m (an int array) is kept as float64 in the member
    and gives the run of the same float disturbance."""
    s = SimulationSettings(duration=0.02, control_dt=0.01, saturate=False)
    d_int = np.array([[1, 2], [0, -3], [0, 0]])
    got = simulate_batch(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0), s,
                         disturbance=[d_int])
    want = simulate(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0), s,
                    disturbance=d_int.astype(float))
    assert got.members[0].disturbance.dtype == np.float64
    np.testing.assert_array_equal(got.members[0].disturbance, d_int)
    assert _max_difference(got.trace(0), want) == 0.0


def test_a_batch_shares_one_reference_row_and_names_the_step_scenario(puma):
    """With one reference for all members, q_d and q̇_d are stored once, (N+1, 1, n); with
    a reference per member, (N+1, B, n). An unnamed batch's scenario is "step"."""
    s = SimulationSettings(duration=0.01)
    ref = Step(PUMA_HOME, 1.0)
    ctrls = [CTC(puma, kp=k) for k in (50.0, 80.0, 120.0)]
    shared = simulate_batch(puma, ctrls, ref, s)
    want = ref.evaluate(s.times)
    for a, w in ((shared.q_d, want.q), (shared.v_d, want.v)):
        assert a.shape == (s.n_steps + 1, 1, 3)
        np.testing.assert_array_equal(a[:, 0], w)
    own = simulate_batch(puma, ctrls, [ref, Step(PUMA_HOME, 0.5), ref], s)
    assert own.q_d.shape == own.v_d.shape == (s.n_steps + 1, 3, 3)
    assert [tr.scenario for tr in shared] == ["step"] * 3


def test_a_batch_starts_from_the_given_velocities(puma):
    """v0 given per member, (B, n), is each member's first recorded q̇, and each member is
    then the run that starts there alone."""
    s = SimulationSettings(duration=0.01)
    ref = Step(PUMA_HOME, 1.0)
    v0 = np.array([[0.5, -1.0, 2.0], [-0.3, 0.0, 1.0]])
    batch = simulate_batch(puma, CTC(puma), ref, s, v0=v0)
    np.testing.assert_array_equal(batch.v[0], v0)
    for b in range(2):
        assert _max_difference(batch.trace(b), simulate(puma, CTC(puma), ref, s, v0=v0[b])) == 0


def test_a_prebuilt_batch_plant_runs_its_robots(puma):
    """A BatchPlant built once gives the same runs as its list of Robots."""
    from gtctlc.sim.plant import BatchPlant

    s = SimulationSettings(duration=0.02)
    ref = Step(PUMA_HOME, 1.0)
    robots = [puma, puma.perturbed(mass_scale=1.3)]
    built = simulate_batch(BatchPlant(robots), CTC(puma), ref, s)
    listed = simulate_batch(robots, CTC(puma), ref, s)
    assert [m.plant for m in built.members] == robots
    for b in range(2):
        assert _max_difference(built.trace(b), listed.trace(b)) == 0.0


def test_the_thread_count_is_checked_by_the_plant(puma):
    """threads goes to the plant's Pinocchio calls, which refuse more threads than CPUs."""
    with pytest.raises(ArgumentError, match="threads = 100000"):
        simulate_batch(puma, CTC(puma), Step(PUMA_HOME, 0.0), SimulationSettings(duration=0.01),
                       threads=100000)


@pytest.mark.parametrize("kwargs, match", [
    ({"q0": [0.1, 0.2]}, r"^q0 has 2 values; expected 3 values, one per joint "
                         r"\(joint1, joint2, joint3\)$"),
    ({"q0": [0.1]}, r"^q0 has 1 values; expected 3 values, one per joint "
                    r"\(joint1, joint2, joint3\)$"),
    ({"q0": 0.1}, r"^q0 has 1 values; expected 3 values, one per joint"),
    ({"v0": [0.1, 0.2, 0.3, 0.4]}, r"^v0 has 4 values; expected 3 values, one per joint"),
    ({"v0": np.zeros((2, 4))}, r"^v0 has 4 values; expected 3 values, one per joint"),
])
def test_an_initial_state_of_the_wrong_length_is_a_shape_error_naming_the_joints(
        puma, kwargs, match):
    """q0 and v0 take exactly one value per joint (no scalar broadcast), a ShapeError
    naming the joints otherwise."""
    with pytest.raises(ShapeError, match=match):
        simulate_batch(puma, CTC(puma), Step(PUMA_HOME, 0.0), SimulationSettings(duration=0.01),
                       **kwargs)


@pytest.mark.parametrize("q0", [[True, False, True], ["a", "b", "c"]])
def test_an_initial_state_that_is_not_numbers_is_an_argument_error(puma, q0):
    with pytest.raises(ArgumentError, match="q0 = .* is not a number or list of numbers"):
        simulate(puma, CTC(puma), Step(PUMA_HOME, 0.0), SimulationSettings(duration=0.01),
                 q0=q0)


def test_a_batch_result_has_the_documented_shapes(puma):
    """t (N+1,), X (N+1, 2, B, n), tau_cmd and tau (N+1, B, n), limit (B, n)."""
    s = SimulationSettings(duration=0.01)
    batch = simulate_batch(puma, [CTC(puma, kp=k) for k in (50.0, 80.0)], Step(PUMA_HOME, 1.0), s)
    N = s.n_steps
    assert batch.t.shape == (N + 1,) and batch.X.shape == (N + 1, 2, 2, 3)
    assert batch.tau_cmd.shape == batch.tau.shape == (N + 1, 2, 3)
    assert batch.limit.shape == (2, 3) and len(batch) == 2


class Ragged(Step):
    """A reference breaking its contract: q̇_d has one row fewer than the time grid."""

    def evaluate(self, t):
        q, v, a = super().evaluate(t)
        return type(super().evaluate(t))(q, v[:-1], a)


def test_a_reference_whose_rows_do_not_match_is_an_error_not_a_shorter_run(puma):
    with pytest.raises(ValueError, match="zip"):
        simulate(puma, CTC(puma), Ragged(PUMA_HOME, 0.0), SimulationSettings(duration=0.01))


class NaNAt(Controller):
    """τ = 0, except a NaN torque at sample j alone (t_j = j·dt)."""

    def __init__(self, n, j, dt):
        super().__init__(n, f"nan-at-{j}")
        self.j, self.dt = j, dt

    def torque(self, t, q, v, ref):
        return np.full(q.shape, np.nan if round(t / self.dt) == self.j else 0.0)


BOUNDARY_SAMPLES = [0, 1, 62, 63, 64, 65, 66, 127, 128, 129, 130, 191, 192, 193, 199, 200]


@pytest.mark.parametrize("j", BOUNDARY_SAMPLES)
def test_a_bad_torque_stops_the_run_at_its_sample_wherever_the_checks_fall(planar2, j):
    """The engine checks the recorded samples in blocks; a NaN torque computed at sample j
    is found as such, at t_j, whether j is inside a block, on its edge or the last one:
    the trace holds samples 0 … j − 1."""
    s = SimulationSettings(duration=0.2, saturate=False)
    batch = simulate_batch(planar2, NaNAt(2, j, s.control_dt), Step(np.zeros(2), 0.0), s)
    found = batch.diverged[0]
    assert (found.k, found.joint, found.time) == (j, 0, s.times[j])
    assert found.why.startswith("controller torque is not finite")
    assert batch.trace(0).t.size == j


@pytest.mark.parametrize("j", [k for k in BOUNDARY_SAMPLES if k > 0])
def test_a_state_out_of_bounds_stops_the_run_at_its_sample_wherever_the_checks_fall(
        planar2, j):
    """A 1e9 N·m kick over period j − 1 sends q̇ past the sane bound at sample j exactly;
    the run stops there (its own batch member, next to one that goes on)."""
    s = SimulationSettings(duration=0.2, saturate=False)
    kick = np.zeros((s.n_steps + 1, 2))
    kick[j - 1, 1] = 1e9
    batch = simulate_batch(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0), s,
                           disturbance=[None, kick])
    assert list(batch.diverged) == [1]
    found = batch.diverged[1]
    assert found.k == j and "sane bound" in found.why
    assert np.all(np.abs(batch.trace(1).v) <= s.max_velocity)
    assert batch.trace(1).t.size == j and batch.trace(0).t.size == s.n_steps + 1


def test_a_start_outside_the_sane_bound_stops_at_sample_zero(planar2):
    s = SimulationSettings(duration=0.01, max_position=10.0)
    with pytest.raises(SimulationDiverged, match="sane bound") as info:
        simulate(planar2, Constant([0.0, 0.0]), Step(np.zeros(2), 0.0), s, q0=[0.0, 12.0])
    assert info.value.time == 0.0 and info.value.joint == "joint2"
    assert info.value.trace.t.size == 0


class Meddler(Controller):
    """A controller that tries to write into the measured state."""

    def torque(self, t, q, v, ref):
        q[:] = 0.0
        return np.zeros(q.shape)


def test_a_controller_cannot_write_into_the_state(planar2):
    with pytest.raises(ValueError, match="read-only"):
        simulate(planar2, Meddler(2, "meddler"), Step(np.zeros(2), 0.0),
                 SimulationSettings(duration=0.01), q0=[0.1, 0.2])


def test_a_member_with_another_joint_count_than_the_first_is_named(puma, planar2):
    """Each member consistent in itself, but the second arm has 2 joints, the first 3."""
    with pytest.raises(ShapeError, match=r"^controller 'const' has 2 joints and the reference "
                       r"2; the plant 'planar2' has 2 \(and the first plant 3\)$"):
        simulate_batch([puma, planar2], [Constant([0.0] * 3), Constant([0.0] * 2)],
                       [Step(PUMA_HOME, 0.0), Step(np.zeros(2), 0.0)],
                       SimulationSettings(duration=0.01))


def test_singles_make_one_member_and_a_3d_disturbance_array_is_one_row_per_member(puma):
    """Nothing given per member: a batch of one. A (B, N+1, n) disturbance array is B
    members' disturbances, as the list of its rows is."""
    s = SimulationSettings(duration=0.02)
    ref = Step(PUMA_HOME, 1.0)
    assert len(simulate_batch(puma, CTC(puma), ref, s)) == 1
    dist = np.random.default_rng(3).normal(0.0, 10.0, (2, s.n_steps + 1, 3))
    as_array = simulate_batch(puma, CTC(puma), ref, s, disturbance=dist)
    as_list = simulate_batch(puma, CTC(puma), ref, s, disturbance=list(dist))
    assert len(as_array) == 2
    for b in range(2):
        np.testing.assert_array_equal(as_array.trace(b).tau_dist, dist[b])
        assert _max_difference(as_array.trace(b), as_list.trace(b)) == 0.0


def test_a_bad_torque_stops_an_adaptive_run_at_its_sample_too(planar2):
    """With integrator="scipy" a NaN torque is not handed to solve_ivp (which would shrink
    its step forever): the run stops at the torque's sample."""
    s = SimulationSettings(duration=0.01, saturate=False, integrator="scipy")
    batch = simulate_batch(planar2, NaNAt(2, 3, s.control_dt), Step(np.zeros(2), 0.0), s)
    found = batch.diverged[0]
    assert found.k == 3 and found.why.startswith("controller torque is not finite")


def test_make_integrator_follows_the_settings(puma):
    """"rk4" (the default) gives RK4 with the settings' substeps of control_dt / substeps
    (LoneRK4 for a run alone), "scipy" the adaptive DOP853."""
    from gtctlc.sim.integrator import AdaptiveDOP853, LoneRK4, make_integrator
    from gtctlc.sim.plant import BatchPlant

    plant, u = BatchPlant([puma]), np.zeros((1, 3))
    rk4 = make_integrator(plant, u, SimulationSettings(control_dt=2e-3, plant_dt=5e-4))
    assert type(rk4) is LoneRK4 and len(rk4.substeps) == 4
    np.testing.assert_array_equal(rk4.h, 5e-4)
    assert type(make_integrator(plant, u, SimulationSettings(integrator="scipy"))) is (
        AdaptiveDOP853)
