"""What the controllers of a batch see: encoders, noise, a velocity estimate, a delay.

Member b's sensor at sample k (its :class:`~gtctlc.sim.realism.Sensing`, see there):

    q_meas = quantum·round((q + n_q)/quantum)            n_q ~ N(0, σ_q²)
    v_meas = q̇ + n_v                                     (velocity = "true")
           = y_k = a·y_{k−1} + (1 − a)·(q_meas,k − q_meas,k−1)/T    (velocity = "estimated")

and its controller at t_k sees the sensor's sample of t_{k−d_m} (of t_0 before that).
A member without sensing, or a joint without quantum or noise, sees the true value,
bit for bit. Each member's noises are drawn once, before the run, from its own seeded
streams (:func:`member_streams`), so that they depend neither on the batch nor on
the controller, and a shorter run sees the first samples of a longer one's.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from gtctlc.sim.realism import Sensing, per_joint

__all__ = ["BatchSensing", "member_streams"]

#: The random streams of a member, in this order (one child of its seed each).
STREAMS = ("position_noise", "velocity_noise", "jitter")


def member_streams(seed: int) -> dict[str, np.random.Generator]:
    """A member's independent random streams by part: children of ``SeedSequence(seed)``
    (enabling one part leaves the others' draws as they were)."""
    children = np.random.SeedSequence(seed).spawn(len(STREAMS))
    return {name: np.random.default_rng(c) for name, c in zip(STREAMS, children, strict=True)}


class BatchSensing:
    """The sensors of B members.

    Args:
        specs: Each member's Sensing, or None (the true state).
        n: Joints per member.
        names: The joints' names (for messages).
        control_dt: T [s].
        samples: N + 1, the samples of a run.
        streams: Each member's random streams (:func:`member_streams`).

    Raises:
        ConfigError: a per-joint value of the wrong length.
    """

    def __init__(self, specs: Sequence[Sensing | None], n: int, names: Sequence[str],
                 control_dt: float, samples: int,
                 streams: Sequence[dict[str, np.random.Generator]]) -> None:
        B = len(specs)
        s = [spec or Sensing() for spec in specs]
        self.quantum = np.array([x.quantum(n, names) for x in s]).reshape(B, n)
        self.quantised = self.quantum > 0
        sigma_q = np.array([per_joint(x.position_noise, n, "position_noise", names)
                            for x in s]).reshape(B, n)
        sigma_v = np.array([per_joint(x.velocity_noise, n, "velocity_noise", names)
                            for x in s]).reshape(B, n)
        self.noisy_q, self.noisy_v = sigma_q > 0, sigma_v > 0
        self.noise_q = _draws(sigma_q, samples, streams, "position_noise")
        self.noise_v = _draws(sigma_v, samples, streams, "velocity_noise")
        self.estimated = np.repeat([[x.velocity == "estimated"] for x in s], n, axis=1)
        cut = [x.velocity_cutoff for x in s]
        self.a = np.repeat([[0.0 if f is None else math.exp(-2 * math.pi * f * control_dt)]
                            for f in cut], n, axis=1)
        self.delay = np.array([x.delay_samples for x in s], dtype=np.intp)
        self.T = np.full((B, n), control_dt)

    def bind(self, x: np.ndarray, seen: np.ndarray) -> Callable[[int], None]:
        """A call ``measure(k)`` writing what each controller sees at sample k into
        ``seen`` (2, B, n) [rad, rad/s], from the true state ``x`` (2, B, n) at t_k.

        Called once per sample, k = 0, 1, … in order (the estimator and the delay keep
        what they need of the samples before).
        """
        B, n = x.shape[1:]
        depth = int(self.delay.max()) + 1
        ring = seen[None] if depth == 1 else np.empty((depth, 2, B, n))
        gather = _gather(self.delay, ring, seen)
        q, v = x
        moved_q = bool(self.quantised.any() or self.noisy_q.any())
        estimate = self._estimator(q) if self.estimated.any() else None
        noise_q, noise_v, noisy_q, noisy_v = self.noise_q, self.noise_v, self.noisy_q, \
            self.noisy_v
        quantum, quantised, tmp = self.quantum, self.quantised, np.empty((B, n))
        copyto = np.copyto

        def measure(k: int) -> None:
            qs, vs = ring[k % depth]
            copyto(qs, q)
            if moved_q:
                if noise_q is not None:
                    np.add(q, noise_q[k], out=qs, where=noisy_q)
                np.divide(qs, quantum, out=tmp, where=quantised)
                np.rint(tmp, out=tmp, where=quantised)
                np.multiply(tmp, quantum, out=qs, where=quantised)  # quantum·round(…/quantum)
            copyto(vs, v)
            if noise_v is not None:
                np.add(v, noise_v[k], out=vs, where=noisy_v)
            if estimate is not None:
                estimate(k, qs, vs)
            gather(k)

        return measure

    def _estimator(self, q: np.ndarray) -> Callable[[int, np.ndarray, np.ndarray], None]:
        """``estimate(k, q_meas, v_out)``: the backward difference of q_meas, low-passed,
        written into v_out where the member estimates its velocity."""
        previous, y, raw = np.empty_like(q), np.zeros_like(q), np.empty_like(q)
        a, b, T, mask = self.a, 1.0 - self.a, self.T, self.estimated
        multiply, copyto = np.multiply, np.copyto

        def estimate(k: int, qm: np.ndarray, out: np.ndarray) -> None:
            if k == 0:
                copyto(previous, qm)  # at rest: the first difference is 0
            np.subtract(qm, previous, raw)
            np.divide(raw, T, raw)                  # u_k = (q_meas,k − q_meas,k−1)/T
            copyto(previous, qm)
            multiply(a, y, y)
            multiply(b, raw, raw)
            np.add(y, raw, y)                       # y_k = a·y_{k−1} + (1 − a)·u_k
            copyto(out, y, where=mask)

        return estimate


def _draws(sigma: np.ndarray, samples: int, streams, part: str) -> np.ndarray | None:
    """(N+1, B, n) Gaussian draws of each member's σ from its own stream (zeros for a
    member without), or None when no member has any."""
    if not np.any(sigma):
        return None
    out = np.zeros((samples, *sigma.shape))
    for b, row in enumerate(sigma):
        if np.any(row):
            out[:, b] = streams[b][part].standard_normal((samples, row.size)) * row
    return out


def _gather(delay: np.ndarray, ring: np.ndarray, seen: np.ndarray) -> Callable[[int], None]:
    """``gather(k)``: each member's sample of t_{k−d_m} (t_0 before that) from the ring
    into ``seen``; nothing when the ring is ``seen`` itself (no delay)."""
    depth = ring.shape[0]
    if depth == 1:
        return lambda k: None
    if np.all(delay == delay[0]):
        d = int(delay[0])
        return lambda k: np.copyto(seen, ring[max(k - d, 0) % depth])
    members = np.arange(delay.size)
    by_member = seen.transpose(1, 0, 2)  # (B, 2, n) view

    def gather_each(k: int) -> None:
        by_member[...] = ring[np.maximum(k - delay, 0) % depth, :, members]

    return gather_each
