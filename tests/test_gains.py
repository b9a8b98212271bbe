"""The automatic gain rules (gtctlc.gains) against hand computations.

Every expected number here is worked out in this file, independently of gtctlc.gains:

* the 2-link arm of tests/data/planar2.urdf, whose M(q) and g(q) are written out in closed
  form below, with the rules (R1–R4) applied by hand;
* the PUMA 560 of paper.toml, against the research memo's hand computation (its §9:
  K_p = 21.1151, 27.9730, 99.3884 with gravity max(|g(home)|, |g(goal)|), and the fuzzy
  scales), and against simulation: each model-free law settles on its predicted offset;
* Table 1's τ_fuzzy evaluated here by brute force (min implication, max aggregation, the
  centroid on a 400 001-point grid), so that the static offsets are checked with an F of
  our own.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gtctlc.config import load_config, parse_config
from gtctlc.controllers import CTLC, FSMC, GTCTLC, GTFSMC
from gtctlc.fuzzy import default_alpha_supervisor, paper_tau_fuzzy
from gtctlc.gains.laws import FuzzyShape, LinearLaw, SlidingLaw
from gtctlc.sim.reference import RefSample
from gtctlc.study.experiment import build_experiment, run_one

from conftest import DATA

G = 9.81
ZETA = -math.log(0.0644) / math.sqrt(math.pi**2 + math.log(0.0644) ** 2)  # 0.657655
# planar2.urdf: l1, m1, lc1, I1 (about the COM), m2, lc2, I2
L1, M1, LC1, I1, M2, LC2, I2 = 0.8, 3.0, 0.35, 0.21, 1.7, 0.22, 0.065


def planar_inertia(q) -> np.ndarray:
    """M(q) of the 2-link planar arm, closed form [kg·m²]."""
    c2 = math.cos(q[1])
    m11 = I1 + M1 * LC1**2 + I2 + M2 * (L1**2 + LC2**2 + 2 * L1 * LC2 * c2)
    m12 = I2 + M2 * (LC2**2 + L1 * LC2 * c2)
    return np.array([[m11, m12], [m12, I2 + M2 * LC2**2]])


def planar_gravity(q) -> np.ndarray:
    """g(q) = ∂V/∂q, V = m1·g·lc1·sin q1 + m2·g·(l1 sin q1 + lc2 sin(q1 + q2)) [N·m]."""
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    return np.array([(M1 * LC1 + M2 * L1) * G * c1 + M2 * LC2 * G * c12, M2 * LC2 * G * c12])


def table1(u: float) -> float:
    """Table 1's τ_fuzzy by brute force: u in [−1, 1] → N·m."""
    u = min(1.0, max(-1.0, u))
    peaks_in = np.linspace(-1, 1, 7)
    peaks_out = np.linspace(-85, 85, 7)
    y = np.linspace(-85, 85, 400_001)
    agg = np.zeros_like(y)
    for i in range(7):  # within [−1, 1] the end shoulders are triangles too
        w = max(0.0, 1 - abs(u - peaks_in[i]) * 3)
        if w == 0:
            continue
        tri = np.clip(1 - np.abs(y - peaks_out[i]) / (170 / 6), 0, 1)
        agg = np.maximum(agg, np.minimum(w, tri))
    return float(np.trapezoid(agg * y, y) / np.trapezoid(agg, y))


def _config(urdf: str, **robot) -> dict:
    return {"robot": {"urdf": urdf, **robot},
            "simulation": {"duration": 1.0},
            "scenarios": {"disturbance": {"enabled": False}, "model_error": {"enabled": False}}}


@pytest.fixture(scope="module")
def planar():
    """The planar arm: home (0.3, 0.5), a 0.5 rad step, 1 ms; every gain automatic."""
    data = _config(str(DATA / "planar2.urdf"), home=[0.3, 0.5])
    data["reference"] = {"amplitude": 0.5}
    return build_experiment(parse_config(data))


@pytest.fixture(scope="module")
def puma():
    """paper.toml with every gain left to the rules."""
    data = load_config("paper").to_dict()
    data["controllers"] = {"gains": "auto"}
    return build_experiment(parse_config(data, source=load_config("paper").source))


