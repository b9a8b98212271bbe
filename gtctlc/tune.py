"""Gain optimisation: SciPy's differential evolution against a documented cost.

``gtctlc tune CONFIG --controller NAME`` tunes one controller's gains (λ, K, φ, K_p, K_v,
the fuzzy input/output scales and the supervisor's input scale, as the family has them)
on the config's reference, over a short horizon, and writes the tuned gains as a TOML
``[controllers.NAME]`` snippet, the full config with them merged (which ``gtctlc run``
accepts), and a before/after table.

Cost. For one plant p, with the metrics of :mod:`gtctlc.metrics` per joint j,

    J_p = Σ_j [ w_itae · ITAE_j + w_os · overshoot_pct_j / 100 + w_ch · chattering_j ]

with ITAE [rad·s²] = ∫ t·|e| dt, overshoot_pct [%] (NaN, for a joint with no step, counts
0) and chattering [N·m] = RMS of the per-control-step torque increment. A run that
diverges costs ``w_div`` instead (default 1000, far above any finished run). The cost is
the mean over the plants: J = (1 / P) Σ_p J_p, the plants being the nominal robot
(undisturbed) and, with ``mc = M > 0``, M Monte Carlo plants drawn as ``gtctlc sweep``
draws them (:func:`gtctlc.sweep.draw_plants`, with their disturbances). Default weights
(:class:`CostWeights`): w_itae = 10 1/(rad·s²), w_os = 1, w_ch = 0.01 1/(N·m), w_div = 1000.

Search space. Each tuned gain g = c · g₀ is a factor c on its starting value g₀ (the
config's gain, or the family's default), one factor per gain shared by all joints (the
per-joint ratios of g₀ kept), or one per joint with ``per_joint``. The optimiser works on
ln c. Default bounds c ∈ [0.25, 4] (``scale_range``); absolute bounds [lo, hi] per gain
(in the gain's unit) come from ``TuneSpec.bounds`` or a ``--bounds FILE``:

    # bounds.toml: per controller name, per gain key, [low, high] in the gain's unit
    [CTC]
    kp = [25.0, 400.0]    # [1/s²]
    kv = [5.0, 40.0]      # [1/s]

With shared factors the absolute bounds hold on every joint (c ∈ [max_j lo/g₀_j,
min_j hi/g₀_j]). A gain that starts at 0 (φ = 0 selects sgn) cannot be scaled and is
left out. The starting gains are put in the initial population when they lie inside the
bounds, so the tuned cost is never above the starting one.

Optimiser. ``scipy.optimize.differential_evolution`` with a fixed seed (the config's),
``updating='deferred'``, no polishing, small defaults (popsize 6 × dimensions, 10
generations), and ``workers=`` the map of an :class:`~gtctlc.executors.Executor`: every
candidate is one picklable task, so the result is the same on every backend. The tuned
gains are rounded to 6 significant digits and re-evaluated; if they do not beat the
starting gains, the starting gains are kept.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gtctlc.checks import integer, is_finite_number, number
from gtctlc.controllers.registry import GAIN_UNITS, family
from gtctlc.errors import ConfigError, did_you_mean

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.executors import Executor
    from gtctlc.sweep import PlantSpec, SweepSpec

__all__ = [
    "CostBreakdown",
    "CostWeights",
    "GainCost",
    "TuneResult",
    "TuneSpec",
    "add_cli",
    "read_bounds",
    "tune",
]

# ---------------------------------------------------------------------- specs
@dataclass(frozen=True)
class CostWeights:
    """Weights of the cost (see the module docstring).

    Attributes:
        itae: w_itae [1/(rad·s²)] on ITAE per joint.
        overshoot: w_os on overshoot_pct / 100 per joint.
        chattering: w_ch [1/(N·m)] on chattering per joint.
        diverged: Cost of a diverged run (replaces its J_p).
    """

    itae: float = 10.0
    overshoot: float = 1.0
    chattering: float = 0.01
    diverged: float = 1000.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            number(getattr(self, f.name), f"cost weight {f.name}", error=ConfigError,
                   sign="nonnegative")


@dataclass(frozen=True)
class TuneSpec:
    """What to tune and how.

    Attributes:
        controller: Controller name in the config.
        gains: Gain keys to tune (default: every tunable key of the family whose start
            is not 0).
        per_joint: One factor per joint instead of one per gain.
        scale_range: Default factor bounds (low, high) on the starting gains, 0 < low < high.
        bounds: Absolute bounds per gain key, ``{"kp": (25.0, 400.0)}`` [gain's unit].
        duration: Simulated horizon of each evaluation [s]; None = the config's.
        weights: The cost weights.
        mc: Monte Carlo plants besides the nominal one, ≥ 0.
        mc_spec: Their distribution (its ``n`` is ignored; default :class:`SweepSpec()`).
        popsize: DE population multiplier (population = popsize × dimensions), ≥ 2.
        maxiter: DE generations, ≥ 1.
        tol: DE relative convergence tolerance, ≥ 0.
        seed: Seed of DE and of the Monte Carlo draws; None = the config's.
    """

    controller: str
    gains: tuple[str, ...] | None = None
    per_joint: bool = False
    scale_range: tuple[float, float] = (0.25, 4.0)
    bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    duration: float | None = 1.0
    weights: CostWeights = field(default_factory=CostWeights)
    mc: int = 0
    mc_spec: SweepSpec | None = None
    popsize: int = 6
    maxiter: int = 10
    tol: float = 0.01
    seed: int | None = None

    def __post_init__(self) -> None:
        lo, hi = self.scale_range
        if not (is_finite_number(lo) and is_finite_number(hi) and 0 < lo < hi):
            raise ConfigError(f"tune scale_range = {self.scale_range!r}: expected "
                              "0 < low < high (factors on the starting gains)")
        for key, b in self.bounds.items():
            _check_bound(key, b, "tune bounds")
        if self.duration is not None:
            number(self.duration, "tune duration", error=ConfigError, sign="positive", unit="s")
        for key, low in (("mc", 0), ("popsize", 2), ("maxiter", 1)):
            integer(getattr(self, key), f"tune {key}", error=ConfigError, minimum=low)
        number(self.tol, "tune tol", error=ConfigError, sign="nonnegative")
        integer(self.seed, "tune seed", error=ConfigError, optional=True)


def _check_bound(key: str, b, where: str) -> tuple[float, float]:
    if (not isinstance(b, list | tuple) or len(b) != 2 or not all(is_finite_number(x) for x in b)
            or not 0 < b[0] < b[1]):
        raise ConfigError(f"{where} {key} = {b!r}: expected [low, high] with 0 < low < high "
                          f"[{GAIN_UNITS.get(key, 'gain unit')}]")
    return float(b[0]), float(b[1])


def read_bounds(path: str | Path, controller: str, ctype: str,
                names: Sequence[str]) -> dict[str, tuple[float, float]]:
    """The absolute bounds of one controller from a bounds TOML file (module docstring).

    Args:
        path: The file.
        controller: The controller being tuned (its table; absent = no bounds).
        ctype: Its family, for the valid keys.
        names: Every controller name of the config (other tables are checked, not used).

    Raises:
        ConfigError: missing/invalid file, unknown controller or gain key, bad bound.
    """
    p = Path(path).expanduser()
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"bounds file not found: {str(p)!r}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(f"bounds file {p.name} is not valid TOML: {exc}") from None
    for name, table in data.items():
        if name not in names:
            raise ConfigError(f"bounds file {p.name}: unknown controller {name!r}"
                              f"{did_you_mean(name, names)}")
        if not isinstance(table, dict):
            raise ConfigError(f"bounds file {p.name}: [{name}] must be a table of "
                              "gain = [low, high]")
    out = {}
    tunable = family(ctype).tunable
    for key, b in data.get(controller, {}).items():
        if key not in tunable:
            raise ConfigError(f"bounds file {p.name}: {controller}.{key} is not a tunable gain "
                              f"of a {ctype} controller{did_you_mean(key, tunable)}")
        out[key] = _check_bound(key, b, f"bounds file {p.name}: {controller}.")
    return out


# ---------------------------------------------------------------------- cost
@dataclass(frozen=True)
class CostBreakdown:
    """The cost of one gain set, and its parts (mean over the finished plants).

    Attributes:
        J: The cost.
        itae: Σ_j ITAE_j [rad·s²].
        overshoot_pct: Σ_j overshoot_j [%].
        chattering: Σ_j chattering_j [N·m].
        diverged: Plants on which the run diverged.
        plants: Plants evaluated.
    """

    J: float
    itae: float
    overshoot_pct: float
    chattering: float
    diverged: int
    plants: int


@dataclass(frozen=True)
class GainCost:
    """The picklable cost function x (ln factors) → J that DE evaluates.

    Attributes:
        config: The config at the tuning horizon.
        controller: Controller name.
        ctype: Its family.
        fixed: Gains of the config entry that are not tuned (e.g. m_hat).
        start: Starting value of every tuned key, per joint.
        variables: (key, joint index or None for shared) per dimension of x.
        plants: Nominal + Monte Carlo plants.
        noise_power: Disturbance power per joint [N²·m²·s] (None: no plant is disturbed).
        weights: Cost weights.
    """

    config: Config
    controller: str
    ctype: str
    fixed: dict[str, Any]
    start: dict[str, tuple[float, ...]]
    variables: tuple[tuple[str, int | None], ...]
    plants: tuple[PlantSpec, ...]
    noise_power: tuple[float, ...] | None
    weights: CostWeights

    def gains(self, x) -> dict[str, list[float]]:
        """The gains at ln-factors x (tuned keys as per-joint lists)."""
        out = {k: list(v) for k, v in self.start.items()}
        for (key, j), xi in zip(self.variables, x, strict=True):
            c = math.exp(float(xi))
            if j is None:
                out[key] = [g * c for g in self.start[key]]
            else:
                out[key][j] = self.start[key][j] * c
        return out

    def breakdown(self, gains: Mapping[str, Any]) -> CostBreakdown:
        """Simulate every plant with these gains (tuned keys; the rest fixed)."""
        from gtctlc.config import ControllerConfig
        from gtctlc.errors import SimulationDiverged
        from gtctlc.experiments import make_controller
        from gtctlc.metrics import trace_metrics
        from gtctlc.sim.engine import simulate
        from gtctlc.sweep import experiment_for, plant_noise

        exp = experiment_for(self.config)
        cc = ControllerConfig(self.controller, self.ctype, {**self.fixed, **dict(gains)})
        w = self.weights
        costs, parts, diverged = [], [], 0
        for p in self.plants:
            ctrl = make_controller(cc, exp.robot, exp)  # CTC/SMC: the nominal model
            try:
                tr = simulate(p.build(exp), ctrl, exp.reference, exp.settings, q0=exp.home,
                              disturbance=plant_noise(exp, p, self.noise_power),
                              scenario="tune")
            except SimulationDiverged:
                diverged += 1
                costs.append(w.diverged)
                continue
            m = trace_metrics(tr)
            itae = sum(r["itae"] for r in m)
            os_ = sum(_zero_nan(r["overshoot_pct"]) for r in m)
            ch = sum(_zero_nan(r["chattering"]) for r in m)
            parts.append((itae, os_, ch))
            costs.append(w.itae * itae + w.overshoot * os_ / 100.0 + w.chattering * ch)
        mean = ([sum(v) / len(parts) for v in zip(*parts, strict=True)] if parts
                else [math.nan] * 3)
        return CostBreakdown(J=sum(costs) / len(costs), itae=mean[0], overshoot_pct=mean[1],
                             chattering=mean[2], diverged=diverged, plants=len(self.plants))

    def __call__(self, x) -> float:
        return self.breakdown(self.gains(x)).J


def _zero_nan(v: float) -> float:
    return 0.0 if not math.isfinite(v) else float(v)


# ---------------------------------------------------------------------- result
@dataclass
class TuneResult:
    """The outcome of :func:`tune`.

    Attributes:
        config: The original config (full horizon).
        spec: What was tuned.
        ctype: The controller's family.
        start: Starting gains of the tuned keys, per joint.
        tuned: Tuned gains (6 significant digits), per joint; = start if not improved.
        before: Cost of the starting gains.
        after: Cost of the tuned gains.
        improved: The tuned gains beat the starting ones.
        factor_bounds: (key, joint or None, low, high) per dimension [factor].
        nfev: Cost evaluations.
        nit: DE generations.
        message: DE's message.
        history: Best J after each generation.
        seconds: Wall time [s].
        backend: Executor name × workers.
    """

    config: Config
    spec: TuneSpec
    ctype: str
    start: dict[str, list[float]]
    tuned: dict[str, list[float]]
    before: CostBreakdown
    after: CostBreakdown
    improved: bool
    factor_bounds: list[tuple[str, int | None, float, float]]
    nfev: int = 0
    nit: int = 0
    message: str = ""
    history: list[float] = field(default_factory=list)
    seconds: float = 0.0
    backend: str = "serial×1"

    def entry(self) -> dict[str, Any]:
        """The ``[controllers.NAME]`` table: type, the config's other gains, the tuned ones."""
        cc = self.config.controller(self.spec.controller)
        out: dict[str, Any] = {"type": cc.type, **cc.gains}
        for key, vals in self.tuned.items():
            out[key] = vals[0] if all(v == vals[0] for v in vals) else list(vals)
        return out

    def snippet(self) -> str:
        """The tuned gains as a TOML snippet to merge into the config."""
        import tomli_w

        name = self.spec.controller
        head = (f"# gtctlc tune {self.config.name} --controller {name}: cost "
                f"{self.before.J:.6g} -> {self.after.J:.6g} over {self.before.plants} "
                f"plant(s), horizon {self._horizon():g} s\n")
        return head + tomli_w.dumps({"controllers": {name: self.entry()}})

    def merged_config(self) -> dict:
        """The full config (its own horizon) with the tuned entry, as TOML-able data.

        A relative ``robot.urdf`` that resolves next to the config file is made absolute,
        so the merged file works from anywhere.
        """
        data = self.config.to_dict()
        data["controllers"][self.spec.controller] = self.entry()
        urdf = data["robot"].get("urdf")
        if urdf and self.config.source is not None:
            resolved = self.config.resolve_path(urdf)
            if resolved.is_file():
                data["robot"]["urdf"] = str(resolved.resolve())
        return data

    def write_config(self, path: str | Path) -> Path:
        """Write :meth:`merged_config` as TOML (checked by ``load_config``) to path."""
        import tomli_w

        from gtctlc.config import load_config

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        head = (f"# {self.config.name} with {self.spec.controller}'s gains tuned by "
                "`gtctlc tune` (see tune.md for the before/after table)\n")
        path.write_text(head + tomli_w.dumps(self.merged_config()), encoding="utf-8")
        load_config(path)  # it must round-trip
        return path

    def table(self) -> list[dict]:
        """Before/after rows: each tuned gain, then the cost and its parts."""
        def fmt(vals) -> str:
            vals = list(vals)
            if all(v == vals[0] for v in vals):
                return f"{vals[0]:.6g}"
            return "[" + ", ".join(f"{v:.6g}" for v in vals) + "]"

        rows = [{"item": key, "unit": GAIN_UNITS.get(key, ""), "before": fmt(self.start[key]),
                 "after": fmt(self.tuned[key])} for key in self.tuned]
        for item, unit, attr in (("cost J", "", "J"), ("ITAE (Σ joints)", "rad·s²", "itae"),
                                 ("overshoot (Σ joints)", "%", "overshoot_pct"),
                                 ("chattering (Σ joints)", "N·m", "chattering"),
                                 ("diverged runs", "", "diverged")):
            rows.append({"item": item, "unit": unit,
                         "before": _fmt_num(getattr(self.before, attr)),
                         "after": _fmt_num(getattr(self.after, attr))})
        return rows

    def markdown(self) -> str:
        """:meth:`table` as Markdown."""
        lines = ["| item | unit | before | after |", "|---|---|---|---|"]
        lines += [f"| {r['item']} | {r['unit']} | {r['before']} | {r['after']} |"
                  for r in self.table()]
        return "\n".join(lines) + "\n"

    def write(self, folder: str | Path) -> list[Path]:
        """Write tuned.toml, config_tuned.toml, tune.md, tune.csv and tune.json."""
        import csv
        import io

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        snippet = folder / "tuned.toml"
        snippet.write_text(self.snippet(), encoding="utf-8")
        full = self.write_config(folder / "config_tuned.toml")
        md = folder / "tune.md"
        md.write_text(self.markdown(), encoding="utf-8")
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=["item", "unit", "before", "after"],
                           lineterminator="\n")
        w.writeheader()
        w.writerows(self.table())
        table = folder / "tune.csv"
        table.write_text(buf.getvalue(), encoding="utf-8")
        meta = folder / "tune.json"
        meta.write_text(json.dumps(self._meta(), indent=1, default=str) + "\n")
        return [snippet, full, md, table, meta]

    def _horizon(self) -> float:
        return self.spec.duration or self.config.simulation.duration

    def _meta(self) -> dict:
        spec = dataclasses.asdict(self.spec)
        spec["bounds"] = {k: list(v) for k, v in self.spec.bounds.items()}
        return {
            "config": self.config.name, "controller": self.spec.controller,
            "type": self.ctype, "spec": spec, "horizon_s": self._horizon(),
            "start": self.start, "tuned": self.tuned, "improved": self.improved,
            "before": dataclasses.asdict(self.before), "after": dataclasses.asdict(self.after),
            "factor_bounds": [list(b) for b in self.factor_bounds],
            "nfev": self.nfev, "nit": self.nit, "message": self.message,
            "history": self.history, "seconds": self.seconds, "backend": self.backend,
        }


