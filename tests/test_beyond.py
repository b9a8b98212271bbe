"""The automatic gains B1–B4 and B6 on the paper's PUMA, against their closed forms with
the arm's facts computed here (CRBA with armature, gravity, the effort limits)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from gtctlc.errors import ConfigError
from gtctlc.gains.beyond import (
    BeyondRules,
    asmc_gains,
    integral_gains,
    ismc_gains,
    pbc_gains,
    stiffest_layer,
    stsmc_gains,
)

from conftest import PUMA_HOME
from reference_dynamics import puma_context

TAU_MAX = np.array([97.6, 186.4, 89.4])  # the shipped URDF's effort limits [N·m]
#: paper.toml's bandwidth (R1; its armature rounded to 3 decimals) [rad/s]
PAPER_OMEGA = np.array([4.59512, 5.28895, 9.96937])


@pytest.fixture(scope="module")
def arm():
    """(ctx, M(home), M(goal), g_max, ω) of the paper's PUMA step, computed here."""
    ctx, robot = puma_context()
    model, data = robot.model, robot.model.createData()

    def mass(q):
        M = pin.crba(model, data, q)
        return np.triu(M) + np.triu(M, 1).T

    home, goal = PUMA_HOME, PUMA_HOME + 1.0
    g_max = np.maximum(np.abs(pin.computeGeneralizedGravity(model, data, home)),
                       np.abs(pin.computeGeneralizedGravity(model, data, goal)))
    m_jj = np.diag(mass(home))
    omega = np.minimum(np.sqrt((0.8 * TAU_MAX - g_max) / m_jj), 0.01 / 1e-3)  # R1
    return ctx, mass(home), mass(goal), g_max, omega


def test_the_facts_are_the_papers(arm):
    ctx, M, _, g_max, omega = arm
    np.testing.assert_allclose(ctx.facts.effort_limits, TAU_MAX)
    np.testing.assert_allclose(omega, PAPER_OMEGA, rtol=2e-4)
    np.testing.assert_allclose(ctx.bandwidth.omega, omega, rtol=1e-12)  # R2 lowers none
    np.testing.assert_allclose(g_max, [0.0, 31.809, 3.288], atol=2e-3)


def test_ismc(arm):
    ctx, M, _, g_max, w = arm
    m = np.diag(M)
    got = ismc_gains({}, ctx).gains
    k = TAU_MAX - (m * w**2 + g_max)
    np.testing.assert_allclose(k, 0.2 * TAU_MAX, rtol=1e-9)  # the torque bound binds
    expected = {"lam": w, "k": k, "phi": k / (w * m), "z_max": (2 * w + k / (w * m)) / w**2}
    assert set(got) == set(expected)
    for key, value in expected.items():
        np.testing.assert_allclose(got[key], value, rtol=1e-12, err_msg=key)


def test_stsmc(arm):
    ctx, M, _, _, w = arm
    m = np.diag(M)
    got = stsmc_gains({}, ctx).gains
    L = 0.2 * TAU_MAX * w / m
    np.testing.assert_allclose(L, [24.26, 47.02, 259.7], rtol=1e-3)
    expected = {"lam": w, "k1": 1.5 * np.sqrt(L), "k2": 1.1 * L, "w_max": TAU_MAX / m,
                "eps": np.zeros(3)}
    assert set(got) == set(expected)
    for key, value in expected.items():
        np.testing.assert_allclose(got[key], value, rtol=1e-12, err_msg=key)


