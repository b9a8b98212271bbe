"""The realistic digital loop against independent computations: the delays read off the
Trace, the lag's closed-form step response, jitter's split period against a hand-made
two-piece RK4, a replay of the applied torque through the ideal loop, and batches (a
member equals its run alone bit for bit; an ideal member equals the ideal loop)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.controllers import CTC, SMC, Controller
from gtctlc.sim import SimulationSettings, simulate, simulate_batch
from gtctlc.sim.realism import Actuation, Friction, Realism, Sensing
from gtctlc.sim.reference import Step
from gtctlc.sim.sensing import member_streams

from conftest import PUMA_HOME


class Schedule(Controller):
    """τ_k = a given row per sample, whatever the state (open loop): k = round(t/T)."""

    def __init__(self, rows, control_dt, name="schedule"):
        rows = np.asarray(rows, dtype=float)
        super().__init__(rows.shape[1], name)
        self.rows, self.T = rows, control_dt

    def torque(self, t, q, v, ref):
        return np.broadcast_to(self.rows[int(round(t / self.T))], q.shape).copy()


class Seen(Controller):
    """τ = 0; keeps the (q, q̇) it was shown."""

    def __init__(self, n, name="seen"):
        super().__init__(n, name)
        self.q, self.v = [], []

    def torque(self, t, q, v, ref):
        self.q.append(q.copy())
        self.v.append(v.copy())
        return np.zeros(q.shape)


def _settings(duration=0.2, **kw):
    return SimulationSettings(duration=duration, **kw)


def test_the_controller_sees_only_the_measured_state(puma):
    """Each controller call gets the Trace's q_meas, q̇_meas row, not the true state."""
    r = Realism(sensing=Sensing(encoder_counts=500, gear_ratio=1.0, velocity="estimated",
                                velocity_cutoff=50.0))
    seen = Seen(3)
    tr = simulate(puma, seen, Step(PUMA_HOME, 0.0), _settings(0.05), realism=r)
    np.testing.assert_array_equal(np.array(seen.q)[:, 0], tr.q_meas)
    np.testing.assert_array_equal(np.array(seen.v)[:, 0], tr.v_meas)
    assert tr.measured and not np.array_equal(tr.q_meas, tr.q)


def test_measurement_delay_shows_the_sample_d_m_periods_old(puma):
    """Open loop (the torque ignores the state), so both runs move alike: with d_m = 3
    the controller at t_k sees the d_m = 0 run's measurement of t_{k-3} (t_0 before)."""
    s = _settings(0.05)
    rows = np.tile([5.0, -3.0, 1.0], (s.n_steps + 1, 1))
    runs = [simulate(puma, Schedule(rows, s.control_dt), Step(PUMA_HOME, 0.0), s,
                     realism=Realism(sensing=Sensing(encoder_counts=4000,
                                                     gear_ratio=[62.6, 107.8, 53.7],
                                                     delay_samples=d)))
            for d in (0, 3)]
    now, late = runs
    np.testing.assert_array_equal(now.q, late.q)
    idx = np.maximum(np.arange(s.n_steps + 1) - 3, 0)
    np.testing.assert_array_equal(late.q_meas, now.q_meas[idx])
    np.testing.assert_array_equal(late.v_meas, now.v[idx])


@pytest.mark.parametrize("d_a", [1, 2])
def test_actuation_delay_applies_the_command_of_d_a_samples_earlier(puma, d_a):
    """τ acting at t_k is the saturated command of t_{k−d_a} (the first one before that),
    read exactly off the Trace; and the true state is an ideal run's replaying that
    torque, bit for bit (so the plant really got it)."""
    s = _settings(0.3)
    r = Realism(actuation=Actuation(delay_samples=d_a))
    ref = Step(PUMA_HOME, 1.0)
    tr = simulate(puma, CTC(puma), ref, s, realism=r)
    lim = puma.effort_limits
    sat = np.clip(tr.tau_cmd, -lim, lim)
    idx = np.maximum(np.arange(s.n_steps + 1) - d_a, 0)
    np.testing.assert_array_equal(tr.tau, sat[idx])
    assert not np.array_equal(tr.tau, sat)  # the delay is visible
    replay = simulate(puma, Schedule(tr.tau, s.control_dt), ref, s)
    np.testing.assert_array_equal(replay.q, tr.q)
    np.testing.assert_array_equal(replay.v, tr.v)


