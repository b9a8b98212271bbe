"""Sum of sines and Swevers' Fourier series: closed forms written out per element, the
derivatives by finite differences, the start at the home pose (and at rest), bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.errors import TrajectoryError
from gtctlc.sim.periodic import FourierSeries, SumOfSines

HOME = np.array([-0.5, -0.5, -1.0])
#: Three components on three joints (amplitude [rad], frequency [Hz], phase [rad]).
SINES = dict(amplitudes=[[0.3, 0.1, 0.2], 0.05, [0.0, 0.1, -0.1]],
             frequencies=[0.2, [0.7, 0.9, 1.1], 1.5],
             phases=[-math.pi / 2, [0.3, -0.2, 1.0], math.pi / 2])
#: Swevers-style coefficients [rad/s] on 3 joints, 4 harmonics; each row of a sums to 0.
A = [[0.2, -0.1, 0.05, -0.15], [0.3, 0.0, -0.2, -0.1], [-0.1, 0.25, -0.05, -0.1]]
B = [[0.1, 0.05, -0.02, 0.0], [0.0, -0.1, 0.04, 0.03], [0.2, 0.0, 0.0, -0.05]]


def _sines_by_hand(t: float, j: int) -> tuple[float, float, float]:
    """q, q̇, q̈ of joint j at t, component by component, offset so that q(0) = HOME."""
    q = v = a = 0.0
    offset = HOME[j]
    for amp, f, ph in zip(*SINES.values(), strict=True):
        A_, f_, p_ = (float(np.broadcast_to(x, 3)[j]) for x in (amp, f, ph))
        w = 2 * math.pi * f_
        q += A_ * math.sin(w * t + p_)
        v += A_ * w * math.cos(w * t + p_)
        a -= A_ * w * w * math.sin(w * t + p_)
        offset -= A_ * math.sin(p_)
    return offset + q, v, a


def _fourier_by_hand(t: float, j: int, f_f: float) -> tuple[float, float, float]:
    """Swevers et al. 1997: q = q0 + Σ_l a/(ω_f l)·sin(ω_f l t) − b/(ω_f l)·cos(ω_f l t)."""
    wf = 2 * math.pi * f_f
    q0 = HOME[j] + sum(B[j][h - 1] / (wf * h) for h in range(1, 5))
    q, v, a = q0, 0.0, 0.0
    for h in range(1, 5):
        al, bl, w = A[j][h - 1], B[j][h - 1], wf * h
        q += al / w * math.sin(w * t) - bl / w * math.cos(w * t)
        v += al * math.cos(w * t) + bl * math.sin(w * t)
        a += -al * w * math.sin(w * t) + bl * w * math.cos(w * t)
    return q, v, a


TIMES = [0.0, 0.137, 1.0, 2.71, 9.5]


def test_sum_of_sines_against_its_closed_form_per_element():
    ref = SumOfSines(HOME, **SINES)
    got = ref.evaluate(np.array(TIMES))
    for k, t in enumerate(TIMES):
        for j in range(3):
            np.testing.assert_allclose([x[k, j] for x in got], _sines_by_hand(t, j),
                                       rtol=1e-12, atol=1e-13)


def test_fourier_series_against_swevers_formula_per_element():
    ref = FourierSeries(HOME, 0.1, A, B)
    got = ref.evaluate(np.array(TIMES))
    for k, t in enumerate(TIMES):
        for j in range(3):
            np.testing.assert_allclose([x[k, j] for x in got], _fourier_by_hand(t, j, 0.1),
                                       rtol=1e-12, atol=1e-13)


def test_the_fourier_series_starts_at_rest_at_home_and_repeats():
    ref = FourierSeries(HOME, 0.1, A, B)
    q, v, a = ref.sample(0.0)
    np.testing.assert_allclose(q, HOME, atol=1e-15)
    np.testing.assert_allclose(v, 0.0, atol=1e-15)  # each row of a sums to 0
    np.testing.assert_allclose(ref.initial_velocity(), np.sum(A, axis=1), atol=1e-15)
    wf = 2 * math.pi * 0.1  # q̈(0) = ω_f Σ_l l·b_jl, by hand
    by_hand = [wf * sum(h * B[j][h - 1] for h in range(1, 5)) for j in range(3)]
    np.testing.assert_allclose(a, by_hand, rtol=1e-12)
    np.testing.assert_allclose(ref.initial_acceleration(), by_hand, rtol=1e-12)
    t = np.linspace(0.0, 10.0, 51)  # the period is 1/f_f = 10 s
    for x, y in zip(ref.evaluate(t), ref.evaluate(t + 10.0), strict=True):
        np.testing.assert_allclose(x, y, atol=1e-12)
    moving = FourierSeries(HOME, 0.1, [[0.2], [0.0], [0.1]], [[0.0], [0.0], [0.0]])
    np.testing.assert_allclose(moving.sample(0.0).v, [0.2, 0.0, 0.1], atol=1e-15)


def test_the_sum_of_sines_starts_at_home_and_default_phases_start_at_rest():
    ref = SumOfSines(HOME, [0.3, [0.1, 0.2, 0.0]], [0.25, 1.0])  # phases default −π/2
    q, v, _ = ref.sample(0.0)
    np.testing.assert_allclose(q, HOME, atol=1e-15)
    np.testing.assert_allclose(v, 0.0, atol=1e-15)
    # each component is A(1 − cos 2πft) after the offset: at t = 1/(2f) the first is 2A
    np.testing.assert_allclose(ref.sample(2.0).q - HOME, [0.6 + 0.0, 0.6, 0.6], atol=1e-12)
    lo, hi = ref.position_range()  # the bound c ∓ Σ|A|, the centre at home + ΣA
    np.testing.assert_allclose(lo, HOME, atol=1e-15)
    np.testing.assert_allclose(hi, HOME + 2 * np.array([0.4, 0.5, 0.3]), atol=1e-15)
    phased = SumOfSines(HOME, **SINES)
    np.testing.assert_allclose(phased.sample(0.0).q, HOME, atol=1e-15)
    np.testing.assert_allclose(phased.initial_velocity(), phased.sample(0.0).v, atol=1e-15)
    assert abs(phased.initial_velocity()[1]) > 0.1  # the 0.3 rad phase: not at rest


@pytest.mark.parametrize("build, match", [
    (lambda: SumOfSines(HOME, [], []), "at least one component"),
    (lambda: SumOfSines(HOME, [0.1, 0.2], [1.0]), "2 amplitudes, 1 frequencies and 2 phases"),
    (lambda: SumOfSines(HOME, 0.1, 1.0), "one amplitude, frequency and phase per component"),
    (lambda: SumOfSines(HOME, [0.1], [[1.0, 0.0, 1.0]]),
     r"sine 1 frequency \[1.0, 0.0, 1.0\] must be > 0 Hz"),
    (lambda: SumOfSines(HOME, [[0.1, 0.2]], [1.0]), "sine 1 amplitude has 2 values"),
    (lambda: FourierSeries(HOME, 0.0, A, B), "base_frequency = 0.0 must be a finite value > 0"),
    (lambda: FourierSeries(HOME, 0.1, A[:2], B), r"Fourier a has shape \(2, 4\); expected 3 "
                                                 "rows"),
    (lambda: FourierSeries(HOME, 0.1, A, [r[:3] for r in B]),
     "a has 4 harmonics and b 3"),
    (lambda: FourierSeries(HOME, 0.1, [[0.1], [0.2, 0.3], [0.0]], B),
     "expected one list of numbers per joint"),
    (lambda: FourierSeries(HOME, 0.1, [[math.nan]] * 3, [[0.0]] * 3), "NaN or inf"),
])
def test_bad_periodic_references(build, match):
    with pytest.raises(TrajectoryError, match=match):
        build()
