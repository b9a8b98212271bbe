"""Monte Carlo robustness: every controller on N randomly perturbed plants.

A sweep draws N plants from a seeded distribution of model errors, runs every
controller of a config on each (the config's reference, from its home pose), and tabulates the
metrics of :mod:`gtctlc.metrics` per plant × controller × joint. Only the plant
changes: CTC and SMC keep the NOMINAL model (``Experiment.controller`` hands it to
them), so their errors grow with the perturbation while a model-free law's may not.

The distribution (:class:`SweepSpec`, or the CLI options of ``gtctlc sweep``), per plant:

* mass scale per link body ~ U[1 − mass_spread, 1 + mass_spread] (default spread 0.2);
* inertia scale per link ~ U[1 − inertia_spread, 1 + inertia_spread], or equal to the
  mass scale when inertia_spread is None (a uniformly denser link; the default);
* payload mass ~ U[0, payload_max] kg (default 2 kg) at the config's
  ``scenarios.model_error.payload_frame`` and ``payload_offset`` (none if the config
  names no payload frame);
* extra viscous friction per joint ~ U[0, friction_max] N·m·s/rad, added to the
  config's (default 0: none);
* a disturbance seed: the plant's own realisation of the scenario-2 band-limited white
  noise (:func:`gtctlc.sim.disturbance.band_limited_white_noise`), whose power is set once
  from the nominal, undisturbed run of ``scenarios.disturbance.signal_controller``
  exactly as ``gtctlc run`` does. Off with ``disturbance=False`` (``--no-disturbance``);
  the default follows ``scenarios.disturbance.enabled``.

Plant i draws from ``numpy.random.default_rng(SeedSequence(seed).spawn(N)[i])`` with
``seed`` the config's (or the spec's), always in the same order and the same number of
draws, so the same seed gives the same table on every backend, and plant i is the same
in a sweep of any size ≥ i + 1. Explicit plants (``run_sweep(cfg, plants=[PlantSpec(...)])``)
skip the distribution.

Each run (plant × controller) is one task of an :class:`~gtctlc.executors.Executor`: the
payload is the config and a :class:`PlantSpec`; every worker process builds the
Experiment once (cached by config text). A run that diverges gives rows with status
``"diverged"`` and NaN metrics; a task that raises gives rows with status ``"error"``
and the message; neither stops the sweep. Ctrl-C keeps the finished runs.

Outputs of :meth:`SweepResult.write` (``gtctlc sweep --out DIR``): ``sweep.csv`` (one row
per plant × controller × joint), ``summary.csv`` (per controller, joint and metric:
counts, failure and divergence rates, mean, std, min, percentiles 5/25/50/75/95, max),
``plants.csv`` (one row per plant), ``sweep.json``, ``config.toml`` and the box plot
``sweep_box.png``/``.svg``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import threading
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gtctlc.checks import integer, is_finite_number, joint_vector, number
from gtctlc.errors import ConfigError, did_you_mean

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.executors import Completed, Executor
    from gtctlc.experiments import Experiment
    from gtctlc.robot import Robot

__all__ = [
    "PlantSpec",
    "STATUSES",
    "SUMMARY_METRICS",
    "SweepResult",
    "SweepSpec",
    "SweepTask",
    "add_cli",
    "draw_plants",
    "run_sweep",
    "run_task",
    "summarize",
]

#: Run statuses in the table.
STATUSES = ("ok", "diverged", "error")
#: Metrics drawn in the box plot and printed by the CLI.
SUMMARY_METRICS = ("rms_error_rad", "itae", "overshoot_pct", "chattering")
#: Units of the metrics, for axis labels.
METRIC_UNITS = {"overshoot_pct": "%", "rise_time_s": "s", "settling_time_s": "s",
                "steady_state_error_rad": "rad", "rms_error_rad": "rad", "iae": "rad·s",
                "itae": "rad·s²", "peak_torque_nm": "N·m", "effort": "N²·m²·s",
                "chattering": "N·m", "torque_tv_per_s": "N·m/s", "saturation_pct": "%"}
#: Percentiles of summary.csv [%].
PERCENTILES = (5, 25, 50, 75, 95)


# ---------------------------------------------------------------------- plants
PerJoint = float | tuple[float, ...]


def _per_joint(value, what: str, *, positive: bool = False, allow_none: bool = False):
    """A scalar (kept a float) or one number per joint (a tuple), checked."""
    if value is None and allow_none:
        return None
    arr = joint_vector(value, None, what, error=ConfigError,
                       sign="positive" if positive else None)
    return float(arr) if arr.ndim == 0 else tuple(arr.tolist())


@dataclass(frozen=True)
class PlantSpec:
    """One Monte Carlo plant: the perturbation of the nominal robot and its noise seed.

    Attributes:
        mass_scale: Factor on each link body's mass, scalar or one per joint, > 0.
        inertia_scale: Factor on each link's rotational inertia; None = mass_scale.
        payload_mass: Point payload [kg], ≥ 0 (0: none).
        payload_frame: Frame carrying it; None = the config's
            ``scenarios.model_error.payload_frame``.
        extra_viscous_friction: Viscous friction added to the nominal's [N·m·s/rad],
            scalar or per joint. The distribution draws ≥ 0; a negative value makes an
            energy-injecting (unstable) plant, useful to test divergence handling.
        disturbance_seed: Seed of this plant's torque noise; None = no disturbance.
        label: Name in the tables (default ``plant<i>``).
    """

    mass_scale: PerJoint = 1.0
    inertia_scale: PerJoint | None = None
    payload_mass: float = 0.0
    payload_frame: str | None = None
    extra_viscous_friction: PerJoint = 0.0
    disturbance_seed: int | None = None
    label: str = ""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "mass_scale", _per_joint(self.mass_scale, "mass_scale", positive=True))
        set_(self, "inertia_scale", _per_joint(self.inertia_scale, "inertia_scale",
                                               positive=True, allow_none=True))
        set_(self, "extra_viscous_friction",
             _per_joint(self.extra_viscous_friction, "extra_viscous_friction"))
        set_(self, "payload_mass", number(self.payload_mass, "payload_mass", error=ConfigError,
                                          sign="nonnegative", unit="kg"))
        integer(self.disturbance_seed, "disturbance_seed", error=ConfigError, optional=True)

    def build(self, exp: Experiment) -> Robot:
        """The perturbed plant: a copy of the experiment's nominal robot.

        Raises:
            RobotError: a wrong-length vector, a payload with no frame here or in the
                config, or an unknown payload frame.
        """
        from gtctlc.robot import scaled_plant

        me = exp.config.scenarios.model_error
        return scaled_plant(exp.robot, name=f"{exp.robot.name}-{self.label or 'plant'}",
                            mass_scale=self.mass_scale, inertia_scale=self.inertia_scale,
                            payload_mass=self.payload_mass,
                            payload_frame=self.payload_frame or me.payload_frame,
                            payload_offset=me.payload_offset,
                            extra_viscous_friction=self.extra_viscous_friction)

    def per_joint(self, n: int) -> dict[str, list[float]]:
        """mass_scale, inertia_scale and extra_viscous_friction as n values each."""
        def vec(key: str, v) -> list[float]:
            return joint_vector(v, n, f"plant {self.label!r} {key}", error=ConfigError).tolist()

        inertia = self.mass_scale if self.inertia_scale is None else self.inertia_scale
        return {"mass_scale": vec("mass_scale", self.mass_scale),
                "inertia_scale": vec("inertia_scale", inertia),
                "extra_viscous_friction": vec("extra_viscous_friction",
                                              self.extra_viscous_friction)}


@dataclass(frozen=True)
class SweepSpec:
    """The Monte Carlo distribution of plants (see the module docstring).

    Attributes:
        n: Number of plants, ≥ 1.
        mass_spread: Mass scale ~ U[1 − s, 1 + s] per link, 0 ≤ s < 1.
        inertia_spread: Inertia scale ~ U[1 − s, 1 + s] per link, drawn independently;
            None = the inertia scales with the mass.
        payload_max: Payload mass ~ U[0, payload_max] [kg], ≥ 0, at the config's
            model_error payload_frame (ignored if the config names none).
        friction_max: Extra viscous friction ~ U[0, friction_max] [N·m·s/rad], ≥ 0.
        disturbance: Torque noise on every plant; None = the config's
            ``scenarios.disturbance.enabled``.
        seed: Seed of the draws; None = the config's ``seed``.
    """

    n: int = 20
    mass_spread: float = 0.2
    inertia_spread: float | None = None
    payload_max: float = 2.0
    friction_max: float = 0.0
    disturbance: bool | None = None
    seed: int | None = None

    def __post_init__(self) -> None:
        integer(self.n, "sweep n", error=ConfigError, minimum=1)
        for key in ("mass_spread", "inertia_spread"):
            v = getattr(self, key)
            if v is None and key == "inertia_spread":
                continue
            if not is_finite_number(v) or not 0 <= v < 1:
                raise ConfigError(f"sweep {key} = {v!r}: expected a number in [0, 1) "
                                  "(scales are drawn from U[1 - s, 1 + s] and must stay > 0)")
        for key, unit in (("payload_max", "kg"), ("friction_max", "N·m·s/rad")):
            number(getattr(self, key), f"sweep {key}", error=ConfigError, sign="nonnegative",
                   unit=unit)
        integer(self.seed, "sweep seed", error=ConfigError, optional=True)


def draw_plants(config: Config, spec: SweepSpec, n_joints: int) -> list[PlantSpec]:
    """The spec's N plants, drawn deterministically from the seed.

    Args:
        config: The config (its seed, payload frame and disturbance switch).
        spec: The distribution.
        n_joints: Joints of the robot.

    Returns:
        N PlantSpecs labelled ``plant0`` … ``plant<N-1>``.
    """
    import numpy as np

    seed = config.seed if spec.seed is None else spec.seed
    disturbance = (config.scenarios.disturbance.enabled if spec.disturbance is None
                   else spec.disturbance)
    payload_ok = bool(config.scenarios.model_error.payload_frame)
    plants = []
    for i, child in enumerate(np.random.SeedSequence(seed).spawn(spec.n)):
        rng = np.random.default_rng(child)
        # always the same draws in the same order, whatever the options
        ms = rng.uniform(1 - spec.mass_spread, 1 + spec.mass_spread, n_joints)
        inert = rng.uniform(1 - (spec.inertia_spread or 0.0), 1 + (spec.inertia_spread or 0.0),
                            n_joints)
        payload = float(rng.uniform(0.0, spec.payload_max))
        friction = rng.uniform(0.0, spec.friction_max, n_joints)
        dseed = int(rng.integers(0, 2**63 - 1))
        plants.append(PlantSpec(
            mass_scale=tuple(float(x) for x in ms),
            inertia_scale=None if spec.inertia_spread is None else tuple(float(x) for x in inert),
            payload_mass=payload if payload_ok else 0.0,
            extra_viscous_friction=tuple(float(x) for x in friction),
            disturbance_seed=dseed if disturbance else None,
            label=f"plant{i}",
        ))
    return plants


# ---------------------------------------------------------------------- one run
@dataclass(frozen=True)
class SweepTask:
    """The picklable payload of one run: config, plant, controller, noise power.

    Attributes:
        config: The (frozen) config; the worker builds its Experiment once.
        plant: The perturbation.
        plant_index: Row key of the plant in the table.
        controller: Controller name in the config.
        noise_power: Simulink noise power per joint [N²·m²·s], or None (no noise).
    """

    config: Config
    plant: PlantSpec
    plant_index: int
    controller: str
    noise_power: tuple[float, ...] | None = None


_CACHE: dict[str, Experiment] = {}
_CACHE_LOCK = threading.Lock()


def _cache_key(config: Config) -> str:
    return f"{config.source}\n{config.to_toml()}"


def experiment_for(config: Config) -> Experiment:
    """The Experiment of a config, built once per process (cached by its TOML text)."""
    key = _cache_key(config)
    with _CACHE_LOCK:
        exp = _CACHE.get(key)
        if exp is None:
            from gtctlc.errors import PhysicalInertiaWarning
            from gtctlc.experiments import build_experiment

            with warnings.catch_warnings():  # the parent showed them once already
                warnings.simplefilter("ignore", PhysicalInertiaWarning)
                exp = build_experiment(config)
            if len(_CACHE) >= 8:
                _CACHE.clear()
            _CACHE[key] = exp
    return exp


def _remember(exp: Experiment) -> None:
    with _CACHE_LOCK:
        _CACHE[_cache_key(exp.config)] = exp


def plant_noise(exp: Experiment, plant: PlantSpec, power) -> Any:
    """This plant's torque noise on the control grid (N+1, n) [N·m], or None."""
    if plant.disturbance_seed is None or power is None:
        return None
    import numpy as np

    from gtctlc.sim.disturbance import band_limited_white_noise

    d = exp.config.scenarios.disturbance
    rng = np.random.default_rng(plant.disturbance_seed)
    return band_limited_white_noise(exp.settings.n_steps + 1, exp.settings.control_dt,
                                    d.sample_time, np.asarray(power, float), rng)


