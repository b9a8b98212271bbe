"""A batch that mixes the six families against the same members as one batch per family.

On the paper's PUMA (RK4, 1 kHz, one OpenMP thread), process CPU time, best of
``repeats``, the two interleaved:

* *suite*: the paper suite's runs, each controller on the nominal arm twice (the step and
  the disturbed step, with the scenario's noise) and once on the model-error plant. Per
  family: a batch per controller of its 3 (the suite's plan before the mixed batch).
  Mixed: one batch of them all, in two orders: by plant as the suite runs it
  (:func:`gtctlc.study.suite_runs.engine_order`: the nominal members, then the perturbed
  ones, each law's members together within a plant and the law at the boundary
  contiguous: two ABA calls per RK4 stage, the other families' members gathered at every
  sample) and by family (each controller's three next to each other: views, but the
  plant in many groups of 2 and 1);
* *sweep*: a sweep block, each family on 16 perturbed plants of their own (stacked
  models), noise on every plant. Per family: 6 batches of 16 (the sweep before this
  change). Mixed: one batch of 96, controller by controller (what ``run_block`` runs).

Every member of the mixed batches must equal its member of the per-family batches, bit
for bit (checked here on the recorded states and torques). Target: a mixed batch no
slower than the same members per family (ratio ≤ 1).
"""

from __future__ import annotations

import os
import time
import warnings

import numpy as np

from benchmarks import verdict

TARGET = 1.0


def _suite_members(exp):
    """(controller, plant, disturbance) of the suite's runs, 3 per controller."""
    from gtctlc.sim.disturbance import noise_power
    from gtctlc.study.noise import signal_power_of

    d = exp.config.scenarios.disturbance
    noise = exp.noise(noise_power(signal_power_of(exp), d.power_fraction, d.sample_time),
                      exp.config.seed)
    nominal, perturbed = exp.robot, exp.plant("model_error")
    return [[(c, nominal, None), (c, nominal, noise), (c, perturbed, None)]
            for c in (exp.controller(name) for name in exp.controller_names)]


def _as_the_suite_runs(members):
    """The members in the order a suite batch steps them (by plant, then law)."""
    from gtctlc.sim.batch_laws import law_key
    from gtctlc.study.suite_runs import engine_order

    order = engine_order([law_key(c) for c, _, _ in members], [id(p) for _, p, _ in members])
    return [members[b] for b in order]


def _sweep_members(exp, plants: int):
    from gtctlc import SweepSpec
    from gtctlc.study.plants import draw_plants
    from gtctlc.study.sweep import plant_noise, signal_noise_power

    specs = draw_plants(exp.config, SweepSpec(n=plants), exp.robot.nv)
    power = signal_noise_power(exp)
    built = [(s.build(exp), plant_noise(exp, s, power)) for s in specs]
    return [[(c, robot, noise) for robot, noise in built]
            for c in (exp.controller(name) for name in exp.controller_names)]


def _batch(exp, members, s):
    from gtctlc.sim import simulate_batch

    ctrls, plants, dist = zip(*members, strict=True)
    return simulate_batch(list(plants), list(ctrls), exp.reference, s, q0=exp.home,
                          disturbance=[None if d is None else d[:s.n_steps + 1]
                                       for d in dist])  # the noise's first samples


def _case(exp, families: list[list], orders: dict[str, list], s, repeats: int) -> dict:
    """CPU time of the families as their own batches, and of each mixed order."""
    fns = {"per_family": lambda: [_batch(exp, f, s) for f in families]}
    for name, members in orders.items():
        fns[name] = lambda members=members: _batch(exp, members, s)
    best = dict.fromkeys(fns, float("inf"))
    out = {}
    for _ in range(repeats):
        for key, fn in fns.items():
            t0 = time.process_time()
            out[key] = fn()
            best[key] = min(best[key], time.process_time() - t0)
    alone = {(id(c), id(p), id(d)): (r, b) for f, r in zip(families, out["per_family"],
                                                           strict=True)
             for b, (c, p, d) in enumerate(f)}
    identical = True
    for name, members in orders.items():
        for b, (c, p, d) in enumerate(members):
            ref, rb = alone[id(c), id(p), id(d)]
            identical &= bool(np.array_equal(out[name].X[:, :, b], ref.X[:, :, rb])
                              and np.array_equal(out[name].tau_cmd[:, b], ref.tau_cmd[:, rb]))
    runs = sum(len(f) for f in families)
    steps = runs * (s.n_steps + 1)
    return {"runs": runs, "steps": s.n_steps + 1, "identical": identical,
            "us_per_run_step": {k: v / steps * 1e6 for k, v in best.items()},
            "ratio": {k: best[k] / best["per_family"] for k in orders}}


def run(quick: bool = False, repeats: int = 3) -> dict:
    """Both cases, mixed against per family.

    Args:
        quick: Short runs, one repeat (a smoke test).
        repeats: Best of this many interleaved timings.
    """
    from gtctlc import build_experiment
    from gtctlc.sim import SimulationSettings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exp = build_experiment("paper")
        repeats = 1 if quick else repeats
        s = SimulationSettings(duration=0.2 if quick else 2.0)
        load = os.getloadavg()[0]
        suite = _suite_members(exp)
        by_plant = _as_the_suite_runs([m for f in suite for m in f])
        cases = {"suite": _case(exp, suite, {"by_plant": by_plant,
                                             "by_family": [m for f in suite for m in f]},
                                s, repeats)}
        sweep = _sweep_members(exp, 4 if quick else 16)
        cases["sweep"] = _case(exp, sweep, {"by_controller": [m for f in sweep for m in f]},
                               s, repeats)
    return {"name": "mixed", "cases": cases, "target": TARGET, "load_before": load,
            "load_after": os.getloadavg()[0]}


def report(result: dict) -> str:
    lines = [f"Mixed batches (PUMA, 1 kHz RK4; load {result['load_before']:.1f} → "
             f"{result['load_after']:.1f}): CPU time × the same members as one batch per "
             f"family, target ≤ {result['target']:g}:"]
    target = result["target"]
    for name, c in result["cases"].items():
        us = c["us_per_run_step"]
        cells = ", ".join(
            f"{k} {us[k]:.2f} µs/run-step = {r:.2f}× "
            f"({verdict(r, target)})"
            for k, r in c["ratio"].items())
        lines.append(f"  {name} ({c['runs']} runs × {c['steps']} steps): per family "
                     f"{us['per_family']:.2f} µs/run-step; mixed {cells}; every member "
                     f"bit for bit the same: {c['identical']}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
