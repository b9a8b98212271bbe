"""Step-response metrics as MATLAB's ``stepinfo`` and python-control's ``step_info``
define them: relative to the response's own settled value, not to the reference.

For a response y(t) of one joint from y₀ = y(t₀) towards a reference r, with y_f the
settled value (the mean of the last 5 % of the samples, :func:`settled_value`):

* overshoot [%] = 100 · max(0, (peak − y_f)/(y_f − y₀)), the peak taken in the step's
  direction (the sampled extreme of (y − y₀)/(y_f − y₀)). A steady offset is not
  overshoot: a response that creeps up to y_f ≠ r without passing it has 0.
* overshoot vs reference [%] = 100 · max(0, (peak − r)/(r − y₀)): the excursion past r,
  which papers sometimes call overshoot (kept as its own number).
* rise time [s]: from the first 10 % to the first 90 % crossing of y_f − y₀.
* settling time [s]: the first time after which |y − y_f| ≤ 2 % of |y_f − y₀| holds to
  the end of the run, measured from the run's first sample t₀ (the step's start in the
  paper's scenarios, whose steps start at t₀ = 0).

Crossings are interpolated linearly between samples (python-control takes the sample at
or after each crossing instead, so on a control grid of period dt the two differ by less
than dt: rise |Δ| < dt, settling −dt < Δ ≤ 0; the tests compare them so). Downward
steps are handled by the normalisation; a joint with no step (r = y₀) or no net motion
(y_f = y₀) has NaN overshoot, rise and settling time.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["SETTLING_BAND", "TAIL_SHARE", "rise_time", "settled_value", "settling_time",
           "step_overshoot", "tail_start"]

#: Share of the run whose mean is the settled value y_f (and the steady-state error).
TAIL_SHARE = 0.05
#: The settling band: |y − y_f| within this share of |y_f − y₀|.
SETTLING_BAND = 0.02


def tail_start(n_samples: int) -> int:
    """Index of the first sample of the last 5 % (at least one sample)."""
    return n_samples - max(1, math.ceil(TAIL_SHARE * n_samples))


def settled_value(y: np.ndarray) -> float:
    """y_f: the mean of the last 5 % of the samples (at least one)."""
    return float(np.mean(y[tail_start(y.size):]))


def _normalised(y: np.ndarray, y0: float, y_final: float) -> np.ndarray | None:
    """(y − y₀)/(y_final − y₀): 0 → 1 in the step's direction; None without a step."""
    step = y_final - y0
    if step == 0 or not math.isfinite(step):
        return None
    return (y - y0) / step


def step_overshoot(y: np.ndarray, y0: float, y_final: float) -> float:
    """Overshoot [%] of y past y_final, over the step y_final − y₀ (0 if never past).

    With y_final = y_f this is ``stepinfo``'s overshoot; with y_final = r it is the
    overshoot vs the reference. NaN when y_final = y₀.
    """
    x = _normalised(y, y0, y_final)
    if x is None or x.size == 0:
        return math.nan
    return float(max(0.0, np.max(x) - 1.0) * 100.0)


def _first_crossing(t: np.ndarray, x: np.ndarray, level: float) -> float:
    """First time the normalised x reaches level, interpolated; NaN if never."""
    above = np.flatnonzero(x >= level)
    if above.size == 0:
        return math.nan
    k = int(above[0])
    if k == 0:
        return float(t[0])
    x0, x1 = x[k - 1], x[k]
    return float(t[k - 1] + (level - x0) / (x1 - x0) * (t[k] - t[k - 1]))


def rise_time(t: np.ndarray, y: np.ndarray, y0: float, y_final: float,
              low: float = 0.1, high: float = 0.9) -> float:
    """10–90 % rise time [s] of y_final − y₀ (first crossings, interpolated); NaN if y
    never reaches 90 % or there is no step."""
    x = _normalised(y, y0, y_final)
    if x is None:
        return math.nan
    return _first_crossing(t, x, high) - _first_crossing(t, x, low)


def settling_time(t: np.ndarray, y: np.ndarray, y0: float, y_final: float,
                  band: float = SETTLING_BAND) -> float:
    """Time [s] from t[0] after which |y − y_final| ≤ band·|y_final − y₀| holds to the end.

    The exit from the band after the last sample outside it is interpolated; 0 when no
    sample is outside; NaN when the last sample is outside or there is no step.
    """
    x = _normalised(y, y0, y_final)
    if x is None or x.size == 0:
        return math.nan
    dev = np.abs(x - 1.0)
    outside = np.flatnonzero(dev > band)
    if outside.size == 0:
        return 0.0
    k = int(outside[-1])
    if k == t.size - 1:
        return math.nan
    d0, d1 = dev[k], dev[k + 1]
    return float(t[k] + (d0 - band) / (d0 - d1) * (t[k + 1] - t[k]) - t[0])