# ---------------------------------------------------------------- CTC and SMC (R1–R4)
def test_planar_ctc_gains_by_hand(planar):
    home, goal = np.array([0.3, 0.5]), np.array([0.8, 1.0])
    m = planar_inertia(home)
    g_max = np.maximum(np.abs(planar_gravity(home)), np.abs(planar_gravity(goal)))
    limit, step = np.array([100.0, 50.0]), 0.5
    omega = np.minimum(np.sqrt((0.8 * limit - g_max) / (np.diag(m) * step)), 0.01 / 0.001)
    kp = omega**2
    assert omega[0] < 10 and omega[1] == 10  # joint 1 torque-bound, joint 2 sampling-bound
    # R2: joint 1's worst-sign demand exceeds 100 N·m; its own K_p is lowered to fit.
    demand = np.abs(m) @ (kp * step) + g_max
    assert demand[0] > limit[0] and demand[1] < limit[1]
    kp[0] = (limit[0] - g_max[0] - abs(m[0, 1]) * kp[1] * step) / (m[0, 0] * step)
    auto = planar.auto_gains["CTC"].gains
    np.testing.assert_allclose(auto["kp"], kp, rtol=1e-9)
    np.testing.assert_allclose(auto["kv"], 2 * ZETA * np.sqrt(kp), rtol=1e-9)
    smc = planar.auto_gains["SMC"].gains
    np.testing.assert_allclose(smc["lam"], np.sqrt(kp), rtol=1e-9)
    np.testing.assert_allclose(smc["phi"], np.sqrt(kp) * step, rtol=1e-9)
    np.testing.assert_allclose(smc["k"], kp * step * np.diag(m), rtol=1e-9)


def test_puma_ctc_and_smc_gains_by_hand(puma):
    """The lead's numbers: K_p = ω² with gravity max(|g(home)|, |g(goal)|), margin 0.8."""
    ctc, smc = puma.auto_gains["CTC"].gains, puma.auto_gains["SMC"].gains
    np.testing.assert_allclose(ctc["kp"], [21.1151, 27.9730, 99.3884], atol=5e-5)
    np.testing.assert_allclose(ctc["kv"], [6.04401, 6.95661, 13.1128], atol=5e-5)
    np.testing.assert_allclose(smc["k"], [78.0800, 117.3113, 68.2321], atol=5e-4)
    np.testing.assert_allclose(smc["lam"], [4.59512, 5.28895, 9.96937], atol=5e-6)