def test_asmc(arm):
    ctx, M_home, M_goal, g_max, w = arm
    got = asmc_gains({}, ctx).gains
    k_max = 0.8 * TAU_MAX - g_max
    np.testing.assert_allclose(k_max, [78.080, 117.311, 68.232], rtol=1e-4)  # SMC's K (R4)
    np.testing.assert_allclose(got["k_max"], k_max, rtol=1e-12)
    np.testing.assert_allclose(got["k_min"], 0.25 * k_max, rtol=1e-12)
    np.testing.assert_allclose(got["sigma"], w / 4, rtol=1e-12)
    np.testing.assert_allclose(got["gamma"], w / 4 * 0.75 * k_max / got["phi"], rtol=1e-12)
    # φ: the layer's slope at K_max, K_max/φ, meets R9 (0.5) per joint and coupled, at home
    # and at the goal, and is as stiff as that allows (one of the bounds is met)
    slope, dt = k_max / got["phi"], 1e-3
    inverse = [np.linalg.inv(M_home), np.linalg.inv(M_goal)]
    per_joint = max(np.max(slope * dt * np.diag(m)) for m in inverse)
    coupled = max(np.max(np.linalg.eigvals(dt * m @ np.diag(slope)).real) for m in inverse)
    assert per_joint <= 0.5 + 1e-12 and coupled <= 0.5 * (1 + 1e-9)
    assert max(per_joint, coupled) > 0.5 * 0.97  # within the softening's last 3 % step


def test_the_stiffest_layer_of_a_decoupled_arm_is_the_per_joint_bound(arm):
    ctx = arm[0]
    diagonal = dataclasses.replace(ctx.facts, inertia_home=np.diag([2.0, 3.0, 4.0]),
                                   inertia_goal=np.diag([2.0, 3.0, 4.0]))
    np.testing.assert_allclose(stiffest_layer(diagonal, ctx.rules).k,
                               0.5 * np.array([2.0, 3.0, 4.0]) / 1e-3, rtol=1e-9)


def test_pbc(arm):
    ctx, M, _, _, w = arm
    got = pbc_gains({}, ctx).gains
    np.testing.assert_allclose(got["lam"], w, rtol=1e-12)
    np.testing.assert_allclose(got["kd"], w * np.diag(M), rtol=1e-12)
    # at t = 0 of the step from rest: τ = g + K_D·Λ·|step| = 0.8·τ_max where g_max is g(home)
    np.testing.assert_allclose(got["kd"] * w + arm[3], 0.8 * TAU_MAX, rtol=1e-9)


@pytest.mark.parametrize("family, key", [("FSMC", "lam"), ("GTFSMC", "lam"),
                                         ("CTLC", "kp"), ("GTCTLC", "kp")])
def test_ki(arm, family, key):
    ctx, *_, w = arm
    base = {"lam": [3.0, 4.0, 5.0], "kp": [9.0, 16.0, 25.0]}
    got = integral_gains(family, base, ctx, offsets=np.array([0.0, 0.02, -0.08])).gains
    np.testing.assert_allclose(got["ki"], np.array(base[key]) * w / 4, rtol=1e-12)
    np.testing.assert_allclose(got["ki_band"], [0.1, 0.1, 0.16], rtol=1e-12)
    unpredicted = integral_gains(family, base, ctx).gains
    np.testing.assert_allclose(unpredicted["ki_band"], 0.1, rtol=1e-12)
    given = integral_gains(family, {**base, "ki": 2.0, "ki_band": 0.3}, ctx).gains
    assert given == {}


@pytest.mark.parametrize("band", [None, 0.01])
def test_a_ki_laws_predicted_offset_is_the_one_its_integral_leaves(arm, band):
    """config show's offset line of FSMC with ki: 0 where the memoryless law's offset (the
    rule's own prediction, R7) lies within ki_band, that offset where it does not."""
    from gtctlc.gains.families import fsmc_gains

    ctx = arm[0]
    memoryless = fsmc_gains({}, ctx).offsets
    assert abs(memoryless[1]) > 0.01  # joint 2 carries the gravity offset (~0.02 rad)
    given = {"ki": "auto"} if band is None else {"ki": "auto", "ki_band": band}
    out = fsmc_gains(given, ctx)
    np.testing.assert_array_equal(out.offsets, memoryless)  # design.py applies ki itself
    kept = memoryless if band is None else np.where(np.abs(memoryless) <= band, 0.0,
                                                    memoryless)
    expected = np.zeros(3) if band is None else kept
    assert expected[1] == (0.0 if band is None else memoryless[1])
    text = out.offset_text
    assert text.startswith("predicted static offset e = q_d − q at rest with ki: ")
    shown = text.split("with ki: ")[1].split(" rad")[0]
    from gtctlc.gains.notes import fmt

    assert shown == fmt(expected)
    assert fmt(memoryless) in text  # the law's offset without ki, named as such


