"""Cost of a run-step (one control period of one run) at B = 1, 8, 64, 256, per controller.

For each of the six controllers on the paper's PUMA (RK4 plant, 1 kHz, one OpenMP
thread), the engine steps a batch of B runs on one shared plant, and B = 64 runs on
plants of their own (perturbed masses: stacked models); the cost per run-step is the
batch's CPU time over B × (N + 1), with N ≥ 1000 steps so that the batch's setup
(each member's gains stacked into rows) counts for at most a few per cent. Beside it, in
the same process and interleaved (best of ``repeats``, process CPU time, so that a
descheduled moment does not count):

* the *floor*: a Python loop of one run's Pinocchio calls per step and nothing else
  (4 × ABA; plus 1 CRBA + 1 NLE for the model-based CTC and SMC);
* *today*: the single-run loop before the batched engine (``benchmarks/legacy.py``,
  its hand-strided RK4 and float paths), at B = 1.

Targets (issue 14): at B = 64 on a shared plant every controller ≤ 0.7 × the floor (the
compiled loop's 3.4 µs on the machine that target was set on; this one is slower, so the
ratio is the measure); on plants of their own ≤ 1.5 × the floor; at B = 1 no slower than
today (ratio ≤ 1.0, ±5 % is this machine's noise).

The laws beyond the paper (issue 27: beyond.toml's ISMC, STSMC, ASMC, PBC, APBC with their
automatic gains, and FSMC-I, CTLC-I, the paper's FSMC and CTLC with ``ki = "auto"``, built
as a run builds them) are timed the same way at B = 1 and B = 64 on the
shared plant, interleaved with SMC's and their own floor; target: every stateful law
≤ 1.3 × SMC's cost at the same B (and FSMC, CTLC with ki ≤ 1.3 × the same law without: both
ratios are printed, a verdict judges the larger). Beside APBC, its bound: the law's own
calls (APBC's and SMC's torque on a batch at rest, without the plant) and Pinocchio's two
regressor calls per member inside it, timed alone; the plant's share of SMC's run-step
(SMC's run-step − SMC's law) plus those calls is what APBC costs at least, whatever the
array work around them.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
import pinocchio as pin

from benchmarks import verdict

TARGET_SHARED = 0.7  # × floor, B = 64 on one plant
TARGET_OWN = 1.5  # × floor, B = 64 on plants of their own
TARGET_BEYOND = 1.3  # × SMC (or the law without ki), the laws beyond the paper
BATCHES = (1, 8, 64, 256)


def _floor(model, steps: int, model_based: bool):
    """A loop of one run's Pinocchio calls per step (nothing else)."""
    data = model.createData()
    q, v, tau = np.array([-0.5, -0.5, -1.0]), np.zeros(model.nv), np.zeros(model.nv)
    aba, crba, nle = pin.aba, pin.crba, pin.nonLinearEffects

    def loop() -> None:
        for _ in range(steps):
            if model_based:
                crba(model, data, q)
                nle(model, data, q, v)
            aba(model, data, q, v, tau)
            aba(model, data, q, v, tau)
            aba(model, data, q, v, tau)
            aba(model, data, q, v, tau)
    return loop


def _best(fns: dict, repeats: int) -> dict:
    """Best process CPU time of each function [s]; every repeat runs each once."""
    best = dict.fromkeys(fns, float("inf"))
    for _ in range(repeats):
        for key, fn in fns.items():
            t0 = time.process_time()
            fn()
            best[key] = min(best[key], time.process_time() - t0)
    return best