def test_puma_ctc_shows_its_designed_overshoot_out_of_saturation(puma):
    """10 s step: 6.44 ± 0.1 % on every joint (peak over the settled value y_f, the mean of
    the last 5 %), and the torque never at its limit."""
    trace, failure = run_one(puma, "step", "CTC", puma.robot)
    assert failure is None and not trace.saturated.any()
    y0, y_f = trace.q[0], trace.q[-len(trace.t) // 20:].mean(axis=0)
    overshoot = 100 * (trace.q.max(axis=0) - y_f) / (y_f - y0)
    np.testing.assert_allclose(overshoot, 6.44, atol=0.1)


# ---------------------------------------------------------------- the fuzzy laws (R5–R10)
def test_puma_fuzzy_scales_by_hand(puma):
    """Memo §9: output scales from the limits, input scales for a 2 % offset on joint 2."""
    a = puma.auto_gains
    np.testing.assert_allclose(a["FSMC"].gains["output_scale"], np.array([97.6, 186.4, 89.4])
                               * 0.8 / (75.5555556 + 50), rtol=1e-6)
    np.testing.assert_allclose(a["FSMC"].gains["input_scale"], [1.624049, 0.645861, 3.693251],
                               atol=2e-6)
    np.testing.assert_allclose(a["GTFSMC"].gains["input_scale"][1], 0.575657, atol=2e-6)
    np.testing.assert_allclose(a["CTLC"].gains["input_scale"], [78.08, 6.714342, 68.232097],
                               atol=2e-5)
    np.testing.assert_allclose(a["CTLC"].gains["output_scale"], [0.193765, 0.791057, 0.221002],
                               atol=2e-6)
    np.testing.assert_allclose(a["GTCTLC"].gains["input_scale"][1], 5.936296, atol=2e-5)
    np.testing.assert_allclose(a["GTCTLC"].gains["alpha_input_scale"],
                               [78.08, 117.311283, 68.232097], atol=2e-5)
    np.testing.assert_allclose(a["GTFSMC"].gains["alpha_input_scale"],
                               a["GTFSMC"].gains["lam"], rtol=1e-12)  # λ·1 rad


def test_puma_predicted_offsets_hold_with_an_independent_f(puma):
    """At the predicted rest point each law's torque (with our own F) equals gravity."""
    q_d = puma.home + 1.0
    for name in ("FSMC", "CTLC"):
        auto = puma.auto_gains[name]
        e = auto.offsets
        assert e[1] == pytest.approx(0.02, abs=1e-9)  # joint 2: the 2 % target binds
        g = puma.robot.gravity(q_d - e)
        gains = auto.gains
        for j in (1, 2):
            if name == "FSMC":
                u = gains["lam"][j] * e[j] / gains["input_scale"][j]
                tau = gains["output_scale"][j] * table1(u) + gains["k"][j] * min(1.0, abs(u)) \
                    * math.copysign(1, u)
            else:
                L = puma.m_hat[j] * gains["kp"][j] * e[j]
                tau = gains["output_scale"][j] * table1(L / gains["input_scale"][j]) + L
            assert tau == pytest.approx(g[j], abs=2e-4), (name, j)


@pytest.mark.parametrize("name", ["FSMC", "GTCTLC"])
def test_puma_runs_settle_on_their_predicted_offsets(puma, name):
    trace, failure = run_one(puma, "step", name, puma.robot)
    assert failure is None
    tail = trace.e[-100:].mean(axis=0)
    np.testing.assert_allclose(tail, puma.auto_gains[name].offsets, atol=2e-5)


def test_law_models_equal_the_controllers_at_rest(puma):
    """gains.laws' τ_law(e; s) is the controllers' own torque at rest, joint by joint."""
    shape, alpha = FuzzyShape(paper_tau_fuzzy()), default_alpha_supervisor()
    a_of = lambda x: float(alpha(np.array([x]))[0])  # noqa: E731
    q_d = puma.home + 1.0
    zero = np.zeros(3)
    m_hat = puma.m_hat
    rng = np.random.default_rng(3)
    for name, cls in (("FSMC", FSMC), ("GTFSMC", GTFSMC), ("CTLC", CTLC), ("GTCTLC", GTCTLC)):
        g = {k: np.asarray(v) for k, v in puma.auto_gains[name].gains.items()}
        kw = {k: v for k, v in g.items()}
        ctrl = cls(3, m_hat, **kw) if "CTLC" in name else cls(3, **kw)
        for e in rng.uniform(-0.3, 0.3, (5, 3)):
            tau = ctrl.torque(0.0, q_d - e, zero, RefSample(q_d, zero, zero))
            for j in range(3):
                if "FSMC" in name:
                    law = SlidingLaw(shape, g["lam"][j], g["k"][j], g["output_scale"][j],
                                     g["phi"][j], a_of if name == "GTFSMC" else None,
                                     g.get("alpha_input_scale", [None] * 3)[j])
                else:
                    law = LinearLaw(shape, m_hat[j] * g["kp"][j], m_hat[j] * g["kv"][j],
                                    g["output_scale"][j], a_of if name == "GTCTLC" else None,
                                    g.get("alpha_input_scale", [None] * 3)[j])
                assert law.torque(e[j], g["input_scale"][j]) == pytest.approx(tau[j],
                                                                               abs=1e-10)


def test_table1_facts_of_the_rules():
    shape = FuzzyShape(paper_tau_fuzzy())
    assert shape.plateau == pytest.approx(85 - 170 / 18, abs=1e-9)  # 75.56 N·m
    assert shape.plateau == pytest.approx(table1(1.0), abs=1e-4)
    assert shape.slope0 == pytest.approx(127.5, abs=1e-3)  # memo §3.1


def _fsmc_torque(g: dict, j: int, e: float) -> float:
    """FSMC at rest by hand: S = λe, τ = os·F(S/s) + K·sat(S/φ)."""
    S = g["lam"][j] * e
    return (g["output_scale"][j] * table1(S / g["input_scale"][j])
            + g["k"][j] * max(-1.0, min(1.0, S / g["phi"][j])))


def test_planar_fsmc_scales_by_hand(planar):
    """R5 output scale and K from the limits; R7: at the closed-form rest point the law
    holds gravity, joint 1 (the loaded one) exactly at 2 % of the step; R9 holds."""
    g = planar.auto_gains["FSMC"].gains
    limit, step = np.array([100.0, 50.0]), 0.5
    np.testing.assert_allclose(g["output_scale"], 0.8 * limit / (85 - 170 / 18 + 50), rtol=1e-9)
    np.testing.assert_allclose(g["k"], 50 * g["output_scale"], rtol=1e-12)
    np.testing.assert_allclose(g["lam"], planar.auto_gains["SMC"].gains["lam"], rtol=1e-12)
    e = planar.auto_gains["FSMC"].offsets
    q_d = np.array([0.8, 1.0])
    gravity = planar_gravity(q_d - e)
    for j in range(2):
        assert _fsmc_torque(g, j, e[j]) == pytest.approx(gravity[j], abs=2e-4)
    assert abs(e[0]) == pytest.approx(0.02 * step, abs=1e-9)
    assert abs(e[1]) <= 0.02 * step + 1e-9
    k = (g["output_scale"] * 127.5 + g["k"]) / g["input_scale"]  # velocity gain at S = 0
    for q in (np.array([0.3, 0.5]), q_d):
        m_inv = np.linalg.inv(planar_inertia(q))
        assert np.all(k * 0.001 * np.diag(m_inv) <= 0.5 + 1e-6)
        root = np.sqrt(k)
        assert np.linalg.eigvalsh(0.001 * root[:, None] * m_inv * root[None, :]).max() \
            <= 0.5 + 1e-6
    # R8's damping cap: the linearised law at least critically damped, k ≥ 4λM_jj
    assert np.all(k >= 4 * g["lam"] * np.diag(planar_inertia([0.3, 0.5])) * (1 - 1e-9))


def test_planar_ctlc_is_softened_and_within_the_fast_bound(planar):
    """CTLC's unsoftened scale breaks dt·λ_max(M⁻¹K) ≤ 0.5 on this coupled arm: the rule
    lowers K (k = (1 + os·F'(0)/s)·M̂_jj·K_v by hand) to the bound and says so."""
    auto = planar.auto_gains["CTLC"]
    g = auto.gains
    m_hat = np.diag(planar_inertia([0.3, 0.5]))
    k = (1 + g["output_scale"] * 127.5 / g["input_scale"]) * m_hat * g["kv"]
    worst = max(np.linalg.eigvalsh(0.001 * np.sqrt(k)[:, None] * np.linalg.inv(planar_inertia(q))
                                   * np.sqrt(k)[None, :]).max()
                for q in ([0.3, 0.5], [0.8, 1.0]))
    assert 0.45 < worst <= 0.5 + 1e-6
    assert auto.notes and "softened on joint1, joint2" in auto.notes[0]
    assert "input_scale (auto)" in "\n".join(auto.lines())


@pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning")
def test_ur10_wrist_fast_mode_is_softened():
    """UR10 wrist 3 (M_jj = 5e-4 kg·m²): the offset rule alone would put k·dt·(M⁻¹)_jj
    near 23 (memo §8.3: every fuzzy law chatters); the rule brings it to ≤ 0.5 and, the
    wrist carrying no gravity, keeps the offset."""
    exp = build_experiment("ur10")
    auto = exp.auto_gains["FSMC"]
    g = auto.gains
    k = (g["output_scale"] * 127.5 + g["k"]) / g["input_scale"]
    m_inv = np.linalg.inv(exp.robot.mass_matrix(exp.home))
    assert k[5] * 0.001 * m_inv[5, 5] <= 0.5 + 1e-6
    unsoftened = (g["output_scale"][5] * 127.5 + g["k"][5]) / min(
        g["lam"][5] * 0.5, (g["output_scale"][5] * 127.5 + g["k"][5])
        / (4 * g["lam"][5] * exp.robot.mass_matrix(exp.home)[5, 5]))
    assert unsoftened * 0.001 * m_inv[5, 5] > 20
    assert "wrist_3_joint" in auto.notes[0]
    assert abs(auto.offsets[5]) < 1e-6


@pytest.mark.parametrize("name", ["CTC", "SMC", "FSMC", "CTLC", "GTFSMC", "GTCTLC"])
def test_paper_toml_gains_are_the_rules(puma, name):
    """paper.toml writes its gains out (rounded to 5–6 figures); they are what the rules
    give for the PUMA."""
    written = load_config("paper").controller(name).gains
    derived = puma.auto_gains[name].gains
    numeric = {k: v for k, v in written.items() if k not in ("m_hat", "alpha_scales")}
    assert set(numeric) == set(derived)
    for key, value in numeric.items():
        np.testing.assert_allclose(np.broadcast_to(value, (3,)), derived[key], rtol=5e-5,
                                   err_msg=f"{name}.{key}")


@pytest.mark.parametrize("name", ["FSMC", "GTFSMC", "CTLC", "GTCTLC"])
def test_predicted_offsets_agree_with_the_controllers_own_rest_point(puma, name):
    """gains.offsets (the laws' closed forms) and controllers.static_offset (the
    controller's own torque) solve τ_law(e) = g(q_d − e) independently: same rest point."""
    from gtctlc.analysis.static_offset import static_offset

    ctrl = puma.controller(name)
    e = static_offset(ctrl, puma.home + 1.0, puma.robot.gravity)
    np.testing.assert_allclose(e, puma.auto_gains[name].offsets, atol=1e-9)


@pytest.fixture(scope="module")
def panda7():
    """The shipped whole Panda: at 1 kHz R9 softens every fuzzy law on every joint."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_experiment("panda7")


@pytest.mark.parametrize("name", ["FSMC", "GTFSMC"])
def test_softening_keeps_r8_by_lowering_lambda(panda7, name):
    """R9 softens k on every joint; where k then falls below R8's 4λM_jj (joints 1 and 3,
    where ζ = ½√(k/(λM_jj)) was 0.81–0.90 with λ = ω = 10 rad/s), λ is lowered to at
    most k/(4M_jj) (ζ ≥ 1; the rules then run again and k moves a little, so λ is lowered
    in rounds and may end below it), λ = ω elsewhere; the warning says where and from
    what."""
    auto = panda7.auto_gains[name]
    g = auto.gains
    m_jj = np.diag(panda7.robot.mass_matrix(panda7.home))
    k = (g["output_scale"] * 127.5 + g["k"]) / g["input_scale"]  # by hand, φ = s
    omega = panda7.auto_gains["CTC"].gains["kp"] ** 0.5
    zeta = 0.5 * np.sqrt(k / (g["lam"] * m_jj))
    assert np.all(zeta >= 1 - 1e-6), zeta
    lowered = g["lam"] < omega * (1 - 1e-9)
    assert np.flatnonzero(lowered).tolist() == [0, 2]
    assert np.all(g["lam"][lowered] <= k[lowered] / (4 * m_jj[lowered]) * (1 + 1e-9))
    assert np.min(np.abs(zeta[lowered] - 1)) < 1e-6  # critically damped on one of them
    np.testing.assert_allclose(g["lam"][~lowered], omega[~lowered], rtol=1e-12)
    with_omega = 0.5 * np.sqrt(k / (omega * m_jj))
    assert np.all((with_omega[lowered] > 0.8) & (with_omega[lowered] < 0.91)), with_omega
    assert "R8 kept: λ lowered on panda_joint1, panda_joint3 from 10 to (" in auto.notes[0]
    if name == "GTFSMC":  # R10 follows the lowered λ
        np.testing.assert_allclose(g["alpha_input_scale"], g["lam"] * 0.5, rtol=1e-12)


@pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning")
def test_softening_with_a_given_lambda_says_what_damping_it_loses():
    """The config's λ is kept: the note gives ζ = ½√(k/(λM_jj)) < 1 where R8 breaks."""
    data = load_config("panda7").to_dict()
    data["controllers"] = {"order": ["FSMC"], "FSMC": {"lam": 10.0}}
    data["scenarios"]["disturbance"]["enabled"] = False
    exp = build_experiment(parse_config(data, source=load_config("panda7").source))
    auto = exp.auto_gains["FSMC"]
    assert "lam" not in auto.gains
    g = {**auto.gains, "lam": np.full(7, 10.0)}
    k = (g["output_scale"] * 127.5 + g["k"]) / g["input_scale"]
    zeta = 0.5 * np.sqrt(k / (10.0 * np.diag(exp.robot.mass_matrix(exp.home))))
    short = np.flatnonzero(zeta < 1)
    assert short.tolist() == [0, 2]
    note = auto.notes[0]
    assert "R8 is not kept on panda_joint1, panda_joint3" in note
    assert f"ζ = ({zeta[0]:.3g}, {zeta[2]:.3g})" in note and "expect overshoot" in note