def test_given_gains_are_kept_and_read_by_the_rules_after_them(arm):
    ctx, M, _, g_max, _ = arm
    m = np.diag(M)
    out = ismc_gains({"lam": [2.0, 3.0, 4.0]}, ctx)
    assert "lam" not in out.gains
    k = TAU_MAX - (m * np.array([2.0, 3.0, 4.0]) ** 2 + g_max)
    np.testing.assert_allclose(out.gains["k"], k, rtol=1e-12)
    out = asmc_gains({"k_max": 50.0, "phi": 0.5}, ctx)
    np.testing.assert_allclose(out.gains["k_min"], 12.5)
    np.testing.assert_allclose(out.gains["gamma"], out.gains["sigma"] * 37.5 / 0.5)
    assert pbc_gains({"lam": 1.0, "kd": 2.0}, ctx).gains == {}


def test_every_derived_gain_has_its_rule_line(arm):
    ctx = arm[0]
    for rule, tag in ((ismc_gains, "(B1)"), (stsmc_gains, "(B2)"), (asmc_gains, "(B3)"),
                      (pbc_gains, "(B4)")):
        out = rule({}, ctx)
        lines = out.lines()
        assert len(lines) == len(out.gains)
        assert all(line.endswith(tag) or "(R1–R2)" in line for line in lines), lines


def test_no_room_for_a_switching_gain_is_a_config_error(arm):
    ctx = arm[0]
    with pytest.raises(ConfigError, match=r"joint 'joint1': ISMC's demand at t = 0 takes the "
                                          r"whole effort limit 97.6 N·m"):
        ismc_gains({"lam": 10.0}, ctx)
    with pytest.raises(ConfigError, match=r"ASMC's γ rule divides by phi = 0"):
        asmc_gains({"phi": 0.0}, ctx)
    with pytest.raises(ConfigError, match="ki is a gain of FSMC, GTFSMC, CTLC and GTCTLC, not "
                                          "of SMC"):
        integral_gains("SMC", {}, ctx)


@pytest.mark.parametrize("kwargs, match", [
    (dict(adaptation_ratio=0.0), r"adaptation_ratio = 0.0: expected a finite number > 0"),
    (dict(k_min_share=1.0), r"k_min_share = 1.0: expected a share of K_max in \[0, 1\)"),
    (dict(k_min_share=-0.1), r"k_min_share = -0.1"),
    (dict(learning_share=float("nan")), r"learning_share = nan"),
    (dict(integral_band_share=1.5), r"integral_band_share = 1.5: expected a share of the "),
    (dict(integral_band_share=0.0), r"integral_band_share = 0.0"),
])
def test_bad_constants(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        BeyondRules(**kwargs)


def test_the_constants_change_the_rules(arm):
    ctx, *_, w = arm
    slow = BeyondRules(adaptation_ratio=8.0, k_min_share=0.5, integral_band_share=0.05)
    got = asmc_gains({}, ctx, slow).gains
    np.testing.assert_allclose(got["sigma"], w / 8, rtol=1e-12)
    np.testing.assert_allclose(got["k_min"], 0.5 * got["k_max"], rtol=1e-12)
    ki = integral_gains("FSMC", {"lam": 1.0}, ctx, beyond=slow).gains
    np.testing.assert_allclose(ki["ki"], w / 8, rtol=1e-12)
    np.testing.assert_allclose(ki["ki_band"], 0.05, rtol=1e-12)