def _fmt_num(v) -> str:
    if isinstance(v, int):
        return str(v)
    return "nan" if not math.isfinite(v) else f"{v:.6g}"


def _round(v: float, digits: int = 6) -> float:
    return float(f"{v:.{digits}g}")


# ---------------------------------------------------------------------- tuning
class _DEMap:
    """The ``workers=`` map for DE: the executor's ordered map, tracking the best J."""

    def __init__(self, executor: Executor) -> None:
        self.executor = executor
        self.best = math.inf
        self.nfev = 0

    def __call__(self, func, iterable) -> list[float]:
        values = self.executor.map(func, iterable)
        self.nfev += len(values)
        finite = [v for v in values if math.isfinite(v)]
        if finite:
            self.best = min(self.best, min(finite))
        return values


def _variables(spec: TuneSpec, ctype: str, start: dict[str, list[float]], n: int,
               names: list[str]):
    """Dimensions of x and their ln-factor bounds."""
    tunable = family(ctype).tunable
    if spec.gains is not None:
        keys = list(spec.gains)
        if not keys:
            raise ConfigError("tune: the list of gains to tune is empty")
        for key in keys:
            if key not in tunable:
                raise ConfigError(f"tune: {key!r} is not a tunable gain of a {ctype} "
                                  f"controller{did_you_mean(key, tunable)}")
            if any(g == 0 for g in start[key]):
                raise ConfigError(f"tune: {spec.controller}.{key} starts at {start[key]}; a "
                                  "gain that is 0 cannot be scaled (give it a start > 0)")
    else:
        keys = [k for k in tunable if all(g > 0 for g in start[k])]
    for key in spec.bounds:
        if key not in tunable:
            raise ConfigError(f"tune bounds: {key!r} is not a tunable gain of a {ctype} "
                              f"controller{did_you_mean(key, tunable)}")
    variables, bounds = [], []
    for key in keys:
        g0 = start[key]
        joints: list[int | None] = list(range(n)) if spec.per_joint else [None]
        for j in joints:
            g = g0 if j is None else [g0[j]]
            if key in spec.bounds:
                lo, hi = spec.bounds[key]
                f_lo, f_hi = max(lo / x for x in g), min(hi / x for x in g)
                if not f_lo < f_hi:
                    where = "" if j is None else f" on joint {names[j]!r}"
                    raise ConfigError(
                        f"tune bounds {key} = [{lo:g}, {hi:g}] {GAIN_UNITS[key]}{where}: no "
                        f"common factor keeps the starting gains {g} inside them"
                        + ("; try --per-joint" if j is None else ""))
            else:
                f_lo, f_hi = spec.scale_range
            variables.append((key, j))
            bounds.append((f_lo, f_hi))
    return tuple(variables), bounds


