"""``ki`` on FSMC, CTLC, GTFSMC and GTCTLC: the paper's torques bit for bit without it, the
integral with conditional integration against a per-element implementation, and the PUMA
step settled to 1e-4 rad where the paper's laws leave 0.02."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from gtctlc.analysis.metrics import trace_metrics
from gtctlc.analysis.static_offset import static_offset
from gtctlc.controllers.ctlc import CTLC
from gtctlc.controllers.fsmc import FSMC
from gtctlc.controllers.integral import band_vector
from gtctlc.controllers.registry import FAMILIES as REGISTERED
from gtctlc.controllers.run_state import first_sample_torque
from gtctlc.errors import ArgumentError, GainError
from gtctlc.gains.beyond import integral_gains
from gtctlc.sim import SimulationSettings, simulate
from gtctlc.sim.reference import RefSample

from reference_dynamics import assert_batch_equals_alone, puma_context

#: The families with the ki option (their registry rows declare it).
FAMILIES = tuple(f.type for f in REGISTERED if "ki" in f.gain_keys)


@pytest.fixture(scope="module")
def paper():
    from gtctlc import build_experiment

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_experiment("paper")


def with_ki(ctrl, **given):
    """The paper's controller with the automatic ki and ki_band (B6) on top of its gains."""
    ctx, _ = puma_context()
    gains = ctrl.gains()
    auto = integral_gains(type(ctrl).__name__, gains, ctx).gains
    return ctrl.rebuild({**gains, **{k: v.tolist() for k, v in auto.items()},
                         "effort_limits": ctx.facts.effort_limits.tolist(), **given})


@pytest.mark.parametrize("name", FAMILIES)
def test_ki_zero_gives_the_papers_torques_bit_for_bit(paper, name):
    ctrl = paper.controller(name)
    assert "ki" not in ctrl.gains() and "ki_band" not in ctrl.gains()
    zero = ctrl.rebuild({**ctrl.gains(), "ki": 0.0})
    assert zero.gains()["ki"] == [0.0] * 3 and zero.gains()["ki_band"] == [np.inf] * 3
    s = SimulationSettings(duration=1.0)
    a = simulate(paper.robot, ctrl, paper.reference, s)
    b = simulate(paper.robot, zero, paper.reference, s)
    assert np.array_equal(a.tau_cmd, b.tau_cmd) and np.array_equal(a.q, b.q)


class ElementIntegral:
    """z per joint of one member, held where |e| > band or the torque saturates in e's
    direction; the law's memoryless part from the controller without ki."""

    def __init__(self, base, ki, band, limits, dt):
        self.base, self.dt = base, dt
        self.ki, self.band, self.limits = (np.broadcast_to(np.asarray(x, float), (base.n,))
                                           for x in (ki, band, limits))
        self.z = np.zeros(base.n)

    def torque(self, q, v, qd, vd, ad):
        e, de = qd - q, vd - v
        name = type(self.base).__name__
        iz = self.ki * self.z
        if name == "FSMC":
            tau = self.base.law(de + self.base.lam * e + iz)
        elif name == "GTFSMC":
            a = self.base.alpha(de + self.base.lam * e)
            tau = self.base.law(de + a * self.base.lam * e + iz)
        elif name == "CTLC":
            tau = self.base.law(self.base.linear_part(e, de, ad + iz))
        else:
            a = self.base.alpha(self.base.linear_part(e, de, ad))
            tau = self.base.law(self.base.linear_part(e, de, ad + iz, a, a))
        for j in range(self.base.n):
            held = abs(e[j]) > self.band[j] or (abs(tau[j]) >= self.limits[j]
                                                and e[j] * tau[j] > 0)
            if not held:
                self.z[j] += self.dt * e[j]
        return tau


@pytest.mark.parametrize("name", FAMILIES)
def test_the_integral_with_conditional_integration_against_a_per_element_one(paper, name, rng):
    """Random states and references, tight effort limits and a band: every hold case."""
    base = paper.controller(name)
    gains = [dict(ki=[3.0, 0.0, 8.0], ki_band=[0.5, np.inf, 0.8]), dict(ki=2.0, ki_band=0.6)]
    limits = [20.0, 40.0, 15.0]
    law = type(base).stack([base.rebuild({**base.gains(), **g, "effort_limits": limits})
                            for g in gains])
    elements = [ElementIntegral(base, g["ki"], g["ki_band"], limits, 1e-3) for g in gains]
    held = {"band": 0, "saturation": 0, "integrated": 0}
    q, v = rng.uniform(-1, 1, (2, 2, 3))
    for k in range(60):
        ref = RefSample(*rng.uniform(-1, 1, (3, 2, 3)))
        tau = law.torque(k * 1e-3, q, v, ref)
        for b, element in enumerate(elements):
            before = element.z.copy()
            np.testing.assert_allclose(tau[b], element.torque(q[b], v[b], ref.q[b], ref.v[b],
                                                              ref.a[b]), rtol=0, atol=1e-9)
            np.testing.assert_allclose(law.integral.z[b], element.z, rtol=0, atol=1e-12)
            e = ref.q[b] - q[b]
            moved = element.z != before
            held["integrated"] += int(moved.sum())
            held["band"] += int(np.sum(np.abs(e) > element.band))
            held["saturation"] += int(np.sum((np.abs(tau[b]) >= limits) & (e * tau[b] > 0)
                                             & (np.abs(e) <= element.band)))
        q, v = q + 1e-3 * v, v + rng.normal(0, 0.05, (2, 3))
    assert all(count > 10 for count in held.values()), held


