"""Absurd gains are config errors: a torque demand no arm could mean.

Every gain is checked to be a finite positive number when the controller is built; that
still admits ``kp = 1e300``, which validates, simulates, saturates on every sample and
would be reported like any other run. :func:`check_torque_demand` rejects such gains
before anything is simulated: it asks the controller for its torque in the states a run
starts from (the home pose at rest against the reference at its start and at its end)
and in the same states with a 1 rad/s velocity error on every joint (a speed any arm
here reaches), and raises when any joint's demand is not finite or exceeds
:data:`SANE_DEMAND_FACTOR` times its effort limit. Sound gains ask for at most about the
limit (paper.toml's peak at t = 0 is 95 % of it); the factor of 100 leaves room for any
deliberately aggressive tuning and still catches gains that are wrong by orders of
magnitude. A stateful law is probed at the first sample of a run
(:func:`~gtctlc.controllers.run_state.first_sample_torque`: reset before and after).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gtctlc.controllers.base import Controller
from gtctlc.controllers.run_state import first_sample_torque
from gtctlc.errors import GainError
from gtctlc.sim.reference import RefSample

__all__ = ["PROBE_VELOCITY", "SANE_DEMAND_FACTOR", "check_torque_demand"]

#: A demand beyond this multiple of the effort limit is a config error.
SANE_DEMAND_FACTOR = 100.0
#: The velocity error of the second probe state [rad/s].
PROBE_VELOCITY = 1.0


def check_torque_demand(ctrl: Controller, q0: np.ndarray, refs: Sequence[RefSample],
                        effort_limits: np.ndarray, joint_names: Sequence[str]) -> None:
    """Raise GainError if the controller's torque in a probe state is absurd.

    Args:
        ctrl: The controller, as built from its config entry.
        q0: The pose a run starts from [rad].
        refs: Reference samples to probe against (the start and the end of the run).
        effort_limits: τ_max per joint [N·m]; joints without a finite, positive limit are
            only checked for a finite demand.
        joint_names: For the message.

    Raises:
        GainError: naming the controller, the joint, the demand and the limit.
    """
    limits = np.asarray(effort_limits, dtype=float)
    bounded = np.isfinite(limits) & (limits > 0)
    q = np.array(q0, dtype=float).reshape(1, -1)  # a batch of one
    for sample in refs:
        ref = RefSample(*(np.asarray(x, dtype=float).reshape(1, -1) for x in sample))
        for dv in (0.0, PROBE_VELOCITY):
            v = ref.v - dv  # ė = dv on every joint
            tau = np.asarray(first_sample_torque(ctrl, 0.0, q, v, ref), dtype=float).reshape(-1)
            ratio = np.where(bounded, np.abs(tau) / np.where(bounded, limits, 1.0), 0.0)
            bad = ~np.isfinite(tau) | (ratio > SANE_DEMAND_FACTOR)
            if np.any(bad):
                j = int(np.flatnonzero(bad)[0])
                state = "at rest" if dv == 0 else f"with a {dv:g} rad/s velocity error"
                gains = ", ".join(f"{k} = {v}" for k, v in ctrl.gains().items() if k != "m_hat")
                raise GainError(
                    f"{ctrl.name}: gains {gains} ask for {tau[j]:.4g} N·m on joint "
                    f"{joint_names[j]!r} from the home pose {state}, "
                    + (f"{ratio[j]:.3g}× its effort limit {limits[j]:g} N·m; expected "
                       f"at most {SANE_DEMAND_FACTOR:g}× (absurd gains?)" if bounded[j]
                       and np.isfinite(tau[j]) else "not a finite torque (absurd gains?)"))
