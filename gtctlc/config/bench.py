"""The ``[bench]`` table: the robustness bench's levels, task set and success spec.

``gtctlc bench`` (:mod:`gtctlc.bench`) varies one criterion at a time from the nominal
plant, in ``levels`` levels each, and runs every controller of the config on each level
and each task of ``tasks``. A run succeeds when it does not diverge and meets the spec,
on every joint (a = ``amplitude``, the task's travel per joint [rad or m]):

* post-transient RMS error ≤ ``rms_pct`` % of |a| (over t ≥ ``transient``);
* |e_ss| ≤ ``ess_pct`` % of |a| (the mean error over the last 5 % of the run; step and
  quintic tasks only: a sum of sines has no final value);
* overshoot ≤ ``overshoot_pct`` % (``stepinfo``'s; step and quintic tasks only);
* saturation ≤ ``saturation_pct`` % of the samples (commanded torque over the limit);
* none of the health flags ``fail_flags`` (default: chattering).

Every key has a default, so an empty (or absent) table runs the bench as shipped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Union

from gtctlc.errors import ConfigError, did_you_mean

__all__ = ["BENCH_TASKS", "RUN_FLAGS", "BenchConfig", "check_bench"]

#: The tasks a bench may run (``[bench] tasks``): a step of ``amplitude``, a quintic
#: point-to-point move of the same travel over ``quintic_duration``, and a sum of two
#: sines whose excursion is that travel.
BENCH_TASKS = ("step", "quintic", "sines")

#: The health flags a run raises by itself (:func:`gtctlc.output.health.run_health`), of
#: which ``fail_flags`` picks those that fail a bench run.
RUN_FLAGS = ("saturated", "chattering", "unsettled", "over_velocity")

PerJoint = Union[float, list[float]]  # noqa: UP007 (runtime introspection by the reader)


@dataclass(frozen=True)
class BenchConfig:
    """``[bench]``: what ``gtctlc bench`` varies, runs and calls a success.

    Attributes:
        levels: Levels per criterion, ≥ 2 (default 11), increasing (the nominal level is
            the first, or for the link masses the middle one).
        criteria: The criteria to run, by name (None: every one available,
            :data:`gtctlc.bench.criteria.CRITERIA`).
        tasks: The task set, some of :data:`BENCH_TASKS`.
        duration: Simulated time per run [s]; None: the config's ``simulation.duration``.
        transient: The post-transient window starts here [s]; None: half the run.
        amplitude: The tasks' travel a per joint [rad or m]; None: the config's
            ``reference.amplitude``.
        quintic_duration: The quintic move's duration [s].
        sine_frequencies: The two sines' frequencies [Hz] (their amplitudes are 0.3·a
            and 0.2·a, each starting at rest: an excursion of a).
        mass_scale_min, mass_scale_max: Link masses (and inertias) ×min…×max, in levels
            spaced geometrically (×1 is the middle level for an odd count and the default
            0.5…2).
        payload_max: Payload 0…payload_max [kg], a point mass.
        payload_frame: The frame carrying it; None: the config's
            ``scenarios.model_error.payload_frame`` (and its offset), else the arm's last
            frame.
        payload_known: The model-based laws' model carries the payload too.
        noise_max: Torque noise 0…noise_max as the disturbance scenario's power share (the
            paper's band-limited noise; its sample time, ``power_of`` and signal
            controller are those of ``[scenarios.disturbance]``, the signal measured on the
            bench's step task).
        push_count: Pushes per joint and run.
        push_width: Width of each push [s].
        push_max: Push amplitude 0…push_max as a share of each joint's effort limit.
        friction_preset: The realism preset whose ``[friction]`` the friction criterion
            scales when the config's ``[realism]`` has none; None: the URDF's
            ``<dynamics>`` (:mod:`gtctlc.bench.loop_levels`). A friction criterion whose
            reference is zero on every joint is refused (:mod:`gtctlc.bench.guards`).
        friction_max: Friction ×0…friction_max of that reference.
        position_noise_max: Measurement noise σ_q 0…position_noise_max [rad] on the
            positions (default 1e-4 rad: 4× the PUMA 560's motor-encoder quantum of
            2.5e-5 rad at the joint; the velocity estimated from them, low-passed at
            100 Hz: on the PUMA bench σ ≥ 5e-5 rad already makes every family's torque
            chatter).
        velocity_cutoff: The estimated velocity's low-pass cutoff [Hz] for that
            criterion (the ``puma-1khz`` preset's 100 Hz), when the nominal loop does not
            estimate the velocity itself.
        lag_max: Actuator lag T_a 0…lag_max [s].
        delay_max: Computation delay 0…delay_max [samples].
        rms_pct, ess_pct, overshoot_pct, saturation_pct: The success spec (see the
            module docstring) [%].
        fail_flags: Health flags that fail a run (``[health]``'s thresholds; default
            chattering: the sign-switching SMC meets the error bounds by chattering).
    """

    levels: int = 11
    criteria: list[str] | None = None
    tasks: list[str] = field(default_factory=lambda: list(BENCH_TASKS))
    duration: float | None = None
    transient: float | None = None
    amplitude: PerJoint | None = None
    quintic_duration: float = 2.0
    sine_frequencies: list[float] = field(default_factory=lambda: [0.2, 0.5])
    mass_scale_min: float = 0.5
    mass_scale_max: float = 2.0
    payload_max: float = 2.0
    payload_frame: str | None = None
    payload_known: bool = False
    noise_max: float = 0.8
    push_count: int = 3
    push_width: float = 0.05
    push_max: float = 0.5
    friction_preset: str | None = None
    friction_max: float = 2.0
    position_noise_max: float = 1e-4
    velocity_cutoff: float = 100.0
    lag_max: float = 0.01
    delay_max: int = 10
    rms_pct: float = 1.0
    ess_pct: float = 2.0
    overshoot_pct: float = 20.0
    saturation_pct: float = 5.0
    fail_flags: list[str] = field(default_factory=lambda: ["chattering"])


def _positive(value: float, key: str, unit: str) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(f"bench.{key} = {value!r}: expected a number > 0 {unit}".rstrip())


def _check_ranges(bench: BenchConfig) -> None:
    """The criteria's ranges (and the friction criterion's preset)."""
    for key, unit in (("noise_max", ""), ("push_max", ""), ("friction_max", ""),
                      ("position_noise_max", "rad"), ("velocity_cutoff", "Hz"), ("lag_max", "s"),
                      ("delay_max", "samples")):
        _positive(getattr(bench, key), key, unit)
    if bench.friction_preset is not None:
        from gtctlc.config.realism import PRESETS

        if bench.friction_preset not in PRESETS:
            raise ConfigError(f"bench.friction_preset = {bench.friction_preset!r}: expected "
                              f"a realism preset ({', '.join(PRESETS)})"
                              f"{did_you_mean(bench.friction_preset, PRESETS)}")


def check_bench(bench: BenchConfig, duration: float | None = None,
                criteria: tuple[str, ...] | None = None) -> BenchConfig:
    """The values a type cannot check; when given (``gtctlc bench`` gives them, the
    reader does not: a config run with ``--duration`` 0.05 s is still a valid config),
    against the runs' duration [s] and the criteria the bench knows.

    Raises:
        ConfigError: one line naming the key, its value and what was expected.
    """
    if bench.levels < 2:
        raise ConfigError(f"bench.levels = {bench.levels}: expected an integer ≥ 2 (the "
                          "nominal level and at least one more)")
    for name in bench.criteria or ():
        if criteria is not None and name not in criteria:
            raise ConfigError(f"bench.criteria: {name!r} is not a criterion"
                              f"{did_you_mean(name, criteria)}")
    if bench.criteria is not None and not bench.criteria:
        raise ConfigError("bench.criteria = []: expected at least one criterion")
    if not bench.tasks:
        raise ConfigError(f"bench.tasks = []: expected some of {', '.join(BENCH_TASKS)}")
    for task in bench.tasks:
        if task not in BENCH_TASKS:
            raise ConfigError(f"bench.tasks: {task!r} is not a task"
                              f"{did_you_mean(task, BENCH_TASKS)}")
    for flag in bench.fail_flags:
        if flag not in RUN_FLAGS:
            raise ConfigError(f"bench.fail_flags: {flag!r} is not a health flag of a run"
                              f"{did_you_mean(flag, RUN_FLAGS)}")
    for key in ("criteria", "tasks", "fail_flags"):
        values = getattr(bench, key) or []
        if len(set(values)) < len(values):
            raise ConfigError(f"bench.{key} = {values!r}: a name is listed twice")
    for key, unit in (("duration", "s"), ("transient", "s"), ("quintic_duration", "s"),
                      ("push_width", "s"), ("payload_max", "kg")):
        value = getattr(bench, key)
        if value is not None:
            _positive(value, key, unit)
    run = duration if bench.duration is None else bench.duration
    if run is not None and bench.transient is not None and bench.transient >= run:
        raise ConfigError(f"bench.transient = {bench.transient} s: expected less than the "
                          f"run's duration {run} s")
    if run is not None and bench.quintic_duration >= run:
        raise ConfigError(f"bench.quintic_duration = {bench.quintic_duration} s: expected "
                          f"less than the run's duration {run} s")
    if len(bench.sine_frequencies) != 2 or not all(
            math.isfinite(f) and f > 0 for f in bench.sine_frequencies):
        raise ConfigError(f"bench.sine_frequencies = {bench.sine_frequencies!r}: expected "
                          "two frequencies > 0 Hz")
    if not 0 < bench.mass_scale_min < bench.mass_scale_max:
        raise ConfigError(f"bench.mass_scale_min, mass_scale_max = {bench.mass_scale_min}, "
                          f"{bench.mass_scale_max}: expected 0 < min < max")
    _check_ranges(bench)
    if bench.push_count < 1:
        raise ConfigError(f"bench.push_count = {bench.push_count}: expected an integer ≥ 1")
    for key in ("rms_pct", "ess_pct", "overshoot_pct", "saturation_pct"):
        value = getattr(bench, key)
        if not (math.isfinite(value) and value >= 0):
            raise ConfigError(f"bench.{key} = {value!r}: expected a share ≥ 0 %")
    return bench