def run_task(task: SweepTask) -> list[dict]:
    """Run one controller on one plant; one row per joint (status ok or diverged).

    This is the function the executor ships to the workers.
    """
    from gtctlc.experiments import run_one
    from gtctlc.metrics import METRIC_KEYS, trace_metrics

    exp = experiment_for(task.config)
    plant = task.plant.build(exp)
    noise = plant_noise(exp, task.plant, task.noise_power)
    trace, failure = run_one(exp, "sweep", task.controller, plant, noise)
    if failure is None:
        metrics = trace_metrics(trace)
        return [_row(task, exp, j, "ok", "", {k: m[k] for k in METRIC_KEYS})
                for j, m in enumerate(metrics)]
    nan = {k: math.nan for k in METRIC_KEYS}
    return [_row(task, exp, j, "diverged", failure.message, nan)
            for j in range(exp.robot.nv)]


def _row(task: SweepTask, exp: Experiment, j: int, status: str, message: str,
         metrics: dict) -> dict:
    pj = task.plant.per_joint(exp.robot.nv)
    return {
        "plant": task.plant_index,
        "label": task.plant.label or f"plant{task.plant_index}",
        "controller": task.controller,
        "joint": exp.robot.joint_names[j],
        "status": status,
        "message": message,
        "mass_scale": pj["mass_scale"][j],
        "inertia_scale": pj["inertia_scale"][j],
        "payload_mass": task.plant.payload_mass,
        "extra_viscous_friction": pj["extra_viscous_friction"][j],
        "disturbance_seed": task.plant.disturbance_seed,
        **metrics,
    }


