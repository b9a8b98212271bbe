"""How real the digital loop is: sensing, actuation, friction and jitter (off by default).

A :class:`Realism` names a whole loop; ``Realism()`` is the ideal one (``"ideal"``, the
paper's: the controller sees the true state, the torque acts at once, no friction beyond
the Robot's own options), and then the engine runs today's loop, bit for bit. Its parts,
each optional, are also a config's tables (``[realism.sensing]``, ``[realism.actuation]``,
``[realism.friction]``; :mod:`gtctlc.config.realism` reads them and the presets):

* :class:`Sensing`: q_meas = quantum·round((q + n_q)/quantum), n_q ~ N(0, σ_q²); the
  velocity the true one plus N(0, σ_v²) noise, or estimated from q_meas by a backward
  difference and a first-order low-pass; a measurement delay of d_m samples.
* :class:`Actuation`: a computation delay of d_a samples, a first-order torque lag T_a
  (state of the plant, integrated with it by the same RK4), a torque–speed envelope
  |τ| ≤ τ_max(1 − |q̇|/ω_nl), and an optional torque ripple.
* :class:`Friction`: asymmetric Coulomb, Stribeck and viscous friction in the plant.
* ``jitter``: the torque update lands δ_k ~ U[0, jitter) into the period.

Everything here is checked without the arm; what needs it (joint counts, effort limits,
the URDF's friction) is checked when a batch is set up (:mod:`gtctlc.sim.digital_loop`).
Each dataclass is self-contained, so that a scenario can carry a Realism of its own.
Nothing here imports Pinocchio.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Union

import numpy as np

from gtctlc.checks import integer, joint_vector, number
from gtctlc.errors import ConfigError, did_you_mean
from gtctlc.sim.settings import SimulationSettings

__all__ = ["ENVELOPES", "IDEAL", "VELOCITY_SOURCES", "Actuation", "Friction", "PerJoint",
           "Realism", "Sensing", "per_joint"]

#: Scalar or one value per joint.
PerJoint = Union[float, list[float]]  # noqa: UP007 (runtime introspection by the reader)
#: Where the controller's velocity comes from (``Sensing.velocity``).
VELOCITY_SOURCES = ("true", "estimated")
#: Which quadrants the torque–speed envelope bounds (``Actuation.envelope``).
ENVELOPES = ("both", "motoring")


def _per_joint(value, what: str, sign: str | None = "nonnegative") -> None:
    """A scalar or a list of finite numbers (with the sign), any length."""
    if value is not None:
        joint_vector(value, None, what, error=ConfigError, sign=sign)  # type: ignore[arg-type]


def _choice(value: str, choices: tuple[str, ...], what: str) -> None:
    if value not in choices:
        raise ConfigError(f"{what} = {value!r}: expected one of {', '.join(choices)}"
                          f"{did_you_mean(value, choices)}")


@dataclass(frozen=True)
class Sensing:
    """What the controller sees (``[realism.sensing]``).

    Attributes:
        position_quantum: The encoder's step per joint [rad or m]; 0 on a joint: not
            quantised. Give it, or ``encoder_counts`` (not both); neither: no quantisation.
        encoder_counts: Counts per revolution of the encoder's shaft; the quantum is then
            2π/(encoder_counts·|gear_ratio|) [rad].
        gear_ratio: Encoder revolutions per joint revolution, per joint: |G| for a motor
            encoder (the sign is ignored), 1 for a joint encoder.
        position_noise: σ_q of the Gaussian noise added before quantising [rad].
        velocity: ``"true"`` (the true q̇ plus N(0, σ_v²)) or ``"estimated"``: the backward
            difference (q_meas,k − q_meas,k−1)/T, then the low-pass y_k = a·y_{k−1} +
            (1 − a)·u_k, a = exp(−2π·f_c·T): the exact (ZOH) pole of 1/(τs + 1), τ =
            1/(2π f_c), unit gain at DC and no extra sample of delay (the ZOH-equivalent
            y_k = a·y_{k−1} + (1 − a)·u_{k−1} would add one). It starts at rest: the first
            difference is 0 and the filter's state 0.
        velocity_noise: σ_v [rad/s] (``velocity = "true"`` only).
        velocity_cutoff: f_c [Hz], below the Nyquist frequency 1/(2·control_dt)
            (``"estimated"`` only); None: the backward difference alone.
        delay_samples: d_m: the controller at t_k sees the measurement of t_{k−d_m} (the
            first measurement before that).
    """

    position_quantum: PerJoint | None = None
    encoder_counts: float | None = None
    gear_ratio: PerJoint = 1.0
    position_noise: PerJoint = 0.0
    velocity: str = "true"
    velocity_noise: PerJoint = 0.0
    velocity_cutoff: float | None = None
    delay_samples: int = 0

    def __post_init__(self) -> None:
        _per_joint(self.position_quantum, "position_quantum [rad]")
        if self.encoder_counts is not None:
            number(self.encoder_counts, "encoder_counts", error=ConfigError, sign="positive")
            if self.position_quantum is not None:
                raise ConfigError("give position_quantum or encoder_counts (with gear_ratio), "
                                  "not both")
        _per_joint(self.gear_ratio, "gear_ratio", None)
        if np.any(np.asarray(self.gear_ratio, dtype=float) == 0):
            raise ConfigError(f"gear_ratio = {self.gear_ratio!r}: expected a non-zero ratio "
                              "on every joint (1 for an encoder on the joint)")
        _per_joint(self.position_noise, "position_noise [rad]")
        _per_joint(self.velocity_noise, "velocity_noise [rad/s]")
        _choice(self.velocity, VELOCITY_SOURCES, "velocity")
        if self.velocity == "estimated" and np.any(np.asarray(self.velocity_noise) != 0):
            raise ConfigError("velocity_noise applies to velocity = \"true\"; an estimated "
                              "velocity's noise comes from the positions (position_noise)")
        if self.velocity_cutoff is not None:
            number(self.velocity_cutoff, "velocity_cutoff", error=ConfigError, sign="positive",
                   unit="Hz")
            if self.velocity != "estimated":
                raise ConfigError("velocity_cutoff filters an estimated velocity: give "
                                  "velocity = \"estimated\" or leave velocity_cutoff out")
        integer(self.delay_samples, "delay_samples", error=ConfigError)

    def quantum(self, n: int, names=None) -> np.ndarray:
        """The quantum per joint, (n,) [rad or m]; 0 where not quantised."""
        if self.position_quantum is not None:
            return per_joint(self.position_quantum, n, "position_quantum [rad]", names)
        if self.encoder_counts is None:
            return np.zeros(n)
        gear = np.abs(per_joint(self.gear_ratio, n, "gear_ratio", names))
        return 2.0 * math.pi / (self.encoder_counts * gear)

    @property
    def is_ideal(self) -> bool:
        """Whether the controller sees the true state."""
        return (self.position_quantum is None or not np.any(self.position_quantum)) and \
            self.encoder_counts is None and not np.any(self.position_noise) and \
            self.velocity == "true" and not np.any(self.velocity_noise) and \
            self.delay_samples == 0


@dataclass(frozen=True)
class Actuation:
    """What happens to a commanded torque (``[realism.actuation]``).

    The command is saturated at the effort limit τ_max (``[simulation] saturate``),
    delayed, passed through the lag, bounded by the envelope and rippled; the disturbance
    and friction act after that.

    Attributes:
        delay_samples: d_a: the torque computed at t_k acts from t_{k+d_a}. Before the
            first command arrives, the first command acts (the loop taken as running
            before t = 0 on the state it starts in: no start-up transient).
        lag: T_a [s] > 0 of the torque loop τ̇_a = (u − τ_a)/T_a, u the delayed command;
            τ_a is part of the plant's state [q, q̇, τ_a], integrated by the same RK4 (its
            step at most T_a/2), and starts at the first command. None: no lag.
        no_load_speed: ω_nl per joint [rad/s] > 0 of the torque–speed envelope
            |τ| ≤ τ_max·max(0, 1 − |q̇|/ω_nl) (the voltage limit of a drive whose stall
            torque is τ_max). None: no envelope.
        envelope: ``"both"`` bounds the torque in both quadrants, as the formula reads;
            ``"motoring"`` only a torque that drives the motion (sign τ = sign q̇), braking
            torque keeping τ_max (a DC drive's voltage limit is a motoring limit).
        ripple: Amplitude share r of the commutation ripple τ·(1 + r·sin(p·q + φ)), in
            [0, 1) (0: none): proportional to the torque, periodic in the joint angle.
            Cogging (a ripple at zero torque) is not modelled.
        ripple_periods: p, ripple periods per joint revolution [1/rad·2π] (for a motor
            ripple of m periods per motor turn: m·|G|).
        ripple_phase: φ [rad].
    """

    delay_samples: int = 0
    lag: float | None = None
    no_load_speed: PerJoint | None = None
    envelope: str = "both"
    ripple: float = 0.0
    ripple_periods: PerJoint = 0.0
    ripple_phase: PerJoint = 0.0

    def __post_init__(self) -> None:
        integer(self.delay_samples, "delay_samples", error=ConfigError)
        if self.lag is not None:
            number(self.lag, "lag", error=ConfigError, sign="positive",
                   unit="s (leave lag out for none)")
        _per_joint(self.no_load_speed, "no_load_speed [rad/s]", "positive")
        _choice(self.envelope, ENVELOPES, "envelope")
        number(self.ripple, "ripple", error=ConfigError, sign="nonnegative")
        if self.ripple >= 1:
            raise ConfigError(f"ripple = {self.ripple!r}: expected a share in [0, 1)")
        _per_joint(self.ripple_periods, "ripple_periods")
        _per_joint(self.ripple_phase, "ripple_phase [rad]", None)
        if self.ripple > 0 and not np.any(self.ripple_periods):
            raise ConfigError("ripple > 0 needs ripple_periods > 0 (periods per joint "
                              "revolution)")

    @property
    def is_ideal(self) -> bool:
        """Whether the torque acts as commanded, at once."""
        return self.delay_samples == 0 and self.lag is None and \
            self.no_load_speed is None and self.ripple == 0


@dataclass(frozen=True)
class Friction:
    """Friction in the plant (``[realism.friction]``), per joint:

        τ_f = −([F_c± + (F_s − F_c±)·exp(−(|q̇|/v_s)^δ)]·tanh(q̇/v_ε) + F_v·q̇)

    F_c+ where q̇ ≥ 0, F_c− where q̇ < 0 (magnitudes). A key left out comes from the URDF's
    ``<dynamics damping friction>`` (F_v, F_c±) when ``urdf`` is true, else 0. The Robot's
    own options (``[robot] viscous_friction``, ``coulomb_friction``, and a model-error or
    sweep plant's extra viscous friction) add to these, their Coulomb term smoothed at
    this v_ε.

    Attributes:
        viscous: F_v [N·m·s/rad] ≥ 0.
        coulomb: F_c [N·m] ≥ 0 in both directions (or give the two below).
        coulomb_positive: F_c+ [N·m] ≥ 0 (q̇ > 0).
        coulomb_negative: F_c− [N·m] ≥ 0 (q̇ < 0).
        static: F_s [N·m] ≥ F_c± (the breakaway torque); None: F_s = F_c± (no Stribeck
            effect).
        stribeck_velocity: v_s [rad/s] > 0.
        stribeck_exponent: δ > 0 (2: Gaussian, 1: exponential).
        smoothing: v_ε [rad/s] > 0 of tanh(q̇/v_ε) ≈ sign(q̇) (the default, 0.01, is the
            Robot's Coulomb option's).
        urdf: Read the keys not given from the URDF's ``<dynamics>``.
        scale: A factor ≥ 0 on every force here (not on the Robot's options).
    """

    viscous: PerJoint | None = None
    coulomb: PerJoint | None = None
    coulomb_positive: PerJoint | None = None
    coulomb_negative: PerJoint | None = None
    static: PerJoint | None = None
    stribeck_velocity: PerJoint = 0.1
    stribeck_exponent: PerJoint = 2.0
    smoothing: float = 1e-2
    urdf: bool = True
    scale: float = 1.0

    def __post_init__(self) -> None:
        for key in ("viscous", "coulomb", "coulomb_positive", "coulomb_negative", "static"):
            _per_joint(getattr(self, key), key)
        if self.coulomb is not None and (self.coulomb_positive is not None
                                         or self.coulomb_negative is not None):
            raise ConfigError("give coulomb (both directions) or coulomb_positive and "
                              "coulomb_negative, not both")
        _per_joint(self.stribeck_velocity, "stribeck_velocity [rad/s]", "positive")
        _per_joint(self.stribeck_exponent, "stribeck_exponent", "positive")
        number(self.smoothing, "smoothing", error=ConfigError, sign="positive", unit="rad/s")
        number(self.scale, "scale", error=ConfigError, sign="nonnegative")


@dataclass(frozen=True)
class Realism:
    """A whole digital loop (a config's ``[realism]``); ``Realism()`` is the ideal one.

    Attributes:
        name: What it is called in tables (a preset's name, or the config's own).
        sensing: What the controller sees; None: the true state.
        actuation: What a command becomes; None: it acts at once, as computed.
        friction: The plant's friction; None: the Robot's own options only.
        jitter: The torque update of period k lands δ_k ~ U[0, jitter) into it [s], in
            [0, control_dt); the integrator splits the period there (RK4 over
            [t_k, t_k + δ_k] with the torque before, the rest with the new one).
        seed: Seed of the loop's random streams (the noises, the jitter), one per member
            of a batch: a member's draws do not depend on the batch.
        control_dt: The loop's period [s], if it fixes one (a preset's rate); the run's
            ``control_dt`` must then be it.
        plant_dt: The largest RK4 step [s] the loop allows (a lag's T_a/2 at most), if it
            fixes one (the run's step when ``[simulation]`` gives none).
        assumptions: What its numbers assume, in words (a preset states every one).
    """

    name: str = "ideal"
    sensing: Sensing | None = None
    actuation: Actuation | None = None
    friction: Friction | None = None
    jitter: float = 0.0
    seed: int = 0
    control_dt: float | None = None
    plant_dt: float | None = None
    assumptions: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        number(self.jitter, "jitter", error=ConfigError, sign="nonnegative", unit="s")
        integer(self.seed, "seed", error=ConfigError)
        for key in ("control_dt", "plant_dt"):
            if getattr(self, key) is not None:
                number(getattr(self, key), key, error=ConfigError, sign="positive", unit="s")

    @property
    def is_ideal(self) -> bool:
        """Whether this is the ideal loop (the engine's own, bit for bit)."""
        return (self.sensing is None or self.sensing.is_ideal) and \
            (self.actuation is None or self.actuation.is_ideal) and \
            self.friction is None and self.jitter == 0

    def table(self) -> dict:
        """The loop as plain TOML-able data (None values left out): a config's
        ``[realism]`` table, and what a Trace's settings record."""
        return _without_none(dataclasses.asdict(self))

    def check(self, settings: SimulationSettings) -> None:
        """What the loop asks of the run's settings.

        Raises:
            ConfigError: another control_dt than the loop's, a plant_dt above it, the adaptive
                integrator, jitter not below control_dt, a cutoff at or above Nyquist,
                a delay as long as the run, an RK4 step above T_a/2.
        """
        T, h = settings.control_dt, settings.control_dt / settings.substeps
        if self.control_dt is not None and not math.isclose(self.control_dt, T, rel_tol=1e-9):
            raise ConfigError(f"realism {self.name!r} runs at control_dt = {self.control_dt:g}"
                              f" s; the run's is {T:g} s: set [simulation] control_dt = "
                              f"{self.control_dt:g}")
        if self.plant_dt is not None and h > self.plant_dt * (1 + 1e-9):
            raise ConfigError(f"realism {self.name!r} needs plant_dt ≤ {self.plant_dt:g} s; "
                              f"the run's is {h:g} s: set [simulation] plant_dt = "
                              f"{self.plant_dt:g} (or less, dividing control_dt)")
        if self.is_ideal:
            return
        if settings.integrator != "rk4":
            raise ConfigError(f"realism {self.name!r} needs integrator = \"rk4\" (its "
                              f"torque lag and split periods are RK4's); got "
                              f"{settings.integrator!r}")
        if self.jitter >= T:
            raise ConfigError(f"realism jitter = {self.jitter:g} s: expected below "
                              f"control_dt = {T:g} s")
        self._check_parts(settings, T, h)

    def _check_parts(self, settings: SimulationSettings, T: float, h: float) -> None:
        s, a = self.sensing, self.actuation
        nyquist = 0.5 / T
        if s is not None and s.velocity_cutoff is not None and s.velocity_cutoff >= nyquist:
            raise ConfigError(f"realism sensing.velocity_cutoff = {s.velocity_cutoff:g} Hz: "
                              f"expected below the Nyquist frequency {nyquist:g} Hz "
                              f"(1/(2·control_dt), control_dt = {T:g} s)")
        for part, d in (("sensing", s and s.delay_samples), ("actuation", a and a.delay_samples)):
            if d and d >= settings.n_steps:
                raise ConfigError(f"realism {part}.delay_samples = {d}: the run has "
                                  f"{settings.n_steps} control periods "
                                  f"({settings.duration:g} s); expected fewer")
        if a is not None and a.lag is not None and h > a.lag / 2 * (1 + 1e-9):
            raise ConfigError(f"realism actuation.lag = {a.lag:g} s needs an RK4 step of at "
                              f"most T_a/2 = {a.lag / 2:g} s (its step response is then "
                              f"within 3e-4 of 1 − exp(−t/T_a)); the step is {h:g} s: set "
                              f"[simulation] plant_dt = {a.lag / 2:g} or less, dividing "
                              "control_dt")


#: The ideal loop.
IDEAL = Realism()


def per_joint(value, n: int, what: str, names=None, sign=None) -> np.ndarray:
    """A realism's per-joint value on an arm of n joints (a scalar broadcast), (n,).

    Raises:
        ConfigError: the wrong length (naming the joints) or sign.
    """
    return joint_vector(value, n, what, error=ConfigError, names=names, sign=sign)


def _without_none(obj):
    if isinstance(obj, dict):
        return {k: _without_none(v) for k, v in obj.items() if v is not None}
    return obj
