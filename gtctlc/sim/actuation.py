"""What a batch's commanded torques become: delay, lag, torque–speed envelope, ripple.

Member b's actuator (its :class:`~gtctlc.sim.realism.Actuation`, see there):

* the command saturated at the effort limit is queued for d_a samples: the torque due
  at t_k is the command of t_{k−d_a} (the first command before that);
* with a lag, τ_a follows it, τ̇_a = (u − τ_a)/T_a, as part of the plant's state;
* the torque acting is then bounded by the envelope, |τ| ≤ τ_max·max(0, 1 − |q̇|/ω_nl)
  (τ_max the effort limit; ``"motoring"``: only where τ drives the motion), and rippled,
  τ·(1 + r·sin(p·q + φ)); both are evaluated at every RK4 stage on its (q, q̇).

A member without actuation, or a joint without these parts, passes its torque on bit
for bit (the envelope's bound is then +inf, the ripple's factor exactly 1).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from gtctlc.errors import ConfigError
from gtctlc.sim.realism import Actuation, per_joint

__all__ = ["BatchActuation"]


class BatchActuation:
    """The actuators of B members.

    Args:
        specs: Each member's Actuation, or None (torque as commanded, at once).
        effort: Each member's effort limits τ_max, (B, n) [N·m] (inf where none).
        names: The joints' names (for messages).

    Raises:
        ConfigError: a per-joint value of the wrong length, an envelope on a joint
            without an effort limit.
    """

    def __init__(self, specs: Sequence[Actuation | None], effort: np.ndarray,
                 names: Sequence[str]) -> None:
        B, n = effort.shape
        a = [spec or Actuation() for spec in specs]
        self.delay = np.array([x.delay_samples for x in a], dtype=np.intp)
        lag = np.array([[0.0 if x.lag is None else 1.0 / x.lag] for x in a])
        self.inv_lag = np.repeat(lag, n, axis=1)  # 1/T_a, 0 without a lag
        self.lagged = self.inv_lag > 0
        speed = np.array([np.full(n, np.inf) if x.no_load_speed is None else per_joint(
            x.no_load_speed, n, "realism actuation.no_load_speed", names, "positive")
            for x in a]).reshape(B, n)
        self.bounded = np.isfinite(speed)
        if np.any(self.bounded & ~np.isfinite(effort)):
            b, j = np.argwhere(self.bounded & ~np.isfinite(effort))[0]
            raise ConfigError(f"realism actuation.no_load_speed on joint {names[j]!r}: the "
                              "torque–speed envelope needs the joint's effort limit (the URDF "
                              "gives none; set robot.effort_limits)")
        self.inv_speed = np.where(self.bounded, 1.0 / speed, 0.0)  # 1/ω_nl
        self.tau_max = np.where(self.bounded, effort, np.inf)
        self.motoring = np.repeat([[x.envelope == "motoring"] for x in a], n, axis=1)
        self.ripple = np.repeat([[x.ripple] for x in a], n, axis=1)
        self.periods = np.array([per_joint(x.ripple_periods, n, "ripple_periods", names)
                                 for x in a]).reshape(B, n)
        self.phase = np.array([per_joint(x.ripple_phase, n, "ripple_phase", names)
                               for x in a]).reshape(B, n)

    @property
    def shapes(self) -> bool:
        """Whether the torque acting differs from the torque due anywhere (an envelope or
        a ripple; the lag is the plant's state)."""
        return bool(self.bounded.any() or self.ripple.any())

    def queue(self, sat: np.ndarray, due: np.ndarray) -> Callable[[int], None]:
        """``enqueue(k)``: the saturated command of sample k (``sat``, (B, n)) queued, and
        ``due`` set to each member's command of sample k − d_a (at k = 0 the queue is
        filled with the first command)."""
        depth = int(self.delay.max()) + 1
        if depth == 1:
            return lambda k: np.copyto(due, sat)
        ring = np.empty((depth, *sat.shape))
        uniform = bool(np.all(self.delay == self.delay[0]))
        d, delay, members = int(self.delay[0]), self.delay, np.arange(self.delay.size)

        def enqueue(k: int) -> None:
            if k == 0:
                ring[...] = sat
            else:
                np.copyto(ring[k % depth], sat)
            if uniform:
                np.copyto(due, ring[(k - d) % depth])
            else:
                due[...] = ring[(k - delay) % depth, members]

        return enqueue

    def bind(self, q: np.ndarray, v: np.ndarray, base: np.ndarray, out: np.ndarray,
             clipped: np.ndarray | None = None) -> Callable[[], None]:
        """A call with no arguments writing the torque acting, from the torque ``base``
        (the lag's τ_a or the command due) at (q, q̇), into ``out`` (all (B, n) fixed
        buffers); with ``clipped`` (bool (B, n)), also where the envelope bounded it."""
        bounded, rippled = bool(self.bounded.any()), bool(self.ripple.any())
        tau_max, inv_speed, motoring = self.tau_max, self.inv_speed, self.motoring
        r, p, phase = self.ripple, self.periods, self.phase
        bound, upper, lower, s = (np.empty_like(out) for _ in range(4))
        not_forward, not_backward = np.empty(out.shape, bool), np.empty(out.shape, bool)
        one, zero = np.ones(()), np.zeros(())
        multiply, copyto = np.multiply, np.copyto

        def acting() -> None:
            if bounded:
                np.abs(v, s)
                multiply(s, inv_speed, s)
                np.subtract(one, s, s)
                np.maximum(s, zero, out=s)
                multiply(tau_max, s, bound)        # τ_max·max(0, 1 − |q̇|/ω_nl)
                copyto(upper, bound)
                np.negative(bound, lower)
                # "motoring": a torque against the motion (braking) keeps τ_max
                np.less_equal(v, zero, not_forward)
                np.logical_and(not_forward, motoring, not_forward)
                np.greater_equal(v, zero, not_backward)
                np.logical_and(not_backward, motoring, not_backward)
                copyto(upper, tau_max, where=not_forward)
                np.negative(tau_max, s)
                copyto(lower, s, where=not_backward)
                np.minimum(base, upper, out=out)
                np.maximum(out, lower, out=out)
                if clipped is not None:
                    np.not_equal(out, base, clipped)
            elif out is not base:
                copyto(out, base)
            if rippled:
                multiply(p, q, s)
                np.add(s, phase, s)
                np.sin(s, s)
                multiply(r, s, s)
                np.add(one, s, s)
                multiply(out, s, out)              # τ·(1 + r·sin(p·q + φ))

        return acting