def _error_rows(task: SweepTask, joint_names: list[str], message: str) -> list[dict]:
    from gtctlc.metrics import METRIC_KEYS

    out = []
    try:
        pj = task.plant.per_joint(len(joint_names))
    except ConfigError:
        pj = {k: [math.nan] * len(joint_names)
              for k in ("mass_scale", "inertia_scale", "extra_viscous_friction")}
    for j, joint in enumerate(joint_names):
        out.append({
            "plant": task.plant_index,
            "label": task.plant.label or f"plant{task.plant_index}",
            "controller": task.controller, "joint": joint, "status": "error",
            "message": message, "mass_scale": pj["mass_scale"][j],
            "inertia_scale": pj["inertia_scale"][j], "payload_mass": task.plant.payload_mass,
            "extra_viscous_friction": pj["extra_viscous_friction"][j],
            "disturbance_seed": task.plant.disturbance_seed,
            **{k: math.nan for k in METRIC_KEYS},
        })
    return out


# ---------------------------------------------------------------------- results
@dataclass
class SweepResult:
    """A finished (or interrupted) sweep.

    Attributes:
        config: The config that ran.
        plants: The plants, by index.
        controllers: The controllers, in order.
        rows: One dict per plant × controller × joint, in that order (finished runs only).
        spec: The distribution (None for explicit plants).
        backend: Executor name and worker count, e.g. ``"process×2"``.
        total_runs: Plant × controller runs asked for.
        finished_runs: Runs that finished (ok, diverged or error).
        interrupted: Ctrl-C cut the sweep short.
        seconds: Wall time of the runs [s].
        noise_power: Per-joint noise power used [N²·m²·s], or None.
    """

    config: Config
    plants: list[PlantSpec]
    controllers: list[str]
    rows: list[dict] = field(default_factory=list)
    spec: SweepSpec | None = None
    backend: str = "serial"
    total_runs: int = 0
    finished_runs: int = 0
    interrupted: bool = False
    seconds: float = 0.0
    noise_power: tuple[float, ...] | None = None

    @property
    def table(self):
        """The rows as a pandas DataFrame (plant, controller, joint columns kept)."""
        import pandas as pd

        return pd.DataFrame(self.rows, columns=_columns())

    def summary(self) -> list[dict]:
        """Summary records: see :func:`summarize`."""
        return summarize(self.rows, self.controllers)

    @property
    def runs_per_second(self) -> float:
        """Finished runs per wall-clock second."""
        return self.finished_runs / self.seconds if self.seconds > 0 else math.nan

    def status_counts(self) -> dict[str, dict[str, int]]:
        """Runs per status, by controller."""
        out = {c: dict.fromkeys(STATUSES, 0) for c in self.controllers}
        seen = set()
        for r in self.rows:
            key = (r["plant"], r["controller"])
            if key not in seen:
                seen.add(key)
                out[r["controller"]][r["status"]] += 1
        return out

    def plot(self, metrics: Sequence[str] = SUMMARY_METRICS):
        """Box plots (points overlaid) of metrics per controller, one column per joint."""
        return plot_sweep(self.rows, self.controllers, metrics)

    def write(self, folder: str | Path, *, figures: bool = True) -> list[Path]:
        """Write sweep.csv, summary.csv, plants.csv, sweep.json, config.toml, figures."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        paths = [folder / "sweep.csv", folder / "summary.csv", folder / "plants.csv",
                 folder / "sweep.json", folder / "config.toml"]
        paths[0].write_text(_csv(self.rows, _columns()))
        summ = self.summary()
        paths[1].write_text(_csv(summ, list(summ[0]) if summ else ["controller"]))
        paths[2].write_text(self._plants_csv())
        paths[3].write_text(json.dumps(self._meta(), indent=1) + "\n")
        paths[4].write_text(self.config.to_toml())
        if figures and self.rows:
            from gtctlc.plots import save_figure

            fig = self.plot()
            paths += save_figure(fig, folder, "sweep_box")
            import matplotlib.pyplot as plt

            plt.close(fig)
        return paths

    def _plants_csv(self) -> str:
        n = len(self._joint_names())
        names = self._joint_names()
        rows = []
        for i, p in enumerate(self.plants):
            pj = p.per_joint(n)
            row: dict[str, Any] = {"plant": i, "label": p.label or f"plant{i}"}
            for key, vals in pj.items():
                row.update({f"{key}[{names[j]}]": v for j, v in enumerate(vals)})
            row["payload_mass"] = p.payload_mass
            row["payload_frame"] = (p.payload_frame or
                                    self.config.scenarios.model_error.payload_frame or "")
            row["disturbance_seed"] = p.disturbance_seed
            rows.append(row)
        return _csv(rows, list(rows[0]) if rows else ["plant"])

    def _joint_names(self) -> list[str]:
        names = list(dict.fromkeys(r["joint"] for r in self.rows))
        if not names:
            names = experiment_for(self.config).robot.joint_names
        return names

    def _meta(self) -> dict:
        return {
            "config": self.config.name,
            "spec": None if self.spec is None else dataclasses.asdict(self.spec),
            "plants": len(self.plants),
            "controllers": self.controllers,
            "backend": self.backend,
            "total_runs": self.total_runs,
            "finished_runs": self.finished_runs,
            "complete": self.finished_runs == self.total_runs,
            "interrupted": self.interrupted,
            "seconds": self.seconds,
            "runs_per_second": self.runs_per_second,
            "noise_power": None if self.noise_power is None else list(self.noise_power),
            "status_counts": self.status_counts(),
        }


def _columns() -> list[str]:
    from gtctlc.metrics import METRIC_KEYS

    return ["plant", "label", "controller", "joint", "status", "message", "mass_scale",
            "inertia_scale", "payload_mass", "extra_viscous_friction", "disturbance_seed",
            *METRIC_KEYS]


def _csv(rows: Sequence[dict], columns: Sequence[str]) -> str:
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow(["" if r.get(k) is None else (repr(r[k]) if isinstance(r[k], float)
                                                  else r[k]) for k in columns])
    return buf.getvalue()


def summarize(rows: Sequence[dict], controllers: Sequence[str] | None = None) -> list[dict]:
    """Per controller × joint (and ``"all"`` joints pooled) × metric statistics.

    Rates count runs (plant × controller): failure_rate = (diverged + error) / runs,
    divergence_rate = diverged / runs. The statistics are over the finite values of the
    ok runs (``n_values`` of them): mean, sample std (ddof = 1; NaN below 2 values), min,
    the percentiles :data:`PERCENTILES` (linear interpolation) and max.

    Args:
        rows: Table rows as :func:`run_task` makes them.
        controllers: Order of the controllers (default: first appearance).
    """
    import numpy as np

    from gtctlc.metrics import METRIC_KEYS

    names = list(controllers or dict.fromkeys(r["controller"] for r in rows))
    joints = list(dict.fromkeys(r["joint"] for r in rows))
    keys = [k for k in METRIC_KEYS if any(k in r for r in rows)]
    out = []
    for c in names:
        mine = [r for r in rows if r["controller"] == c]
        runs: dict[int, str] = {}
        for r in mine:
            runs.setdefault(r["plant"], r["status"])
        n_runs = len(runs)
        counts = {s: sum(1 for v in runs.values() if v == s) for s in STATUSES}
        rates = {
            "n_runs": n_runs, "n_ok": counts["ok"], "n_diverged": counts["diverged"],
            "n_error": counts["error"],
            "failure_rate": ((counts["diverged"] + counts["error"]) / n_runs
                             if n_runs else math.nan),
            "divergence_rate": counts["diverged"] / n_runs if n_runs else math.nan,
        }
        for joint in [*joints, "all"]:
            sel = [r for r in mine if r["status"] == "ok" and joint in (r["joint"], "all")]
            for key in keys:
                vals = np.array([r[key] for r in sel], dtype=float)
                vals = vals[np.isfinite(vals)]
                stats: dict[str, float] = {"n_values": int(vals.size)}
                if vals.size:
                    pct = np.percentile(vals, PERCENTILES)
                    stats.update(mean=float(vals.mean()),
                                 std=float(vals.std(ddof=1)) if vals.size > 1 else math.nan,
                                 min=float(vals.min()),
                                 **{f"p{p}": float(v) for p, v in zip(PERCENTILES, pct,
                                                                     strict=True)},
                                 max=float(vals.max()))
                else:
                    stats.update(mean=math.nan, std=math.nan, min=math.nan,
                                 **{f"p{p}": math.nan for p in PERCENTILES}, max=math.nan)
                out.append({"controller": c, "joint": joint, "metric": key, **rates, **stats})
    return out


def plot_sweep(rows: Sequence[dict], controllers: Sequence[str],
               metrics: Sequence[str] = SUMMARY_METRICS):
    """A box plot per metric (rows) and joint (columns), one box per controller.

    Each box spans the ok runs; the points are the runs (deterministic jitter); the
    x labels count the failed runs. Returns the Figure.
    """
    import numpy as np

    from gtctlc.plots import COLORS, _pyplot

    plt = _pyplot()
    joints = list(dict.fromkeys(r["joint"] for r in rows))
    fig, axes = plt.subplots(len(metrics), len(joints), squeeze=False,
                             figsize=(3.2 * len(joints) + 1, 2.4 * len(metrics) + 0.8))
    jitter = np.random.default_rng(0)
    failed = {c: len({r["plant"] for r in rows if r["controller"] == c and r["status"] != "ok"})
              for c in controllers}
    labels = [f"{c}\n({failed[c]} failed)" if failed[c] else c for c in controllers]
    for a, key in enumerate(metrics):
        for b, joint in enumerate(joints):
            ax = axes[a, b]
            data = []
            for c in controllers:
                v = np.array([r[key] for r in rows if r["controller"] == c
                              and r["joint"] == joint and r["status"] == "ok"], dtype=float)
                data.append(v[np.isfinite(v)])
            pos = np.arange(1, len(controllers) + 1)
            nonempty = [i for i, d in enumerate(data) if d.size]
            if nonempty:
                box = ax.boxplot([data[i] for i in nonempty], positions=pos[nonempty],
                                 widths=0.6, showfliers=False, patch_artist=True)
                for patch, i in zip(box["boxes"], nonempty, strict=True):
                    patch.set_facecolor(COLORS.get(controllers[i], "#7f7f7f"))
                    patch.set_alpha(0.35)
            for i, d in enumerate(data):
                ax.plot(pos[i] + jitter.uniform(-0.15, 0.15, d.size), d, ".", ms=3,
                        color=COLORS.get(controllers[i], "#7f7f7f"))
            ax.set_xticks(pos, labels, fontsize=7)
            if a == 0:
                ax.set_title(joint)
            if b == 0:
                unit = METRIC_UNITS.get(key)
                ax.set_ylabel(f"{key} [{unit}]" if unit else key, fontsize=8)
            ax.grid(True, axis="y", alpha=0.3)
    n_plants = len({r["plant"] for r in rows})
    fig.suptitle(f"Monte Carlo sweep: {n_plants} plants")
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------- running
def signal_noise_power(exp: Experiment) -> tuple[float, ...]:
    """Noise power per joint [N²·m²·s] as scenario 2 sets it, from the nominal run.

    power = power_fraction · P_signal · T_s with P_signal the mean-square torque of the
    signal controller's undisturbed step run on the nominal robot.

    Raises:
        ConfigError: the signal controller is missing or diverged.
    """
    from gtctlc.experiments import run_one
    from gtctlc.sim.disturbance import noise_power, signal_power

    d = exp.config.scenarios.disturbance
    exp.config.controller(d.signal_controller)  # raises with the valid names
    tr, failure = run_one(exp, "step", d.signal_controller, exp.robot)
    if failure is not None:
        raise ConfigError(f"the disturbance's signal controller {d.signal_controller!r} "
                          f"diverged on the nominal step: {failure.message}")
    power = noise_power(signal_power(tr.tau), d.power_fraction, d.sample_time)
    return tuple(float(x) for x in power)


def run_sweep(config: Config | str, spec: SweepSpec | None = None, *,
              plants: Sequence[PlantSpec] | None = None,
              controllers: Sequence[str] | None = None,
              executor: Executor | None = None, quiet: bool = True) -> SweepResult:
    """Run every controller on every plant.

    Args:
        config: A Config, or a path / shipped config name.
        spec: The plant distribution (default :class:`SweepSpec()`); ignored when
            ``plants`` is given.
        plants: Explicit plants instead of a random draw.
        controllers: Controller names (default: all in the config, in order).
        executor: Where the runs go (default: :class:`~gtctlc.executors.SerialExecutor`).
            The caller keeps ownership (it is not closed here).
        quiet: No progress output (tqdm on a terminal, plain lines otherwise).

    Returns:
        The SweepResult; rows in plant × controller × joint order whatever the backend.

    Raises:
        ConfigError: bad config, spec, or an unknown controller name.
    """
    from gtctlc.config import load_config
    from gtctlc.executors import Progress, SerialExecutor, TaskError

    if isinstance(config, str | Path):
        config = load_config(config)
    exp = build_and_cache(config)
    names = list(controllers) if controllers is not None else exp.controller_names
    if not names:
        raise ConfigError("sweep: no controller to run")
    for name in names:
        if name not in exp.controller_names:
            raise ConfigError(f"unknown controller {name!r}"
                              f"{did_you_mean(name, exp.controller_names)}")
    if len(set(names)) != len(names):
        raise ConfigError(f"sweep controllers {names}: each name may appear only once")
    if plants is None:
        spec = spec or SweepSpec()
        plants = draw_plants(config, spec, exp.robot.nv)
    else:
        spec = None
        plants = list(plants)
        if not plants:
            raise ConfigError("sweep: the plant list is empty; expected at least one plant")
        for i, p in enumerate(plants):
            if not isinstance(p, PlantSpec):
                raise ConfigError(f"plants[{i}] = {p!r}: expected a PlantSpec")
    power = (signal_noise_power(exp) if any(p.disturbance_seed is not None for p in plants)
             else None)
    tasks = [SweepTask(config, p, i, name, power)
             for i, p in enumerate(plants) for name in names]
    executor = executor or SerialExecutor()
    progress = Progress(len(tasks), quiet=quiet, desc="sweep")

    def on_result(i: int, r) -> None:
        ok = not isinstance(r, TaskError) and all(row["status"] == "ok" for row in r)
        progress.step(ok)

    try:
        done = executor.run(run_task, tasks, on_result=on_result)
    finally:
        progress.close()
    return _collect(config, spec, plants, names, tasks, done, exp, executor, power)


def build_and_cache(config: Config) -> Experiment:
    """Build (and validate) a config's Experiment here, and cache it for this process."""
    from gtctlc.experiments import build_experiment

    exp = build_experiment(config)
    _remember(exp)  # the serial backend reuses it
    return exp


