"""The disturbance of scenario 2 for a suite: the signal run, its power, the noise.

"The signal" is the undisturbed step run of the config's ``signal_controller`` on the
nominal robot (:func:`signal_trace`), measured once per config over the config's own
horizon (a ``--duration`` override runs on the first samples of the same noise), unless
the config gives its power; P_signal is its torque's variance or mean square
(``power_of``, :func:`signal_power_of`), and the noise's variance power_fraction ·
P_signal (:func:`disturbance_for`).

The suite, the sweep, the tuner and the bench all take P_signal from
:func:`signal_power_of`, which keeps it per process (not on disk: a result there could go
stale), keyed by what the signal run depends on (:func:`signal_key`: the arm, the signal
controller and its gains, the reference, the simulation settings over the horizon, the
step's own table and ``power_of``), so that a process that needs it twice runs it once.
"""

from __future__ import annotations

import dataclasses
import threading
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.checks import joint_vector
from gtctlc.errors import ConfigError
from gtctlc.sim.disturbance import noise_power, signal_power

if TYPE_CHECKING:
    from gtctlc.sim.trace import Trace
    from gtctlc.study.experiment import Experiment, RunFailure

__all__ = ["MAX_POWERS", "disturbance_for", "signal_key", "signal_power_of", "signal_trace"]

#: Signal powers kept per process (it starts afresh when full).
MAX_POWERS = 8

_POWERS: dict[str, np.ndarray] = {}
_LOCK = threading.Lock()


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
        return _measured_power(exp, runs)
    return joint_vector(given, exp.robot.nv, "scenarios.disturbance.signal_power [N²·m²]",
                        error=ConfigError, names=exp.robot.joint_names, sign="nonnegative")


def _measured_power(exp: Experiment, runs) -> np.ndarray:
    """P_signal from the run in ``runs`` when it is there (kept for the process), else
    the kept value, else from the signal run made here (and kept)."""
    name = exp.config.scenarios.disturbance.signal_controller
    key = signal_key(exp)
    have = runs is not None and ("step", name) in runs and \
        exp.settings.duration == exp.config.horizon
    if not have:
        with _LOCK:
            kept = _POWERS.get(key)
        if kept is not None:
            return kept.copy()
    power = signal_power(signal_trace(exp, runs).tau, exp.config.scenarios.disturbance.power_of)
    with _LOCK:
        if len(_POWERS) >= MAX_POWERS:
            _POWERS.clear()
        _POWERS[key] = power.copy()
    return power


def signal_key(exp: Experiment) -> str:
    """What the signal run and its power depend on, as text: the config's source (its
    relative paths) and its resolved TOML without what does not touch the run (names,
    seeds, the other controllers and scenarios, health, output, bench), the duration the
    horizon's, and the experiment's settings over the horizon."""
    import tomli_w

    cfg = exp.config
    d = cfg.scenarios.disturbance
    data = cfg.to_dict()
    for k in ("name", "description", "seed", "seeds", "paper_experiment", "health",
              "output", "bench"):
        data.pop(k, None)
    data["controllers"] = {d.signal_controller: data["controllers"][d.signal_controller]}
    step = {k: v for k, v in data["scenarios"].get("step", {}).items() if k != "enabled"}
    data["scenarios"] = {"step": step, "signal": [d.signal_controller, d.power_of]}
    data["simulation"]["duration"] = cfg.horizon
    settings = dataclasses.replace(exp.settings, duration=cfg.horizon)
    return f"{cfg.source}\n{tomli_w.dumps(data)}\n{settings!r}"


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
