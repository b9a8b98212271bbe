"""The divergence watch against a sample-by-sample reference: the first bad sample of
each member, wherever its bad value lies (NaN, inf, just past a bound, a torque), and no
divergence for values at a bound or torques whose sum overflows."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from gtctlc.sim import SimulationSettings
from gtctlc.sim.divergence import DivergenceWatch

S = SimulationSettings(duration=0.1, max_position=10.0, max_velocity=50.0)
M, B, N_J = 65, 4, 3  # samples in a block, members, joints


def _first_bad(X: np.ndarray, tau: np.ndarray, b: int) -> int | None:
    """The first bad sample of member b, one sample at a time: a state not finite or past
    a bound at k, or a torque not finite at k (which makes sample k bad)."""
    for k in range(X.shape[0]):
        q, v = X[k, 0, b], X[k, 1, b]
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))) or \
                np.any(np.abs(q) > S.max_position) or np.any(np.abs(v) > S.max_velocity):
            return k
        if k < X.shape[0] - 1 and not np.all(np.isfinite(tau[k, b])):
            return k
    return None


def _watch(X, tau):
    x = X[-1].copy()
    return DivergenceWatch(X, tau, x, np.arange(X.shape[0]) * 1e-3, S)


BAD = [math.nan, math.inf, -math.inf, 10.0 + 1e-12, -10.0 - 1e-12, 1e300]


def _block(rng):
    X = rng.uniform(-1, 1, (M, 2, B, N_J)) * np.array([10.0, 50.0])[None, :, None, None]
    return X, rng.normal(0.0, 100.0, (M, B, N_J))


@pytest.mark.parametrize("seed", range(12))
def test_the_first_bad_sample_of_each_member_is_the_reference_s(seed):
    """Several members with bad values anywhere in the block."""
    rng = np.random.default_rng(seed)
    X, tau = _block(rng)
    for b in range(B):
        if rng.random() < 0.75:
            where = (rng.integers(M), rng.integers(2), b, rng.integers(N_J))
            if rng.random() < 0.3:  # a torque instead of a state
                tau[where[0], b, where[3]] = math.nan
            else:
                X[where] = BAD[rng.integers(len(BAD))] * (5.0 if where[1] else 1.0)
    want = {b: k for b in range(B) if (k := _first_bad(X, tau, b)) is not None}
    watch = _watch(X, tau)
    watch.check(0, M)
    assert {b: d.k for b, d in watch.found.items()} == want


@pytest.mark.parametrize("part", ["q", "v", "tau"])
@pytest.mark.parametrize("bad", BAD, ids=repr)
def test_one_bad_value_alone_in_a_block_is_found_at_its_sample(part, bad):
    """The only bad value of the block, even a hair past its bound, stops its member."""
    rng = np.random.default_rng(len(part) + BAD.index(bad))
    X, tau = _block(rng)
    k, b, j = int(rng.integers(M - 1)), int(rng.integers(B)), int(rng.integers(N_J))
    if part == "tau":
        tau[k, b, j] = bad
    else:
        X[k, int(part == "v"), b, j] = bad * (5.0 if part == "v" else 1.0)
    watch = _watch(X, tau)
    watch.check(0, M)
    finite_torque = part == "tau" and math.isfinite(bad)
    assert {m: d.k for m, d in watch.found.items()} == ({} if finite_torque else {b: k})


def test_states_at_their_bounds_and_the_largest_torques_are_not_divergence():
    X = np.zeros((M, 2, B, N_J))
    X[:, 0] = [10.0, -10.0, 0.0]
    X[:, 1] = [-50.0, 50.0, 49.0]
    tau = np.full((M, B, N_J), 1.7e308)  # finite (their sum is not)
    watch = _watch(X, tau)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # and no overflow warning on the way
        watch.check(0, M)
    assert watch.found == {} and watch.alive.all()


def test_a_bad_torque_at_a_blocks_last_sample_is_the_next_blocks():
    """A check of samples [0, M) looks at torques 0 … M − 2: the torque at M − 2 makes
    sample M − 2 bad; the one at M − 1 is computed after the check, in the next block."""
    X, tau = _block(np.random.default_rng(1))
    tau[M - 1, 1, 0] = math.nan
    watch = _watch(X, tau)
    watch.check(0, M)
    assert watch.found == {}
    tau[M - 2, 2, 2] = math.inf
    watch.check(0, M)
    assert {b: d.k for b, d in watch.found.items()} == {2: M - 2}
