"""RunClock: which call starts a run, the spacing of the calls; replay of a law's state."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.controllers.run_state import RunClock, control_period, first_sample_torque, replay
from gtctlc.errors import ArgumentError, GainError, ShapeError


def test_only_the_first_call_after_clear_starts_a_run():
    clock = RunClock(1e-3, "ISMC")
    assert clock.starts(0.0, (2, 3))
    assert not clock.starts(1e-3, (2, 3))
    assert not clock.starts(2e-3, (2, 3))
    clock.clear()
    assert clock.starts(7.0, (5, 3))  # any time, any batch after a reset
    assert not clock.starts(7.001, (5, 3))


@pytest.mark.parametrize("t", [2e-3, 1e-3, 0.0])
def test_a_call_not_after_the_last_without_a_reset_is_an_error(t):
    """The same time again, or earlier: a new run that did not reset its law."""
    clock = RunClock(1e-3, "ISMC")
    clock.starts(0.0, (1, 3))
    clock.starts(1e-3, (1, 3))
    clock.starts(2e-3, (1, 3))
    with pytest.raises(ArgumentError, match=r"ISMC was called at t = .*, not after its "
                                            r"previous call at 0.002 s, without reset\(\)"):
        clock.starts(t, (1, 3))
    assert not clock.starts(3e-3, (1, 3))  # the failed call did not move the clock


def test_calls_k_periods_apart_over_a_long_run_keep_their_spacing():
    clock = RunClock(1e-3, "ASMC")
    times = np.arange(100001) * 1e-3  # the engine's grid over 100 s
    assert clock.starts(float(times[0]), (1, 3))
    assert not any(clock.starts(float(t), (1, 3)) for t in times[1:])


@pytest.mark.parametrize("t", [2e-3, 1.5e-3, 1e-3 + 1e-8])
def test_a_call_not_one_period_after_the_last_is_an_error(t):
    clock = RunClock(1e-3, "STSMC")
    clock.starts(0.0, (1, 3))
    with pytest.raises(ArgumentError, match=r"STSMC was built for control_dt = 0.001 s, but "
                                            r"was called at t = .* after its previous call"):
        clock.starts(t, (1, 3))
    assert not clock.starts(1e-3, (1, 3))  # the failed call did not move the clock


def test_a_call_within_a_run_on_another_shape_is_an_error():
    clock = RunClock(1e-3, "APBC")
    clock.starts(0.0, (4, 3))
    with pytest.raises(ShapeError, match=r"APBC: its state holds shape \(4, 3\) .* shape "
                                         r"\(2, 3\)"):
        clock.starts(1e-3, (2, 3))


@pytest.mark.parametrize("bad", [0.0, -1e-3, float("nan"), float("inf"), "1ms", True, None])
def test_control_dt_must_be_a_positive_number(bad):
    with pytest.raises(GainError, match=r"ISMC control_dt = .*: expected a finite number > 0 s"):
        control_period(bad, "ISMC")
    with pytest.raises(GainError):
        RunClock(bad, "ISMC")


def test_replay_refuses_a_trace_its_controller_did_not_make(puma):
    from gtctlc.controllers.asmc import ASMC
    from gtctlc.sim import SimulationSettings, Step, simulate

    ref = Step(np.array([-0.5, -0.5, -1.0]), 0.2)
    law = ASMC(puma)
    tr = simulate(puma, law, ref, SimulationSettings(duration=0.05))
    k_hat = replay(law, tr, ref, "k_hat")
    assert k_hat.shape == (51, 3)
    assert np.all(k_hat >= law.k_min) and np.all(k_hat <= law.k_max)
    with pytest.raises(ArgumentError, match="differs from the recorded one"):
        replay(law.with_gains(lam=1.0), tr, ref, "k_hat")


def _stateful_laws():
    """Two members of each stateful family (own gains), FSMC and CTLC with ki among them."""
    from test_integral import with_ki  # the automatic ki on the paper's laws

    from gtctlc import build_experiment
    from gtctlc.controllers.apbc import APBC
    from gtctlc.controllers.asmc import ASMC
    from gtctlc.controllers.ismc import ISMC
    from gtctlc.controllers.stsmc import STSMC

    paper = build_experiment("paper")
    arm = paper.robot
    laws = [ISMC(arm), ISMC(arm, lam=[4.0, 6.0, 9.0]), STSMC(arm),
            STSMC(arm, k1=[3.0, 4.0, 9.0]), ASMC(arm), ASMC(arm, gamma=[50.0, 80.0, 40.0]),
            APBC(arm, gamma=1e-2), APBC(arm, lam=[3.0, 4.0, 6.0], gamma=5e-2)]
    laws += [with_ki(paper.controller(name)) for name in ("FSMC", "CTLC")]
    return laws, paper.robot


@pytest.mark.parametrize("order", ["families together", "interleaved"])
def test_a_batch_mixing_stateful_families_equals_each_run_alone(order):
    """ISMC, STSMC, ASMC, APBC (two members each, own gains) and FSMC, CTLC with ki in one
    batch, with a stateless CTC among them and per-member start poses: each member's
    torques and motion are its run alone, bit for bit, and a second batch repeats the first
    (the engine resets every law at the start of a run)."""
    from gtctlc.controllers.ctc import CTC
    from gtctlc.sim import SimulationSettings, Step, simulate, simulate_batch

    laws, robot = _stateful_laws()
    laws.append(CTC(robot))
    rng = np.random.default_rng(27)
    order_ = np.arange(len(laws)) if order == "families together" else rng.permutation(len(laws))
    laws = [laws[i] for i in order_]
    q0 = np.zeros(3) + rng.uniform(-0.05, 0.05, (len(laws), 3))
    ref, s = Step(np.array([-0.5, -0.5, -1.0]), 0.5), SimulationSettings(duration=0.3)
    first = simulate_batch(robot, laws, ref, s, q0=q0)
    again = simulate_batch(robot, laws, ref, s, q0=q0)
    assert not first.diverged
    for b, law in enumerate(laws):
        alone = simulate(robot, law, ref, s, q0=q0[b])
        for run in (first, again):
            assert np.array_equal(run.trace(b).tau_cmd, alone.tau_cmd), law.name
            assert np.array_equal(run.trace(b).q, alone.q), law.name


def test_a_probe_starts_a_run_and_leaves_the_law_reset(puma):
    """first_sample_torque: the torque of a run's first sample, whatever the law did before,
    and the next run starts clean (its first call may come at any time)."""
    from gtctlc.controllers.ismc import ISMC
    from gtctlc.sim.reference import RefSample

    law = ISMC(puma)
    q = np.array([[0.1, -0.2, 0.3]])
    ref = RefSample(q + 0.05, 0 * q, 0 * q)
    law.reset()
    fresh = law.torque(0.0, q, 0 * q, ref)
    moved = [law.torque(k * 1e-3, q, 0 * q, ref) for k in range(1, 50)]
    assert not np.array_equal(moved[-1], fresh)  # z moved the torque
    assert np.array_equal(first_sample_torque(law, 0.0, q, 0 * q, ref), fresh)
    assert law.z.shape == (0, 3)  # reset after the probe
    assert np.array_equal(law.torque(5.0, q, 0 * q, ref), fresh)  # a new run at t = 5