def _collect(config, spec, plants, names, tasks, done: Completed, exp, executor,
             power) -> SweepResult:
    from gtctlc.executors import TaskError

    rows: list[dict] = []
    for i, r in done.ordered():
        if isinstance(r, TaskError):
            rows += _error_rows(tasks[i], exp.robot.joint_names, str(r))
        else:
            rows += r
    return SweepResult(config=config, plants=list(plants), controllers=names, rows=rows,
                       spec=spec, backend=f"{executor.name}×{executor.workers}",
                       total_runs=len(tasks), finished_runs=len(done.results),
                       interrupted=done.interrupted, seconds=done.seconds,
                       noise_power=power)


# ---------------------------------------------------------------------- CLI
def _nonneg_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(v) and v >= 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number ≥ 0")
    return v


def _pos_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be ≥ 1")
    return v


def add_executor_options(p: argparse.ArgumentParser) -> None:
    """--workers and --dask (shared with ``gtctlc tune``)."""
    p.add_argument("--workers", metavar="W", type=_pos_int,
                   help="local worker processes (default: the usable CPUs); 1 runs serially "
                        "in this process")
    p.add_argument("--dask", metavar="ADDRESS",
                   help="run on a Dask cluster: a scheduler address (tcp://host:8786), or "
                        "'local' for a loopback LocalCluster of --workers processes "
                        "(needs the dask extra)")