def test_torque_lag_matches_its_closed_form_step_response(puma):
    """A step of the command at t_s = k0·T through the lag T_a = 4 ms, RK4 step h = T/4:
    τ_a(t) = u(1 − e^{−(t−t_s)/T_a}) within 2e-5 relative (RK4's error on e^{−h/T_a} is
    (h/T_a)^5/120 ≈ 8e-6 per step), and exactly (to rounding) RK4's own amplification
    R(z) = 1 + z + z²/2 + z³/6 + z⁴/24, z = −h/T_a: τ_a(t_s + m·h) = u(1 − R^m)."""
    T, Ta, k0 = 1e-3, 4e-3, 5
    s = SimulationSettings(duration=0.03, control_dt=T, plant_dt=T / 4)
    u = np.array([3.0, -2.0, 1.5])
    rows = np.zeros((s.n_steps + 1, 3))
    rows[k0:] = u
    tr = simulate(puma, Schedule(rows, T), Step(PUMA_HOME, 0.0), s,
                  realism=Realism(actuation=Actuation(lag=Ta)))
    t = tr.t[k0:] - tr.t[k0]
    closed = u * (1 - np.exp(-t / Ta))[:, None]
    np.testing.assert_array_equal(tr.tau[:k0], 0.0)
    np.testing.assert_allclose(tr.tau[k0:], closed, rtol=0, atol=2e-5 * np.abs(u).max())
    z = -(T / 4) / Ta
    R = 1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24
    m = 4 * np.arange(t.size)
    np.testing.assert_allclose(tr.tau[k0:], u * (1 - R ** m)[:, None], rtol=1e-12,
                               atol=1e-13)


def test_envelope_and_ripple_shape_the_torque_acting(puma):
    """τ acting at t_k = clip(τ_sat, ±τ_max(1 − |q̇_k|/ω_nl))·(1 + r·sin(p·q_k + φ)), on the
    Trace's own true state; where the envelope bounds it, ``saturated`` says so."""
    s = _settings(0.3)
    wnl = np.array([2.0, 1.5, 2.5])
    a = Actuation(no_load_speed=wnl.tolist(), ripple=0.05, ripple_periods=[10.0, 20.0, 5.0],
                  ripple_phase=0.3)
    rows = np.tile([90.0, -150.0, 30.0], (s.n_steps + 1, 1))
    tr = simulate(puma, Schedule(rows, s.control_dt), Step(PUMA_HOME, 0.0), s,
                  realism=Realism(actuation=a))
    lim = puma.effort_limits
    bound = lim * np.maximum(0.0, 1 - np.abs(tr.v) / wnl)
    clipped = np.clip(np.clip(tr.tau_cmd, -lim, lim), -bound, bound)
    want = clipped * (1 + 0.05 * np.sin(np.array([10.0, 20.0, 5.0]) * tr.q + 0.3))
    np.testing.assert_allclose(tr.tau, want, rtol=1e-14, atol=1e-12)
    bounded = np.abs(clipped) < np.abs(np.clip(tr.tau_cmd, -lim, lim))
    assert bounded.any()
    assert np.all(tr.saturated[bounded])


def test_motoring_envelope_leaves_a_braking_torque_its_limit(planar2):
    """``envelope = "motoring"``: a torque against the motion keeps τ_max."""
    s = _settings(0.2)
    rows = np.zeros((s.n_steps + 1, 2))
    rows[:, 0] = 100.0
    rows[100:, 0] = -100.0  # brake from t = 0.1 s
    tr = simulate(planar2, Schedule(rows, s.control_dt), Step(np.zeros(2), 0.0), s,
                  realism=Realism(actuation=Actuation(no_load_speed=5.0,
                                                      envelope="motoring")))
    lim = planar2.effort_limits[0]
    moving = tr.v[:, 0] > 0
    braking = moving & (tr.tau_cmd[:, 0] < 0)
    motoring = moving & (tr.tau_cmd[:, 0] > 0)
    assert braking.any() and motoring.any()
    np.testing.assert_array_equal(tr.tau[braking, 0], -lim)
    np.testing.assert_allclose(tr.tau[motoring, 0],
                               lim * np.maximum(0, 1 - tr.v[motoring, 0] / 5.0), rtol=1e-14)


def _rk4(f, x, h):
    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * (k2 + k3) + k4)


