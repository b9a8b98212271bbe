"""The rest point of a model-free law under gravity: against closed forms, hand-written
laws solved directly, and the offsets the paper runs settle on."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from gtctlc.analysis.static_offset import rest_torque, static_offset
from gtctlc.controllers import CTC, CTLC, FSMC, GTCTLC
from gtctlc.fuzzy import paper_tau_fuzzy
from gtctlc.study.experiment import build_experiment

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")


def linear(c):
    return lambda x: c * np.asarray(x, dtype=float)


def test_a_linear_law_against_linear_gravity_closed_form():
    """FSMC with F(x) = c·x inside its boundary layer is τ = k·e at rest,
    k = λ(os·c/s + K/φ); against g(q) = a ⊙ q the exact rest point is
    k e = a (q_d − e), e = a q_d / (k + a); the first-order form gives a q_d / k."""
    lam, k_sw, phi, s_in, os_, c = 2.0, 10.0, 50.0, 4.0, 3.0, 6.0
    ctrl = FSMC(2, linear(c), lam=lam, k=k_sw, phi=phi, input_scale=s_in, output_scale=os_)
    k = lam * (os_ * c / s_in + k_sw / phi)
    a, q_d = np.array([1.5, -0.7]), np.array([0.3, 0.8])
    np.testing.assert_allclose(rest_torque(ctrl, q_d, np.array([0.01, -0.02])),
                               k * np.array([0.01, -0.02]), rtol=1e-12)
    exact = static_offset(ctrl, q_d, lambda q: a * q)
    np.testing.assert_allclose(exact, a * q_d / (k + a), rtol=1e-10)
    first = static_offset(ctrl, q_d, lambda q: a * q, coupled=False)
    np.testing.assert_allclose(first, a * q_d / k, rtol=1e-10)


def test_a_law_too_weak_for_gravity_has_no_rest_point():
    ctrl = FSMC(1, lam=1.0, k=1.0, phi=1.0, input_scale=1.0, output_scale=0.1)  # ≤ 8.6 N·m
    e = static_offset(ctrl, [0.0], lambda q: np.array([20.0]))
    assert e[0] == math.inf


def test_the_model_based_laws_hold_gravity_exactly(puma):
    home = np.array([-0.5, -0.5, -1.0])
    e = static_offset(CTC(puma, kp=20.0, kv=6.0), home + 1.0, puma.gravity)
    np.testing.assert_allclose(e, 0.0, atol=1e-12)


def test_the_paper_fsmc_and_ctlc_by_hand_written_laws():
    """The first-order offsets of paper.toml's FSMC and CTLC, each solved here from the
    law written out (os·F(λe/s) + K·sat(λe/φ) = g_j(q_d); os·F(M̂K_p e/s) + M̂K_p e =
    g_j(q_d)) with Table 1's F, not from the controllers."""
    exp = build_experiment("paper")
    F = paper_tau_fuzzy()
    q_d = exp.home + 1.0
    g = exp.robot.gravity(q_d)
    fs, ct = exp.controller("FSMC").gains(), exp.controller("CTLC").gains()
    mk = np.asarray(exp.m_hat) * np.asarray(ct["kp"])
    for j in (1, 2):  # joint 1 has no gravity: 0 by both
        def fsmc(e, j=j):
            S = fs["lam"][j] * e
            return (fs["output_scale"][j] * F(np.array([S / fs["input_scale"][j]]))[0]
                    + fs["k"][j] * np.clip(S / fs["phi"][j], -1, 1) - g[j])

        def ctlc(e, j=j):
            L = mk[j] * e
            return ct["output_scale"][j] * F(np.array([L / ct["input_scale"][j]]))[0] + L - g[j]

        for law, name in ((fsmc, "FSMC"), (ctlc, "CTLC")):
            lo, hi = sorted((0.0, math.copysign(1.0, g[j])))
            expected = brentq(law, lo, hi, xtol=1e-15)
            got = static_offset(exp.controller(name), q_d, exp.robot.gravity, coupled=False)
            assert got[j] == pytest.approx(expected, abs=1e-12), (name, j)
            assert got[0] == 0.0


def test_the_paper_runs_settle_on_the_predicted_coupled_offsets(paper_suite):
    """Each model-free law's measured e_ss (10 s step) equals its coupled prediction within
    1e-5 rad, and paper.toml's scales meet the 2 % target (joint 2 binds at 0.0200)."""
    from gtctlc.analysis.metrics import trace_metrics

    exp = paper_suite.experiment
    q_d = exp.home + 1.0
    for name in ("FSMC", "CTLC", "GTFSMC", "GTCTLC"):
        predicted = static_offset(exp.controller(name), q_d, exp.robot.gravity)
        measured = [r["steady_state_error_rad"]
                    for r in trace_metrics(paper_suite.trace("step", name))]
        np.testing.assert_allclose(measured, predicted, rtol=0, atol=1e-5, err_msg=name)
        assert np.all(np.abs(predicted) <= 0.02 + 1e-5), (name, predicted)
        assert predicted[1] == pytest.approx(0.02, abs=1e-5), name  # the scale is the largest


def test_gtctlc_alpha_changes_its_rest_point():
    """At rest α = A(L/alpha_input_scale) < 1 softens L, so with CTLC's scale GTCTLC would
    settle further off: the reason paper.toml gives it its own joint-2 scale."""
    exp = build_experiment("paper")
    q_d = exp.home + 1.0
    ct = exp.controller("CTLC").gains()
    base = {k: ct[k] for k in ("kp", "kv", "input_scale", "output_scale")}
    gt = GTCTLC(3, exp.m_hat, alpha_input_scale=exp.controller("GTCTLC").gains()[
        "alpha_input_scale"], **base)
    e_ctlc = static_offset(CTLC(3, exp.m_hat, **base), q_d, exp.robot.gravity)
    e_gt = static_offset(gt, q_d, exp.robot.gravity)
    assert e_gt[1] > e_ctlc[1] + 1e-3