def tune(config: Config | str, spec: TuneSpec, *, executor: Executor | None = None,
         quiet: bool = True) -> TuneResult:
    """Tune one controller's gains (see the module docstring for the cost and the search).

    Args:
        config: A Config, or a path / shipped config name.
        spec: The controller, gains, bounds, horizon, weights, Monte Carlo set and DE
            settings.
        executor: Where the cost evaluations run (default serial; not closed here).
        quiet: No progress lines.

    Returns:
        The TuneResult (``.snippet()``, ``.write_config(path)``, ``.markdown()``).

    Raises:
        ConfigError: unknown controller (with did-you-mean), gain key, or bad bounds.
    """
    import numpy as np
    from scipy.optimize import differential_evolution

    from gtctlc.config import load_config
    from gtctlc.executors import SerialExecutor
    from gtctlc.sweep import PlantSpec, SweepSpec, build_and_cache, draw_plants, signal_noise_power

    if isinstance(config, str | Path):
        config = load_config(config)
    cc = config.controller(spec.controller)  # did-you-mean on a wrong name
    horizon = config.with_duration(spec.duration) if spec.duration is not None else config
    exp = build_and_cache(horizon)
    n, names = exp.robot.nv, exp.robot.joint_names
    all_gains = exp.controller(spec.controller).gains()
    tunable = family(cc.type).tunable
    start = {k: [float(v) for v in all_gains[k]] for k in tunable}
    variables, fbounds = _variables(spec, cc.type, start, n, names)
    seed = config.seed if spec.seed is None else spec.seed
    plants: list[PlantSpec] = [PlantSpec(label="nominal")]
    if spec.mc:
        mc_spec = dataclasses.replace(spec.mc_spec or SweepSpec(), n=spec.mc, seed=seed)
        plants += draw_plants(horizon, mc_spec, n)
    power = (signal_noise_power(exp) if any(p.disturbance_seed is not None for p in plants)
             else None)
    tuned_keys = {k for k, _ in variables}
    cost = GainCost(
        config=horizon, controller=spec.controller, ctype=cc.type,
        fixed={k: v for k, v in cc.gains.items() if k not in tuned_keys},
        start={k: tuple(start[k]) for k in sorted(tuned_keys, key=tunable.index)},
        variables=variables, plants=tuple(plants), noise_power=power, weights=spec.weights)
    executor = executor or SerialExecutor()
    t0 = time.perf_counter()
    before = cost.breakdown(cost.start)
    log_bounds = [(math.log(lo), math.log(hi)) for lo, hi in fbounds]
    x0 = np.zeros(len(variables))
    inside = all(lo <= 0.0 <= hi for lo, hi in log_bounds)
    demap = _DEMap(executor)
    history: list[float] = []

    def progress(xk, convergence=0.0) -> None:
        history.append(demap.best)
        if not quiet:
            print(f"[tune {spec.controller}] generation {len(history)}/{spec.maxiter}: "
                  f"best J = {demap.best:.6g} (start {before.J:.6g}, {demap.nfev} runs × "
                  f"{len(plants)} plant(s))", file=sys.stderr, flush=True)

    res = differential_evolution(
        cost, log_bounds, seed=seed, popsize=spec.popsize, maxiter=spec.maxiter, tol=spec.tol,
        polish=False, updating="deferred", workers=demap, init="latinhypercube",
        x0=x0 if inside else None, callback=progress)
    tuned = {k: [_round(v) for v in vals] for k, vals in cost.gains(res.x).items()}
    after = cost.breakdown(tuned)
    improved = after.J < before.J
    if not improved:
        tuned, after = {k: list(v) for k, v in cost.start.items()}, before
    return TuneResult(
        config=config, spec=spec, ctype=cc.type,
        start={k: list(v) for k, v in cost.start.items()}, tuned=tuned, before=before,
        after=after, improved=improved,
        factor_bounds=[(k, j, lo, hi) for (k, j), (lo, hi) in
                       zip(variables, fbounds, strict=True)],
        nfev=int(res.nfev), nit=int(res.nit), message=str(res.message), history=history,
        seconds=time.perf_counter() - t0, backend=f"{executor.name}×{executor.workers}")


