"""Periodic references: a sum of sines, and the finite Fourier series of Swevers et al.

Both start at the given pose, q_d(0) = start: their constant offset is chosen so. Whether
they also start at rest (q̇_d(0) = 0, what a run from rest needs) depends on the
coefficients; :meth:`SumOfSines.initial_velocity` and
:meth:`FourierSeries.initial_velocity` say it in closed form, and the experiment refuses
a reference that does not (:mod:`gtctlc.sim.reference_checks`).

* :class:`SumOfSines`: q_j(t) = c_j + Σ_k A_jk·sin(2π·f_jk·t + φ_jk), c_j = start_j −
  Σ_k A_jk·sin φ_jk. At rest at t = 0 when Σ_k A_jk·2π·f_jk·cos φ_jk = 0: with every
  φ = −π/2 (the default) each component is A·(1 − cos 2πft), at rest at t = 0.
* :class:`FourierSeries`, the exciting trajectory of Swevers, Ganseman, Tükel, De
  Schutter and Van Brussel (IEEE Trans. Robot. Autom. 13(5), 1997), with ω_f = 2π·f_f:
  q_j(t) = q0_j + Σ_{l=1}^{L} a_jl/(ω_f·l)·sin(ω_f·l·t) − b_jl/(ω_f·l)·cos(ω_f·l·t),
  q0_j = start_j + Σ_l b_jl/(ω_f·l) so that q_j(0) = start_j; then q̇_j(0) = Σ_l a_jl
  and q̈_j(0) = ω_f·Σ_l l·b_jl. Its period is 1/f_f.
"""

from __future__ import annotations

import numpy as np

from gtctlc.checks import joint_vector
from gtctlc.errors import TrajectoryError
from gtctlc.sim.reference import Reference, RefSample

__all__ = ["FourierSeries", "SumOfSines"]


def _vector(value, what: str, n: int | None = None) -> np.ndarray:
    return joint_vector(value, n, what, error=TrajectoryError).reshape(-1)