def add_distribution_options(p: argparse.ArgumentParser) -> None:
    """The SweepSpec options (shared with ``gtctlc tune --mc``)."""
    d = SweepSpec()
    p.add_argument("--mass-spread", metavar="S", type=_nonneg_float, default=d.mass_spread,
                   help="link mass scale ~ U[1-S, 1+S] per link (default %(default)s)")
    p.add_argument("--inertia-spread", metavar="S", type=_nonneg_float, default=None,
                   help="link inertia scale ~ U[1-S, 1+S], drawn independently (default: "
                        "the inertia scales with the mass)")
    p.add_argument("--payload-max", metavar="KG", type=_nonneg_float, default=d.payload_max,
                   help="payload mass ~ U[0, KG] at the config's model_error payload_frame "
                        "(default %(default)s kg; none if the config names no frame)")
    p.add_argument("--friction-max", metavar="B", type=_nonneg_float, default=d.friction_max,
                   help="extra viscous friction ~ U[0, B] N·m·s/rad per joint "
                        "(default %(default)s)")
    p.add_argument("--no-disturbance", action="store_true",
                   help="no torque noise (default: as scenarios.disturbance.enabled)")


def spec_from_args(args, n: int) -> SweepSpec:
    """The SweepSpec of parsed CLI options."""
    return SweepSpec(n=n, mass_spread=args.mass_spread, inertia_spread=args.inertia_spread,
                     payload_max=args.payload_max, friction_max=args.friction_max,
                     disturbance=False if args.no_disturbance else None, seed=args.seed)


