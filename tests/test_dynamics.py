"""Batched dynamics: pools and stacks give every member the bits of its own model's call."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gtctlc.checks import usable_cpus
from gtctlc.errors import ArgumentError
from gtctlc.robot import Payload
from gtctlc.sim.dynamics import (
    Grouped,
    SharedModel,
    StackedModels,
    batch_dynamics,
    check_threads,
    stack_models,
)

from conftest import random_states


def _states(robot, rng, B):
    q, v, a = (np.array(x) for x in zip(*random_states(robot, rng, B), strict=True))
    return q, v, a


def _one_by_one(models, q, v, tau):
    """Each member through its own model's pin.aba (WORLD) and pin.rnea."""
    acc, inv = np.empty_like(q), np.empty_like(q)
    for b, m in enumerate(models):
        d = m.createData()
        acc[b] = pin.aba(m, d, q[b], v[b], tau[b], pin.Convention.WORLD)
        inv[b] = pin.rnea(m, d, q[b], v[b], tau[b])
    return acc, inv


def _perturbed(puma, rng, count):
    return [puma.perturbed(mass_scale=rng.uniform(0.7, 1.4, 3),
                           payload=Payload(float(rng.uniform(0, 3)), "wrist_centre"))
            for _ in range(count)]


def test_a_shared_pool_gives_each_member_the_bits_of_its_own_call(puma, rng):
    q, v, tau = _states(puma, rng, 5)
    dyn = SharedModel(puma.model)
    acc, inv = np.empty_like(q), np.empty_like(q)
    dyn.aba(q, v, tau, acc)
    dyn.rnea(q, v, tau, inv)
    ref_acc, ref_inv = _one_by_one([puma.model] * 5, q, v, tau)
    np.testing.assert_array_equal(acc, ref_acc)
    np.testing.assert_array_equal(inv, ref_inv)
    # and it is the dynamics: M(q)·q̈ + N(q, q̇) = τ, from CRBA and NLE (another algorithm)
    for b in range(5):
        M, N = puma.mass_matrix(q[b]), puma.nonlinear_effects(q[b], v[b])
        np.testing.assert_allclose(M @ acc[b] + N, tau[b], atol=1e-9)


def test_one_member_alone_gets_the_bits_it_gets_in_a_pool(puma, rng):
    """A single run's rows take Pinocchio's own calls (aba, rnea, a bound aba writing in
    place): the same bits as that member among others in the pool's call."""
    q, v, tau = _states(puma, rng, 4)
    pool = SharedModel(puma.model)
    acc, inv = np.empty_like(q), np.empty_like(q)
    pool.aba(q, v, tau, acc)
    pool.rnea(q, v, tau, inv)
    for b in range(4):
        one = SharedModel(puma.model)
        rows = (q[b:b + 1], v[b:b + 1], tau[b:b + 1])
        a1, r1, bound = np.full((1, 3), np.nan), np.full((1, 3), np.nan), np.empty((1, 3))
        one.aba(*rows, a1)
        one.rnea(*rows, r1)
        one.bind_aba(*rows, bound)()
        np.testing.assert_array_equal(a1[0], acc[b])
        np.testing.assert_array_equal(bound[0], acc[b])
        np.testing.assert_array_equal(r1[0], inv[b])
    in_place = tau[:1].copy()  # rnea's output may be its input (the laws do so)
    SharedModel(puma.model).rnea(q[:1], v[:1], in_place, in_place)
    np.testing.assert_array_equal(in_place[0], inv[0])


def test_a_stack_of_perturbed_arms_gives_each_the_bits_of_its_own_model(puma, rng):
    robots = _perturbed(puma, rng, 5)
    models = [r.model for r in robots]
    stacked = stack_models(models)
    for b, m in enumerate(models):  # inertias copied exactly, armature concatenated
        for j in range(1, m.njoints):
            jid = stacked.getJointId(f"m{b}_{m.names[j]}")
            np.testing.assert_array_equal(stacked.inertias[jid].toDynamicParameters(),
                                          m.inertias[j].toDynamicParameters())
    np.testing.assert_array_equal(stacked.armature, np.concatenate([m.armature
                                                                    for m in models]))
    q, v, tau = _states(puma, rng, 5)
    dyn = StackedModels(models, max_nv=6)  # chunks of 2 arms: 3 stacks
    assert [p[0] for p in dyn.parts] == [slice(0, 2), slice(2, 4), slice(4, 5)]
    acc, inv = np.empty_like(q), np.empty_like(q)
    dyn.aba(q, v, tau, acc)
    dyn.rnea(q, v, tau, inv)
    ref_acc, ref_inv = _one_by_one(models, q, v, tau)
    np.testing.assert_array_equal(acc, ref_acc)
    np.testing.assert_array_equal(inv, ref_inv)


def test_members_are_grouped_by_model_object(puma, rng):
    a, b, c, d, e = (r.model for r in _perturbed(puma, rng, 5))
    dyn = batch_dynamics([a, a, b, c, d, d, e])
    assert isinstance(dyn, Grouped)
    kinds = [(sl.start, sl.stop, type(g).__name__) for sl, g in dyn.groups]
    assert kinds == [(0, 2, "SharedModel"), (2, 4, "StackedModels"), (4, 6, "SharedModel"),
                     (6, 7, "SharedModel")]
    assert isinstance(batch_dynamics([a, a, a]), SharedModel)
    q, v, tau = _states(puma, rng, 7)
    acc = np.empty_like(q)
    dyn.bind_aba(q, v, tau, acc)()
    np.testing.assert_array_equal(acc, _one_by_one([a, a, b, c, d, d, e], q, v, tau)[0])


@pytest.mark.parametrize("threads", [0, 1.5, usable_cpus() + 1])
def test_thread_counts_outside_the_cpus_are_rejected(threads):
    with pytest.raises(ArgumentError, match="threads"):
        check_threads(threads)


def test_two_threads_give_the_same_bits(puma, rng):
    if usable_cpus() < 2:
        pytest.skip("one CPU")
    q, v, tau = _states(puma, rng, 6)
    one, two = np.empty_like(q), np.empty_like(q)
    SharedModel(puma.model, threads=1).aba(q, v, tau, one)
    SharedModel(puma.model, threads=2).aba(q, v, tau, two)
    np.testing.assert_array_equal(one, two)
