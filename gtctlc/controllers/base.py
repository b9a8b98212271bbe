"""The one abstract Controller every control law implements.

The simulator calls every controller the same way, once per control period:

    tau = controller.torque(t, q, v, ref)

with ``t`` the sample time [s], ``q`` the measured joint positions (n,) [rad], ``v`` the
measured joint velocities (n,) [rad/s] and ``ref`` the reference sample
(:class:`~gtctlc.sim.reference.RefSample`: q_d [rad], q̇_d [rad/s], q̈_d [rad/s²], each (n,)).
It returns the commanded joint torques (n,) [N·m]; the simulator saturates them at the
effort limits and holds them until the next sample (zero-order hold). ``q`` and ``v``
are read-only views of the simulator's state, valid during the call: copy them to keep
them.

Errors are e = q_d − q [rad] and ė = q̇_d − q̇ [rad/s]; every gain is per joint
(diagonal), given as a scalar (broadcast) or a length-n vector.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from gtctlc.checks import joint_vector
from gtctlc.errors import GainError
from gtctlc.sim.reference import RefSample

__all__ = ["Controller", "gain_vector"]


def gain_vector(value, n: int, what: str, *, allow_zero: bool = False) -> np.ndarray:
    """Validate a per-joint gain: finite, > 0 (or ≥ 0), scalar broadcast to n joints.

    Args:
        value: Scalar or sequence of n numbers.
        n: Number of joints.
        what: Name used in the error message, with its unit, e.g. ``"CTC kp [1/s²]"``.
        allow_zero: Accept 0 (e.g. a boundary-layer width φ = 0 selecting sgn).

    Returns:
        A new read-only (n,) array.

    Raises:
        GainError: naming the value and what was expected.
    """
    return joint_vector(value, n, what, error=GainError,
                        sign="nonnegative" if allow_zero else "positive", readonly=True)


class Controller(ABC):
    """A joint-torque control law.

    Attributes:
        name: Label used in tables, plots and file names (e.g. ``"CTC"``).
        n: Number of joints.
        uses_model: Whether the law needs the robot's M and N at run time. Controllers
            with ``uses_model = False`` are never handed a Robot.
    """

    uses_model: ClassVar[bool] = False

    def __init__(self, n: int, name: str) -> None:
        if int(n) < 1:
            raise GainError(f"controller {name!r} needs n ≥ 1 joints, got {n!r}")
        self.n = int(n)
        self.name = name

    def reset(self) -> None:  # noqa: B027 - optional hook; most laws are stateless
        """Forget any internal state before a new run (the default has none)."""

    @abstractmethod
    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        """Commanded joint torques [N·m], shape (n,), at sample time t [s]."""

    def gains(self) -> dict[str, list[float]]:
        """The controller's gains as plain lists (for configs, reports and the tuner)."""
        return {}

    def __repr__(self) -> str:
        g = ", ".join(f"{k}={v}" for k, v in self.gains().items())
        return f"{type(self).__name__}({self.name!r}, {g})"