# ---------------------------------------------------------------------- CLI
def _pair(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected LOW,HIGH") from None
    return lo, hi


def add_cli(subparsers) -> None:
    """Register ``gtctlc tune``."""
    from gtctlc.cli import _csv_list, _positive_float
    from gtctlc.sweep import (
        _nonneg_float,
        _pos_int,
        add_distribution_options,
        add_executor_options,
    )

    d, w = TuneSpec("x"), CostWeights()
    p = subparsers.add_parser(
        "tune", help="optimise a controller's gains (differential evolution)",
        description="Tune one controller's gains with SciPy's differential evolution against "
                    "J = Σ_joints [w_itae·ITAE + w_os·overshoot%/100 + w_ch·chattering] "
                    "(a diverged run costs w_div), averaged over the nominal plant and "
                    "--mc Monte Carlo plants. Writes the tuned [controllers.NAME] TOML "
                    "snippet, the full config with it merged, and a before/after table.")
    p.add_argument("config", nargs="?", default="paper",
                   help="config file, or the name of a shipped config (default: paper)")
    p.add_argument("--controller", required=True, metavar="NAME",
                   help="the controller to tune (its name in the config)")
    p.add_argument("--gains", metavar="A,B", type=_csv_list,
                   help="gain keys to tune (default: all of the family's, except those at 0)")
    p.add_argument("--per-joint", action="store_true",
                   help="one factor per joint (default: one per gain, joints' ratios kept)")
    p.add_argument("--scale-range", metavar="LOW,HIGH", type=_pair, default=d.scale_range,
                   help="default bounds as factors on the starting gains (default 0.25,4)")
    p.add_argument("--bounds", metavar="FILE", type=Path,
                   help="TOML file of absolute bounds: [NAME] gain = [low, high]")
    p.add_argument("--duration", metavar="SECONDS", type=_positive_float, default=d.duration,
                   help="simulated horizon per evaluation (default %(default)s s)")
    p.add_argument("--mc", metavar="M", type=int, default=0,
                   help="Monte Carlo plants besides the nominal one (default 0); their "
                        "distribution as for gtctlc sweep")
    add_distribution_options(p)
    p.add_argument("--seed", type=int, default=None,
                   help="seed of DE and of the Monte Carlo draws (default: the config's)")
    p.add_argument("--w-itae", type=_nonneg_float, default=w.itae, metavar="W",
                   help="ITAE weight [1/(rad·s²)] (default %(default)s)")
    p.add_argument("--w-overshoot", type=_nonneg_float, default=w.overshoot, metavar="W",
                   help="overshoot weight per 100 %% (default %(default)s)")
    p.add_argument("--w-chattering", type=_nonneg_float, default=w.chattering, metavar="W",
                   help="chattering weight [1/(N·m)] (default %(default)s)")
    p.add_argument("--w-diverged", type=_nonneg_float, default=w.diverged, metavar="J",
                   help="cost of a diverged run (default %(default)s)")
    p.add_argument("--popsize", type=_pos_int, default=d.popsize,
                   help="DE population per dimension (default %(default)s)")
    p.add_argument("--maxiter", type=_pos_int, default=d.maxiter,
                   help="DE generations (default %(default)s)")
    add_executor_options(p)
    p.add_argument("--out", metavar="DIR", type=Path,
                   help="output folder (default: runs/<timestamp>-<config>-tune-<NAME>); an "
                        "existing folder is an error unless --force")
    p.add_argument("--write-config", metavar="OUT.toml", type=Path,
                   help="also write the full config with the tuned gains here "
                        "(`gtctlc run OUT.toml` runs it)")
    p.add_argument("--force", action="store_true",
                   help="replace an existing output folder / --write-config file")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(handler=_cmd_tune)


def _cmd_tune(args) -> int:
    from gtctlc.config import load_config
    from gtctlc.executors import make_executor
    from gtctlc.runfolder import staged_run_folder
    from gtctlc.sweep import spec_from_args

    cfg = load_config(args.config)
    cc = cfg.controller(args.controller)
    bounds = ({} if args.bounds is None else
              read_bounds(args.bounds, cc.name, cc.type, [c.name for c in cfg.controllers]))
    spec = TuneSpec(
        controller=cc.name, gains=tuple(args.gains) if args.gains else None,
        per_joint=args.per_joint, scale_range=args.scale_range, bounds=bounds,
        duration=args.duration,
        weights=CostWeights(args.w_itae, args.w_overshoot, args.w_chattering, args.w_diverged),
        mc=args.mc, mc_spec=spec_from_args(args, 1), popsize=args.popsize,
        maxiter=args.maxiter, seed=args.seed)
    out = args.out or Path("runs") / f"{time.strftime('%Y%m%d-%H%M%S')}-{cfg.name}-tune-{cc.name}"
    if Path(out).exists() and not args.force:
        raise ConfigError(f"output folder {str(out)!r} already exists; pass --force to "
                          "replace it")
    if args.write_config is not None and args.write_config.exists() and not args.force:
        raise ConfigError(f"{str(args.write_config)!r} already exists; pass --force to "
                          "replace it")
    with make_executor(args.workers, args.dask) as ex:
        result = tune(cfg, spec, executor=ex, quiet=args.quiet)
    with staged_run_folder(out, force=args.force,
                           manifest_extra={"command": "tune", "config": cfg.name,
                                           "controller": cc.name}) as stage:
        result.write(stage)
    print(result.markdown())
    print(result.snippet())
    if args.write_config is not None:
        result.write_config(args.write_config)
        print(f"Full config with the tuned gains: {args.write_config} "
              f"(gtctlc run {args.write_config})")
    note = "" if result.improved else " (no improvement: the starting gains are kept)"
    print(f"Tuned {cc.name} in {result.seconds:.1f} s, {result.nfev} evaluations on "
          f"{result.backend}{note}; results in {Path(out).expanduser().resolve()}")
    return 0
