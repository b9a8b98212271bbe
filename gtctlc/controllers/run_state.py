"""When a stateful law's run starts, and that it is stepped once per control period.

A law with memory (an integral, an adaptive gain, parameter estimates) keeps one row of
state per member of the batch, (B, …) arrays inside the controller. The engine calls
``reset()`` before every run and then ``torque`` once per control period, at
t_k = k·control_dt; the law initialises its state at the first call of a run and
updates it once per call by explicit Euler at ``control_dt``.

:class:`RunClock` is that bookkeeping, shared by every stateful law: a call *starts a
run* when it is the first after :meth:`RunClock.clear`, or when its time is not after
the previous call's (a probe of the law at t = 0, as the static-offset solver and the
torque-demand check make, is then always the first sample of a run). Any other call must
come exactly one control period after the previous one: a law built for 1 ms that is
called every 2 ms would integrate its state at the wrong rate, and says so.

A Trace records what the plant saw, not the law's memory; :func:`replay` recovers it (an
adaptive law's estimates over a run, to plot them) by calling a fresh copy of the law on
the trace's samples, and checks that it commands the recorded torques bit for bit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from gtctlc.checks import number
from gtctlc.errors import ArgumentError, GainError, ShapeError
from gtctlc.sim.reference import RefSample

if TYPE_CHECKING:
    from gtctlc.controllers.base import Controller
    from gtctlc.sim.reference import Reference
    from gtctlc.sim.trace import Trace

__all__ = ["RunClock", "control_period", "replay"]

#: Relative tolerance on the spacing of two calls, t − t_prev = control_dt.
SPACING_TOLERANCE = 1e-6


def control_period(control_dt, what: str) -> float:
    """Validate a law's control period [s]: a finite number > 0 (GainError otherwise)."""
    return number(control_dt, f"{what} control_dt", error=GainError, sign="positive",
                  unit="s")


class RunClock:
    """The calls of one stateful law: which starts a run, and their spacing.

    Args:
        control_dt: The period the law integrates its state with [s], > 0.
        what: The law's name, for messages.
    """

    def __init__(self, control_dt, what: str) -> None:
        self.dt = control_period(control_dt, what)
        self.what = what
        self._last: float | None = None
        self._shape: tuple[int, ...] | None = None

    def clear(self) -> None:
        """Forget the run: the next call starts one."""
        self._last = None
        self._shape = None

    def starts(self, t: float, shape: tuple[int, ...]) -> bool:
        """Whether the call at time t [s] on a state of ``shape`` (B, n) starts a run.

        Raises:
            ArgumentError: t is later than the previous call, but not by control_dt.
            ShapeError: a call within a run with another number of members or joints.
        """
        last, self._last = self._last, float(t)
        if last is None or t <= last:
            self._shape = shape
            return True
        if abs((t - last) - self.dt) > SPACING_TOLERANCE * self.dt:
            self._last = last
            raise ArgumentError(
                f"{self.what} was built for control_dt = {self.dt:g} s, but was called at "
                f"t = {t:.9g} s, {t - last:.6g} s after its previous call at {last:.9g} s: "
                "a stateful law integrates its state once per control period; build it "
                "with the simulation's control_dt")
        if shape != self._shape:
            raise ShapeError(
                f"{self.what}: its state holds shape {self._shape} in this run, but it was "
                f"called at t = {t:.9g} s on a state of shape {shape}; call reset() "
                "before a run with another batch")
        return False


def replay(controller: Controller, trace: Trace, reference: Reference,
           state: str) -> np.ndarray:
    """A stateful law's state over a run, recovered from its Trace.

    Args:
        controller: The controller the run used (a copy of it is replayed, as the engine
            runs one).
        trace: The run's Trace (a run alone, as :func:`~gtctlc.sim.engine.simulate`
            gives it, or one member of a batch).
        reference: The run's reference (the Trace holds no q̈_d).
        state: The name of the state attribute, e.g. ``"theta"`` (APBC), ``"k_hat"``.

    Returns:
        The state after each sample's update, (N+1, …) (row k: the state the law holds
        from t_k + control_dt on; the first row of a batch of one).

    Raises:
        ArgumentError: the replayed torques differ from the Trace's (another controller,
            reference or plant than the run's).
    """
    law = type(controller).stack([controller])
    law.reset()
    ref = reference.evaluate(trace.t)
    states = []
    for k, t in enumerate(trace.t.tolist()):
        row = slice(k, k + 1)
        tau = law.torque(t, trace.q[row], trace.v[row],
                         RefSample(ref.q[row], ref.v[row], ref.a[row]))
        if not np.array_equal(np.asarray(tau).reshape(-1), trace.tau_cmd[k]):
            raise ArgumentError(
                f"replaying {controller.name} on the trace of {trace.controller!r}: its "
                f"torque at t = {t:.6g} s differs from the recorded one; replay the run's "
                "own controller and reference")
        states.append(np.array(getattr(law, state))[0])
    return np.array(states)
