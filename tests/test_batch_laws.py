"""The laws of a batch: which members run as one law, on views or gathered rows, each law
reset once per run; a stateful law in a mixed batch equals its run alone."""

from __future__ import annotations

import numpy as np
import pytest
from test_engine import Constant  # τ = a constant; no gains, no rebuild

from gtctlc.controllers import CTC, FSMC, GTCTLC, SMC, Controller
from gtctlc.controllers.base import gain_vector
from gtctlc.sim import SimulationSettings, batch_laws, simulate_batch
from gtctlc.sim.batch_laws import BatchLaws, law_key
from gtctlc.sim.reference import RefSample, Step

from conftest import PUMA_HOME


class IntegralPD(Controller):
    """τ = kp·e + kd·ė + ki·Σe·dt: per-member state (B, n), initialised by the first torque
    call of a run and cleared by reset(); counts its resets."""

    resets: list[int] = []  # noqa: RUF012 - a test double's shared log

    def __init__(self, n, kp=50.0, kd=10.0, ki=20.0, name="IPD"):
        super().__init__(n, name)
        self.kp, self.kd, self.ki = (gain_vector(g, n, w, allow_zero=True) for g, w in
                                     ((kp, "kp"), (kd, "kd"), (ki, "ki")))
        self.integral = None

    def reset(self):
        IntegralPD.resets.append(id(self))
        self.integral = None

    def torque(self, t, q, v, ref):
        e = ref.q - q
        if self.integral is None:
            self.integral = np.zeros(q.shape)
        tau = self.kp * e + self.kd * (ref.v - v) + self.ki * self.integral
        self.integral = self.integral + e * 1e-3
        return tau

    def gains(self):
        return {"kp": self.kp.tolist(), "kd": self.kd.tolist(), "ki": self.ki.tolist()}

    def rebuild(self, gains):
        return IntegralPD(self.n, name=self.name, **gains)


def _sizes(laws: BatchLaws) -> list[tuple[str, object]]:
    return [(type(g.law).__name__, g.members if isinstance(g.members, slice)
             else g.members.tolist()) for g in laws.groups]


def test_members_of_one_family_and_model_are_one_law_in_the_order_first_met(puma):
    other = puma.copy()
    a, b = CTC(puma, kp=50.0), CTC(puma, kp=80.0)
    f1 = FSMC(3, lam=5.0)
    f2 = f1.with_gains(lam=7.0)  # the same fuzzy system (FSMC(3) builds one of its own)
    laws = BatchLaws([a, b, SMC(puma), CTC(other), f1, f2, a])
    assert _sizes(laws) == [("CTC", [0, 1, 6]), ("SMC", slice(2, 3)), ("CTC", slice(3, 4)),
                            ("FSMC", slice(4, 6))]
    ctc = laws.groups[0].law
    assert ctc.kp.tolist() == [[50.0] * 3, [80.0] * 3, [50.0] * 3] and ctc.model is puma
    assert laws.groups[2].law.model is other
    np.testing.assert_array_equal(laws.groups[3].law.lam, [[5.0] * 3, [7.0] * 3])
    assert [g.size for g in laws.groups] == [3, 1, 1, 2]


def test_one_object_for_many_members_is_its_own_law_and_laws_without_gains_stay_apart():
    c1, c2 = Constant([1.0, 2.0, 3.0]), Constant([-1.0, 0.0, 4.0])
    laws = BatchLaws([c1, c1, c2, c1])
    assert [g.law for g in laws.groups] == [c1, c2]
    assert law_key(c1) != law_key(c2)
    tau = np.zeros((1, 4, 3))
    q = np.zeros((4, 3))
    ref = RefSample(*(np.zeros((1, 1, 3)) for _ in range(3)))
    laws.bind(q, q, ref, tau)(0, 0.0)
    np.testing.assert_array_equal(tau[0], [[1, 2, 3], [1, 2, 3], [-1, 0, 4], [1, 2, 3]])


def test_settings_that_are_not_numbers_split_a_family(puma):
    """Two GTCTLC with other alpha_scales cannot share a law: two groups, not an error."""
    m = np.diag(puma.mass_matrix(PUMA_HOME))
    both, kp_only = GTCTLC(3, m), GTCTLC(3, m, alpha_scales=["kp"])
    kp_only = kp_only.rebuild({**kp_only.gains()})  # fresh objects, the same gains
    assert law_key(both) != law_key(kp_only)
    laws = BatchLaws([both, kp_only])
    assert [g.law.alpha_scales for g in laws.groups] == [("kp", "kv"), ("kp",)]


