"""PBC (Slotine–Li) against the explicit Christoffel C; V = ½sᵀMs on the exact model."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.controllers.pbc import PBC
from gtctlc.errors import GainError
from gtctlc.gains.beyond import pbc_gains
from gtctlc.sim import SimulationSettings, Step, simulate
from gtctlc.sim.reference import RefSample

from conftest import PUMA_HOME, random_states
from reference_dynamics import assert_batch_equals_alone, puma_context, slotine_li_reference


def auto_pbc(robot) -> PBC:
    ctx, _ = puma_context()
    return PBC(robot, **{k: v.tolist() for k, v in pbc_gains({}, ctx).gains.items()})


def test_the_torque_is_the_slotine_li_law_with_the_christoffel_c(puma, rng):
    law = PBC(puma, lam=[4.0, 5.0, 6.0], kd=[15.0, 20.0, 7.0])
    for q, v, _ in random_states(puma, rng, 6):
        ref = RefSample(*rng.uniform(-1.0, 1.0, (3, 3)))
        e, de = ref.q - q, ref.v - v
        v_r, a_r, s = ref.v + law.lam * e, ref.a + law.lam * de, de + law.lam * e
        expected = slotine_li_reference(puma, q, v, v_r, a_r) + law.kd * s
        got = law.torque(0.0, q[None], v[None], RefSample(*(x[None] for x in ref)))
        np.testing.assert_allclose(got[0], expected, rtol=0, atol=1e-7)
        # a single joint vector works too (element-wise law)
        np.testing.assert_allclose(law.torque(0.0, q, v, ref), got[0], rtol=0, atol=1e-12)


def test_v_decreases_on_the_exact_model_at_the_rate_of_the_damping(puma):
    """V = ½sᵀM(q)s, s = ė + Λe: V̇ = −sᵀK_D s ≤ 0 on the exact model (Ṁ − 2C skew).

    Sampled at 0.1 ms with the torque held (zero-order hold), V falls at every sample of
    the first second, and its measured rate matches −sᵀK_D s to 1 % (the hold lags the
    torque by half a period: O(Λ·dt) = 5e-4).
    """
    law = auto_pbc(puma)
    s_ = SimulationSettings(duration=1.0, control_dt=1e-4, saturate=False)
    tr = simulate(puma, law, Step(PUMA_HOME, 1.0), s_)
    e, de = tr.e, tr.v_d - tr.v
    s = de + law.lam * e
    V = np.array([0.5 * sk @ puma.mass_matrix(qk) @ sk for sk, qk in zip(s, tr.q, strict=True)])
    assert np.all(np.diff(V) < 0)
    rate = np.diff(V) / 1e-4
    damping = -np.einsum("kj,j,kj->k", s, law.kd, s)
    mid = 0.5 * (damping[1:] + damping[:-1])
    big = V[:-1] > 1e-8 * V[0]
    np.testing.assert_allclose(rate[big], mid[big], rtol=1e-2)


def test_on_the_exact_model_the_step_is_critically_damped_at_lambda(puma):
    """With K_D = Λ·M_jj and a nearly diagonal M, s decays at Λ and ė + Λe = s: the error
    is e(0)(1 + Λt)e^(−Λt), which enters the 2 % band at Λt = 5.834 (the root of
    (1 + x)e^(−x) = 0.02) and never overshoots. The PUMA's M is not diagonal: its coupling
    moves the settling time by < 3 % and leaves an overshoot < 1e-5 of the step."""
    from scipy.optimize import brentq

    law = auto_pbc(puma)
    tr = simulate(puma, law, Step(PUMA_HOME, 1.0), SimulationSettings(duration=3.0))
    x = brentq(lambda x: (1 + x) * np.exp(-x) - 0.02, 1.0, 20.0)
    assert x == pytest.approx(5.8339, abs=1e-4)
    for j, lam in enumerate(law.lam):
        outside = np.flatnonzero(np.abs(tr.e[:, j]) >= 0.02)
        assert tr.t[outside[-1] + 1] == pytest.approx(x / lam, rel=0.03)
        assert tr.e[:, j].min() > -1e-5


def test_members_of_a_batch_equal_their_runs_alone(puma):
    base = auto_pbc(puma)
    members = [base, base.with_gains(lam=[3.0, 4.0, 5.0]), base.with_gains(kd=[9.0, 8.0, 7.0])]
    assert_batch_equals_alone(puma, members)


def test_gains_and_rebuild(puma):
    law = PBC(puma, lam=2.0, kd=[1.0, 2.0, 3.0], name="P")
    assert law.gains() == {"lam": [2.0] * 3, "kd": [1.0, 2.0, 3.0]}
    again = law.rebuild(law.gains())
    assert again.gains() == law.gains() and again.name == "P" and again.model is puma
    assert PBC.uses_model and law.shared() == (puma,)


@pytest.mark.parametrize("kwargs, match", [
    (dict(lam=0.0), r"P lam \[1/s\] = \[0.0, 0.0, 0.0\] must be finite and > 0"),
    (dict(kd=[1.0, 2.0]), r"P kd \[N·m·s/rad\] has 2 values; expected a scalar or 3"),
    (dict(kd=float("nan")), r"P kd .*nan"),
])
def test_bad_gains(puma, kwargs, match):
    with pytest.raises(GainError, match=match):
        PBC(puma, name="P", **kwargs)
