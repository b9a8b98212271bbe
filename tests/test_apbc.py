"""APBC: PBC at t = 0; Yθ̂ and ΓYᵀs against the explicit-Christoffel term of a model with
the estimated parameters; an unknown payload's mass learnt on an exciting trajectory."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.controllers.apbc import APBC
from gtctlc.controllers.pbc import PBC
from gtctlc.controllers.run_state import replay
from gtctlc.errors import GainError
from gtctlc.gains.adaptation import apbc_gains
from gtctlc.robot.perturb import Payload
from gtctlc.sim import SimulationSettings, Step, simulate
from gtctlc.sim.passivity import inertial_parameters
from gtctlc.sim.reference import Reference, RefSample

from conftest import PUMA_HOME
from reference_dynamics import assert_batch_equals_alone, explicit_term, model_with, puma_context


class Fourier(Reference):
    """An exciting trajectory (Swevers et al.): per joint a finite Fourier series,
    q_d = start + Σ_l (a_l/(lω_f))·sin(lω_f t) − (b_l/(lω_f))·(cos(lω_f t) − 1)."""

    def __init__(self, start, a, b, base_hz: float) -> None:
        self.start = np.asarray(start, dtype=float)
        self.a, self.b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        self.w = 2 * np.pi * base_hz * np.arange(1, self.a.shape[1] + 1)

    def evaluate(self, t):
        wt = np.asarray(t, dtype=float)[:, None, None] * self.w
        a, b, w = self.a, self.b, self.w
        q = self.start + np.sum(a / w * np.sin(wt) - b / w * (np.cos(wt) - 1), axis=-1)
        v = np.sum(a * np.cos(wt) + b * np.sin(wt), axis=-1)
        acc = np.sum(-a * w * np.sin(wt) + b * w * np.cos(wt), axis=-1)
        return RefSample(q, v, acc)

    def position_range(self):
        q = self.evaluate(np.linspace(0.0, 2 * np.pi / self.w[0], 4001)).q
        return q.min(axis=0), q.max(axis=0)


def auto_apbc(robot) -> APBC:
    ctx, _ = puma_context()
    return APBC(robot, **{k: v.tolist() for k, v in apbc_gains({}, ctx, robot).gains.items()})


def test_at_the_first_call_it_is_pbc(puma, rng):
    law = auto_apbc(puma)
    pbc = PBC(puma, lam=law.lam, kd=law.kd)
    q, v = rng.uniform(-1, 1, (2, 4, 3))
    ref = RefSample(*rng.uniform(-1, 1, (3, 4, 3)))
    np.testing.assert_allclose(law.torque(0.0, q, v, ref), pbc.torque(0.0, q, v, ref),
                               rtol=0, atol=1e-9)
    np.testing.assert_array_equal(law.theta0, inertial_parameters(puma.model))


def test_the_torque_and_the_update_against_the_model_of_the_estimates(puma, rng):
    """After some updates θ̂ ≠ θ: Yθ̂ + J_m q̈_r is the Slotine–Li term of a model whose
    bodies carry θ̂ (explicit Christoffel), and θ̂ moves by control_dt·Γ·∂(sᵀτ)/∂θ, the
    gradient by raising each parameter by 1 (τ is linear in θ)."""
    law = APBC(puma, lam=[3.0, 4.0, 6.0], kd=[10.0, 12.0, 5.0], gamma=0.05)
    q, v = rng.uniform(-1, 1, (2, 1, 3))
    for k in range(30):  # move θ̂ away from θ
        law.torque(k * 1e-3, q, v, RefSample(*rng.uniform(-1, 1, (3, 1, 3))))
    theta = law.theta[0].copy()
    assert np.max(np.abs(theta - law.theta0)) > 1e-3
    ref = RefSample(*rng.uniform(-1, 1, (3, 1, 3)))
    e, de = (ref.q - q)[0], (ref.v - v)[0]
    v_r, a_r, s = ref.v[0] + law.lam * e, ref.a[0] + law.lam * de, de + law.lam * e
    tau = law.torque(30e-3, q, v, ref)[0]

    def term(th: np.ndarray) -> np.ndarray:
        """The term of θ, affine in θ: extrapolated from θ + 1 kg and θ + 2 kg on the
        massless link 1, whose first moments θ̂ moved (a body needs a mass to carry them)."""
        one = np.zeros_like(th)
        one[0] = 1.0
        at = [explicit_term(model_with(puma.model, th + c * one), q[0], v[0], v_r, a_r)
              for c in (1.0, 2.0)]
        return 2 * at[0] - at[1]

    base = term(theta)
    np.testing.assert_allclose(tau, base + law.kd * s, rtol=0, atol=1e-6)
    gradient = np.zeros(theta.size)
    for p in range(theta.size):
        raised = theta.copy()
        raised[p] += 1.0
        gradient[p] = s @ (term(raised) - base)
    np.testing.assert_allclose(law.theta[0], theta + 1e-3 * law.gamma * gradient, rtol=0,
                               atol=1e-9)


def test_the_projection_keeps_every_mass_nonnegative(puma):
    """At rest with a constant error, Yᵀs is gravity's regressor times s = Λe; an error
    against the direction in which link 3's mass raises gravity's torque drives its
    estimate down, through 0 with a far too fast Γ: the projection holds it at 0."""
    theta = inertial_parameters(puma.model)
    heavier = theta.copy()
    heavier[20] += 1.0
    lift = explicit_term(model_with(puma.model, heavier), PUMA_HOME, *np.zeros((3, 3))) - \
        explicit_term(model_with(puma.model, theta), PUMA_HOME, *np.zeros((3, 3)))
    law = APBC(puma, lam=5.0, kd=20.0, gamma=1e3)
    q = PUMA_HOME[None, :]
    ref = RefSample(q - 0.5 * np.sign(lift), 0 * q, 0 * q)
    for k in range(20):
        law.torque(k * 1e-3, q, 0 * q, ref)
        assert np.all(law.theta[:, [0, 10, 20]] >= 0)
    assert law.theta[0, 20] == 0.0  # the projection acted


def test_an_unknown_payload_is_learnt_on_an_exciting_trajectory(puma):
    """The plant carries 2 kg at the wrist that the model lacks. On a Fourier trajectory
    APBC's estimate of link 3's mass moves from the nominal 4.8 kg toward 6.8 kg (by more
    than 0.4 kg in 10 s, never past it), the Γ⁻¹-weighted distance to the true parameters
    shrinks (V = ½sᵀMs + ½θ̃ᵀΓ⁻¹θ̃ cannot grow), and over the last quarter joints 2 and 3
    track 5 and 1.5 times better than PBC. (Only combinations of the parameters move the
    torques: link 3's mass alone does not reach 6.8 kg, the combinations that carry the
    payload's weight do.)"""
    plant = puma.perturbed(payload=Payload(2.0, "wrist_centre"), name="payload")
    rng = np.random.default_rng(3)
    ref = Fourier(PUMA_HOME + [0.0, 0.3, 0.5], rng.uniform(-0.5, 0.5, (3, 3)),
                  rng.uniform(-0.5, 0.5, (3, 3)), 0.2)
    ref.check_limits(puma.lower_limits, puma.upper_limits, puma.joint_names)
    law = auto_apbc(puma)
    s = SimulationSettings(duration=10.0)
    tr = simulate(plant, law, ref, s)
    pbc = simulate(plant, PBC(puma, lam=law.lam, kd=law.kd), ref, s)
    theta = replay(law, tr, ref, "theta")
    true, nominal = inertial_parameters(plant.model), law.theta0
    assert true[20] - nominal[20] == pytest.approx(2.0)
    mass = theta[:, 20]
    assert nominal[20] + 0.4 < mass[-1] and np.all(mass < true[20])
    moved = law.gamma > 0
    distance = [np.sum((th - true)[moved] ** 2 / law.gamma[moved]) for th in (nominal, theta[-1])]
    assert distance[1] < distance[0]
    quarter = tr.t >= 7.5
    rms = [np.sqrt(np.mean(x.e[quarter] ** 2, axis=0)) for x in (tr, pbc)]
    assert rms[0][1] < rms[1][1] / 5 and rms[0][2] < rms[1][2] / 1.5


def test_the_papers_model_error_offset_is_learnt_away(puma):
    """On the paper's model error (joints 2-3 ×1.2, 2 kg at the wrist) PBC's step settles
    0.056 rad off on joint 3 and 0.083 on joint 2; APBC within a tenth of both in 10 s."""
    plant = puma.perturbed(mass_scale=[1.0, 1.2, 1.2], payload=Payload(2.0, "wrist_centre"),
                           name="model_error")
    law, s, ref = auto_apbc(puma), SimulationSettings(duration=10.0), Step(PUMA_HOME, 1.0)
    fixed = np.abs(simulate(plant, PBC(puma, lam=law.lam, kd=law.kd), ref, s).e[-1])
    learnt = np.abs(simulate(plant, law, ref, s).e[-1])
    assert fixed[1] > 0.05 and fixed[2] > 0.05
    assert np.all(learnt[1:] < 0.1 * fixed[1:])


def test_members_of_a_batch_equal_their_runs_alone_across_chunks(puma):
    """Ten members: two stacked chunks of the regressor (8 + 2)."""
    base = auto_apbc(puma)
    members = [base.with_gains(lam=base.lam * (1 + 0.05 * b)) for b in range(10)]
    assert_batch_equals_alone(puma, members, 0.1, which=(0, 7, 8, 9))


@pytest.mark.parametrize("arm", [{}, {"armature": False, "joints": ["joint1"]}])
def test_a_single_run_adapts_with_the_same_bits_as_a_batch(arm, rng):
    """A single run is computed on Python floats and (p,) vectors, a batch on (B, n, p)
    arrays: the same torques and θ̂ bit for bit over calls on random states (errors from
    1e-3 to 10 rad, a NaN at the end), the projection holding a mass of the PUMA at 0; and
    on a one-joint arm (whose regressor Pinocchio returns as a vector)."""
    from gtctlc.robot import Robot

    arm = Robot.puma560(**arm)
    n, p = arm.nv, 10 * (arm.model.njoints - 1)
    gamma = rng.uniform(0, 30, p)
    gamma[::10] = 1e4  # the masses' estimates swing through 0
    law = APBC(arm, lam=rng.uniform(1, 5, n), kd=rng.uniform(5, 20, n), gamma=gamma)
    alone, pair = APBC.stack([law]), APBC.stack([law, law])
    floored = np.zeros(p // 10, dtype=bool)
    for k in range(400):
        q, v = rng.uniform(-2, 2, (2, 1, n)) * rng.choice([1e-3, 1.0, 5.0])
        ref = RefSample(*rng.uniform(-2, 2, (3, 1, n)))
        if k == 399:
            q[0, 0] = np.nan  # a diverged state: NaN torques, the same in both
        one = alone.torque(k * 1e-3, q, v, ref)
        two = pair.torque(k * 1e-3, *(np.repeat(x, 2, axis=0) for x in (q, v)),
                          RefSample(*(np.repeat(x, 2, axis=0) for x in ref)))
        assert one.shape == (1, n)
        assert np.array_equal(one[0], two[0], equal_nan=True), k
        assert np.array_equal(alone.theta[0], pair.theta[0], equal_nan=True), k
        floored |= (alone.theta[0, ::10] == 0.0) & (law.theta0[::10] > 0)
    assert np.isnan(one).all()
    assert floored.any() or n == 1  # joint 1 alone (a vertical axis): no mass in its torque


def test_a_copy_made_between_runs_runs_as_the_original(puma, rng):
    """A single run's scratch rows are views of one array, made at the run's start: a deep
    copy of the law after a run commands the same torques as the law in the next."""
    import copy

    law = auto_apbc(puma)
    samples = [(k * 1e-3, *rng.uniform(-1, 1, (2, 1, 3)), RefSample(*rng.uniform(-1, 1, (3, 1, 3))))
               for k in range(20)]
    first = [law.torque(*x) for x in samples]
    law.reset()
    twin = copy.deepcopy(law)
    for x, tau in zip(samples, first, strict=True):
        assert np.array_equal(twin.torque(*x), tau) and np.array_equal(law.torque(*x), tau)


def test_gains_rebuild_and_one_member_as_a_joint_vector(puma, rng):
    law = APBC(puma, lam=2.0, kd=3.0, gamma=np.arange(30.0), name="AP")
    assert law.gains() == {"lam": [2.0] * 3, "kd": [3.0] * 3, "gamma": list(np.arange(30.0))}
    assert law.rebuild(law.gains()).gains() == law.gains()
    q, v = rng.uniform(-1, 1, (2, 3))
    ref = RefSample(*rng.uniform(-1, 1, (3, 3)))
    twin = law.rebuild(law.gains())
    np.testing.assert_array_equal(
        law.torque(0.0, q, v, ref),
        twin.torque(0.0, q[None], v[None], RefSample(*(x[None] for x in ref)))[0])


@pytest.mark.parametrize("kwargs, match", [
    (dict(gamma=[1.0, 2.0]), r"AP gamma \[θ²/J\] has 2 values; expected a scalar or 30"),
    (dict(gamma=-1.0), r"AP gamma .* ≥ 0"),
    (dict(kd=0.0), r"AP kd \[N·m·s/rad\]"),
])
def test_bad_gains(puma, kwargs, match):
    with pytest.raises(GainError, match=match):
        APBC(puma, name="AP", **kwargs)


@pytest.mark.parametrize("members", [1, 3])
def test_one_joint_arm_is_pbc_at_the_first_call(members, rng):
    """A one-joint arm (the PUMA's joint 1, the others locked): Pinocchio returns the (1, p)
    regressor of one member as a vector; APBC still equals PBC at t = 0."""
    from gtctlc.robot import Robot

    arm = Robot.puma560(armature=False, joints=["joint1"])
    law, pbc = APBC(arm, lam=5.0, kd=20.0, gamma=0.1), PBC(arm, lam=5.0, kd=20.0)
    q, v = rng.uniform(-1, 1, (2, members, 1))
    ref = RefSample(*rng.uniform(-1, 1, (3, members, 1)))
    np.testing.assert_allclose(law.torque(0.0, q, v, ref), pbc.torque(0.0, q, v, ref),
                               rtol=0, atol=1e-9)
