"""References the arm cannot follow: each refusal one line, naming the joint and the time
(computed here from the reference's closed form), and what passes."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from gtctlc.errors import TrajectoryError
from gtctlc.sim.periodic import FourierSeries, SumOfSines
from gtctlc.sim.reference import Quintic, Sine, Step
from gtctlc.sim.reference_checks import check_reference
from gtctlc.sim.trapezoid import Trapezoid

from conftest import PUMA_HOME

TIMES = np.arange(2001) * 1e-3  # 2 s at 1 ms


def _refused(ref, robot, **kw) -> str:
    with pytest.raises(TrajectoryError) as info:
        check_reference(ref, robot, TIMES, q0=PUMA_HOME, **kw)
    message = str(info.value)
    assert "\n" not in message  # one line on the command line
    return message


def test_a_sum_of_sines_that_leaves_a_joint_limit_names_the_first_sample(puma):
    """Joint 3 from −1 rad under 0.9·(1 − cos πt) (phase −π/2, f = 0.5 Hz) passes its upper
    limit π/4 where 1 − cos πt = (π/4 + 1)/0.9, at t* = arccos(1 − (π/4 + 1)/0.9)/π."""
    ref = SumOfSines(PUMA_HOME, [[0.0, 0.0, 0.9]], [0.5])
    t_star = math.acos(1 - (math.pi / 4 + 1) / 0.9) / math.pi
    k = int(np.argmax(TIMES > t_star))
    q_k = -1 + 0.9 * (1 - math.cos(math.pi * TIMES[k]))
    assert _refused(ref, puma) == (
        f"reference (sines) on joint 'joint3' reaches {q_k:.4g} rad at t = {TIMES[k]:.4g} s, "
        "above the upper joint limit 0.7854 rad")


def test_a_step_or_move_leaving_the_limits_keeps_its_closed_form_message(puma):
    message = _refused(Step(PUMA_HOME, [0.0, 0.0, 2.0]), puma)
    assert message.startswith("reference on joint 'joint3' spans [-1, 1] rad, outside")
    message = _refused(Trapezoid.time_optimal(PUMA_HOME, PUMA_HOME + [0, -0.5, 0], 1, 1), puma)
    assert "joint 'joint2' spans [-1, -0.5] rad, outside the joint limits [-0.7854" in message


@pytest.mark.parametrize("ref, said", [
    (Sine(PUMA_HOME, amplitude=0.2, frequency=0.5),  # q̇(0) = 0.2·2π·0.5 = 0.2π
     f"starts moving: q̇_d(0) = {0.2 * math.pi:.4g} rad/s on joint 'joint1'"),
    (Sine(PUMA_HOME, amplitude=0.2, frequency=0.5, phase=[0.0, 0.5, 0.0]),  # 0.2·sin 0.5
     f"starts at q_d(0) = {-0.5 + 0.2 * math.sin(0.5):.6g} rad on joint 'joint2', not at -0.5"),
    (SumOfSines(PUMA_HOME, [0.1], [1.0], [[-math.pi / 2, -math.pi / 2, 0.0]]),
     f"starts moving: q̇_d(0) = {0.1 * 2 * math.pi:.4g} rad/s on joint 'joint3'"),
    (FourierSeries(PUMA_HOME, 0.2, [[0.1, -0.1], [0.0, 0.05], [0.0, 0.0]], [[0.0, 0.0]] * 3),
     "starts moving: q̇_d(0) = 0.05 rad/s on joint 'joint2'"),  # Σ_l a_2l = 0.05
])
def test_a_reference_that_does_not_start_at_rest_at_home_is_refused(puma, ref, said):
    message = _refused(ref, puma)
    kind = ref.describe()["kind"]
    assert message.startswith(f"reference ({kind}) {said}, and the run starts at rest at the "
                              "home pose (|q_d(0) − q0| ≤ 1e-09 rad and |q̇_d(0)| ≤ 0.0001 "
                              "rad/s expected); ")
    hint = {"sine": "use kind = 'sines'", "sines": "every phase −π/2, the default",
            "fourier": "coefficients a sum to 0 (q̇_d(0) = Σ_l a_jl)"}[kind]
    assert hint in message


def test_a_reference_faster_than_the_urdf_velocity_limits_is_refused(puma):
    """A 1 rad quintic over 1 s peaks at 1.875 rad/s; joint 2's limit is 1.51 rad/s, first
    passed where 30·s²(1 − s)² = 1.51, s(1 − s) = √(1.51/30)."""
    ref = Quintic(PUMA_HOME, PUMA_HOME + [0.5, 1.0, 0.5], duration=1.0)
    s = (1 - math.sqrt(1 - 4 * math.sqrt(1.51 / 30))) / 2
    k = int(np.argmax(TIMES > s))
    v_k = 30 * TIMES[k] ** 2 * (1 - TIMES[k]) ** 2
    assert _refused(ref, puma) == (
        f"reference (quintic) on joint 'joint2' needs |q̇_d| = {v_k:.4g} rad/s at t = "
        f"{TIMES[k]:.4g} s, over 1 × its URDF velocity limit 1.51 rad/s "
        "(reference.velocity_limit_factor = 1): slow the reference down, or allow a larger "
        "factor")
    check_reference(ref, puma, TIMES, q0=PUMA_HOME, velocity_factor=1.875 / 1.51 + 1e-9)
    assert "over 0.5 × its URDF velocity limit 1.92" in _refused(
        Quintic(PUMA_HOME, PUMA_HOME + [1.0, 0.0, 0.0], 1.0), puma, velocity_factor=0.5)


def test_a_reference_needing_more_torque_than_the_limits_is_refused(puma):
    """A 1 rad quintic in 0.3 s: q̈ peaks at 10/√3·D/T² = 64 rad/s², beyond what joint 2's
    186.4 N·m can give; the torque named is Pinocchio's RNEA at that sample."""
    ref = Quintic(PUMA_HOME, PUMA_HOME + [0.0, 1.0, 0.0], duration=0.3)
    message = _refused(ref, puma, velocity_factor=10.0)
    head = "reference (quintic) on joint 'joint2' needs τ = "
    assert message.startswith(head) and "over its effort limit 186.4 N·m" in message
    t = float(message.split(" at t = ")[1].split(" s")[0])
    q, v, a = ref.sample(t)
    tau = pin.rnea(puma.model, puma.data, q, v, a)
    assert float(message[len(head):].split(" N·m")[0]) == pytest.approx(tau[1], rel=1e-3)
    assert abs(tau[1]) > 186.4
    k = int(round(t / 1e-3))  # and no sample before it needed that much
    for tk in TIMES[:k]:
        assert abs(pin.rnea(puma.model, puma.data, *ref.sample(tk))[1]) <= 186.4
    check_reference(ref, puma, TIMES, q0=PUMA_HOME, velocity_factor=10.0, torque=False)


def test_what_the_arm_can_follow_passes(puma):
    for ref in (Step(PUMA_HOME, 1.0), Quintic(PUMA_HOME, PUMA_HOME + 0.5, 1.0),
                Trapezoid.time_optimal(PUMA_HOME, PUMA_HOME + 0.5, 1.0, 2.0),
                SumOfSines(PUMA_HOME, [0.2, 0.05], [0.5, 1.5]),
                FourierSeries(PUMA_HOME, 0.2, [[0.1, -0.1]] * 3, [[0.05, 0.0]] * 3)):
        check_reference(ref, puma, TIMES, q0=PUMA_HOME)


def test_a_reference_for_another_arm_is_refused(puma):
    assert _refused(SumOfSines([0.0, 0.0], [0.1], [1.0]), puma) == (
        "reference has 2 joints; the robot has 3 (joint1, joint2, joint3)")
