"""Control step cost of each controller, RK4 plant included, over the Pinocchio floor.

For each of the six controllers, a 10 s, 1 kHz step run of the paper's PUMA arm is
timed through :func:`gtctlc.sim.engine.simulate`, and divided by the *floor*: a loop making
the same Pinocchio calls per control step (the controller's model calls — one RNEA for
CTC and SMC, none for the fuzzy controllers — plus 4 × ABA for the RK4 stages) with no
other work. Both are timed in the same process, interleaved, best of ``repeats``.

Target (issue 6): ratio ≤ 2.5 for every controller.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pinocchio as pin

TARGET_RATIO = 2.5


def _floor_per_step(model, n_steps: int, model_calls: int) -> float:
    data = model.createData()
    q = np.zeros(model.nq)
    v = np.zeros(model.nv)
    tau = np.zeros(model.nv)
    aba, rnea = pin.aba, pin.rnea
    t0 = time.perf_counter()
    for _ in range(n_steps):
        for _ in range(model_calls):
            rnea(model, data, q, v, tau)
        aba(model, data, q, v, tau)
        aba(model, data, q, v, tau)
        aba(model, data, q, v, tau)
        aba(model, data, q, v, tau)
    return (time.perf_counter() - t0) / n_steps


def run(quick: bool = False, repeats: int = 3) -> dict:
    """Time each controller's control step and its floor; returns the numbers.

    Args:
        quick: 1 s runs instead of 10 s.
        repeats: Best of this many timings for each.
    """
    from gtctlc import SimulationSettings, build_experiment, simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exp = build_experiment("paper")
    duration = 1.0 if quick else 10.0
    settings = SimulationSettings(duration=duration, control_dt=1e-3, plant_dt=1e-3)
    n_steps = settings.n_steps
    rows = []
    for name in exp.controller_names:
        ctrl = exp.controller(name)
        calls = 1 if ctrl.uses_model else 0
        best_sim, best_floor = float("inf"), float("inf")
        for _ in range(repeats):
            best_floor = min(best_floor, _floor_per_step(exp.robot.model, n_steps, calls))
            t0 = time.perf_counter()
            simulate(exp.robot, exp.controller(name), exp.reference, settings)
            best_sim = min(best_sim, (time.perf_counter() - t0) / (n_steps + 1))
        ratio = best_sim / best_floor
        rows.append({"controller": name, "step_us": best_sim * 1e6,
                     "floor_us": best_floor * 1e6, "ratio": ratio,
                     "target": TARGET_RATIO, "met": ratio <= TARGET_RATIO})
    return {"name": "control_step", "duration_s": duration, "rows": rows}


def report(result: dict) -> str:
    lines = [f"Control step (PUMA, {result['duration_s']:g} s at 1 kHz, RK4 plant), "
             f"target ≤ {TARGET_RATIO}× floor:",
             f"  {'controller':<8} {'step µs':>9} {'floor µs':>9} {'ratio':>6}  verdict"]
    for r in result["rows"]:
        verdict = "ok" if r["met"] else f"MISSED by {r['ratio'] / r['target']:.2f}×"
        lines.append(f"  {r['controller']:<8} {r['step_us']:9.1f} {r['floor_us']:9.1f} "
                     f"{r['ratio']:6.2f}  {verdict}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
