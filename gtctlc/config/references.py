"""The ``[reference]`` table: which desired trajectory, and its parameters.

Every kind is relative to the home pose, where every run starts at rest; the reference
is built and checked against the arm by :func:`gtctlc.study.references.reference_from_config`
(joint limits, a start at rest at home, the URDF velocity limits, the torque to follow
it). Keys by kind (:data:`KIND_KEYS`; ``velocity_limit_factor`` for every kind):

* ``step``: ``amplitude`` [rad], ``t0`` [s].
* ``quintic``: rest to rest over ``duration`` [s] from ``t0``, travel ``amplitude``.
* ``trapezoid``: a trapezoidal velocity profile of travel ``amplitude`` from ``t0``;
  with ``max_velocity`` [rad/s] and ``max_acceleration`` [rad/s²] each joint as fast as
  they allow (a triangle where the move is short, ``duration`` unused), else every
  joint arriving after ``duration`` with one of them or neither
  (:class:`gtctlc.sim.trapezoid.Trapezoid`).
* ``sine``: home + amplitude·sin(2π·frequency·t + phase); it starts moving, which a run
  from rest refuses: ``sines`` is the sum of sines that starts at rest.
* ``sines``: a sum of sines, one ``[[reference.sines]]`` table per component (amplitude
  [rad], frequency [Hz], phase [rad], per joint), offset so that q_d(0) = home
  (:class:`gtctlc.sim.periodic.SumOfSines`).
* ``fourier``: Swevers' finite Fourier series of base frequency ``base_frequency`` [Hz]
  with coefficients ``a``, ``b`` [rad/s] (one row per joint, one column per harmonic),
  offset so that q_d(0) = home (:class:`gtctlc.sim.periodic.FourierSeries`).
* ``circle``: the ``frame`` going round a circle in task space through its home
  position, centred at ``centre`` [m] from it (world axes; the radius is its length),
  in the plane of ``normal``, one turn per ``period`` [s] after ``ramp`` [s] from rest
  (:class:`gtctlc.sim.circle.TaskCircle`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Union

from gtctlc.errors import ConfigError

__all__ = ["KIND_KEYS", "REFERENCE_KINDS", "ReferenceConfig", "SineComponent"]

#: Scalar or one value per joint.
PerJoint = Union[float, list[float]]  # noqa: UP007 (runtime introspection by the reader)

#: The keys each kind reads, besides ``kind`` and ``velocity_limit_factor``.
KIND_KEYS = {
    "step": ("amplitude", "t0"),
    "quintic": ("amplitude", "t0", "duration"),
    "trapezoid": ("amplitude", "t0", "duration", "max_velocity", "max_acceleration"),
    "sine": ("amplitude", "frequency", "phase"),
    "sines": ("sines",),
    "fourier": ("base_frequency", "a", "b"),
    "circle": ("frame", "centre", "normal", "period", "ramp"),
}
#: The reference kinds, sorted (``[reference] kind``).
REFERENCE_KINDS = tuple(sorted(KIND_KEYS))
#: Keys every kind has a value for (the step's, quintic's and sine's, with defaults);
#: the others default to None and belong to one kind alone.
_SHARED = ("kind", "amplitude", "t0", "duration", "frequency", "phase",
           "velocity_limit_factor")
#: What each kind cannot do without.
_REQUIRED = {"sines": ("sines",), "fourier": ("base_frequency", "a"),
             "circle": ("frame", "centre", "period")}


@dataclass(frozen=True)
class SineComponent:
    """One component of a sum of sines, A·sin(2π·f·t + φ) (``[[reference.sines]]``).

    Attributes:
        amplitude: A [rad], per joint.
        frequency: f [Hz], per joint, > 0.
        phase: φ [rad], per joint; default −π/2: the component A·(1 − cos 2πft) after the
            offset, at rest at t = 0.
    """

    amplitude: PerJoint
    frequency: PerJoint
    phase: PerJoint = -math.pi / 2


@dataclass(frozen=True)
class ReferenceConfig:
    """The desired trajectory, relative to the home pose (module docstring).

    Attributes:
        kind: One of :data:`REFERENCE_KINDS` (default ``"step"``).
        amplitude: Step size / quintic or trapezoid travel / sine amplitude [rad], per
            joint.
        t0: Step, quintic or trapezoid start time [s].
        duration: Quintic transfer time [s]; a trapezoid's unless it gives both bounds.
        frequency: Sine frequency [Hz].
        phase: Sine phase [rad].
        max_velocity: Trapezoid: its largest |q̇_d| [rad/s], per joint.
        max_acceleration: Trapezoid: its |q̈_d| in the blends [rad/s²], per joint.
        sines: The components of a sum of sines.
        base_frequency: Fourier: f_f = ω_f/2π [Hz]; the trajectory's period is 1/f_f.
        a: Fourier: a_jl [rad/s], one list per joint of one value per harmonic.
        b: Fourier: b_jl [rad/s], shaped as a (default 0).
        frame: Circle: the frame of the arm that goes round.
        centre: Circle: the centre's offset from the frame's home position, world axes
            [m]; the radius is its length.
        normal: Circle: the normal of its plane, world axes (default [0, 0, 1]:
            horizontal, counter-clockwise seen from above).
        period: Circle: one turn at full speed [s].
        ramp: Circle: time from rest to full speed [s] (default one period).
        velocity_limit_factor: The reference may ask each joint for up to this factor ×
            its URDF velocity limit [1] (default 1: the limit itself).
    """

    kind: str = "step"
    amplitude: PerJoint = 1.0
    t0: float = 0.0
    duration: float = 1.0
    frequency: PerJoint = 0.5
    phase: PerJoint = 0.0
    max_velocity: PerJoint | None = None
    max_acceleration: PerJoint | None = None
    sines: list[SineComponent] | None = None
    base_frequency: float | None = None
    a: list[list[float]] | None = None
    b: list[list[float]] | None = None
    frame: str | None = None
    centre: list[float] | None = None
    normal: list[float] | None = None
    period: float | None = None
    ramp: float | None = None
    velocity_limit_factor: float = 1.0

    def __post_init__(self) -> None:
        if self.kind not in KIND_KEYS:
            return  # the reader names the kinds
        own = KIND_KEYS[self.kind]
        for f in dataclasses.fields(self):
            if f.name not in _SHARED and f.name not in own and getattr(self, f.name) is not None:
                owner = next(k for k, keys in KIND_KEYS.items() if f.name in keys)
                raise ConfigError(
                    f"reference.{f.name} is a key of kind = {owner!r}, not of kind = "
                    f"{self.kind!r} (whose keys are {', '.join(own)})")
        for key in _REQUIRED.get(self.kind, ()):
            if getattr(self, key) is None or getattr(self, key) == []:
                raise ConfigError(f"kind = {self.kind!r} needs reference.{key} "
                                  f"({_NEEDS[key]})")
        if not (math.isfinite(self.velocity_limit_factor) and self.velocity_limit_factor > 0):
            raise ConfigError(f"velocity_limit_factor = {self.velocity_limit_factor!r}: "
                              "expected a number > 0")
        if self.kind == "circle":
            if self.normal is None:
                object.__setattr__(self, "normal", [0.0, 0.0, 1.0])
            if self.ramp is None:
                object.__setattr__(self, "ramp", self.period)
        if self.kind == "fourier" and self.b is None:
            object.__setattr__(self, "b", [[0.0] * len(row) for row in self.a or []])

    def table(self) -> dict:
        """The table as a config writes it: ``kind``, the kind's own keys
        (:data:`KIND_KEYS`, resolved; none that is None) and ``velocity_limit_factor``."""
        keys = ("kind", *KIND_KEYS.get(self.kind, ()), "velocity_limit_factor")
        plain = dataclasses.asdict(self)
        return {k: plain[k] for k in keys if plain[k] is not None}


_NEEDS = {"sines": "one [[reference.sines]] table per component: amplitude, frequency, "
                   "phase",
          "base_frequency": "f_f [Hz], the period's inverse",
          "a": "one list of a_jl [rad/s] per joint, one value per harmonic",
          "frame": "a frame of the arm, e.g. the tool's",
          "centre": "the centre's offset from the frame's home position [m], 3 numbers",
          "period": "one turn [s]"}