def _table(value, n: int, what: str, unit: str) -> np.ndarray:
    """A (n, L) table of finite numbers, one row per joint, L ≥ 1 columns."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise TrajectoryError(f"{what} = {value!r}: expected one list of numbers per "
                              f"joint [{unit}], all of one length") from None
    if arr.ndim != 2 or arr.shape[0] != n or arr.shape[1] == 0:
        raise TrajectoryError(f"{what} has shape {arr.shape}; expected {n} rows (one per "
                              f"joint) of at least one value each [{unit}]")
    if not np.all(np.isfinite(arr)):
        raise TrajectoryError(f"{what} = {arr.tolist()} contains NaN or inf")
    return arr


class SumOfSines(Reference):
    """q_d = c + Σ_k A_k·sin(2π·f_k·t + φ_k), c chosen so that q_d(0) = start.

    Args:
        start: The pose at t = 0 [rad], (n,).
        amplitudes: A_k [rad], (K, n) or (K,) (one value per component on every joint).
        frequencies: f_k [Hz] > 0, shaped as amplitudes.
        phases: φ_k [rad], shaped as amplitudes; default −π/2 (each component at rest at
            t = 0).
    """

    def __init__(self, start, amplitudes, frequencies, phases=None) -> None:
        self.start = _vector(start, "sum of sines start")
        try:
            amplitudes, frequencies = list(amplitudes), list(frequencies)
            K = len(amplitudes)
            phases = [-np.pi / 2] * K if phases is None else list(phases)
        except TypeError:
            raise TrajectoryError("a sum of sines takes one amplitude, frequency and phase "
                                  "per component (lists)") from None
        if K == 0:
            raise TrajectoryError("a sum of sines needs at least one component")
        if len(frequencies) != K or len(phases) != K:
            raise TrajectoryError(
                f"a sum of sines has {K} amplitudes, {len(frequencies)} frequencies and "
                f"{len(phases)} phases; expected one of each per component")
        self.amplitude = np.array([_vector(a, f"sine {k + 1} amplitude", self.n)
                                   for k, a in enumerate(amplitudes)])
        self.frequency = np.array([_vector(f, f"sine {k + 1} frequency", self.n)
                                   for k, f in enumerate(frequencies)])
        self.phase = np.array([_vector(p, f"sine {k + 1} phase", self.n)
                               for k, p in enumerate(phases)])
        if np.any(self.frequency <= 0):
            k = int(np.argmax(np.any(self.frequency <= 0, axis=1)))
            raise TrajectoryError(f"sine {k + 1} frequency {self.frequency[k].tolist()} "
                                  "must be > 0 Hz")
        self.centre = self.start - np.sum(self.amplitude * np.sin(self.phase), axis=0)

    def evaluate(self, t: np.ndarray) -> RefSample:
        w = 2 * np.pi * self.frequency  # (K, n)
        arg = np.asarray(t, dtype=float)[:, None, None] * w + self.phase  # (N, K, n)
        A = self.amplitude
        return RefSample(self.centre + np.sum(A * np.sin(arg), axis=1),
                         np.sum(A * w * np.cos(arg), axis=1),
                         -np.sum(A * w**2 * np.sin(arg), axis=1))

    def initial_velocity(self) -> np.ndarray:
        """q̇_d(0) = Σ_k A_k·2π·f_k·cos φ_k [rad/s]."""
        return np.sum(self.amplitude * 2 * np.pi * self.frequency * np.cos(self.phase),
                      axis=0)

    def position_range(self) -> tuple[np.ndarray, np.ndarray]:
        """A bound: c ∓ Σ_k |A_k| (reached where the components' peaks line up; one
        component reaches it exactly)."""
        a = np.sum(np.abs(self.amplitude), axis=0)
        return self.centre - a, self.centre + a

    def describe(self) -> dict:
        return {"kind": "sines", "start": self.start.tolist(), "centre": self.centre.tolist(),
                "amplitude": self.amplitude.tolist(), "frequency": self.frequency.tolist(),
                "phase": self.phase.tolist()}


class FourierSeries(Reference):
    """Swevers' finite Fourier series with q_d(0) = start (module docstring).

    Args:
        start: The pose at t = 0 [rad], (n,).
        base_frequency: f_f = ω_f/2π [Hz] > 0: the trajectory's period is 1/f_f.
        a: a_jl [rad/s], (n, L): joint j's sine coefficient of harmonic l = 1 … L.
        b: b_jl [rad/s], (n, L): its cosine coefficient.
    """

    def __init__(self, start, base_frequency: float, a, b) -> None:
        self.start = _vector(start, "Fourier series start")
        if not (np.isfinite(base_frequency) and base_frequency > 0):
            raise TrajectoryError(f"Fourier base_frequency = {base_frequency!r} must be a "
                                  "finite value > 0 Hz")
        self.base_frequency = float(base_frequency)
        self.a = _table(a, self.n, "Fourier a", "rad/s")
        self.b = _table(b, self.n, "Fourier b", "rad/s")
        if self.a.shape != self.b.shape:
            raise TrajectoryError(f"Fourier a has {self.a.shape[1]} harmonics and b "
                                  f"{self.b.shape[1]}; expected the same number")
        self.omega = 2 * np.pi * self.base_frequency
        self.harmonics = np.arange(1, self.a.shape[1] + 1, dtype=float)
        self.offset = self.start + np.sum(self.b / (self.omega * self.harmonics), axis=1)

    def evaluate(self, t: np.ndarray) -> RefSample:
        wl = self.omega * self.harmonics  # (L,)
        arg = np.asarray(t, dtype=float)[:, None, None] * wl  # (N, 1, L)
        s, c = np.sin(arg), np.cos(arg)
        a, b = self.a, self.b  # (n, L)
        return RefSample(self.offset + np.sum((a * s - b * c) / wl, axis=2),
                         np.sum(a * c + b * s, axis=2),
                         np.sum(wl * (b * c - a * s), axis=2))

    def initial_velocity(self) -> np.ndarray:
        """q̇_d(0) = Σ_l a_jl [rad/s]."""
        return np.sum(self.a, axis=1)

    def initial_acceleration(self) -> np.ndarray:
        """q̈_d(0) = ω_f·Σ_l l·b_jl [rad/s²]."""
        return self.omega * np.sum(self.harmonics * self.b, axis=1)

    def position_range(self) -> tuple[np.ndarray, np.ndarray]:
        """A bound: q0 ∓ Σ_l √(a² + b²)/(ω_f·l) (each harmonic's own amplitude)."""
        r = np.sum(np.hypot(self.a, self.b) / (self.omega * self.harmonics), axis=1)
        return self.offset - r, self.offset + r

    def describe(self) -> dict:
        return {"kind": "fourier", "start": self.start.tolist(),
                "base_frequency": self.base_frequency, "a": self.a.tolist(),
                "b": self.b.tolist(), "offset": self.offset.tolist(),
                "initial_velocity": self.initial_velocity().tolist(),
                "initial_acceleration": self.initial_acceleration().tolist()}
