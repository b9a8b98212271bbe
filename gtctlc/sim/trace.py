"""Trace: the time series of one simulation run, as NumPy arrays.

Everything downstream of :func:`gtctlc.sim.engine.simulate` (metrics, plots, Meshcat
HTML, reports) reads a Trace and never re-simulates. A Trace saves to and loads from
``.npz`` losslessly, and exports to CSV (one row per sample) and to pandas.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gtctlc.errors import TraceFileError

__all__ = ["Trace"]

_ARRAYS = ("t", "q", "v", "q_d", "v_d", "tau_cmd", "tau", "tau_dist", "saturated")
#: What the controller saw, and the state it stands for: left out of files where equal.
_MEASURED = {"q_meas": "q", "v_meas": "v"}


@dataclass
class Trace:
    """One run: samples at the control instants t_k = k·control_dt, k = 0 … N.

    Row k holds the state at t_k, what the controller saw of it and the torque it
    computed from that, held over [t_k, t_{k+1}) (in a realistic loop, acting from
    t_{k+d_a}: :mod:`gtctlc.sim.realism`).

    Attributes:
        t: Sample times, shape (N+1,) [s].
        q: Joint positions, (N+1, n) [rad].
        v: Joint velocities, (N+1, n) [rad/s].
        q_d: Desired positions, (N+1, n) [rad].
        v_d: Desired velocities, (N+1, n) [rad/s].
        tau_cmd: Torque the controller commanded, (N+1, n) [N·m].
        tau: Torque applied to the plant, (N+1, n) [N·m]: after saturation, and in a
            realistic loop as it acts (after delay, lag, torque–speed envelope and
            ripple, at t_k); the disturbance ``tau_dist`` is added on top of it.
        tau_dist: External disturbance torque at the joints, (N+1, n) [N·m].
        saturated: Whether |tau_cmd| exceeded the effort limit (or the torque–speed
            envelope bounded the torque acting), (N+1, n) bool.
        controller: Controller name.
        scenario: Scenario name (``"step"``, ``"disturbance"``, ``"model_error"`` …).
        joint_names: Names of the n joints.
        settings: Run settings (time steps, integrator, gains, reference …), JSON-able.
        success: False when the run stopped early (see ``message``).
        message: Why the run stopped early, or "".
        q_meas: The positions the controller saw, (N+1, n) [rad] (quantised, noisy,
            delayed); ``q`` itself when it saw the true ones (None given).
        v_meas: The velocities it saw, (N+1, n) [rad/s]; ``v`` itself when true.

    Metrics read the true state (``q``, ``v``); ``q_meas`` and ``v_meas`` are what the
    controller acted on.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    tau_cmd: np.ndarray
    tau: np.ndarray
    tau_dist: np.ndarray
    saturated: np.ndarray
    controller: str
    scenario: str
    joint_names: list[str]
    settings: dict[str, Any] = field(default_factory=dict)
    success: bool = True
    message: str = ""
    # None given: the true q, v themselves (set in __post_init__)
    q_meas: np.ndarray = None  # type: ignore[assignment]
    v_meas: np.ndarray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        for name, true in _MEASURED.items():
            if getattr(self, name) is None:
                setattr(self, name, getattr(self, true))

    @property
    def measured(self) -> bool:
        """Whether the controller saw something else than the true state."""
        return not all(_same_bits(getattr(self, m), getattr(self, t))
                       for m, t in _MEASURED.items())

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    @property
    def e(self) -> np.ndarray:
        """Tracking error e = q_d − q, (N+1, n) [rad]."""
        return self.q_d - self.q

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return float(self.t[1] - self.t[0]) if self.t.size > 1 else float("nan")

    @property
    def label(self) -> str:
        """``"<scenario>/<controller>"``."""
        return f"{self.scenario}/{self.controller}"

    # ------------------------------------------------------------------ I/O
    def save_npz(self, path: str | Path, *, compress: bool = True) -> Path:
        """Save losslessly to an ``.npz`` file (zlib-compressed unless told not to).

        One array per attribute, except ``tau`` when it is ``tau_cmd`` bit for bit (no
        sample saturated) and ``q_meas``, ``v_meas`` when they are ``q``, ``v``: they are
        then left out and :meth:`load_npz` puts them back.
        """
        path = Path(path)
        arrays = {name: getattr(self, name) for name in (*_ARRAYS, *_MEASURED)}
        for name, same_as in (("tau", "tau_cmd"), *_MEASURED.items()):
            if _same_bits(arrays[name], arrays[same_as]):
                del arrays[name]
        (np.savez_compressed if compress else np.savez)(
            path, **arrays, meta=np.array(json.dumps(self._meta(), default=_json_default)))
        return path

    @classmethod
    def load(cls, path: str | Path) -> Trace:
        """Load a Trace saved as ``.npz`` (:meth:`save_npz`) or ``.csv`` (:meth:`to_csv`),
        bit for bit."""
        suffix = Path(path).suffix.lower()
        if suffix not in (".npz", ".csv"):
            raise TraceFileError(f"{str(path)!r} is not a trace file; expected .npz or .csv")
        return cls.load_npz(path) if suffix == ".npz" else cls.load_csv(path)

    @classmethod
    def load_npz(cls, path: str | Path) -> Trace:
        """Load a Trace written by :meth:`save_npz`.

        Raises:
            TraceFileError: not a file, not an ``.npz``, or not a gtctlc trace (a missing
                array, metadata that is not the trace's, arrays of the wrong shapes).
        """
        import zipfile

        path = _existing(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [k for k in (*_ARRAYS, "meta") if k not in z.files and k != "tau"]
                if missing:
                    raise TraceFileError(f"{str(path)!r} is not a gtctlc trace: missing "
                                         f"{missing}")
                arrays = {name: np.array(z[name]) for name in (*_ARRAYS, *_MEASURED)
                          if name in z.files}
                meta = json.loads(str(z["meta"]))
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            if isinstance(exc, TraceFileError):
                raise
            raise TraceFileError(f"{str(path)!r} is not a gtctlc trace: {exc}") from None
        arrays.setdefault("tau", arrays["tau_cmd"].copy())  # left out: nothing saturated
        return _built(cls, arrays, meta, path)

    def columns(self) -> dict[str, np.ndarray]:
        """Flat columns ``t``, ``q[<joint>]``, ``q_d[<joint>]`` … for tables (and
        ``q_meas[<joint>]``, ``v_meas[<joint>]`` where the controller saw another state)."""
        cols: dict[str, np.ndarray] = {"t": self.t}
        measured = [m for m, t in _MEASURED.items()
                    if not _same_bits(getattr(self, m), getattr(self, t))]
        for name in (*_ARRAYS[1:], *measured):
            arr = getattr(self, name)
            for i, joint in enumerate(self.joint_names):
                cols[f"{name}[{joint}]"] = arr[:, i].astype(float)
        return cols

    def _meta(self) -> dict:
        return {"controller": self.controller, "scenario": self.scenario,
                "joint_names": list(self.joint_names), "settings": self.settings,
                "success": self.success, "message": self.message}

    def to_csv(self, path: str | Path) -> Path:
        """Write one row per sample: t [s], then q, v, q_d, v_d, τ_cmd, τ, τ_dist, sat
        (then q_meas, v_meas where the controller saw another state).

        The first line is ``# `` and the run's metadata as JSON (controller, scenario,
        joints, settings); numbers use 17 significant digits, so :meth:`load_csv` gets the
        same Trace back.
        """
        path = Path(path)
        cols = self.columns()
        meta = json.dumps(self._meta(), default=_json_default)
        data = np.column_stack(list(cols.values()))
        np.savetxt(path, data, delimiter=",", header=f"# {meta}\n" + ",".join(cols),
                   comments="", fmt="%.17g", encoding="utf-8")
        return path

    @classmethod
    def load_csv(cls, path: str | Path) -> Trace:
        """Load a Trace written by :meth:`to_csv`.

        Raises:
            TraceFileError: not a file, or not a gtctlc trace CSV (no metadata line,
                missing columns, numbers that do not parse, rows of the wrong length).
        """
        path = _existing(path)
        try:
            with path.open(encoding="utf-8") as f:
                first = f.readline()
                header = f.readline().strip().split(",")
            if not first.startswith("# {") or header[:1] != ["t"]:
                raise TraceFileError(f"{str(path)!r} is not a gtctlc trace CSV (no metadata "
                                     "line)")
            meta = json.loads(first[2:])
            data = np.loadtxt(path, delimiter=",", skiprows=2, ndmin=2)
            col = {name: data[:, i] for i, name in enumerate(header)}
            joints = meta["joint_names"]
            arrays = {"t": col["t"]}
            for name in (*_ARRAYS[1:], *_MEASURED):
                if name in _ARRAYS or f"{name}[{joints[0]}]" in col:
                    arrays[name] = np.column_stack([col[f"{name}[{j}]"] for j in joints])
        except (OSError, ValueError, KeyError, IndexError, TypeError) as exc:
            if isinstance(exc, TraceFileError):
                raise
            raise TraceFileError(f"{str(path)!r} is not a gtctlc trace CSV: {exc!r}") from None
        arrays["saturated"] = arrays["saturated"].astype(bool)
        return _built(cls, arrays, meta, path)

    def to_pandas(self):
        """The columns of :meth:`columns` as a pandas DataFrame indexed by t."""
        import pandas as pd

        return pd.DataFrame(self.columns()).set_index("t")


_META = ("controller", "scenario", "joint_names", "settings", "success", "message")


def _built(cls, arrays: dict, meta, path: Path) -> Trace:
    """A loaded Trace, after checking that its metadata and arrays are a trace's: the
    metadata's keys, t of N+1 samples, every other array (N+1, n) with n the joint count,
    saturated bool and the rest floats.

    Raises:
        TraceFileError: naming what does not fit.
    """
    where = f"{str(path)!r} is not a gtctlc trace"
    if not isinstance(meta, dict) or set(meta) - set(_META) or "joint_names" not in meta:
        raise TraceFileError(f"{where}: its metadata is not a trace's")
    n = len(meta["joint_names"]) if isinstance(meta["joint_names"], list) else -1
    t = arrays["t"]
    if t.ndim != 1 or not np.issubdtype(t.dtype, np.floating):
        raise TraceFileError(f"{where}: t has shape {t.shape}, dtype {t.dtype}; expected "
                             "(N+1,) floats")
    for name in (*_ARRAYS[1:], *(m for m in _MEASURED if m in arrays)):
        a = arrays[name]
        kind, kinds = (np.bool_, "bools") if name == "saturated" else (np.floating, "floats")
        if a.shape != (t.size, n) or not np.issubdtype(a.dtype, kind):
            raise TraceFileError(f"{where}: {name} has shape {a.shape}, dtype {a.dtype}; "
                                 f"expected ({t.size}, {n}) {kinds} ({t.size} samples, "
                                 f"{n} joints)")
    return cls(**arrays, **meta)


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two arrays are equal bit for bit (so also in -0.0 and NaN payloads)."""
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _existing(path: str | Path) -> Path:
    path = Path(path)
    if not path.is_file():
        raise TraceFileError(f"trace file not found: {str(path)!r}")
    return path


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot store {type(obj).__name__} in trace settings")