@pytest.mark.parametrize("name", FAMILIES)
def test_a_single_run_integrates_with_the_same_bits_as_a_batch(paper, name, rng):
    """A single run's integral is updated on Python floats, a batch's on arrays (5
    members: 15 inputs, past every law's float path): the same torques and z bit for bit
    through every hold case (each seen alone), and a NaN error held the same way."""
    base = paper.controller(name)
    limits = np.array([20.0, 40.0, 400.0])  # joint 3 rarely saturates: its band holds alone
    law = base.rebuild({**base.gains(), "ki": [3.0, 0.0, 8.0], "ki_band": [0.5, np.inf, 0.8],
                        "effort_limits": limits.tolist()})
    alone, batch = type(law).stack([law]), type(law).stack([law] * 5)
    seen = {"band alone": 0, "saturation alone": 0, "integrated": 0}
    q, v = rng.uniform(-1, 1, (2, 1, 3))
    for k in range(120):
        ref = RefSample(q + rng.uniform(-1, 1, (1, 3)) * rng.choice([0.02, 0.2, 1.0]),
                        v + rng.uniform(-0.1, 0.1, (1, 3)), rng.uniform(-1, 1, (1, 3)))
        if k == 119:
            q[0, 1] = np.nan  # a diverged state: e = NaN is held, z_j + dt·NaN·0 = NaN
        one = alone.torque(k * 1e-3, q, v, ref)
        two = batch.torque(k * 1e-3, *(np.repeat(x, 5, axis=0) for x in (q, v)),
                           RefSample(*(np.repeat(x, 5, axis=0) for x in ref)))
        assert np.array_equal(one[0], two[0], equal_nan=True)
        assert np.array_equal(two[0], two[1], equal_nan=True)
        assert np.array_equal(alone.integral.z[0], batch.integral.z[0], equal_nan=True)
        e, tau = (ref.q - q)[0], one[0]
        outside = np.abs(e) > law.integral.band
        saturating = (np.abs(tau) >= limits) & (e * tau > 0)
        seen["band alone"] += int(np.sum(outside & ~saturating))
        seen["saturation alone"] += int(np.sum(saturating & ~outside))
        seen["integrated"] += int(np.sum(~outside & ~saturating & (law.integral.ki > 0)))
    assert all(count > 5 for count in seen.values()), seen
    assert np.isnan(alone.integral.z[0, 1]) and not np.isnan(alone.integral.z[0, [0, 2]]).any()


@pytest.mark.parametrize("name", FAMILIES)
def test_with_the_automatic_ki_the_puma_step_settles_without_the_offset(paper, name):
    """The paper's laws must hold gravity with an error: 0.0200 rad on joint 2 (predicted by
    the static-offset solver, paper.toml's R7). With ki (B6: the integral's pole near
    −ω/4, band 10 % of the step) the 10 s step ends with |e_ss| ≤ 1e-4 rad on every
    joint, and its overshoot stays under 8 % (no windup: without the band it is 20-34 %)."""
    ctrl = paper.controller(name)
    offset = static_offset(ctrl, paper.reference.final, paper.robot.gravity)
    assert offset[1] == pytest.approx(0.0200, abs=2e-4)
    tr = simulate(paper.robot, with_ki(ctrl), paper.reference, SimulationSettings())
    for j, rec in enumerate(trace_metrics(tr)):
        assert abs(rec["steady_state_error_rad"]) <= 1e-4, (j, rec["steady_state_error_rad"])
        assert rec["overshoot_pct"] < 8.0
        assert rec["saturation_pct"] == 0.0


