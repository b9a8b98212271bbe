"""What the controller sees: quantised positions on the encoder's grid, the velocity
estimate against a hand-written backward difference and low-pass, seeded noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.controllers import CTC
from gtctlc.sim import SimulationSettings, simulate
from gtctlc.sim.realism import Realism, Sensing
from gtctlc.sim.reference import Step
from gtctlc.sim.sensing import BatchSensing, member_streams

from conftest import PUMA_HOME

GEARS = np.array([62.6111, 107.815, 53.7063])


@pytest.fixture(scope="module")
def encoder_run(puma):
    """CTC on the PUMA's 4000-count motor encoders, the velocity estimated at 100 Hz."""
    r = Realism(sensing=Sensing(encoder_counts=4000, gear_ratio=GEARS.tolist(),
                                velocity="estimated", velocity_cutoff=100.0))
    return simulate(puma, CTC(puma), Step(PUMA_HOME, 1.0),
                    SimulationSettings(duration=0.5), realism=r)


def test_measured_positions_are_multiples_of_the_quantum(encoder_run):
    """q_meas = j·quantum, quantum = 2π/(4000·|G|), within half a quantum of q."""
    quantum = 2 * math.pi / (4000 * GEARS)
    counts = encoder_run.q_meas / quantum
    np.testing.assert_allclose(counts, np.round(counts), rtol=0, atol=1e-6)
    assert np.all(np.abs(encoder_run.q_meas - encoder_run.q) <= quantum / 2 * (1 + 1e-9))
    assert np.unique(np.round(counts[:, 0])).size > 10  # the arm moved across the grid


def test_velocity_estimate_matches_a_hand_written_filter(encoder_run):
    """y_k = a·y_{k−1} + (1 − a)(q_k − q_{k−1})/T, a = e^{−2π f_c T}, from rest."""
    T, fc = 1e-3, 100.0
    a = math.exp(-2 * math.pi * fc * T)
    qm = encoder_run.q_meas
    y, prev, out = np.zeros(3), qm[0], []
    for row in qm:
        y = a * y + (1 - a) * (row - prev) / T
        prev = row
        out.append(y)
    np.testing.assert_allclose(encoder_run.v_meas, np.array(out), rtol=1e-12, atol=1e-12)
    # and it follows the true velocity, a few filter time constants late
    assert np.abs(encoder_run.v_meas - encoder_run.v).max() < 0.5 * np.abs(encoder_run.v).max()


def test_backward_difference_alone_without_a_cutoff(puma):
    r = Realism(sensing=Sensing(position_quantum=1e-4, velocity="estimated"))
    tr = simulate(puma, CTC(puma), Step(PUMA_HOME, 1.0), SimulationSettings(duration=0.1),
                  realism=r)
    want = np.vstack([np.zeros((1, 3)), np.diff(tr.q_meas, axis=0) / 1e-3])
    np.testing.assert_allclose(tr.v_meas, want, rtol=1e-12, atol=1e-9)


def test_true_velocity_plus_noise_and_unquantised_joints(puma):
    """velocity = "true": q̇ + N(0, σ_v²) from the member's own stream; a joint of
    quantum 0 sees its true position bit for bit."""
    r = Realism(seed=9, sensing=Sensing(position_quantum=[1e-3, 0.0, 0.0],
                                        velocity_noise=[0.0, 0.01, 0.0]))
    s = SimulationSettings(duration=0.1)
    tr = simulate(puma, CTC(puma), Step(PUMA_HOME, 1.0), s, realism=r)
    np.testing.assert_array_equal(tr.q_meas[:, 1:], tr.q[:, 1:])
    draws = member_streams(9)["velocity_noise"].standard_normal((s.n_steps + 1, 3))
    np.testing.assert_allclose(tr.v_meas[:, 1] - tr.v[:, 1], 0.01 * draws[:, 1], rtol=0,
                               atol=1e-15)
    np.testing.assert_array_equal(tr.v_meas[:, [0, 2]], tr.v[:, [0, 2]])


def test_a_members_draws_do_not_depend_on_the_batch():
    """The same seed's noise in a batch of one and as member 2 of three."""
    spec = Sensing(position_noise=1e-3)
    names = ["a", "b"]
    alone = BatchSensing([spec], 2, names, 1e-3, 50, [member_streams(4)])
    batch = BatchSensing([None, Sensing(position_noise=2e-3), spec], 2, names, 1e-3, 50,
                         [member_streams(s) for s in (1, 2, 4)])
    np.testing.assert_array_equal(batch.noise_q[:, 2], alone.noise_q[:, 0])
    np.testing.assert_array_equal(batch.noise_q[:, 0], 0.0)
