"""The torque disturbance of scenario 2: band-limited white noise, and its power.

Like Simulink's Band-Limited White Noise block: a new Gaussian sample every sample time
T_s, held in between, with variance = noise power / T_s (Simulink's "noise power" is the
height of the PSD). The paper sets the noise to 40 % of "the signal's power" P_signal,
here measured on the applied torque of each joint in an undisturbed run, so that the
Simulink power parameter is power_fraction · P_signal · T_s (:func:`noise_power`).

"The signal's power" has two readings, and a config says which (``power_of``,
:data:`POWER_OF`): ``"variance"`` (the default), the variance of the torque about its mean
over the run, or ``"mean_square"``, its mean square, which also counts the mean (on the
PUMA's shoulder over 10 s, mostly gravity's constant torque: 692.8 of 820.6 N²·m²). The
variance is the default: it is what the controller does (its torque's variation), so that
40 % means the same on any arm and pose, where the mean square grows with the static load
the pose happens to carry. paper.toml says ``"mean_square"``, as the numbers of earlier
versions were made.
"""

from __future__ import annotations

import math

import numpy as np

from gtctlc.errors import ArgumentError

__all__ = ["POWER_OF", "band_limited_white_noise", "noise_power", "signal_power"]

#: The definitions of "the signal's power" (``scenarios.disturbance.power_of``).
POWER_OF = ("variance", "mean_square")


def band_limited_white_noise(n_samples: int, control_dt: float, sample_time: float,
                             power: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Simulink's Band-Limited White Noise on the control grid.

    A new Gaussian sample every ``sample_time`` T_s, held in between, with variance
    ``power / T_s`` (Simulink's "noise power" is the height of the PSD).

    Args:
        n_samples: Rows of the output (control samples N+1).
        control_dt: Control period [s]; T_s must be a whole multiple of it.
        sample_time: Noise sample time T_s [s].
        power: Noise power per joint [N²·m²·s] (PSD height).
        rng: The seeded generator.

    Returns:
        (n_samples, n) torques [N·m].
    """
    hold = int(round(sample_time / control_dt))
    if hold < 1 or abs(hold * control_dt - sample_time) > 1e-9 * sample_time:
        raise ArgumentError(f"noise sample_time {sample_time} s is not a whole multiple of "
                          f"control_dt {control_dt} s")
    power = np.asarray(power, dtype=float)
    n_draws = math.ceil(n_samples / hold)
    draws = rng.standard_normal((n_draws, power.size)) * np.sqrt(power / sample_time)
    return np.repeat(draws, hold, axis=0)[:n_samples]


def signal_power(tau: np.ndarray, power_of: str) -> np.ndarray:
    """P_signal of each joint, (n,) [N²·m²], of a (N+1, n) torque [N·m].

    Args:
        tau: The signal run's applied torque.
        power_of: ``"mean_square"``: mean(τ²), the constant part included;
            ``"variance"``: mean((τ − mean τ)²), the variation alone (:data:`POWER_OF`).

    Raises:
        ArgumentError: another ``power_of``.
    """
    if power_of == "mean_square":
        return np.mean(tau**2, axis=0)
    if power_of == "variance":
        return np.var(tau, axis=0)
    raise ArgumentError(f"power_of = {power_of!r}: expected one of {', '.join(POWER_OF)}")


def noise_power(p_signal: np.ndarray, power_fraction: float, sample_time: float) -> np.ndarray:
    """The Simulink noise power per joint [N²·m²·s]: power_fraction · P_signal · T_s.

    The noise's variance is then power / T_s = power_fraction · P_signal.
    """
    return power_fraction * p_signal * sample_time