@pytest.mark.parametrize("name", ["CTLC", "GTCTLC"])
def test_the_integral_removes_the_offset_of_the_papers_model_error_too(paper, name):
    """The paper's model error (joints 2-3 ×1.2, 2 kg at the wrist) leaves CTLC and GTCTLC
    0.066 and 0.085 rad off on joint 3 (beyond the offsets the rules predicted on the
    nominal arm, within the band's 10 %): with ki, |e_ss| ≤ 1e-4 rad."""
    plant, ctrl = paper.plant("model_error"), paper.controller(name)
    without = simulate(plant, ctrl, paper.reference, SimulationSettings(duration=3.0))
    assert 0.05 < abs(without.e[-1, 2]) < 0.1
    tr = simulate(plant, with_ki(ctrl), paper.reference, SimulationSettings())
    assert all(abs(rec["steady_state_error_rad"]) <= 1e-4 for rec in trace_metrics(tr))


def test_without_the_band_the_integral_winds_up_over_the_transient(paper):
    tr = simulate(paper.robot, with_ki(paper.controller("FSMC"), ki_band=np.inf),
                  paper.reference, SimulationSettings(duration=3.0))
    assert max(rec["overshoot_pct"] for rec in trace_metrics(tr)) > 15.0


def test_members_with_and_without_ki_share_a_batch(paper):
    ctrl = paper.controller("CTLC")
    members = [ctrl, with_ki(ctrl), ctrl.rebuild({**ctrl.gains(), "kp": [30.0, 30.0, 90.0]})]
    assert_batch_equals_alone(paper.robot, members)
    other = with_ki(ctrl, effort_limits=[1.0, 2.0, 3.0])
    with pytest.raises(ArgumentError, match="differ in their integral term's effort limits"):
        type(ctrl).stack([with_ki(ctrl), other])


@pytest.mark.parametrize("stacked", [False, True], ids=["arrays", "floats"])
def test_the_integral_restarts_with_every_run(paper, stacked):
    """A run's integral starts at 0 (the stacked law of one member: the float path)."""
    law = with_ki(paper.controller("FSMC"))
    if stacked:
        law = type(law).stack([law])
    q = paper.home[None, :]
    assert law.on_floats(q, RefSample(q, q, q)) == stacked
    ref = RefSample(q + 0.01, 0 * q, 0 * q)
    first = [law.torque(k * 1e-3, q, 0 * q, ref) for k in range(5)]
    law.reset()
    again = [law.torque(k * 1e-3, q, 0 * q, ref) for k in range(5)]
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    assert not np.array_equal(first[0], first[4])  # z moved the torque
    with pytest.raises(ArgumentError, match=r"not after its previous call .* without reset"):
        law.torque(0.0, q, 0 * q, ref)  # t = 0 again without a reset: not a new run
    assert np.array_equal(first_sample_torque(law, 0.0, q, 0 * q, ref), first[0])


@pytest.mark.parametrize("kwargs, match", [
    (dict(ki_band=0.1), r"F: ki_band = 0.1 is given without ki"),
    (dict(ki=-1.0), r"F ki \[1/s²\] .* ≥ 0"),
    (dict(ki=1.0, ki_band=0.0), r"F ki_band \[rad\] = 0.0: expected numbers > 0"),
    (dict(ki=1.0, effort_limits=[1.0, 0.0, 1.0]), r"F effort_limits \[N·m\]"),
    (dict(ki=1.0, control_dt=-1.0), r"F control_dt = -1.0"),
])
def test_bad_integral_settings(kwargs, match):
    with pytest.raises(GainError, match=match):
        FSMC(3, name="F", **kwargs)
    if "ki" in kwargs:
        with pytest.raises(GainError):
            CTLC(3, [1.0, 1.0, 1.0], name="F", **kwargs)


@pytest.mark.parametrize("value, match", [
    ("wide", r"b = 'wide': expected numbers > 0 \(inf: no band\), a scalar or 3 values"),
    ([1.0, [2.0, 3.0], 4.0], r"expected numbers > 0"),
    (True, r"b = True: expected numbers > 0"),
    (None, r"b = None: expected numbers > 0"),
    (float("nan"), r"b = nan"),
    (0.0, r"b = 0.0"),
    ([1.0, 2.0], r"b has 2 values; expected a scalar or 3 values"),
])
def test_bad_bands(value, match):
    with pytest.raises(GainError, match=match):
        band_vector(value, 3, "b")


def test_a_band_may_be_infinite_per_joint_and_per_member():
    np.testing.assert_array_equal(band_vector(np.inf, 3, "b"), [np.inf] * 3)
    rows = band_vector([[0.1, np.inf, 2.0], [np.inf, 1.0, 1.0]], 3, "b")
    np.testing.assert_array_equal(rows, [[0.1, np.inf, 2.0], [np.inf, 1.0, 1.0]])
    assert not rows.flags.writeable


