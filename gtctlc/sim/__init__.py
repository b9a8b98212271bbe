"""Simulation: the sampled-data engine and what it reads and writes.

* :mod:`~gtctlc.sim.settings`: :class:`SimulationSettings` (also a config's
  ``[simulation]`` table).
* :mod:`~gtctlc.sim.reference`: references (:class:`Step`, :class:`Quintic`, :class:`Sine`);
  :mod:`~gtctlc.sim.trapezoid` (:class:`Trapezoid`), :mod:`~gtctlc.sim.periodic`
  (:class:`SumOfSines`, :class:`FourierSeries`), :mod:`~gtctlc.sim.circle`
  (:class:`TaskCircle`, through :mod:`~gtctlc.sim.ik`), and the checks a reference passes
  (:mod:`~gtctlc.sim.reference_checks`).
* :mod:`~gtctlc.sim.disturbance`: band-limited white noise and its power (scenario 2).
* :mod:`~gtctlc.sim.engine`: :func:`simulate` (one run → :class:`Trace`) and
  :func:`simulate_batch` (B runs stepped at once → :class:`BatchResult`), controller at
  control_dt, plant in between.
* :mod:`~gtctlc.sim.dynamics`, :mod:`~gtctlc.sim.plant`, :mod:`~gtctlc.sim.integrator`,
  :mod:`~gtctlc.sim.divergence`, :mod:`~gtctlc.sim.batch`: the engine's parts (batched
  Pinocchio calls, the batch of plants, RK4, divergence per member, the batch's result).
* :mod:`~gtctlc.sim.trace`: :class:`Trace`, the result, with npz/CSV/pandas I/O.

Names are imported lazily, so that the settings can be used without Pinocchio.
"""

from gtctlc._lazy import lazy_exports

_WHERE = {
    "SimulationSettings": "gtctlc.sim.settings",
    "Reference": "gtctlc.sim.reference",
    "RefSample": "gtctlc.sim.reference",
    "Step": "gtctlc.sim.reference",
    "Quintic": "gtctlc.sim.reference",
    "Sine": "gtctlc.sim.reference",
    "Trapezoid": "gtctlc.sim.trapezoid",
    "SumOfSines": "gtctlc.sim.periodic",
    "FourierSeries": "gtctlc.sim.periodic",
    "TaskCircle": "gtctlc.sim.circle",
    "band_limited_white_noise": "gtctlc.sim.disturbance",
    "noise_power": "gtctlc.sim.disturbance",
    "simulate": "gtctlc.sim.engine",
    "simulate_batch": "gtctlc.sim.engine",
    "BatchResult": "gtctlc.sim.batch",
    "Trace": "gtctlc.sim.trace",
}
__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
