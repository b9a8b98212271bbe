"""Gain optimisation: SciPy's differential evolution against a documented cost.

``gtctlc tune CONFIG --controller NAME`` tunes one controller's gains (λ, K, φ, K_p, K_v,
the fuzzy input/output scales and the supervisor's input scale, as the family has them)
on the config's reference, over a short horizon, and writes the tuned gains as a TOML
``[controllers.NAME]`` snippet, the full config with them merged (which ``gtctlc run``
accepts), and a before/after table.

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
generations), and ``workers=`` the map of an :class:`~gtctlc.study.executors.Executor`:
every candidate is one picklable task, so the result is the same on every backend. The
tuned gains are rounded to 6 significant digits and re-evaluated; if they do not beat the
starting gains, the starting gains are kept.

The cost (J, its weights, the picklable cost function) is :mod:`gtctlc.study.tune_cost`;
the result and its files, :mod:`gtctlc.study.tune_result`.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gtctlc.checks import MAX_SEED, integer, is_finite_number, number
from gtctlc.controllers.registry import GAIN_UNITS, family
from gtctlc.errors import ConfigError, did_you_mean
from gtctlc.names import resolve_name
from gtctlc.study.tune_cost import CostBreakdown, CostWeights, GainCost
from gtctlc.study.tune_result import TuneResult

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.study.executors import Executor
    from gtctlc.study.plants import SweepSpec

__all__ = ["CostBreakdown", "CostWeights", "GainCost", "TuneResult", "TuneSpec", "cost_of",
           "read_bounds", "tune"]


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
        integer(self.seed, "tune seed", error=ConfigError, maximum=MAX_SEED, optional=True)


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
    from gtctlc.config.toml_file import read_toml

    p = Path(path).expanduser()
    data = read_toml(p, "bounds file")
    tables = {}
    for name, table in data.items():
        try:
            tables[resolve_name(name, names, "controller")] = table  # up to case
        except ConfigError as exc:
            raise ConfigError(f"bounds file {p.name}: {exc}") from None
        if not isinstance(table, dict):
            raise ConfigError(f"bounds file {p.name}: [{name}] must be a table of "
                              "gain = [low, high]")
    out = {}
    tunable = family(ctype).tunable
    for key, b in tables.get(controller, {}).items():
        if key not in tunable:
            raise ConfigError(f"bounds file {p.name}: {controller}.{key} is not a tunable gain "
                              f"of a {ctype} controller{did_you_mean(key, tunable)}")
        out[key] = _check_bound(key, b, f"bounds file {p.name}: {controller}.")
    return out


def _round(v: float, digits: int = 6) -> float:
    return float(f"{v:.{digits}g}")


class _DEMap:
    """The ``workers=`` map for DE: a generation's gain sets in batches, tracking the best
    candidate (its ln-factors x and J) so that an interrupted tuning can keep it.

    The population is cut into equal blocks (a multiple of the executor's workers, each
    within the engine's batch limit for gain sets × plants), and each block is one task:
    one batch of the engine (:meth:`GainCost.batch`).
    """

    def __init__(self, executor: Executor, cost: GainCost, per_task: int) -> None:
        self.executor, self.cost, self.per_task = executor, cost, per_task
        self.best = math.inf
        self.best_x = None
        self.nfev = 0

    def __call__(self, func, iterable) -> list[float]:
        from gtctlc.study.batching import blocks

        xs = list(iterable)  # func is DE's wrapper of self.cost
        parts = blocks(len(xs), self.executor.workers, self.per_task)
        done = self.executor.map(_evaluate, [(self.cost, [xs[i] for i in p]) for p in parts])
        values = [v for chunk in done for v in chunk]
        self.nfev += len(values)
        for x, v in zip(xs, values, strict=True):
            if math.isfinite(v) and v < self.best:
                self.best, self.best_x = v, x
        return values


def _evaluate(task) -> list[float]:
    """One task of the DE map: J of a block of points x (in a worker)."""
    cost, xs = task
    return cost.batch(xs)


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
                        f"tune bounds {key} = [{lo:g}, {hi:g}] {family(ctype).unit(key)}"
                        f"{where}: no common factor keeps the starting gains {g} inside them"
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
    from gtctlc.config import load_config
    from gtctlc.study.executors import SerialExecutor

    if isinstance(config, str | Path):
        config = load_config(config)
    cc = config.controller(spec.controller)  # did-you-mean on a wrong name
    ctype = cc.type
    spec = dataclasses.replace(spec, controller=cc.name)  # as the config spells it
    if spec.seed is None:  # the config's: recorded in tune.json as the seed actually used
        spec = dataclasses.replace(spec, seed=config.seed)
    cost, fbounds = cost_of(config, spec)
    executor = executor or SerialExecutor()
    t0 = time.perf_counter()
    before = cost.breakdown(cost.start)
    demap = _DEMap(executor, cost, cost.sets_per_batch())
    history: list[float] = []
    common: dict[str, Any] = dict(config=config, spec=spec, ctype=ctype, before=before,
                  start={k: list(v) for k, v in cost.start.items()},
                  factor_bounds=[(k, j, lo, hi) for (k, j), (lo, hi) in
                                 zip(cost.variables, fbounds, strict=True)],
                  history=history, backend=f"{executor.name}×{executor.workers}")
    try:
        res = _search(cost, spec, fbounds, before, demap, history, config.seed, quiet)
    except KeyboardInterrupt:
        if demap.best_x is None:
            raise
        return _interrupted(cost, demap, common, time.perf_counter() - t0)
    tuned = {k: [_round(v) for v in vals] for k, vals in cost.gains(res.x).items()}
    after = cost.breakdown(tuned)
    improved = after.J < before.J
    if not improved:
        tuned, after = {k: list(v) for k, v in cost.start.items()}, before
    return TuneResult(**common, tuned=tuned, after=after, improved=improved,
                      nfev=int(res.nfev), nit=int(res.nit), message=str(res.message),
                      seconds=time.perf_counter() - t0)


def _interrupted(cost: GainCost, demap: _DEMap, common: dict, seconds: float) -> TuneResult:
    """The best gains evaluated before an interrupt (SIGINT/SIGTERM), not re-evaluated.

    Only the cost J of that candidate is known; its parts are NaN. If it does not beat
    the starting gains, those are kept.
    """
    before = common["before"]
    improved = demap.best < before.J
    tuned = (cost.gains(demap.best_x) if improved
             else {k: list(v) for k, v in cost.start.items()})
    after = (CostBreakdown(J=demap.best, itae=math.nan, overshoot_pct=math.nan,
                           chattering=math.nan, diverged=-1, plants=before.plants)
             if improved else before)
    return TuneResult(**common, tuned=tuned, after=after, improved=improved,
                      nfev=demap.nfev, nit=len(common["history"]),
                      message="interrupted: the best gains evaluated so far",
                      seconds=seconds, interrupted=True)


def cost_of(config: Config, spec: TuneSpec) -> tuple[GainCost, list[tuple[float, float]]]:
    """The cost :func:`tune` minimises for a spec (a GainCost of x, the ln factors of the
    spec's variables), and each variable's bounds on its factor (lo, hi), x = ln(factor)."""
    from gtctlc.config.selection import selected
    from gtctlc.study.cache import build_and_cache
    from gtctlc.study.plants import PlantSpec, SweepSpec, draw_plants
    from gtctlc.study.sweep import signal_noise_power

    cc = config.controller(spec.controller)
    horizon = selected(config.with_duration(spec.duration) if spec.duration is not None
                       else config, None, [cc.name])  # only the tuned one is built
    exp = build_and_cache(horizon)
    n, names = exp.robot.nv, exp.robot.joint_names
    all_gains = exp.controller(spec.controller).gains()
    tunable = family(cc.type).tunable
    start = {k: [float(v) for v in all_gains[k]] for k in tunable}
    variables, fbounds = _variables(spec, cc.type, start, n, names)
    plants: list[PlantSpec] = [PlantSpec(label="nominal")]
    if spec.mc:
        seed = config.seed if spec.seed is None else spec.seed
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
    return cost, fbounds


def _search(cost: GainCost, spec: TuneSpec, fbounds: list[tuple[float, float]],
            before: CostBreakdown, demap: _DEMap, history: list[float], config_seed: int,
            quiet: bool):
    """Differential evolution on ln-factors: SciPy's result; the best J per generation is
    appended to ``history``, the best candidate kept by ``demap``."""
    import numpy as np
    from scipy.optimize import differential_evolution

    log_bounds = [(math.log(lo), math.log(hi)) for lo, hi in fbounds]
    x0 = np.zeros(len(cost.variables))
    inside = all(lo <= 0.0 <= hi for lo, hi in log_bounds)

    def progress(xk, convergence=0.0) -> None:
        history.append(demap.best)
        if not quiet:
            print(f"[tune {spec.controller}] generation {len(history)}/{spec.maxiter}: "
                  f"best J = {demap.best:.6g} (start {before.J:.6g}, {demap.nfev} runs × "
                  f"{len(cost.plants)} plant(s))", file=sys.stderr, flush=True)

    res = differential_evolution(
        cost, log_bounds, seed=config_seed if spec.seed is None else spec.seed,
        popsize=spec.popsize, maxiter=spec.maxiter, tol=spec.tol, polish=False,
        updating="deferred", workers=demap, init="latinhypercube",
        x0=x0 if inside else None, callback=progress)
    return res