@pytest.mark.parametrize("limits", [[[1.0, 2.0, 3.0]], [[1.0, 2.0, 3.0], [1.0, 0.5, 3.0]]])
def test_limits_as_rows_hold_per_element(limits):
    """Effort limits given as rows, one (1, n) or one per member (B, n): every member's z
    holds where its own |τ| ≥ τ_max and e·τ > 0, and integrates elsewhere."""
    from gtctlc.controllers.integral import IntegralTerm

    term = IntegralTerm(1.0, 3, limits, 1e-3, "X", "1/s²")
    rows = len(limits)
    e = np.tile([0.01, -0.02, 0.5], (rows, 1))
    tau = np.tile([2.0, -1.0, 0.5], (rows, 1))
    term.term(0.0, e)
    term.update(e, tau)
    expected = [[0.0 if abs(tau[b, j]) >= limits[b][j] and e[b, j] * tau[b, j] > 0
                 else 1e-3 * e[b, j] for j in range(3)] for b in range(rows)]
    np.testing.assert_array_equal(term.z, expected)


@pytest.mark.parametrize("rows", [None, 1, 2], ids=["(n,) gains", "(1, n) gains",
                                                    "(2, n) gains"])
@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")  # inf · 0
def test_the_update_on_floats_holds_at_the_edges_as_the_arrays_do(rows):
    """update_floats (the fuzzy laws' float path) and term_floats against update and term
    on arrays and a per-element rule written here, on errors and torques at the edges
    (|e| = band, |τ| = τ_max), beside them, ±0, NaN and ±inf; bands and limits per member
    and joint."""
    from gtctlc.controllers.integral import IntegralTerm

    B = 2 if rows == 2 else 1
    per_member = np.array([[1.0], [2.0]]) if rows == 2 else 1.0
    band = np.asarray([0.25, 0.5, np.inf]) * per_member
    limits = np.asarray([30.0, 60.0, 15.0]) / per_member
    if rows == 1:
        band, limits = band[None], limits[None]
    b_, l_ = np.broadcast_to(band, (B, 3)), np.broadcast_to(limits, (B, 3))
    rng = np.random.default_rng(5)
    on_floats, on_arrays = (IntegralTerm([2.0, 0.0, 5.0], 3, limits, 1e-3, "X", "1/s²", band)
                            for _ in range(2))
    assert on_floats.on_floats((B, 3)) and not on_floats.on_floats((B + 1, 3))
    by_hand = np.zeros((B, 3))
    seen = {"|e| = band": 0, "|τ| = τ_max": 0}
    for k in range(400):
        sign, factor = rng.choice([-1.0, 1.0], (2, B, 3)), rng.choice([0.5, 1.0, 2.0], (2, B, 3))
        e = np.where(np.isinf(b_), rng.normal(0.0, 3.0, (B, 3)), sign[0] * factor[0] * b_)
        tau = sign[1] * factor[1] * l_
        if k % 5 == 0:
            e.flat[rng.integers(e.size)] = rng.choice([0.0, -0.0, np.nan, np.inf, -np.inf])
            tau.flat[rng.integers(e.size)] = rng.choice([0.0, -0.0, np.nan, np.inf])
        t = k * 1e-3
        np.testing.assert_array_equal(on_floats.term_floats(t, e.shape),
                                      on_arrays.term(t, e).ravel())
        on_floats.update_floats(e.ravel().tolist(), tau.ravel().tolist())
        with np.errstate(invalid="ignore"):
            if B == 1:  # update's own float route for one member: the arrays here
                keep = (np.abs(e) <= band) & ((np.abs(tau) < limits) | (e * tau <= 0))
                on_arrays.z += keep * (1e-3 * e)
            else:
                on_arrays.update(e, tau)
        for b, j in np.ndindex(B, 3):
            e_j, t_j = float(e[b, j]), float(tau[b, j])
            # integrates within the band where τ is below its limit or pulls back (so a
            # NaN error or torque holds: z + (dt·e)·0, NaN for e NaN or ±inf)
            keep = abs(e_j) <= b_[b, j] and (abs(t_j) < l_[b, j] or e_j * t_j <= 0)
            by_hand[b, j] += 1e-3 * e_j * (1.0 if keep else 0.0)
        seen["|e| = band"] += int(np.sum(np.abs(e) == b_))
        seen["|τ| = τ_max"] += int(np.sum((np.abs(tau) == l_) & (np.abs(e) <= b_)))
        for z in (on_arrays.z, by_hand):
            np.testing.assert_array_equal(on_floats.z.reshape(B, 3), z)
            number = ~np.isnan(z)
            assert np.array_equal(np.signbit(on_floats.z.reshape(B, 3)[number]),
                                  np.signbit(z[number]))
    assert all(count > 50 for count in seen.values()), seen
