"""The one abstract Controller every control law implements, in array form.

The simulator calls every controller the same way, once per control period, for a batch
of B closed loops at once (B = 1 for a single run):

    tau = controller.torque(t, q, v, ref)

with ``t`` the sample time [s], ``q`` the measured joint positions (B, n) [rad] (one row
per member), ``v`` the measured joint velocities (B, n) [rad/s] and ``ref`` the reference
sample (:class:`~gtctlc.sim.reference.RefSample`: q_d [rad], q̇_d [rad/s], q̈_d [rad/s²],
each (B, n), with equal rows when every member follows the same reference). It returns
the commanded joint torques (B, n) [N·m]; the simulator saturates them at the effort
limits and holds them until the next sample (zero-order hold). ``q`` and ``v`` are
read-only views of the simulator's state and ``ref``'s arrays views of its buffers, valid
during the call: copy them to keep them. A law written with element-wise operations also
takes a single joint vector (n,) and returns one.

Errors are e = q_d − q [rad] and ė = q̇_d − q̇ [rad/s]; every gain is per joint
(diagonal), given as a scalar (broadcast) or a length-n vector. A controller built so
holds (n,) gains; :meth:`Controller.stack` makes one controller of the same family out
of B of them, holding (B, n) gains, one row per member: the same law on the whole
batch.

**Stateful laws** (an integral, an adaptive gain, parameter estimates: ISMC, STSMC,
ASMC, APBC, the ``ki`` of FSMC and CTLC, or a user's) follow one contract with the
engine:

* their state is per member, arrays shaped (B, …) (row b is member b's), held by the
  controller, and every operation on it is row-wise: a member's state never depends on
  which other members share its batch (so a member equals its run alone, bit for bit);
* the engine calls :meth:`Controller.reset` explicitly at the start of every run, on
  each law of the batch once (:meth:`gtctlc.sim.batch_laws.BatchLaws.reset`); reset
  forgets the state, and the first ``torque`` call after it starts the run (the state is
  set from that sample, e.g. ISMC's z(0), APBC's θ̂(0) = θ of the model);
* then ``torque`` is called exactly once per control period, t_k = t_0 + k·control_dt,
  and the law updates its state once per call (explicit Euler at ``control_dt``).
  A call not one period after the previous one, including a call at the same time
  again without a reset, is an error (:class:`~gtctlc.controllers.run_state.RunClock`
  is that bookkeeping);
* a probe of a law outside a run (the static-offset solver, the torque-demand check)
  is a stateless evaluation: :func:`~gtctlc.controllers.run_state.first_sample_torque`
  resets the law, asks for the torque of a run's first sample, and resets it again.

A stateless law needs none of it: the default :meth:`Controller.reset` does nothing.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from gtctlc.checks import Sign, joint_vector
from gtctlc.controllers.registry import unit_of
from gtctlc.errors import ArgumentError, GainError, ShapeError
from gtctlc.sim.reference import RefSample

__all__ = ["Controller", "gain_vector"]


def gain_vector(value, n: int, what: str, *, allow_zero: bool = False) -> np.ndarray:
    """Validate a per-joint gain: finite, > 0 (or ≥ 0), scalar broadcast to n joints.

    Args:
        value: Scalar, sequence of n numbers, or (B, n) rows (one per member of a batch).
        n: Number of joints.
        what: Name used in the error message, with its unit, e.g. ``"CTC kp [1/s²]"``.
        allow_zero: Accept 0 (e.g. a boundary-layer width φ = 0 selecting sgn).

    Returns:
        A new read-only (n,) array, or (B, n) for rows.

    Raises:
        GainError: naming the value and what was expected.
    """
    sign: Sign = "nonnegative" if allow_zero else "positive"
    try:
        rows = np.ndim(value) == 2
    except ValueError:  # ragged: let joint_vector say what is wrong
        rows = False
    if rows:
        arr = _valid_rows(value, n, sign)
        if arr is None:  # something is wrong: the first bad row's own check says what
            arr = np.array([joint_vector(row, n, what, error=GainError, sign=sign)
                            for row in value])
        arr.setflags(write=False)
        return arr
    return joint_vector(value, n, what, error=GainError, sign=sign, readonly=True)


def _valid_rows(value, n: int, sign: Sign) -> np.ndarray | None:
    """(B, n) rows as a new float array when every entry is a finite number of the sign
    (checked at once, not row by row: a batch's setup), else None."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if arr.ndim != 2 or arr.shape[1] != n or np.asarray(value).dtype == bool:
        return None
    good = arr > 0 if sign == "positive" else arr >= 0
    return arr if bool(np.all(np.isfinite(arr) & good)) else None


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

    def declared(self, key: str, value, *, n: int | None = None,
                 allow_zero: bool = False) -> np.ndarray:
        """One of this law's gains, validated (:func:`gain_vector`) with its declared unit
        in the message (:func:`~gtctlc.controllers.registry.unit_of`): ``"CTC kp [1/s²]"``.

        Args:
            key: The gain's key.
            value: Scalar, n numbers, or (B, n) rows.
            n: Its length (default: the joint count).
            allow_zero: Accept 0.
        """
        return gain_vector(value, self.n if n is None else n,
                           f"{self.name} {key} [{unit_of(type(self), key)}]",
                           allow_zero=allow_zero)

    def reset(self) -> None:  # noqa: B027 - optional hook; most laws are stateless
        """Forget any internal state: the next :meth:`torque` call starts a run. The engine
        calls it at the start of every run (the default has no state)."""

    @abstractmethod
    def torque(self, t: float, q: np.ndarray, v: np.ndarray, ref: RefSample) -> np.ndarray:
        """Commanded joint torques [N·m], shape (B, n), at sample time t [s]."""

    def gains(self) -> dict[str, list]:
        """The controller's gains as plain lists (for configs, reports and the tuner)."""
        return {}

    def shared(self) -> tuple[Any, ...]:
        """What every member of a batch must share with this one (its model, its fuzzy
        systems): the objects themselves, compared by identity."""
        return ()

    def with_gains(self, **gains) -> Controller:
        """The same law with some gains replaced: per joint (n,), or per member (B, n).

        Raises:
            TypeError: a gain this law does not have.
        """
        known = self.gains()
        unknown = sorted(set(gains) - set(known))
        if unknown:
            raise TypeError(f"{type(self).__name__}.with_gains() got unexpected gains "
                            f"{unknown}; its gains are {sorted(known)}")
        return self.rebuild({**known, **gains}) if known else self

    @property
    def rebuilds(self) -> bool:
        """Whether this law can be rebuilt with other gains (its family overrides
        :meth:`rebuild`): members of one family with different gains then run as one
        law (:meth:`stack`)."""
        return type(self).rebuild is not Controller.rebuild

    def rebuild(self, gains: dict[str, Any]) -> Controller:
        """A controller of this family with these gains (all of them), on the same model
        and fuzzy systems: what :meth:`with_gains` and :meth:`stack` call. A law with
        gains overrides it."""
        raise ArgumentError(f"{type(self).__name__} does not say how to rebuild itself with "
                            "other gains (override Controller.rebuild)")

    @classmethod
    def stack(cls, members: Sequence[Controller]) -> Controller:
        """One controller running B members at once: member b's gains in row b.

        Args:
            members: B controllers of one family, on the same model and fuzzy systems.

        A law that does not override :meth:`rebuild` runs a batch only as one object
        (every member the same controller).

        Raises:
            ArgumentError: members of different families, or not sharing their parts.
            ShapeError: members with different joint counts.
        """
        members = list(members)
        if not members:
            raise ArgumentError("a batch needs at least one controller")
        first = members[0]
        for m in members[1:]:
            if type(m) is not type(first):
                raise ArgumentError(f"one family per batch: {first.name!r} is a "
                                    f"{type(first).__name__}, {m.name!r} a {type(m).__name__}")
            if m.n != first.n:
                raise ShapeError(f"controllers {first.name!r} and {m.name!r} have {first.n} "
                                 f"and {m.n} joints; a batch has one joint count")
            if any(a is not b for a, b in zip(m.shared(), first.shared(), strict=True)):
                raise ArgumentError(f"controllers {first.name!r} and {m.name!r} do not share "
                                    "their model or fuzzy systems; a batch needs one of each")
        every = [m.gains() for m in members]
        if not every[0] or (not first.rebuilds and all(m is first for m in members)):
            return first  # one object runs every member, its (n,) gains broadcast
        if not first.rebuilds:
            raise ArgumentError(f"{type(first).__name__} cannot run members with different "
                                "gains in one batch (it does not override Controller.rebuild)")
        return first.rebuild({k: _member_rows(k, [g[k] for g in every]) for k in every[0]})

    def __repr__(self) -> str:
        g = ", ".join(f"{k}={v}" for k, v in self.gains().items())
        return f"{type(self).__name__}({self.name!r}, {g})"


def _member_rows(key: str, values: list) -> Any:
    """One gain of every member: numbers as rows (B, n) (or (B, n, n)); a setting that is
    not a number (e.g. GTCTLC's ``alpha_scales``) must be the same for all members."""
    try:
        return np.array(values, dtype=float)
    except (TypeError, ValueError):
        if any(v != values[0] for v in values):
            raise ArgumentError(f"the members of a batch differ in {key} ({values[0]!r} and "
                                f"others); it cannot vary within a batch") from None
        return values[0]