def test_a_spread_group_reads_its_members_rows_and_writes_only_its_own():
    """Gathered rows: member b's state and reference reach the law in member order."""
    c = IntegralPD(2, kp=[1.0, 10.0], kd=0.0, ki=0.0)
    d = c.with_gains(kp=[100.0, 1000.0])
    laws = BatchLaws([c, Constant([7.0, 7.0]), d])
    assert _sizes(laws) == [("IntegralPD", [0, 2]), ("Constant", slice(1, 2))]
    q = np.array([[0.1, 0.2], [5.0, 5.0], [0.3, 0.4]])
    ref = RefSample(np.array([[[1.0, 1.0], [9.0, 9.0], [2.0, 2.0]]]),
                    np.zeros((1, 3, 2)), np.zeros((1, 3, 2)))
    tau = np.full((1, 3, 2), np.nan)
    laws.reset()
    laws.bind(q, np.zeros((3, 2)), ref, tau)(0, 0.0)
    want = [[1.0 * 0.9, 10.0 * 0.8], [7.0, 7.0], [100.0 * 1.7, 1000.0 * 1.6]]
    np.testing.assert_allclose(tau[0], want, rtol=1e-15)


def test_each_law_is_reset_once_per_run_and_a_stateful_law_equals_its_run_alone(puma):
    """A law keeping (B, n) state: in a batch spread among other families, run twice, each
    member equals its run alone; every run resets each of its laws exactly once."""
    s = SimulationSettings(duration=0.3)
    ref = Step(PUMA_HOME, 0.5)
    ipd = IntegralPD(3, kp=400.0, kd=40.0, ki=200.0)
    ctrls = [ipd, CTC(puma), ipd.with_gains(ki=[400.0] * 3), SMC(puma), ipd]
    IntegralPD.resets.clear()
    first = simulate_batch(puma, ctrls, ref, s)
    assert len(IntegralPD.resets) == 1  # one IntegralPD law for members 0, 2 and 4
    again = simulate_batch(puma, ctrls, ref, s)
    assert len(IntegralPD.resets) == 2
    for b, c in enumerate(ctrls):
        alone = simulate_batch(puma, c, ref, s).trace(0)
        for run in (first, again):
            np.testing.assert_array_equal(run.trace(b).q, alone.q)
            np.testing.assert_array_equal(run.trace(b).tau_cmd, alone.tau_cmd)
    assert not np.array_equal(first.trace(0).q, first.trace(2).q)  # ki mattered


@pytest.mark.parametrize("shared_reference", [True, False])
def test_members_under_one_law_get_the_whole_batch_at_once(puma, shared_reference):
    """One group: the law is handed the batch's own state views (no slice, no copy), and
    the reference in the state's shape, a shared one as equal rows."""
    seen = []

    class Spy(CTC):
        def torque(self, t, q, v, ref):
            seen.append((q, ref.q.shape))
            return super().torque(t, q, v, ref)

        def rebuild(self, gains):
            return Spy(self.model, name=self.name, **gains)

    ctrls = [Spy(puma, kp=k) for k in (50.0, 90.0)]
    refs = Step(PUMA_HOME, 0.5) if shared_reference else [Step(PUMA_HOME, x) for x in (0.5, 1)]
    simulate_batch(puma, ctrls, refs, SimulationSettings(duration=0.005))
    assert len({id(q) for q, _ in seen}) == 1 and seen[0][0].shape == (2, 3)
    assert not seen[0][0].flags.writeable
    assert {shape for _, shape in seen} == {(2, 3)}


class RowSpy(Controller):
    """τ = q_d + 10 q̇_d + 100 q̈_d + tag per member, as handed; keeps the shapes it was
    handed. Members share a law when they share ``part``."""

    def __init__(self, n, tag=0.0, part=None, name="spy"):
        super().__init__(n, name)
        self.tag = np.asarray(tag, dtype=float) if np.ndim(tag) == 2 else np.full(n, tag)
        self.part, self.seen = part, []

    def torque(self, t, q, v, ref):
        self.seen.append((q.shape, tuple(x.shape for x in ref),
                          all(not x.flags.writeable for x in ref)))
        return ref.q + 10.0 * ref.v + 100.0 * ref.a + self.tag

    def gains(self):
        return {"tag": self.tag.tolist()}

    def shared(self):
        return (self.part,)

    def rebuild(self, gains):
        return RowSpy(self.n, gains["tag"], self.part, name=self.name)


