"""How a run is simulated: time steps, integrator, saturation, divergence bounds.

:class:`SimulationSettings` is both what :func:`gtctlc.sim.engine.simulate` takes and a
config's ``[simulation]`` table (:mod:`gtctlc.config.schema`); it is validated on
construction and imports nothing heavy, so the config schema can use it without
importing the engine.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gtctlc.checks import number
from gtctlc.errors import ConfigError

__all__ = ["ENGINE_ONLY", "INTEGRATORS", "MEMORY_BOUND", "SimulationSettings",
           "check_trace_memory", "format_bytes", "loop_bytes_per_sample",
           "realistic_run_bytes_per_sample", "trace_bytes_per_sample"]

INTEGRATORS = ("rk4", "scipy")
#: Field metadata of the settings a config does not set (they keep their defaults).
ENGINE_ONLY = {"config": False}

#: Bound on the memory the traces of one command may need at once [bytes]: 4 GiB. A
#: suite holds one trace per scenario × controller, a sweep or tuning worker one at a
#: time; a config beyond it is refused before anything is allocated.
MEMORY_BOUND = 4 * 2**30


def trace_bytes_per_sample(joints: int, measured: bool = False) -> int:
    """Memory of one control sample of a Trace on ``joints`` joints [bytes]: t, q, v,
    q_d, v_d, tau_cmd, tau and tau_dist as float64 (1 + 7n numbers) and the saturation
    flags (n bools); a realistic loop's (``measured``) also keeps what its controller
    saw, q_meas and v_meas (2n float64 more)."""
    return 8 * (1 + (9 if measured else 7) * joints) + joints


def loop_bytes_per_sample(joints: int) -> int:
    """What the engine allocates per member and control sample for a realistic loop
    beside the ideal loop's arrays [bytes] (:func:`gtctlc.sim.digital_loop.run_digital`):
    the measured state X_seen (2n float64), the sensor's position and velocity noise drawn
    before the run (2n float64), the jitter (1 float64) and the envelope's clipping flags
    (n bools): the most any loop needs (a part the loop lacks is not allocated)."""
    return 8 * (4 * joints + 1) + joints


def realistic_run_bytes_per_sample(joints: int) -> int:
    """Memory of one control sample of a realistic run [bytes]: its Trace with q_meas
    and v_meas, and its loop's arrays while its batch runs (a suite's serial plan runs
    all its runs as one batch)."""
    return trace_bytes_per_sample(joints, measured=True) + loop_bytes_per_sample(joints)


def format_bytes(size: float) -> str:
    """A byte count for people: ``"7.3 TiB"``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if size < 1024 or unit == "PiB":
            return f"{size:.3g} {unit}"
        size /= 1024
    raise AssertionError("unreachable")


def check_trace_memory(settings: SimulationSettings, joints: int | None = None,
                       runs: int = 1, what: str = "one run", measured: int = 0) -> None:
    """Refuse a horizon whose traces would need more than :data:`MEMORY_BOUND`.

    Args:
        settings: The duration and control period.
        joints: Joints per trace; None when the arm is not known yet (one joint: the
            least any arm needs).
        runs: Traces held at once (a suite: scenarios × controllers).
        what: What holds them, for the message (``"a suite of 18 runs"``).
        measured: How many of the runs close a realistic loop: each counts
            :func:`realistic_run_bytes_per_sample` instead of the Trace alone.

    Raises:
        ConfigError: naming the samples, the bytes per sample, the total and the bound.
    """
    samples = settings.duration / settings.control_dt + 1
    n = joints or 1
    per_sample = trace_bytes_per_sample(n)
    realistic = realistic_run_bytes_per_sample(n)
    need = samples * (per_sample * (runs - measured) + realistic * measured)
    if need > MEMORY_BOUND:
        arm = "at least " if joints is None else ""
        per = "on one joint" if joints is None else f"on {joints} joints"
        held = f"{per_sample} B per sample {per}"
        if measured:
            held = (f"{realistic} B per sample {per} in a realistic loop: the trace with "
                    "q_meas, v_meas and the loop's arrays"
                    + (f"; {held} for the {runs - measured} others" if measured < runs else ""))
        raise ConfigError(
            f"duration = {settings.duration:g} s at control_dt = {settings.control_dt:g} s "
            f"is {samples:.4g} samples per run: {what} would need {arm}{format_bytes(need)} "
            f"of traces ({held}), over the bound of "
            f"{format_bytes(MEMORY_BOUND)} (gtctlc.sim.settings.MEMORY_BOUND); shorten the "
            "duration or lengthen control_dt")


@dataclass(frozen=True)
class SimulationSettings:
    """How a run is simulated.

    Attributes:
        duration: Simulated time [s], > 0.
        control_dt: Controller period [s] (torque held between samples), > 0.
        plant_dt: RK4 step [s]; must divide control_dt. None means control_dt.
        integrator: ``"rk4"`` (fixed step) or ``"scipy"`` (adaptive ``solve_ivp``).
        rtol: Relative tolerance of the adaptive integrator.
        atol: Absolute tolerance of the adaptive integrator.
        saturate: Clip commanded torques at the plant's effort limits.
        max_position: Sane bound on |q| [rad]; beyond it the run has diverged.
        max_velocity: Sane bound on |q̇| [rad/s].

    A config's ``[simulation]`` table is this class; the fields marked
    :data:`ENGINE_ONLY` (tolerances and divergence bounds) are not config keys and keep
    their defaults there.
    """

    duration: float = 10.0
    control_dt: float = 1e-3
    plant_dt: float | None = None
    integrator: str = "rk4"
    rtol: float = field(default=1e-8, metadata=ENGINE_ONLY)
    atol: float = field(default=1e-10, metadata=ENGINE_ONLY)
    saturate: bool = True
    max_position: float = field(default=100.0, metadata=ENGINE_ONLY)
    max_velocity: float = field(default=1000.0, metadata=ENGINE_ONLY)

    def __post_init__(self) -> None:
        for key in ("duration", "control_dt", "rtol", "atol", "max_position", "max_velocity"):
            number(getattr(self, key), f"simulation {key}", error=ConfigError, sign="positive")
        if self.plant_dt is not None:
            number(self.plant_dt, "simulation plant_dt", error=ConfigError, sign="positive",
                   unit="s")
            ratio = self.control_dt / self.plant_dt
            if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
                raise ConfigError(
                    f"control_dt = {self.control_dt!r} s is not a whole multiple of "
                    f"plant_dt = {self.plant_dt!r} s (ratio {ratio:.6g}); choose plant_dt = "
                    "control_dt / k for a whole k ≥ 1"
                )
        if self.integrator not in INTEGRATORS:
            raise ConfigError(
                f"unknown integrator {self.integrator!r}; expected one of: "
                + ", ".join(INTEGRATORS)
            )
        steps = self.duration / self.control_dt
        if abs(steps - round(steps)) > 1e-6 * max(steps, 1.0) or round(steps) < 1:
            raise ConfigError(
                f"duration = {self.duration!r} s is not a whole number of control periods "
                f"({self.control_dt!r} s)"
            )
        check_trace_memory(self)

    @property
    def n_steps(self) -> int:
        """Number of control periods N."""
        return int(round(self.duration / self.control_dt))

    @property
    def substeps(self) -> int:
        """RK4 steps per control period."""
        return 1 if self.plant_dt is None else int(round(self.control_dt / self.plant_dt))

    @property
    def times(self) -> np.ndarray:
        """Sample times t_k = k·control_dt, k = 0 … N [s]."""
        return np.arange(self.n_steps + 1) * self.control_dt
