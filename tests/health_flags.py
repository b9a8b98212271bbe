"""Run-health flags for the shipped-config tests, as the gains research defined them.

A stand-in, written independently of gtctlc's own metrics, until the run-health module of
issue 10 lands (then the tests use that one). The definitions (research memo §6, its
``health.py``), each per joint and the run flagged if any joint raises it:

* saturated: the commanded torque beyond the effort limit on more than 5 % of the samples
  of some 2 s window ([0, 2), [2, 4), …; a remainder under 1 s joins the window before);
* chattering: after the joint's settling time (else the second half), the share of
  samples where Δτ changes sign, with |Δτ| > 1 % of the limit and no step of the held
  disturbance there, exceeds 0.10;
* unsettled (undisturbed runs): no settling time, or settling in the last 5 %;
* over_velocity: a peak speed over 5× the URDF limit, or over the limit on more than 50 %
  of some 2 s window.

Settling is stepinfo's: the first time after which |y − y_f| stays within 2 % of
|y_f − y₀|, y_f the mean of the last 5 % of the samples.
"""

from __future__ import annotations

import math

import numpy as np

SAT_PCT, WINDOW_S, CHAT_AMP, CHAT_SHARE, VEL_FACTOR, VEL_PCT = 5.0, 2.0, 0.01, 0.10, 5.0, 50.0


def settling_time(t: np.ndarray, y: np.ndarray) -> float:
    """stepinfo's settling time of one joint [s] (NaN if it never settles, or no step)."""
    tail = max(1, math.ceil(0.05 * t.size))
    y_f = float(np.mean(y[-tail:]))
    span = abs(y_f - y[0])
    if span == 0:
        return math.nan
    outside = np.flatnonzero(np.abs(y - y_f) > 0.02 * span)
    if outside.size == 0:
        return float(t[0])
    return math.nan if outside[-1] == t.size - 1 else float(t[outside[-1] + 1])


def _worst_window_pct(mask: np.ndarray, dt: float) -> np.ndarray:
    n = mask.shape[0]
    w = max(1, int(round(WINDOW_S / dt)))
    edges = [*range(0, n, w), n]
    if len(edges) > 2 and edges[-1] - edges[-2] < w // 2:
        edges.pop(-2)
    return np.max([100 * np.mean(mask[a:b], axis=0) for a, b in zip(edges[:-1], edges[1:],
                                                                     strict=True)], axis=0)


def _reversal_share(tau: np.ndarray, dist: np.ndarray, limit: float) -> float:
    d = np.diff(tau)
    if d.size < 3:
        return 0.0
    flips = d[1:] * d[:-1] < 0
    big = np.abs(d[1:]) > CHAT_AMP * limit
    kicked = dist[1:-1] != dist[:-2]
    return float(np.mean(flips & big & ~kicked))


def flags(trace, velocity_limits: np.ndarray, undisturbed: bool) -> list[str]:
    """The health flags of one run (an empty list: healthy)."""
    limits = np.asarray(trace.settings["effort_limits"], dtype=float)
    out = []
    beyond = np.abs(trace.tau_cmd) > limits * (1 + 1e-12)
    if np.any(_worst_window_pct(beyond, trace.dt) > SAT_PCT):
        out.append("saturated")
    late, chatter = False, False
    for j in range(trace.q.shape[1]):
        ts = settling_time(trace.t, trace.q[:, j])
        late |= not math.isfinite(ts) or ts > 0.95 * trace.t[-1]
        k0 = (trace.t.size // 2 if not math.isfinite(ts)
              else int(min(trace.t.size - 3, np.searchsorted(trace.t, ts))))
        share = _reversal_share(trace.tau[k0:, j], trace.tau_dist[k0:, j], limits[j])
        chatter |= share > CHAT_SHARE
    if chatter:
        out.append("chattering")
    if undisturbed and late:
        out.append("unsettled")
    vlim = np.asarray(velocity_limits, dtype=float)
    has = vlim > 0
    if np.any(has):
        speed = np.abs(trace.v[:, has])
        over = _worst_window_pct(speed > vlim[has], trace.dt)
        if np.any(speed.max(axis=0) > VEL_FACTOR * vlim[has]) or np.any(over > VEL_PCT):
            out.append("over_velocity")
    return out
