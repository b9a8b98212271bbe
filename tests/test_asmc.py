"""ASMC against a per-element implementation written here; K̂ follows its explicit-Euler
closed form; the adapted gain leaves a smaller model-error offset than SMC's fixed one."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.controllers.asmc import ASMC
from gtctlc.controllers.smc import SMC
from gtctlc.errors import GainError
from gtctlc.gains.beyond import asmc_gains, ismc_gains
from gtctlc.robot.perturb import Payload
from gtctlc.sim import SimulationSettings, Step, simulate
from gtctlc.sim.reference import RefSample

from conftest import PUMA_HOME
from reference_dynamics import assert_batch_equals_alone, assert_calls_match, puma_context


def auto_asmc(robot, **over) -> ASMC:
    ctx, _ = puma_context()
    return ASMC(robot, **{**{k: v.tolist() for k, v in asmc_gains({}, ctx).gains.items()},
                          **over})


class ElementASMC:
    """One member of ASMC, joint by joint, with M and N from the Robot."""

    def __init__(self, robot, lam, k_min, k_max, gamma, sigma, phi, dt):
        self.robot, self.dt = robot, dt
        self.lam, self.k_min, self.k_max, self.gamma, self.sigma, self.phi = (
            np.broadcast_to(np.asarray(x, float), (robot.nv,))
            for x in (lam, k_min, k_max, gamma, sigma, phi))
        self.k_hat = self.k_min.copy()

    def torque(self, q, v, qd, vd, ad):
        n = q.size
        a, switch, S = np.zeros(n), np.zeros(n), np.zeros(n)
        for j in range(n):
            de = vd[j] - v[j]
            S[j] = de + self.lam[j] * (qd[j] - q[j])
            a[j] = ad[j] + self.lam[j] * de
            sat = (np.sign(S[j]) if self.phi[j] == 0 else
                   min(max(S[j] / self.phi[j], -1.0), 1.0))
            switch[j] = self.k_hat[j] * sat
        tau = self.robot.mass_matrix(q) @ a + self.robot.nonlinear_effects(q, v) + switch
        for j in range(n):
            rate = self.gamma[j] * abs(S[j]) - self.sigma[j] * (self.k_hat[j] - self.k_min[j])
            self.k_hat[j] = min(max(self.k_hat[j] + self.dt * rate, self.k_min[j]),
                                self.k_max[j])
        return tau


def test_each_member_equals_the_per_element_law_call_after_call(puma, rng):
    gains = [dict(lam=[4.0, 5.0, 9.0], k_min=[5.0, 0.0, 2.0], k_max=[40.0, 60.0, 6.0],
                  gamma=[300.0, 50.0, 900.0], sigma=[1.0, 0.0, 3.0], phi=[0.1, 0.0, 0.3]),
             dict(lam=2.0, k_min=1.0, k_max=10.0, gamma=5.0, sigma=0.5, phi=1.0)]
    law = ASMC.stack([ASMC(puma, **g) for g in gains])
    assert_calls_match(law, [ElementASMC(puma, dt=1e-3, **g) for g in gains], rng, "k_hat")
    assert law.k_hat[0, 2] == 6.0  # K_max held


def test_the_gain_follows_its_explicit_euler_closed_form_at_a_constant_surface(puma):
    """At a constant |S| (the same state every call), K̂_k = K_eq + (K_min − K_eq)(1 − σ·dt)^k
    with K_eq = K_min + γ|S|/σ: explicit Euler of K̂̇ = γ|S| − σ(K̂ − K_min), from K_min."""
    law = ASMC(puma, lam=2.0, k_min=[3.0, 1.0, 0.0], k_max=1e6, gamma=[40.0, 7.0, 2.0],
               sigma=[2.0, 0.5, 1.0], phi=0.5)
    q = PUMA_HOME[None, :]
    ref = RefSample(q + 0.1, 0 * q, 0 * q)  # S = λ·0.1 = 0.2 rad/s
    k_eq = law.k_min + law.gamma * 0.2 / law.sigma
    for k in range(200):
        law.torque(k * 1e-3, q, 0 * q, ref)
        expected = k_eq + (law.k_min - k_eq) * (1 - law.sigma * 1e-3) ** (k + 1)
        np.testing.assert_allclose(law.k_hat[0], expected, rtol=1e-12)


def test_the_gain_starts_at_k_min_and_the_first_torque_uses_it(puma):
    law = auto_asmc(puma)
    q = PUMA_HOME[None, :]
    tau = law.torque(0.0, q, 0 * q, RefSample(q + 1.0, 0 * q, 0 * q))
    # at rest on the step: S = λ·1 ≫ φ, so τ(0) = g(home) + K_min
    np.testing.assert_allclose(tau[0], puma.gravity(PUMA_HOME) + law.k_min, rtol=1e-12)


def test_the_adapted_gain_leaves_a_smaller_model_error_offset_than_smc(puma):
    """On the paper's model error, SMC with ISMC's λ, K, φ (a wide layer, K/φ = λM_jj)
    settles about 0.08 rad off on joint 2; ASMC's thin layer and adapted gain within a
    tenth of it."""
    ctx, _ = puma_context()
    plant = puma.perturbed(mass_scale=[1.0, 1.2, 1.2], payload=Payload(2.0, "wrist_centre"),
                           name="model_error")
    smc_gains = ismc_gains({}, ctx).gains
    smc = SMC(puma, lam=smc_gains["lam"], k=smc_gains["k"], phi=smc_gains["phi"])
    s, ref = SimulationSettings(duration=3.0), Step(PUMA_HOME, 1.0)
    smc_off = np.abs(simulate(plant, smc, ref, s).e[-1])
    asmc_off = np.abs(simulate(plant, auto_asmc(puma), ref, s).e[-1])
    assert smc_off[1] > 0.05
    assert np.all(asmc_off[1:] < 0.1 * smc_off[1:])


def test_members_of_a_batch_equal_their_runs_alone_and_runs_restart_clean(puma):
    base = auto_asmc(puma)
    members = [base, base.with_gains(gamma=[10.0, 20.0, 30.0]), base.with_gains(sigma=0.0)]
    assert_batch_equals_alone(puma, members)


def test_gains_and_rebuild(puma):
    law = ASMC(puma, lam=1.0, k_min=2.0, k_max=3.0, gamma=4.0, sigma=5.0, phi=0.0, name="A")
    assert law.gains() == {"lam": [1.0] * 3, "k_min": [2.0] * 3, "k_max": [3.0] * 3,
                           "gamma": [4.0] * 3, "sigma": [5.0] * 3, "phi": [0.0] * 3}
    assert law.rebuild(law.gains()).gains() == law.gains()


@pytest.mark.parametrize("kwargs, match", [
    (dict(k_min=5.0, k_max=4.0), r"A: k_min = \[5.0, 5.0, 5.0\] N·m exceeds k_max"),
    (dict(k_max=0.0), r"A k_max \[N·m\] .* > 0"),
    (dict(gamma=-1.0), r"A gamma \[N·m/rad\] .* ≥ 0"),
    (dict(sigma=float("inf")), r"A sigma \[1/s\]"),
    (dict(phi=-1.0), r"A phi \[rad/s\]"),
])
def test_bad_gains(puma, kwargs, match):
    with pytest.raises(GainError, match=match):
        ASMC(puma, name="A", **kwargs)