def add_cli(subparsers) -> None:
    """Register ``gtctlc sweep``."""
    from gtctlc.cli import _csv_list, _positive_float

    p = subparsers.add_parser(
        "sweep", help="Monte Carlo robustness: every controller on N perturbed plants",
        description="Draw N plants from a seeded distribution of model errors (link mass "
                    "and inertia scales, payload, friction) and disturbance seeds, run every "
                    "controller on each (CTC and SMC keep the nominal model), and write "
                    "DIR/sweep.csv (plant × controller × joint), DIR/summary.csv and a box "
                    "plot. The same seed gives the same tables on every backend.")
    p.add_argument("config", nargs="?", default="paper",
                   help="config file, or the name of a shipped config (default: paper)")
    p.add_argument("--n", metavar="N", type=_pos_int, default=SweepSpec.n,
                   help="number of plants (default %(default)s)")
    p.add_argument("--out", metavar="DIR", type=Path,
                   help="output folder (default: runs/<timestamp>-<config name>-sweep); an "
                        "existing folder is an error unless --force")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("--controllers", metavar="A,B", type=_csv_list,
                   help="comma-separated controller names (default: all in the config)")
    p.add_argument("--duration", metavar="SECONDS", type=_positive_float,
                   help="simulated time per run, overriding the config")
    add_distribution_options(p)
    p.add_argument("--seed", type=int, default=None,
                   help="seed of the draws (default: the config's seed)")
    add_executor_options(p)
    p.add_argument("--no-figures", action="store_true", help="skip the box plot")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(handler=_cmd_sweep)


