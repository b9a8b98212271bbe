"""Input checks written once: per-joint vectors, numbers, integers.

Every layer (controllers, robot, references, simulator, sweep, tuning, executors)
validates its input with these helpers, parametrised by what is allowed and raising the
caller's error type with the caller's label, so that the same mistake reads the same
everywhere::

    kp = joint_vector(kp, n, "CTC kp [1/s²]", error=GainError, sign="positive")
    # GainError: CTC kp [1/s²] has 2 values; expected a scalar or 3 values, one per joint

Labels carry the unit where there is one; joint names are listed when known.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Literal

from gtctlc.errors import ArgumentError, GtctlcError

if TYPE_CHECKING:  # NumPy is imported where a vector is checked: the command line's
    import numpy as np  # parser and --workers check start no NumPy (~0.1 s)

__all__ = ["MAX_INPUT_BYTES", "MAX_SEED", "Sign", "integer", "is_finite_number",
           "joint_vector", "number", "read_input_file", "usable_cpus"]

#: The largest seed: TOML's integers are signed 64-bit, and a run folder's config.toml
#: must hold the seed it ran with.
MAX_SEED = 2**63 - 1
#: The largest file gtctlc reads as input (a config, a bounds file, a URDF) [bytes].
MAX_INPUT_BYTES = 64 * 2**20

Sign = Literal["positive", "nonnegative"]
_NEED = {"positive": "> 0", "nonnegative": "≥ 0"}


def is_finite_number(value) -> bool:
    """A real int or float (not a bool), finite."""
    return (not isinstance(value, bool) and isinstance(value, int | float)
            and math.isfinite(value))


def number(value, what: str, *, error: type[GtctlcError] = ArgumentError,
           sign: Sign | None = None, unit: str = "") -> float:
    """A finite real number (not a bool), optionally > 0 or ≥ 0.

    Args:
        value: What the caller was given.
        what: Its label in the message, e.g. ``"tune duration"``.
        error: The error type to raise.
        sign: ``"positive"`` (> 0), ``"nonnegative"`` (≥ 0) or None (any finite number).
        unit: Unit appended to the expectation, e.g. ``"kg"``.

    Raises:
        error: ``"<what> = <value>: expected a finite number ≥ 0 kg"``.
    """
    ok = is_finite_number(value) and (sign is None or (value > 0 if sign == "positive"
                                                        else value >= 0))
    if not ok:
        need = f" {_NEED[sign]}" if sign else ""
        tail = f" {unit}" if unit else ""
        raise error(f"{what} = {value!r}: expected a finite number{need}{tail}")
    return float(value)


def integer(value, what: str, *, error: type[GtctlcError] = ArgumentError,
            minimum: int = 0, maximum: int | None = None,
            optional: bool = False) -> int | None:
    """An int (not a bool) ≥ minimum (and ≤ maximum if given); None passes when
    ``optional``.

    Raises:
        error: ``"<what> = <value>: expected an integer ≥ <minimum>"``.
    """
    if value is None and optional:
        return None
    if (isinstance(value, bool) or not isinstance(value, int) or value < minimum
            or (maximum is not None and value > maximum)):
        most = f" and ≤ {maximum}" if maximum is not None else ""
        raise error(f"{what} = {value!r}: expected an integer ≥ {minimum}{most}"
                    + (" or None" if optional else ""))
    return value


def read_input_file(path: str | os.PathLike, what: str, *,
                    error: type[GtctlcError] = ArgumentError,
                    limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of an input file: a regular file of at most ``limit`` bytes, read with
    that bound (a device such as /dev/zero, a pipe or a folder is refused unread).

    Args:
        path: The file.
        what: Its name in messages, e.g. ``"bounds file"``.
        error: The error type to raise.
        limit: The largest size accepted [bytes].

    Raises:
        error: missing, a folder, not a regular file, too large, or unreadable.
    """
    import stat

    shown = repr(str(path))
    try:
        mode = os.stat(path)
    except FileNotFoundError:
        raise error(f"{what} not found: {shown}") from None
    except OSError as exc:
        raise error(f"cannot read {what} {shown}: {exc.strerror}") from None
    if stat.S_ISDIR(mode.st_mode):
        raise error(f"{what} {shown} is a folder; expected a file")
    if not stat.S_ISREG(mode.st_mode):
        raise error(f"{what} {shown} is not a regular file (a device or a pipe); expected "
                    "a file")
    try:
        with open(path, "rb") as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise error(f"cannot read {what} {shown}: {exc.strerror}") from None
    if len(data) > limit:
        raise error(f"{what} {shown} is larger than {limit // 2**20} MiB; expected a "
                    "smaller file")
    return data


def joint_vector(value, n: int | None, what: str, *,
                 error: type[GtctlcError] = ArgumentError,
                 names: Sequence[str] | None = None, broadcast: bool = True,
                 sign: Sign | None = None, readonly: bool = False,
                 shape_error: type[GtctlcError] | None = None) -> np.ndarray:
    """A per-joint vector of finite floats, as a new array.

    Args:
        value: A scalar or a sequence of numbers, one per joint.
        n: Number of joints; None accepts any length ≥ 1 and keeps a scalar 0-d.
        what: Label in messages, with its unit, e.g. ``"CTC kp [1/s²]"``.
        error: The error type to raise (GainError, RobotError, TrajectoryError …).
        names: Joint names, listed in the length message when given.
        broadcast: A scalar stands for the same value on every joint.
        sign: ``"positive"`` (every value > 0), ``"nonnegative"`` (≥ 0) or None.
        readonly: Return the array with its write flag off.
        shape_error: The error type for a wrong length (default: ``error``), e.g.
            :class:`~gtctlc.errors.ShapeError` where the values are an API's argument.

    Returns:
        Shape (n,) (or the input's shape when n is None), dtype float64.

    Raises:
        error: not numbers, wrong length, NaN/inf, or the wrong sign.
    """
    import numpy as np

    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise error(f"{what} = {value!r} is not a number or list of numbers") from exc
    if np.asarray(value).dtype == bool:
        raise error(f"{what} = {value!r} is not a number or list of numbers")
    if n is None:
        if arr.ndim > 1 or arr.size == 0:
            raise error(f"{what} = {value!r}: expected a number or one number per joint")
    else:
        if arr.ndim == 0 and broadcast:
            arr = np.full(n, float(arr))
        if arr.shape != (n,):
            raise (shape_error or error)(_length_message(arr, n, what, names, broadcast))
    if sign is not None:
        good = arr > 0 if sign == "positive" else arr >= 0
        if not np.all(np.isfinite(arr) & good):
            raise error(f"{what} = {arr.tolist()} must be finite and {_NEED[sign]} on "
                        "every joint")
    elif not np.all(np.isfinite(arr)):
        raise error(f"{what} = {arr.tolist()} contains NaN or inf")
    if readonly:
        arr.setflags(write=False)
    return arr


def _length_message(arr: np.ndarray, n: int, what: str, names: Sequence[str] | None,
                    broadcast: bool) -> str:
    got = f"{arr.size} values" if arr.ndim == 1 else f"shape {arr.shape}"
    want = f"a scalar or {n} values" if broadcast else f"{n} values"
    joints = f" ({', '.join(names)})" if names else ""
    return f"{what} has {got}; expected {want}, one per joint{joints}"


def usable_cpus() -> int:
    """The CPUs this process may run on (the bound on worker processes × threads)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)
