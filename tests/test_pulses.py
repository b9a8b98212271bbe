"""Seeded torque pulses: the exact profile, sample by sample, against a loop by hand."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.errors import ArgumentError
from gtctlc.sim.pulses import PulseTrain, draw_pulses, pulse_profile


def _by_hand(starts, signs, width, amp, n_samples, dt):
    out = np.zeros((n_samples, starts.shape[1]))
    for k in range(n_samples):
        t = k * dt
        for p in range(starts.shape[0]):
            for j in range(starts.shape[1]):
                if starts[p, j] <= t < starts[p, j] + width:
                    out[k, j] += signs[p, j] * amp[j]
    return out


def test_a_push_on_the_grid():
    """A push starting at 0.1 s (on a sample) of 0.05 s at dt = 0.01 s: samples 10..14."""
    train = PulseTrain(np.array([[0.1, 0.2]]), np.array([[1.0, -1.0]]), 0.05)
    out = pulse_profile(train, [3.0, 2.0], 31, 0.01)
    expected = np.zeros((31, 2))
    expected[10:15, 0] = 3.0
    expected[20:25, 1] = -2.0
    np.testing.assert_array_equal(out, expected)


def test_drawn_pushes_sample_by_sample():
    dt, n = 0.001, 3001
    train = draw_pulses(3, 4, 0.05, (0.5, 2.5), 7)
    amp = np.array([10.0, 20.0, 5.0])
    out = pulse_profile(train, amp, n, dt)
    ref = _by_hand(train.starts, train.signs, 0.05, amp, n, dt)
    # the profile's 1e-9·dt tolerance may move an edge by one sample where a start falls
    # within it of a sample: none of these draws does
    np.testing.assert_array_equal(out, ref)
    assert train.starts.shape == train.signs.shape == (4, 3)
    assert np.all(train.starts >= 0.5) and np.all(train.starts + 0.05 <= 2.5)
    assert set(np.unique(train.signs)) <= {-1.0, 1.0}
    # each push lasts round(w / dt) = 50 samples: 4 per joint, 200 samples of |A| where
    # pushes do not overlap
    for j in range(3):
        s = np.sort(train.starts[:, j])
        if np.all(np.diff(s) > 0.05):
            assert np.count_nonzero(out[:, j]) == 200
            assert set(np.abs(out[:, j][out[:, j] != 0])) == {amp[j]}


def test_same_seed_same_pushes_and_amplitude_only_scales():
    a, b = draw_pulses(2, 3, 0.02, (0.0, 1.0), 42), draw_pulses(2, 3, 0.02, (0.0, 1.0), 42)
    np.testing.assert_array_equal(a.starts, b.starts)
    np.testing.assert_array_equal(a.signs, b.signs)
    c = draw_pulses(2, 3, 0.02, (0.0, 1.0), 43)
    assert not np.array_equal(a.starts, c.starts)
    one = pulse_profile(a, 1.0, 1001, 0.001)
    np.testing.assert_array_equal(pulse_profile(a, 7.5, 1001, 0.001), 7.5 * one)
    np.testing.assert_array_equal(pulse_profile(a, 0.0, 1001, 0.001), 0 * one)


def test_seeded_by_a_seed_sequence():
    seq = np.random.SeedSequence([2011, 29])
    a = draw_pulses(3, 2, 0.05, (1.0, 2.0), seq)
    rng = np.random.default_rng(np.random.SeedSequence([2011, 29]))
    np.testing.assert_array_equal(a.starts, rng.uniform(1.0, 1.95, (2, 3)))
    np.testing.assert_array_equal(a.signs, np.where(rng.random((2, 3)) < 0.5, -1.0, 1.0))


@pytest.mark.parametrize("args, match", [
    ((3, -1, 0.05, (0.0, 1.0), 0), "push count = -1"),
    ((3, 1, 0.0, (0.0, 1.0), 0), "push width = 0.0: expected a finite number > 0 s"),
    ((3, 1, 0.5, (0.0, 0.4), 0), r"push window \[0, 0.4\] s is shorter than the push width"),
])
def test_bad_draws(args, match):
    with pytest.raises(ArgumentError, match=match):
        draw_pulses(*args)


@pytest.mark.parametrize("amp", [-1.0, float("nan"), [1.0, -2.0]])
def test_bad_amplitudes(amp):
    train = draw_pulses(2, 1, 0.01, (0.0, 1.0), 0)
    with pytest.raises(ArgumentError, match="push amplitude"):
        pulse_profile(train, amp, 100, 0.01)
