"""The stateful-law contract: a run starts at ``reset()``, one call per control period.

A law with memory (an integral, an adaptive gain, parameter estimates) keeps one row of
state per member of the batch, (B, …) arrays inside the controller
(:mod:`gtctlc.controllers.base` states the contract). The engine calls ``reset()``
explicitly at the start of every run (:meth:`gtctlc.sim.batch_laws.BatchLaws.reset`),
then ``torque`` once per control period, at t_k = t_0 + k·control_dt; the law
initialises its state at the first call after the reset and updates it once per call by
explicit Euler at ``control_dt``.

:class:`RunClock` is that bookkeeping, shared by every stateful law: the first call
after :meth:`RunClock.clear` (what ``reset()`` calls) starts a run, and only it. Every
other call must come exactly one control period after the previous one: a law built for
1 ms that is called every 2 ms would integrate its state at the wrong rate, and a call
at the same time again (or earlier) without a reset would carry one run's state into
another; both say so. A probe of a law outside a run (the static-offset solver, the
torque-demand check: the torque at a run's first sample in some state) goes through
:func:`first_sample_torque`, which resets the law before and after.

A Trace records what the plant saw, not the law's memory; :func:`replay` recovers it (an
adaptive law's estimates over a run, to plot them) by calling a fresh copy of the law on
the trace's samples, and checks that it commands the recorded torques bit for bit.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NoReturn

import numpy as np

from gtctlc.checks import number
from gtctlc.errors import ArgumentError, GainError, ShapeError
from gtctlc.sim.reference import RefSample

if TYPE_CHECKING:
    from gtctlc.controllers.base import Controller
    from gtctlc.sim.reference import Reference
    from gtctlc.sim.trace import Trace

__all__ = ["RunClock", "control_period", "first_sample_torque", "replay"]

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
        self._tolerance = SPACING_TOLERANCE * self.dt
        self.what = what
        self._last: float | None = None
        self._shape: tuple[int, ...] | None = None

    def clear(self) -> None:
        """Forget the run: the next call starts one."""
        self._last = None
        self._shape = None

    def starts(self, t: float, shape: tuple[int, ...]) -> bool:
        """Whether the call at time t [s] on a state of ``shape`` (B, n) starts a run: the
        first call after :meth:`clear`, and only it.

        Raises:
            ArgumentError: t is not after the previous call (a new run without a reset),
                or later but not by control_dt.
            ShapeError: a call within a run with another number of members or joints.
        """
        last = self._last
        if last is None:
            self._last, self._shape = float(t), shape
            return True
        if abs((t - last) - self.dt) <= self._tolerance and shape == self._shape:
            self._last = float(t)  # the next call of the run
            return False
        self._refuse(t, last, shape)

    def _refuse(self, t: float, last: float, shape: tuple[int, ...]) -> NoReturn:
        """Raise what is wrong with a call at t [s] after one at ``last`` on ``shape``."""
        if t <= last:
            raise ArgumentError(
                f"{self.what} was called at t = {t:.9g} s, not after its previous call at "
                f"{last:.9g} s, without reset(): a new run starts with reset() (the engine "
                "calls it; a probe outside a run uses run_state.first_sample_torque)")
        if abs((t - last) - self.dt) > self._tolerance:
            raise ArgumentError(
                f"{self.what} was built for control_dt = {self.dt:g} s, but was called at "
                f"t = {t:.9g} s, {t - last:.6g} s after its previous call at {last:.9g} s: "
                "a stateful law integrates its state once per control period; build it "
                "with the simulation's control_dt")
        raise ShapeError(
            f"{self.what}: its state holds shape {self._shape} in this run, but it was "
            f"called at t = {t:.9g} s on a state of shape {shape}; call reset() "
            "before a run with another batch")


def first_sample_torque(controller: Controller, t: float, q: np.ndarray, v: np.ndarray,
                        ref: RefSample) -> np.ndarray:
    """The torque [N·m] a law commands at the first sample of a run in this state.

    A stateless evaluation for probes outside a run (the static-offset solver, the
    torque-demand check): the law is reset before the call, so it starts a run there
    (an integral at 0, estimates at their nominal values), and reset after it, so that
    neither the probe's state nor its clock reaches the next run. A stateless law is
    simply called.

    Args:
        controller: Any controller.
        t: The sample time [s].
        q, v: The state (B, n) [rad, rad/s].
        ref: The reference sample.
    """
    controller.reset()
    try:
        return controller.torque(t, q, v, ref)
    finally:
        controller.reset()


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
        tau = law.torque(t, trace.q_meas[row], trace.v_meas[row],  # what the law saw
                         RefSample(ref.q[row], ref.v[row], ref.a[row]))
        if not np.array_equal(np.asarray(tau).reshape(-1), trace.tau_cmd[k]):
            raise ArgumentError(
                f"replaying {controller.name} on the trace of {trace.controller!r}: its "
                f"torque at t = {t:.6g} s differs from the recorded one; replay the run's "
                "own controller and reference")
        states.append(np.array(getattr(law, state))[0])
    return np.array(states)