def test_jitter_splits_the_period_as_a_hand_made_two_piece_rk4(planar2):
    """The torque of sample k lands δ_k into the period: RK4 over δ_k with the torque
    before, then over T − δ_k with the new one, δ_k ~ U[0, jitter) from the member's
    seeded jitter stream; the same by a hand-written RK4 on Robot.forward_dynamics."""
    T, N, jitter, seed = 0.01, 20, 0.006, 5
    s = SimulationSettings(duration=N * T, control_dt=T, saturate=False)
    t = np.arange(N + 1) * T
    rows = np.column_stack([20 * np.sin(40 * t), 10 * np.cos(25 * t)])
    tr = simulate(planar2, Schedule(rows, T), Step(np.zeros(2), 0.0), s,
                  realism=Realism(jitter=jitter, seed=seed))
    delta = member_streams(seed)["jitter"].uniform(0.0, jitter, N)
    assert np.all((delta >= 0) & (delta < jitter))
    x, before = np.zeros(4), rows[0]
    states = [x]
    for k in range(N):
        for tau, h in ((before, delta[k]), (rows[k], T - delta[k])):
            x = _rk4(lambda y, tau=tau: np.concatenate(
                [y[2:], planar2.forward_dynamics(y[:2], y[2:], tau)]), x, h)
        before = rows[k]
        states.append(x)
    states = np.array(states)
    np.testing.assert_allclose(tr.q, states[:, :2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(tr.v, states[:, 2:], rtol=0, atol=1e-11)
    no_jitter = simulate(planar2, Schedule(rows, T), Step(np.zeros(2), 0.0), s)
    assert np.abs(no_jitter.q - tr.q).max() > 1e-6  # the split is visible


def _realisms():
    puma_like = Realism(name="enc", seed=3,
                        sensing=Sensing(encoder_counts=4000, gear_ratio=[62.6, 107.8, 53.7],
                                        position_noise=1e-5, velocity="estimated",
                                        velocity_cutoff=100.0, delay_samples=1),
                        actuation=Actuation(delay_samples=1, lag=0.002),
                        friction=Friction(viscous=[5.8, 9.5, 3.98],
                                          coulomb_positive=[24.7, 13.6, 7.09],
                                          coulomb_negative=[27.2, 7.65, 5.64]))
    noisy = Realism(name="noisy", seed=4, jitter=3e-4,
                    sensing=Sensing(position_noise=2e-5, velocity_noise=1e-3),
                    actuation=Actuation(no_load_speed=3.0, ripple=0.02, ripple_periods=50.0),
                    friction=Friction(coulomb=5.0, static=8.0, stribeck_velocity=0.05))
    return [puma_like, noisy, None, Realism()]


def test_a_member_equals_its_run_alone_bit_for_bit(puma):
    """Four members, each its own realism (one ideal, one None): each equals its run alone
    (true and measured state, both torques); the ideal ones equal the ideal loop."""
    s = SimulationSettings(duration=0.3, plant_dt=5e-4)
    ref = Step(PUMA_HOME, 1.0)
    realisms = _realisms()
    batch = simulate_batch([puma] * 4, [CTC(puma), SMC(puma), CTC(puma), SMC(puma)], ref, s,
                           q0=PUMA_HOME, realism=realisms)
    alone = [simulate(puma, c, ref, s, realism=r)
             for c, r in zip([CTC(puma), SMC(puma), CTC(puma), SMC(puma)], realisms,
                             strict=True)]
    for b, one in enumerate(alone):
        got = batch.trace(b)
        for key in ("q", "v", "q_meas", "v_meas", "tau_cmd", "tau", "saturated"):
            np.testing.assert_array_equal(getattr(got, key), getattr(one, key), err_msg=key)
    assert batch.trace(0).measured and batch.trace(1).measured
    assert not batch.trace(2).measured and not batch.trace(3).measured
    ideal = simulate(puma, SMC(puma), ref, s)
    np.testing.assert_array_equal(batch.trace(3).q, ideal.q)
    np.testing.assert_array_equal(batch.trace(3).tau, ideal.tau)


def test_noise_is_the_members_own_and_seeded(puma):
    """The same realism and seed: the same bits; another seed: other noise."""
    s = _settings(0.05)
    ref = Step(PUMA_HOME, 0.0)
    make = lambda seed: Realism(seed=seed, sensing=Sensing(position_noise=1e-4))  # noqa: E731
    a, b, c = (simulate(puma, CTC(puma), ref, s, realism=make(seed)) for seed in (1, 1, 2))
    np.testing.assert_array_equal(a.q_meas, b.q_meas)
    assert not np.array_equal(a.q_meas, c.q_meas)
    n_q = a.q_meas - a.q
    assert 0.7e-4 < n_q.std() < 1.3e-4  # N(0, σ_q²), σ_q = 1e-4, 153 draws


def test_an_explicitly_ideal_realism_is_the_ideal_loop(puma):
    s = _settings(0.2)
    ref = Step(PUMA_HOME, 1.0)
    a = simulate(puma, SMC(puma), ref, s)
    b = simulate(puma, SMC(puma), ref, s, realism=Realism(sensing=Sensing(),
                                                          actuation=Actuation()))
    for key in ("q", "v", "tau", "tau_cmd"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    assert "realism" not in b.settings


def test_the_trace_records_the_realism(puma, tmp_path):
    """A realistic run's settings name its loop; its npz keeps q_meas, v_meas losslessly
    and an ideal run's npz has neither."""
    from gtctlc.sim.trace import Trace

    s = _settings(0.05)
    r = _realisms()[0]
    tr = simulate(puma, CTC(puma), Step(PUMA_HOME, 0.0), s, realism=r)
    assert tr.settings["realism"]["name"] == "enc"
    back = Trace.load(tr.save_npz(tmp_path / "r.npz"))
    csv = Trace.load_csv(tr.to_csv(tmp_path / "r.csv"))
    np.testing.assert_array_equal(csv.q_meas, tr.q_meas)
    np.testing.assert_array_equal(back.q_meas, tr.q_meas)
    np.testing.assert_array_equal(back.v_meas, tr.v_meas)
    ideal = simulate(puma, CTC(puma), Step(PUMA_HOME, 0.0), s)
    with np.load(ideal.save_npz(tmp_path / "i.npz")) as z:
        assert "q_meas" not in z.files and "v_meas" not in z.files
    assert math.isclose(back.t[-1], 0.05)


def test_an_ideal_member_on_a_plant_with_friction_keeps_the_ideal_bits(puma):
    """The Robot's own viscous and Coulomb friction in a realistic batch: an ideal
    member's run is the ideal loop's, bit for bit, and a friction table adds to it."""
    rough = puma.perturbed(viscous_friction=[2.0, 1.0, 0.5], coulomb_friction=[3.0, 2.0, 1.0])
    s = _settings(0.2)
    ref = Step(PUMA_HOME, 1.0)
    batch = simulate_batch([rough] * 2, [CTC(rough), CTC(rough)], ref, s, q0=PUMA_HOME,
                           realism=[None, Realism(actuation=Actuation(delay_samples=1))])
    ideal = simulate(rough, CTC(rough), ref, s)
    np.testing.assert_array_equal(batch.trace(0).q, ideal.q)
    np.testing.assert_array_equal(batch.trace(0).v, ideal.v)
    np.testing.assert_array_equal(batch.trace(0).tau, ideal.tau)


def test_the_disturbance_adds_to_the_torque_acting(puma):
    """With a disturbance, the true state is an ideal run's replaying the torque acting
    with the same disturbance, bit for bit."""
    s = _settings(0.2)
    ref = Step(PUMA_HOME, 1.0)
    d = np.random.default_rng(2).normal(0, 5.0, (s.n_steps + 1, 3))
    tr = simulate(puma, SMC(puma), ref, s, disturbance=d,
                  realism=Realism(actuation=Actuation(delay_samples=2)))
    replay = simulate(puma, Schedule(tr.tau, s.control_dt), ref, s, disturbance=d)
    np.testing.assert_array_equal(replay.q, tr.q)
    np.testing.assert_array_equal(tr.tau_dist, d)


def test_a_diverging_member_stops_alone_in_a_realistic_batch(planar2):
    """A runaway member (500 N·m, no saturation) is stopped and recorded; the other,
    with its encoder and lag, equals its run alone."""
    s = SimulationSettings(duration=1.0, saturate=False, max_velocity=50.0, plant_dt=5e-4)
    rows = np.tile([0.0, 500.0], (s.n_steps + 1, 1))
    calm = np.tile([1.0, 0.5], (s.n_steps + 1, 1))
    r = Realism(sensing=Sensing(position_quantum=1e-3),
                actuation=Actuation(lag=1e-3))
    batch = simulate_batch([planar2] * 2, [Schedule(rows, 1e-3, "runaway"),
                                           Schedule(calm, 1e-3, "calm")],
                           Step(np.zeros(2), 0.0), s, realism=[r, r])
    assert set(batch.diverged) == {0} and batch.diverged[0].joint == 1
    alone = simulate(planar2, Schedule(calm, 1e-3, "calm"), Step(np.zeros(2), 0.0), s,
                     realism=r)
    np.testing.assert_array_equal(batch.trace(1).q, alone.q)
    np.testing.assert_array_equal(batch.trace(1).q_meas, alone.q_meas)
    assert not batch.trace(0).success and "diverged" in batch.trace(0).message


def test_a_noisy_sensor_is_checked_on_the_arm_without_drawing(puma):
    """check_on_arm on a loop with position and velocity noise (it raised a KeyError
    before: it gave the sensors no streams), and the lengths are still checked."""
    from gtctlc.errors import ConfigError
    from gtctlc.sim.digital_loop import check_on_arm

    s = SimulationSettings(duration=0.1, control_dt=1e-3)
    check_on_arm(Realism(sensing=Sensing(position_noise=1e-4, velocity_noise=1e-3)), puma, s)
    with pytest.raises(ConfigError, match="position_noise"):
        check_on_arm(Realism(sensing=Sensing(position_noise=[1e-4, 1e-4])), puma, s)
