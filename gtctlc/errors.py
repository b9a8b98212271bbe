"""Every exception and warning gtctlc raises on purpose, in one hierarchy.

Every message names the offending value and what was expected; where there is a
choice of names, the valid names are listed (:func:`did_you_mean`). Every class is also
a built-in exception (``ValueError``, ``RuntimeError`` or ``OSError``), so that callers
may catch either. The type says what went wrong::

    GtctlcError
    ├── ConfigError (ValueError)        a config file, key or value
    │   ├── GainError                   a controller gain
    │   ├── FuzzyError                  a fuzzy system
    │   └── TrajectoryError             a reference trajectory
    ├── RobotError (ValueError)         a URDF, joint, frame or robot name
    ├── ArgumentError (ValueError)      a value passed to a function (range, count, type)
    │   └── ShapeError                  an array of the wrong shape
    ├── TraceFileError (OSError)        a trace file missing or not a gtctlc trace
    ├── RunFolderError (OSError)        an output that exists, is not gtctlc's to replace,
    │                                   cannot be written, or was taken by another run
    ├── SimulationDiverged (RuntimeError)  a run that produced NaN/inf or left its bound
    ├── UserCodeError (RuntimeError)    a user's controller class raised (named, with where)
    ├── ExecutorError (RuntimeError)    a parallel backend missing or unreachable
    │   └── TaskFailed                  a task that raised, as Executor.map reports it
    └── VizError (RuntimeError)         the Meshcat server did not start or answer

    GtctlcWarning (UserWarning)
    ├── PhysicalInertiaWarning          a link inertia that is not a physical rigid body
    └── GainSofteningWarning            automatic gains softened for the sampling rate

The command line prints any GtctlcError as one line and exits with status 2.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from typing import Any

__all__ = [
    "ArgumentError",
    "ConfigError",
    "ExecutorError",
    "FuzzyError",
    "GainError",
    "GainSofteningWarning",
    "GtctlcError",
    "GtctlcWarning",
    "PhysicalInertiaWarning",
    "RobotError",
    "RunFolderError",
    "ShapeError",
    "SimulationDiverged",
    "TaskFailed",
    "TraceFileError",
    "TrajectoryError",
    "UserCodeError",
    "VizError",
    "did_you_mean",
]


class GtctlcError(Exception):
    """Base class of every error gtctlc raises on purpose."""


class ConfigError(GtctlcError, ValueError):
    """A config file, key or value is wrong (unknown key, wrong type, bad range)."""


class GainError(ConfigError):
    """A controller gain is non-positive, non-finite or of the wrong length."""


class FuzzyError(ConfigError):
    """A fuzzy system is ill-formed: unknown set name, unordered peaks, empty universe."""


class TrajectoryError(ConfigError):
    """A reference trajectory is ill-formed or leaves the joint limits."""


class RobotError(GtctlcError, ValueError):
    """A URDF is missing or malformed, or a joint/frame/robot name is unknown."""


class ArgumentError(GtctlcError, ValueError):
    """A value passed to a function is wrong (out of range, a bad count or type), where
    no config is involved (e.g. ``workers=0``, ``fps=-1``)."""


class ShapeError(ArgumentError):
    """An array passed to a function has the wrong shape or the wrong number of joints."""


class TraceFileError(GtctlcError, OSError):
    """A trace file is missing, or is not a trace that gtctlc wrote."""


class RunFolderError(GtctlcError, OSError):
    """A run folder (or tune's config file) already exists and ``force`` was not given, or
    ``force`` may not replace it (not provably gtctlc's), or it cannot be written (a
    read-only file system, a full disk, a path under a file), or another run created it
    while this one ran."""


class SimulationDiverged(GtctlcError, RuntimeError):
    """A simulation produced NaN/inf or left its sane state bound.

    Attributes:
        time: Simulation time of the first bad sample [s].
        joint: Name of the first joint whose state went bad.
        controller: Name of the controller that was running.
        trace: The :class:`~gtctlc.sim.trace.Trace` up to (excluding) the bad sample, or
            None.
    """

    def __init__(self, message: str, *, time: float, joint: str, controller: str,
                 trace: Any = None) -> None:
        super().__init__(message)
        self.time = time
        self.joint = joint
        self.controller = controller
        self.trace = trace

    def __reduce__(self):  # keep it picklable across process pools
        return (_rebuild_diverged, (str(self), self.time, self.joint, self.controller,
                                    self.trace))


def _rebuild_diverged(message, time, joint, controller, trace):
    return SimulationDiverged(message, time=time, joint=joint, controller=controller,
                              trace=trace)


class UserCodeError(GtctlcError, RuntimeError):
    """A user's controller class (``type = "module:Class"`` or an entry point) raised, or
    could not be imported: the message names the class and where its code raised; the
    user's own exception is the ``__cause__``."""


class ExecutorError(GtctlcError, RuntimeError):
    """A parallel backend is not installed or cannot be reached (e.g. a Dask scheduler)."""


class TaskFailed(ExecutorError):
    """:meth:`Executor.map <gtctlc.study.executors.Executor.map>` met a task that raised.

    Attributes:
        error: The task's :class:`~gtctlc.study.executors.TaskError` (index, type,
            message, traceback).
    """

    def __init__(self, error: Any) -> None:
        super().__init__(f"task {error.index} failed: {error}\n{error.traceback}".rstrip())
        self.error = error

    def __reduce__(self):
        return (type(self), (self.error,))


class VizError(GtctlcError, RuntimeError):
    """The Meshcat server did not start or answer, or the exporter is not running."""


class GtctlcWarning(UserWarning):
    """Base class of every warning gtctlc issues.

    Args:
        message: The full text.
        short: What a console shows on one short line (default: the full text, cut).
    """

    def __init__(self, message: str = "", short: str | None = None):
        super().__init__(message)
        self.short = short


class PhysicalInertiaWarning(GtctlcWarning):
    """A link inertia violates the triangle inequality (not a physical rigid body)."""


class GainSofteningWarning(GtctlcWarning):
    """The automatic gains softened a model-free law so that its fast mode stays stable at
    control_dt (the message says what that costs: the static offsets, a lower λ or less
    damping, and a control_dt that would not need it)."""


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """A ' (did you mean 'x'?)' hint, or '' when nothing is close, plus the valid names.

    Closeness ignores case (``ctcc`` → ``CTC``)."""
    choices = sorted(set(choices))
    if not choices:
        return " (there is nothing to choose from)"
    folded = {c.casefold(): c for c in reversed(choices)}
    close = difflib.get_close_matches(name.casefold(), folded, n=1, cutoff=0.6)
    hint = f" (did you mean {folded[close[0]]!r}?)" if close else ""
    return f"{hint}; expected one of: {', '.join(choices)}"