@pytest.mark.parametrize("block_rows, samples", [
    (batch_laws.BLOCK_ROWS, 301), (16, 1), (16, 7), (16, 8), (16, 8 * 3 + 5), (3, 9)])
def test_a_shared_reference_reaches_every_group_as_its_rows_at_every_sample(
        monkeypatch, block_rows, samples):
    """Groups of 2 (contiguous), of 2 spread over the batch and of 1, with a shared
    reference over one or more blocks of samples (block_rows // 2 samples, at least 1):
    every member's torque is the reference of its sample (computed here element by
    element), the groups of several members get read-only (size, n) rows, the lone
    member (1, n)."""
    monkeypatch.setattr(batch_laws, "BLOCK_ROWS", block_rows)
    n = 3
    rng = np.random.default_rng(7)
    ref = RefSample(*(rng.normal(size=(samples, 1, n)) for _ in range(3)))
    a, b, c = (RowSpy(n, tag, part) for tag, part in ((1.0, "a"), (2.0, "b"), (3.0, "c")))
    ctrls = [a, a.with_gains(tag=[1.0] * n), b, c, b.with_gains(tag=[2.0] * n)]
    laws = BatchLaws(ctrls)
    assert _sizes(laws) == [("RowSpy", slice(0, 2)), ("RowSpy", [2, 4]), ("RowSpy", slice(3, 4))]
    tau = np.full((samples, 5, n), np.nan)
    q = np.zeros((5, n))
    control = laws.bind(q, q, ref, tau)
    for k in range(samples):
        control(k, k * 1e-3)
    tags = [1.0, 1.0, 2.0, 3.0, 2.0]
    for k in range(samples):
        for m, tag in enumerate(tags):
            for j in range(n):
                want = (ref.q[k, 0, j] + 10.0 * ref.v[k, 0, j] + 100.0 * ref.a[k, 0, j]) + tag
                assert tau[k, m, j] == want, (k, m, j)
    shapes = [set(g.law.seen) for g in laws.groups]
    assert shapes == [{((2, n), ((2, n),) * 3, True)}, {((2, n), ((2, n),) * 3, True)},
                      {((1, n), ((1, n),) * 3, False)}]


@pytest.mark.parametrize("size", [1, 2, 3])
def test_one_law_for_every_member_reads_its_rows_of_every_block(monkeypatch, size):
    """The batch under one law (a single run: size 1) over several blocks of samples:
    each member's torque is its sample's reference, computed here."""
    monkeypatch.setattr(batch_laws, "BLOCK_ROWS", 4)  # blocks of 4 // size samples
    n, samples = 2, 11
    rng = np.random.default_rng(3)
    ref = RefSample(*(rng.normal(size=(samples, 1, n)) for _ in range(3)))
    laws = BatchLaws([RowSpy(n, 0.5, "one")] * size)
    tau = np.full((samples, size, n), np.nan)
    q = np.zeros((size, n))
    control = laws.bind(q, q, ref, tau)
    for k in range(samples):
        control(k, 0.0)
    want = (ref.q + 10.0 * ref.v + 100.0 * ref.a) + 0.5  # (samples, 1, n), every member's
    np.testing.assert_array_equal(tau, np.broadcast_to(want, tau.shape))
    assert {shapes for _, shapes, _ in laws.groups[0].law.seen} == {((size, n),) * 3}


def test_a_spread_group_with_a_torque_of_its_own_shape_writes_it_as_given():
    """A law returning one (n,) row for its members (broadcast to each), as before."""
    c1, c2 = Constant([1.0, 2.0]), Constant([5.0, 6.0])

    class OneRow(Constant):
        def torque(self, t, q, v, ref):
            return self.tau

    one = OneRow([3.0, 4.0])
    laws = BatchLaws([one, c1, one, c2])
    tau = np.zeros((1, 4, 2))
    laws.bind(np.zeros((4, 2)), np.zeros((4, 2)), RefSample(*(np.zeros((1, 1, 2)),) * 3),
              tau)(0, 0.0)
    np.testing.assert_array_equal(tau[0], [[3, 4], [1, 2], [3, 4], [5, 6]])