def _cmd_sweep(args) -> int:
    from gtctlc.config import load_config
    from gtctlc.executors import make_executor
    from gtctlc.metrics import records_to_markdown
    from gtctlc.runfolder import staged_run_folder

    cfg = load_config(args.config)
    if args.duration is not None:
        cfg = cfg.with_duration(args.duration)
    spec = spec_from_args(args, args.n)
    out = args.out or Path("runs") / f"{time.strftime('%Y%m%d-%H%M%S')}-{cfg.name}-sweep"
    if Path(out).exists() and not args.force:
        raise ConfigError(f"output folder {str(out)!r} already exists; pass --force to "
                          "replace it")
    with make_executor(args.workers, args.dask) as ex:
        result = run_sweep(cfg, spec, controllers=args.controllers, executor=ex,
                           quiet=args.quiet)
    with staged_run_folder(out, force=args.force,
                           manifest_extra={"command": "sweep", "config": cfg.name}) as stage:
        result.write(stage, figures=not args.no_figures)
    rows = [r for r in result.summary() if r["joint"] == "all"
            and r["metric"] in SUMMARY_METRICS]
    print(records_to_markdown(rows, ["controller", "metric", "n_runs", "failure_rate",
                                     "mean", "std", "p5", "p50", "p95"]))
    state = "complete" if not result.interrupted else "INTERRUPTED (finished runs kept)"
    print(f"{result.finished_runs}/{result.total_runs} runs {state} on {result.backend} in "
          f"{result.seconds:.1f} s ({result.runs_per_second:.2f} runs/s); results in "
          f"{Path(out).expanduser().resolve()}")
    if result.interrupted:
        print("gtctlc: sweep interrupted; the finished runs were written", file=sys.stderr)
        return 130
    return 0
