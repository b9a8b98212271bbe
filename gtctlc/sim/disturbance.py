"""The torque disturbance of scenario 2: band-limited white noise, and its power.

Like Simulink's Band-Limited White Noise block: a new Gaussian sample every sample time
T_s, held in between, with variance = noise power / T_s (Simulink's "noise power" is the
height of the PSD). The paper sets the noise to 40 % of "the signal's power"; here the
signal is the mean-square applied torque of each joint in an undisturbed run, so the
Simulink power parameter is power_fraction · P_signal · T_s (:func:`noise_power`).
"""

from __future__ import annotations

import math

import numpy as np

from gtctlc.errors import ArgumentError

__all__ = ["band_limited_white_noise", "noise_power", "signal_power"]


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


def signal_power(tau: np.ndarray) -> np.ndarray:
    """P_signal: the mean-square torque of each joint, (n,) [N²·m²], of a (N+1, n) torque."""
    return np.mean(tau**2, axis=0)


def noise_power(p_signal: np.ndarray, power_fraction: float, sample_time: float) -> np.ndarray:
    """The Simulink noise power per joint [N²·m²·s]: power_fraction · P_signal · T_s.

    The noise's variance is then power / T_s = power_fraction · P_signal.
    """
    return power_fraction * p_signal * sample_time
