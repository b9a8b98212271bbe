"""ISMC against a per-element implementation written here; no reaching phase on the exact
model; the integral removes the model-error offset."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.controllers.ismc import ISMC
from gtctlc.controllers.smc import SMC
from gtctlc.errors import GainError
from gtctlc.gains.beyond import ismc_gains
from gtctlc.robot.perturb import Payload
from gtctlc.sim import SimulationSettings, Step, simulate
from gtctlc.sim.reference import RefSample

from conftest import PUMA_HOME
from reference_dynamics import assert_batch_equals_alone, assert_calls_match, puma_context


def auto_ismc(robot, **over) -> ISMC:
    ctx, _ = puma_context()
    gains = {k: v.tolist() for k, v in ismc_gains({}, ctx).gains.items()}
    return ISMC(robot, **{**gains, **over})


class ElementISMC:
    """One member of ISMC, joint by joint, with M and N from the Robot (CRBA, RNEA)."""

    def __init__(self, robot, lam, k, phi, z_max, dt):
        self.robot, self.dt = robot, dt
        self.lam, self.k, self.phi, self.z_max = (
            np.broadcast_to(np.asarray(x, float), (robot.nv,)) for x in (lam, k, phi, z_max))
        self.z = None

    def torque(self, q, v, qd, vd, ad):
        n = q.size
        e, de = qd - q, vd - v
        if self.z is None:
            self.z = [min(max(-(de[j] + 2 * self.lam[j] * e[j]) / self.lam[j] ** 2,
                              -self.z_max[j]), self.z_max[j]) for j in range(n)]
        a, switch = np.zeros(n), np.zeros(n)
        for j in range(n):
            lam = self.lam[j]
            S = de[j] + 2 * lam * e[j] + lam**2 * self.z[j]
            a[j] = ad[j] + 2 * lam * de[j] + lam**2 * e[j]
            switch[j] = (np.sign(S) if self.phi[j] == 0 else
                         min(max(S / self.phi[j], -1.0), 1.0)) * self.k[j]
        tau = self.robot.mass_matrix(q) @ a + self.robot.nonlinear_effects(q, v) + switch
        for j in range(n):
            self.z[j] = min(max(self.z[j] + self.dt * e[j], -self.z_max[j]), self.z_max[j])
        return tau


def test_each_member_equals_the_per_element_law_call_after_call(puma, rng):
    gains = [dict(lam=[4.0, 5.0, 9.0], k=[20.0, 30.0, 15.0], phi=[1.0, 0.0, 2.0],
                  z_max=[0.5, 0.05, 0.2]),
             dict(lam=2.0, k=10.0, phi=0.5, z_max=1.0),
             dict(lam=[6.0, 3.0, 1.0], k=5.0, phi=[0.0, 0.0, 0.1], z_max=[0.01, 2.0, 2.0])]
    law = ISMC.stack([ISMC(puma, **g) for g in gains])
    assert_calls_match(law, [ElementISMC(puma, dt=1e-3, **g) for g in gains], rng, "z")
    assert np.all(np.abs(law.z) <= law.z_max) and np.any(np.abs(law.z) == law.z_max)


def test_the_surface_starts_at_zero(puma, rng):
    """z(0) = −(ė(0) + 2λe(0))/λ²: the first torque has no switching part."""
    law = auto_ismc(puma)
    q, v = rng.uniform(-1, 1, (2, 1, 3))
    ref = RefSample(*rng.uniform(-0.3, 0.3, (3, 1, 3)))
    e, de = ref.q - q, ref.v - v
    assert law.z.size == 0  # no state before the first call
    tau = law.torque(0.0, q, v, ref)
    a = ref.a + 2 * law.lam * de + law.lam**2 * e
    expected = puma.mass_matrix(q[0]) @ a[0] + puma.nonlinear_effects(q[0], v[0])
    np.testing.assert_allclose(tau[0], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(law.z, -(de + 2 * law.lam * e) / law.lam**2 + 1e-3 * e,
                               rtol=1e-12)


def test_on_the_exact_model_the_error_is_critically_damped_from_the_first_sample(puma):
    """S ≡ 0, so ë + 2λė + λ²e = 0: e = (1 + λt)e^(−λt) for the unit step, per joint.
    Continuous-time closed form; the controller runs at 0.1 ms (as CTC's test)."""
    law = auto_ismc(puma, control_dt=1e-4)
    s = SimulationSettings(duration=1.0, control_dt=1e-4, saturate=False)
    tr = simulate(puma, law, Step(PUMA_HOME, 1.0), s)
    for j, lam in enumerate(law.lam):
        np.testing.assert_allclose(tr.e[:, j], (1 + lam * tr.t) * np.exp(-lam * tr.t),
                                   rtol=0, atol=1e-3)


def test_the_integral_removes_the_offset_a_model_error_leaves(puma):
    """The paper's model error (links ×1.2 on joints 2-3, 2 kg at the wrist): SMC, with the
    same λ, settles off the goal; ISMC on it (|e| < 1e-6 rad after 5 s)."""
    plant = puma.perturbed(mass_scale=[1.0, 1.2, 1.2], payload=Payload(2.0, "wrist_centre"),
                           name="model_error")
    law = auto_ismc(puma)
    smc = SMC(puma, lam=law.lam, k=law.k, phi=law.phi)
    s, ref = SimulationSettings(duration=5.0), Step(PUMA_HOME, 1.0)
    assert np.max(np.abs(simulate(plant, smc, ref, s).e[-1])) > 1e-2
    assert np.max(np.abs(simulate(plant, law, ref, s).e[-1])) < 1e-6


def test_members_of_a_batch_equal_their_runs_alone_and_runs_restart_clean(puma):
    base = auto_ismc(puma)
    members = [base, base.with_gains(lam=[3.0, 4.0, 5.0]), base.with_gains(z_max=0.05)]
    assert_batch_equals_alone(puma, members)
    # the law itself: reset() forgets z, and the same calls give the same torques
    q = np.tile(PUMA_HOME, (2, 1))
    calls = [(k * 1e-3, RefSample(q + 0.1 * k, 0 * q, 0 * q)) for k in range(5)]
    law = ISMC.stack(members[:2])
    first = [law.torque(t, q, 0 * q, r) for t, r in calls]
    law.reset()
    assert all(np.array_equal(a, law.torque(t, q, 0 * q, r))
               for a, (t, r) in zip(first, calls, strict=True))


def test_z_max_bounds_the_integral_and_then_the_run_starts_off_the_surface(puma):
    law = auto_ismc(puma, z_max=0.01)
    q = PUMA_HOME[None, :]
    ref = RefSample(q + 1.0, 0 * q, 0 * q)
    law.torque(0.0, q, 0 * q, ref)
    np.testing.assert_array_equal(law.z, [[-0.01 + 1e-3] * 3])  # −2/λ clipped, then + dt·e
    for k in range(1, 50):
        law.torque(k * 1e-3, q, 0 * q, ref)
    np.testing.assert_array_equal(law.z, [[0.01] * 3])  # e = 1 for 49 ms: up to the bound


def test_gains_rebuild_and_control_dt(puma):
    law = ISMC(puma, lam=2.0, k=3.0, phi=0.0, z_max=0.4, control_dt=2e-3, name="I")
    assert law.gains() == {"lam": [2.0] * 3, "k": [3.0] * 3, "phi": [0.0] * 3,
                           "z_max": [0.4] * 3}
    again = law.rebuild(law.gains())
    assert again.gains() == law.gains() and again.control_dt == 2e-3 and again.name == "I"
    with pytest.raises(Exception, match="built for control_dt = 0.002 s"):
        simulate(puma, law, Step(PUMA_HOME, 0.1), SimulationSettings(duration=0.01))


@pytest.mark.parametrize("kwargs, match", [
    (dict(lam=0.0), r"I lam \[1/s\] = \[0.0, 0.0, 0.0\] must be finite and > 0"),
    (dict(k=-1.0), r"I k \[N·m\]"),
    (dict(phi=-0.1), r"I phi \[rad/s\] .* ≥ 0"),
    (dict(z_max=0.0), r"I z_max \[rad·s\] .* > 0"),
    (dict(control_dt=0.0), r"I control_dt = 0.0: expected a finite number > 0 s"),
])
def test_bad_gains(puma, kwargs, match):
    with pytest.raises(GainError, match=match):
        ISMC(puma, name="I", **kwargs)
