"""STSMC against a per-element implementation written here; w rejects the design's matched
disturbance, which k₁|S|^½ alone cannot."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.controllers.stsmc import STSMC, levant_moreno_gains
from gtctlc.errors import GainError
from gtctlc.gains.beyond import stsmc_gains
from gtctlc.sim import SimulationSettings, Step, simulate

from conftest import PUMA_HOME
from reference_dynamics import assert_batch_equals_alone, assert_calls_match, puma_context


def auto_gains() -> dict:
    ctx, _ = puma_context()
    return {k: v.tolist() for k, v in stsmc_gains({}, ctx).gains.items()}


class ElementSTSMC:
    """One member of STSMC, joint by joint, with M and N from the Robot."""

    def __init__(self, robot, lam, k1, k2, w_max, eps, dt):
        self.robot, self.dt = robot, dt
        self.lam, self.k1, self.k2, self.w_max, self.eps = (
            np.broadcast_to(np.asarray(x, float), (robot.nv,)) for x in (lam, k1, k2, w_max, eps))
        self.w = np.zeros(robot.nv)

    def torque(self, q, v, qd, vd, ad):
        n = q.size
        a, sgn = np.zeros(n), np.zeros(n)
        for j in range(n):
            de = vd[j] - v[j]
            S = de + self.lam[j] * (qd[j] - q[j])
            sgn[j] = np.sign(S) if self.eps[j] == 0 else min(max(S / self.eps[j], -1.0), 1.0)
            u = self.k1[j] * np.sqrt(abs(S)) * sgn[j] + self.w[j]
            a[j] = ad[j] + self.lam[j] * de + u
        tau = self.robot.mass_matrix(q) @ a + self.robot.nonlinear_effects(q, v)
        for j in range(n):
            self.w[j] = min(max(self.w[j] + self.dt * self.k2[j] * sgn[j], -self.w_max[j]),
                            self.w_max[j])
        return tau


def test_levant_moreno_gains():
    k1, k2 = levant_moreno_gains([4.0, 100.0])
    np.testing.assert_allclose(k1, [3.0, 15.0])
    np.testing.assert_allclose(k2, [4.4, 110.0])


def test_each_member_equals_the_per_element_law_call_after_call(puma, rng):
    gains = [dict(lam=[4.0, 5.0, 9.0], k1=[7.0, 10.0, 24.0], k2=[26.0, 50.0, 280.0],
                  w_max=[2.0, 40.0, 0.3], eps=0.0),
             dict(lam=2.0, k1=3.0, k2=4.0, w_max=10.0, eps=[0.5, 0.0, 0.05])]
    law = STSMC.stack([STSMC(puma, **g) for g in gains])
    assert_calls_match(law, [ElementSTSMC(puma, dt=1e-3, **g) for g in gains], rng, "w")
    assert np.any(np.abs(law.w[0]) == law.w_max[0])  # the bound was reached and held


def test_w_rejects_the_matched_disturbance_of_the_gain_rule(puma):
    """The rule's design disturbance, d_j = (1 − m)·τ_max·sin(ωt) per joint (B2): with it,
    the surface stays within 0.01 rad/s after 2 s. Without w (k₂ ≈ 0) the term k₁|S|^½
    must supply ρ = M⁻¹d alone, and |S| swings to about (ρ_max/k₁)² (≈ 0.5-1.2 rad/s
    here; within 35 %: M⁻¹ is not diagonal)."""
    ctx, _ = puma_context()
    gains = auto_gains()
    s = SimulationSettings(duration=3.0)
    d = 0.2 * puma.effort_limits * np.sin(ctx.bandwidth.omega * s.times[:, None])
    tail = s.times >= 2.0
    for k2 in (None, 1e-6):
        law = STSMC(puma, **{**gains, **({} if k2 is None else {"k2": k2})})
        tr = simulate(puma, law, Step(PUMA_HOME, 1.0), s, disturbance=d)
        S = np.abs((tr.v_d - tr.v) + law.lam * tr.e)[tail].max(axis=0)
        if k2 is None:
            assert np.all(S < 0.01)
        else:
            rho = 0.2 * puma.effort_limits / np.diag(puma.mass_matrix(PUMA_HOME + 1.0))
            np.testing.assert_allclose(S, (rho / law.k1) ** 2, rtol=0.35)


def test_on_the_exact_model_the_surface_is_reached_and_kept(puma):
    law = STSMC(puma, **auto_gains())
    tr = simulate(puma, law, Step(PUMA_HOME, 1.0), SimulationSettings(duration=2.0))
    S = (tr.v_d - tr.v) + law.lam * tr.e
    assert np.abs(S[0]).min() > 4.0  # λ·1 rad off the surface at t = 0
    assert np.all(np.abs(S[tr.t >= 1.0]) < 1e-3)
    assert np.all(tr.e[-1] < 1e-3) and np.all(tr.e > -1e-3)  # no overshoot


def test_members_of_a_batch_equal_their_runs_alone_and_runs_restart_clean(puma):
    base = STSMC(puma, **auto_gains())
    members = [base, base.with_gains(k2=[10.0, 20.0, 30.0]), base.with_gains(eps=0.1)]
    assert_batch_equals_alone(puma, members)


def test_gains_and_rebuild(puma):
    law = STSMC(puma, lam=1.0, k1=2.0, k2=3.0, w_max=4.0, eps=0.5, control_dt=5e-4, name="T")
    assert law.gains() == {"lam": [1.0] * 3, "k1": [2.0] * 3, "k2": [3.0] * 3,
                           "w_max": [4.0] * 3, "eps": [0.5] * 3}
    again = law.rebuild(law.gains())
    assert again.gains() == law.gains() and again.control_dt == 5e-4


@pytest.mark.parametrize("kwargs, match", [
    (dict(k1=0.0), r"T k1 \[√\(rad/s³\)\] .* > 0"),
    (dict(k2=[1.0, -1.0, 1.0]), r"T k2 \[rad/s³\]"),
    (dict(w_max=0.0), r"T w_max \[rad/s²\]"),
    (dict(eps=-1.0), r"T eps \[rad/s\] .* ≥ 0"),
])
def test_bad_gains(puma, kwargs, match):
    with pytest.raises(GainError, match=match):
        STSMC(puma, name="T", **kwargs)