def _timed(exp, name: str, quick: bool) -> tuple[dict, dict]:
    """The functions to time for one controller, and the run-steps each makes."""
    from benchmarks.legacy import legacy_controller, legacy_simulate
    from gtctlc.sim import SimulationSettings, simulate_batch

    ctrl, robot = exp.controller(name), exp.robot
    rng = np.random.default_rng(14)
    own = [robot.perturbed(mass_scale=s) for s in rng.uniform(0.8, 1.2, (64, robot.nv))]
    fns, steps = {}, {}

    def settings(B: int) -> SimulationSettings:
        # ≥ 1000 steps: a batch's setup (stacking B members' gains) is then ≤ 2 % of it
        N = max(100 if quick else 1000, 2000 // B)
        return SimulationSettings(duration=N * 1e-3)

    for B in BATCHES:
        s = settings(B)
        fns[f"B{B}"] = (lambda s=s, B=B: simulate_batch(robot, [ctrl] * B, exp.reference, s,
                                                       q0=exp.home))
        steps[f"B{B}"] = B * (s.n_steps + 1)
    s64, s1 = settings(64), settings(1)
    fns["own64"] = lambda: simulate_batch(own, ctrl, exp.reference, s64, q0=exp.home)
    steps["own64"] = 64 * (s64.n_steps + 1)
    fns["today"] = lambda: legacy_simulate(robot, legacy_controller(ctrl), exp.reference, s1,
                                           exp.home)
    steps["today"] = s1.n_steps + 1
    fns["floor"] = _floor(robot.model, 2000, ctrl.uses_model)
    steps["floor"] = 2000
    return fns, steps


def run(quick: bool = False, repeats: int = 3) -> dict:
    """Time every controller at every batch size, its floor and today's loop.

    Args:
        quick: Fewer steps and one repeat (a smoke test).
        repeats: Best of this many interleaved timings.
    """
    import os

    from gtctlc import build_experiment

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exp = build_experiment("paper")
    rows = []
    load = os.getloadavg()[0]
    for name in exp.controller_names:
        fns, steps = _timed(exp, name, quick)
        best = _best(fns, 1 if quick else repeats)
        us = {k: best[k] / steps[k] * 1e6 for k in fns}
        floor = us["floor"]
        rows.append({"controller": name, "floor_us": floor, "today_us": us["today"],
                     **{f"B{B}_us": us[f"B{B}"] for B in BATCHES}, "own64_us": us["own64"],
                     **{f"B{B}_floor": us[f"B{B}"] / floor for B in BATCHES},
                     "own64_floor": us["own64"] / floor,
                     "B1_today": us["B1"] / us["today"]})
    return {"name": "control_step", "rows": rows, "load_before": load,
            "load_after": os.getloadavg()[0], "target_shared": TARGET_SHARED,
            "target_own": TARGET_OWN, "beyond": beyond(quick, repeats)}


#: beyond.toml's laws beyond the paper, each beside the law whose cost it is held to.
BESIDE = {"ISMC": "SMC", "STSMC": "SMC", "ASMC": "SMC", "PBC": "SMC", "APBC": "SMC",
          "FSMC-I": "FSMC", "CTLC-I": "CTLC"}


def beyond_laws() -> tuple[dict, object]:
    """beyond.toml's controllers as a run builds them (the family registry, their rules
    B1-B6: FSMC-I and CTLC-I are the paper's FSMC and CTLC with ki = "auto"), SMC, FSMC
    and CTLC among them; and the experiment."""
    from gtctlc import build_experiment

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exp = build_experiment("beyond")
    names = [*BESIDE, *dict.fromkeys(BESIDE.values())]
    return {name: exp.controller(name) for name in names}, exp


def _law_calls(law, home: np.ndarray, B: int, steps: int):
    """``steps`` calls of a law's torque on a batch of B members at rest 0.1 rad from their
    goal (one run: reset first): the law's own cost, without the plant."""
    from gtctlc.sim.reference import RefSample

    stacked = type(law).stack([law] * B)
    q = np.tile(home, (B, 1))
    ref = RefSample(q[:1] + 0.1, np.zeros((1, q.shape[1])), np.zeros((1, q.shape[1])))

    def loop() -> None:
        stacked.reset()
        for k in range(steps):
            stacked.torque(k * 1e-3, q, 0 * q, ref)
    return loop


def _regressor_calls(model, home: np.ndarray, B: int, steps: int):
    """Pinocchio's calls alone in APBC's regressor for B members, ``steps`` times: two
    ``computeJointTorqueRegressor`` per chunk (with gravity at (q, ½(q̇ + q̇_r), q̈_r), without
    at (q, ½(q̇ − q̇_r), 0)), the part of the law that no batching removes."""
    from gtctlc.sim.dynamics import stack_models
    from gtctlc.sim.passivity import REGRESSOR_CHUNK, gravity_free

    calls = []
    for s0 in range(0, B, REGRESSOR_CHUNK):
        c = min(REGRESSOR_CHUNK, B - s0)
        with_g = stack_models([model] * c)
        free = gravity_free(with_g)
        q, v = np.tile(home, c), np.full(c * model.nv, 0.1)
        calls.append((with_g, with_g.createData(), free, free.createData(), q, v, 0 * v))
    regressor = pin.computeJointTorqueRegressor

    def loop() -> None:
        for _ in range(steps):
            for with_g, data, free, free_data, q, v, zeros in calls:
                regressor(with_g, data, q, v, v)
                regressor(free, free_data, q, v, zeros)
    return loop


def beyond(quick: bool, repeats: int) -> list[dict]:
    """µs per run-step of each law beyond the paper at B = 1 and 64 (shared plant), beside
    SMC's and the law beside it (SMC, or the same law without ki), the model-based floor,
    and for APBC the bound of its Pinocchio calls; all timed interleaved."""
    from gtctlc.sim import SimulationSettings, simulate_batch

    laws, exp = beyond_laws()
    robot = exp.robot
    fns, steps = {}, {}
    for B in (1, 64):
        s = SimulationSettings(duration=max(100 if quick else 1000, 2000 // B) * 1e-3)
        for name, law in laws.items():
            fns[(name, B)] = (lambda s=s, B=B, law=law: simulate_batch(
                robot, [law] * B, exp.reference, s, q0=exp.home))
            steps[(name, B)] = B * (s.n_steps + 1)
        n = s.n_steps + 1
        for name in ("SMC", "APBC"):
            fns[(f"{name} law", B)] = _law_calls(laws[name], exp.home, B, n)
            steps[(f"{name} law", B)] = B * n
        fns[("regressor", B)] = _regressor_calls(robot.model, exp.home, B, n)
        steps[("regressor", B)] = B * n
    fns[("floor", 1)] = _floor(robot.model, 2000, True)
    steps[("floor", 1)] = 2000
    best = _best(fns, 1 if quick else repeats)
    us = {k: best[k] / steps[k] * 1e6 for k in fns}
    floor = us[("floor", 1)]
    rows = []
    for name, beside in BESIDE.items():
        row = {"law": name, "beside": beside, "floor_us": floor}
        for B in (1, 64):
            row |= {f"B{B}_us": us[(name, B)], f"B{B}_beside_us": us[(beside, B)],
                    f"B{B}_floor": us[(name, B)] / floor,
                    f"B{B}_smc": us[(name, B)] / us[("SMC", B)],
                    f"B{B}_ratio": us[(name, B)] / us[(beside, B)]}
            if name == "APBC":  # the plant's share of SMC's run-step plus Pinocchio's calls
                row |= {f"B{B}_smc_law_us": us[("SMC law", B)],
                        f"B{B}_apbc_law_us": us[("APBC law", B)],
                        f"B{B}_regressor_us": us[("regressor", B)]}
                row[f"B{B}_bound"] = (us[("SMC", B)] - us[("SMC law", B)]
                                      + us[("regressor", B)]) / us[("SMC", B)]
        rows.append(row)
    return rows


def beyond_report(rows: list[dict]) -> list[str]:
    """The beyond-the-paper table: µs per run-step, × the floor, × SMC and × the law beside
    (SMC, or the same law without ki), and APBC's bound."""
    lines = [f"Laws beyond the paper (issue 27), µs per run-step, × the floor, × SMC and × the "
             f"law beside (the same law without ki); target ≤ {TARGET_BEYOND}× SMC and "
             "× beside:",
             f"  {'law':<7} {'beside':<6} " + " ".join(
                 f"{'B=' + str(B):>6} {'×floor':>6} {'×SMC':>5} {'×beside':>7}" for B in (1, 64))
             + "  verdicts (B=1, B=64)"]
    for r in rows:
        cells = " ".join(f"{r[f'B{B}_us']:6.2f} {r[f'B{B}_floor']:6.2f} {r[f'B{B}_smc']:5.2f} "
                         f"{r[f'B{B}_ratio']:7.2f}" for B in (1, 64))
        verdicts = ", ".join(verdict(max(r[f"B{B}_smc"], r[f"B{B}_ratio"]), TARGET_BEYOND)
                             for B in (1, 64))
        if "B1_bound" in r:  # beside the verdicts, so that the docs' table row shows it
            cells += (f"  bound {r['B1_bound']:.2f}× / {r['B64_bound']:.2f}× SMC (B = 1 / 64; "
                      "Pinocchio's regressor calls, below)")
        lines.append(f"  {r['law']:<7} {r['beside']:<6} {cells}  {verdicts}")
    apbc = next((r for r in rows if r["law"] == "APBC"), None)
    if apbc is not None:
        lines.append("  APBC's bound, µs per member-step (its law / SMC's law / Pinocchio's two "
                     "regressor calls in it alone → the plant's share of SMC's run-step plus "
                     "those calls, × SMC): " + "; ".join(
                         f"B = {B}: {apbc[f'B{B}_apbc_law_us']:.2f} / "
                         f"{apbc[f'B{B}_smc_law_us']:.2f} / {apbc[f'B{B}_regressor_us']:.2f} → "
                         f"≥ {apbc[f'B{B}_bound']:.2f}×" for B in (1, 64)))
    return lines


def report(result: dict) -> str:
    lines = [f"Run-step cost (PUMA, 1 kHz RK4, 1 thread; load {result['load_before']:.1f} → "
             f"{result['load_after']:.1f}), µs per run-step and × the floor of one run's "
             "Pinocchio calls:",
             f"  {'law':<7} {'floor':>6} {'today':>6} {'B=1':>6} {'×today':>6} "
             + " ".join(f"{'B=' + str(B):>12}" for B in BATCHES[1:])
             + f" {'own B=64':>12}  verdicts (B=64 ≤ {result['target_shared']}, "
             f"own ≤ {result['target_own']}, B=1 ≤ today)"]
    for r in result["rows"]:
        cells = " ".join(f"{r[f'B{B}_us']:6.2f} {r[f'B{B}_floor']:4.2f}×" for B in BATCHES[1:])
        verdicts = ", ".join([verdict(r["B64_floor"], result["target_shared"]),
                              verdict(r["own64_floor"], result["target_own"]),
                              verdict(r["B1_today"], 1.0)])
        lines.append(f"  {r['controller']:<7} {r['floor_us']:6.2f} {r['today_us']:6.2f} "
                     f"{r['B1_us']:6.2f} {r['B1_today']:6.2f} {cells} "
                     f"{r['own64_us']:6.2f} {r['own64_floor']:4.2f}×  {verdicts}")
    if "beyond" in result:
        lines += beyond_report(result["beyond"])
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
