"""The disturbance of scenario 2 for a suite: the signal run, its power, the noise.

"The signal" is the undisturbed step run of the config's ``signal_controller`` on the
nominal robot (:func:`signal_trace`), measured once per config over the config's own
horizon (a ``--duration`` override runs on the first samples of the same noise), unless
the config gives its power; P_signal is its torque's variance or mean square
(``power_of``, :func:`signal_power_of`), and the noise's variance power_fraction ·
P_signal (:func:`disturbance_for`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.checks import joint_vector
from gtctlc.errors import ConfigError
from gtctlc.sim.disturbance import noise_power, signal_power

if TYPE_CHECKING:
    from gtctlc.sim.trace import Trace
    from gtctlc.study.experiment import Experiment, RunFailure

__all__ = ["disturbance_for", "signal_power_of", "signal_trace"]


def signal_trace(exp: Experiment, runs: Mapping[tuple[str, str],
                                                tuple[Trace, RunFailure | None]] | None = None
                 ) -> Trace:
    """The undisturbed step run of the disturbance's signal controller, nominal robot,
    over the config's own horizon (:attr:`Config.horizon
    <gtctlc.config.Config.horizon>`), whatever duration this experiment runs.

    Args:
        exp: The experiment.
        runs: Runs already made, by (scenario, controller); the step run is taken from
            them when it is there and spans the config's own horizon, else run here.

    Raises:
        ConfigError: the signal run diverged, so the noise power is undefined.
    """
    name = exp.config.scenarios.disturbance.signal_controller
    own = exp.config.horizon
    done = (runs or {}).get(("step", name)) if exp.settings.duration == own else None
    if done is None:
        at_own = exp if exp.settings.duration == own else dataclasses.replace(
            exp, settings=dataclasses.replace(exp.settings, duration=own))
        from gtctlc.study.experiment import run_one

        done = run_one(at_own, "step", name, exp.robot)
    tr, failure = done
    if failure is not None:
        raise ConfigError(f"the disturbance's signal controller {name!r} diverged on the "
                          f"undisturbed step, so the noise power is undefined: "
                          f"{failure.message}")
    return tr


def signal_power_of(exp: Experiment, runs: Mapping[tuple[str, str],
                                                   tuple[Trace, RunFailure | None]] | None = None
                    ) -> np.ndarray:
    """P_signal per joint [N²·m²]: the config's ``scenarios.disturbance.signal_power`` when
    it gives one, else the variance or the mean square (``power_of``) of the torque of
    :func:`signal_trace` (measured once per config, over its own horizon)."""
    d = exp.config.scenarios.disturbance
    given = d.signal_power
    if given is None:
        return signal_power(signal_trace(exp, runs).tau, d.power_of)
    return joint_vector(given, exp.robot.nv, "scenarios.disturbance.signal_power [N²·m²]",
                        error=ConfigError, names=exp.robot.joint_names, sign="nonnegative")


def disturbance_for(exp: Experiment, runs: Mapping[tuple[str, str],
                                                   tuple[Trace, RunFailure | None]] | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The scenario-2 noise: variance = power_fraction × P_signal (:func:`signal_power_of`).

    The draws are seeded with the config's seed and taken in order, one every sample
    time, so that a run of any duration sees the first samples of the same realisation.

    Returns:
        (noise (N+1, n) [N·m] over this experiment's run, P_signal per joint [N²·m²]).
    """
    d = exp.config.scenarios.disturbance
    p_signal = signal_power_of(exp, runs)
    return exp.noise(noise_power(p_signal, d.power_fraction, d.sample_time),
                     exp.config.seed), p_signal
