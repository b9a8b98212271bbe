"""RunClock: which call starts a run, the spacing of the calls; replay of a law's state."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.controllers.run_state import RunClock, control_period, replay
from gtctlc.errors import ArgumentError, GainError, ShapeError


def test_the_first_call_and_a_call_not_after_the_last_start_a_run():
    clock = RunClock(1e-3, "ISMC")
    assert clock.starts(0.0, (2, 3))
    assert not clock.starts(1e-3, (2, 3))
    assert not clock.starts(2e-3, (2, 3))
    assert clock.starts(2e-3, (2, 3))  # the same time again: a probe, a new run
    assert not clock.starts(3e-3, (2, 3))
    assert clock.starts(0.0, (5, 3))  # back to 0 with another batch: a new run
    clock.clear()
    assert clock.starts(7.0, (5, 3))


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
