"""The suite's plan (gtctlc.study.suite_runs): the signal run alone, then one batch mixing
every controller's runs (seeds and twins included), or one per worker balanced by cost;
each member equal, bit for bit, to its run in a batch of its own controller."""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest
import tomli_w

from gtctlc.config import load_config
from gtctlc.config.shipped import shipped_config
from gtctlc.controllers.registry import family
from gtctlc.sim import settings as sim_settings
from gtctlc.sim.batch_laws import law_key
from gtctlc.sim.disturbance import noise_power, signal_power
from gtctlc.study.experiment import build_experiment, run_batch
from gtctlc.study.seeds import noise_seed
from gtctlc.study.suite import run_suite
from gtctlc.study.suite_runs import (
    Member,
    batch_bytes_per_sample,
    engine_order,
    plan,
    run_serially,
    with_noise,
)

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

SCENARIOS = ["step", "disturbance", "model_error"]
NAMES = ["CTC", "SMC", "FSMC", "GTCTLC"]


@pytest.fixture(scope="module")
def blowup_cfg(tmp_path_factory):
    """0.3 s of the paper (its own horizon: the signal run is the suite's), SMC the
    signal controller, seeds = 2, and CTC diverging: K_v·control_dt = 2.2 > 2 without
    saturation (test_suite's blow-up)."""
    data = tomllib.loads(shipped_config("paper").read_text())
    data["controllers"]["CTC"]["kv"] = 2200.0
    data["simulation"].update(saturate=False, duration=0.3)
    data["scenarios"]["disturbance"]["signal_controller"] = "SMC"
    data["seeds"] = 2
    path = tmp_path_factory.mktemp("cfg") / "blowup.toml"
    path.write_text(tomli_w.dumps(data))
    return load_config(path).with_controllers(NAMES)


def _per_controller(exp, runs, noise, power):
    """Each controller's runs, (scenario, seed) pairs, as a batch of its own (the plan
    before the mixed batch), written here: (trace, failure) by (scenario, controller[,
    seed])."""
    out = {}
    for name in exp.controller_names:
        dist = [None if s != "disturbance" else noise if k == 0
                else exp.noise(power, noise_seed(exp.config.seed, k)) for s, k in runs]
        got = run_batch(exp, [exp.controller(name) for _ in runs], [s for s, _ in runs],
                        [exp.plant(s, k) for s, k in runs], dist)
        for (s, k), outcome in zip(runs, got, strict=True):
            out[(s, name) + ((k,) if k else ())] = outcome
    return out


def _assert_same(a, b):
    assert (a.scenario, a.controller) == (b.scenario, b.controller)
    for key in ("t", "q", "v", "tau_cmd", "tau", "tau_dist", "saturated"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), (a.scenario, a.controller, key)


@pytest.fixture(scope="module")
def mixed(blowup_cfg):
    return run_suite(blowup_cfg, scenarios=SCENARIOS, workers=1)


def test_the_mixed_batch_equals_each_controllers_own_batch(mixed):
    exp = mixed.experiment
    d = exp.config.scenarios.disturbance
    seeded = [("disturbance", 1), ("model_error", 1)]
    ref = _per_controller(exp, [(s, 0) for s in SCENARIOS] + seeded, mixed.disturbance,
                          noise_power(mixed.signal_power, d.power_fraction, d.sample_time))
    # the noise's scale: the signal controller's own step run, computed here
    assert np.array_equal(mixed.signal_power, signal_power(ref["step", "SMC"][0].tau, d.power_of))
    for tr in mixed.traces:
        _assert_same(tr, ref[tr.scenario, tr.controller][0])
    assert len(mixed.seeded) == 2 * len(NAMES)  # disturbance and model error on seed 1
    for k, tr in mixed.seeded:
        _assert_same(tr, ref[tr.scenario, tr.controller, k][0])
    diverged = {(f.scenario, f.controller) for f in mixed.failures}
    assert diverged == {(s, n) for (s, n, *k), (_, f) in ref.items() if f and not k}
    assert ("step", "CTC") in diverged  # the diverging member is in the test
    assert {(k, f.scenario) for k, f in mixed.seed_failures} == {
        (k[0], s) for (s, n, *k), (_, f) in ref.items() if f and k}


def test_a_suite_without_the_step_runs_each_step_as_an_uncounted_twin(blowup_cfg):
    scenarios = ["disturbance", "model_error"]
    cfg = dataclasses.replace(blowup_cfg, seeds=1)
    result = run_suite(cfg, scenarios=scenarios, workers=1)
    exp = result.experiment
    d = exp.config.scenarios.disturbance
    ref = _per_controller(exp, [(s, 0) for s in ["step", *scenarios]], result.disturbance,
                          noise_power(result.signal_power, d.power_fraction, d.sample_time))
    assert [(t.scenario, t.controller) for t in result.traces] == [
        (s, n) for s in scenarios for n in NAMES]
    for tr in result.traces:
        _assert_same(tr, ref[tr.scenario, tr.controller][0])
    assert sorted(t.controller for t in result.twins) == sorted(NAMES)
    for tr in result.twins:
        _assert_same(tr, ref["step", tr.controller][0])


def test_the_plan_is_the_signal_run_then_one_batch_of_every_other_run(blowup_cfg):
    exp = build_experiment(blowup_cfg)
    first, second = plan(exp, SCENARIOS, NAMES)
    assert [b.members for b in first] == [(Member("SMC", "step"),)]
    assert len(second) == 1
    members = second[0].members
    expected = {(s, n, k) for n in NAMES for s in SCENARIOS for k in (0,)} | {
        (s, n, 1) for n in NAMES for s in ("disturbance", "model_error")}
    assert len(members) == len(expected) - 1
    assert {(m.scenario, m.controller, m.seed) for m in members} == expected - {
        ("step", "SMC", 0)}
    assert all(m.counted for m in members)


@pytest.mark.parametrize("workers", [2, 3])
def test_on_workers_the_runs_are_balanced_by_cost(blowup_cfg, workers):
    exp = build_experiment(blowup_cfg)
    _, serial = plan(exp, SCENARIOS, NAMES)
    _, parts = plan(exp, SCENARIOS, NAMES, workers)
    assert len(parts) == workers
    assert sorted(m for b in parts for m in b.members) == sorted(serial[0].members)

    def cost(b):
        return sum(family(exp.config.controller(m.controller).type).cost + 1
                   for m in b.members)

    costs = sorted(cost(b) for b in parts)
    most = max(family(exp.config.controller(n).type).cost + 1 for n in NAMES)
    assert costs[-1] - costs[0] <= most  # greedy, longest first: within one member
    assert cost(parts[0]) == costs[-1]  # the costliest first


def test_a_batch_too_big_for_the_memory_left_is_cut(blowup_cfg, monkeypatch):
    exp = build_experiment(blowup_cfg)
    _, whole = plan(exp, SCENARIOS, NAMES)
    samples = exp.settings.n_steps + 1
    runs = len(whole[0].members) + 1
    traces = runs * samples * sim_settings.trace_bytes_per_sample(exp.robot.nv)
    member = samples * batch_bytes_per_sample(exp.robot.nv)
    monkeypatch.setattr(sim_settings, "MEMORY_BOUND", traces + 7.5 * member)
    _, cut = plan(exp, SCENARIOS, NAMES)
    assert [len(b.members) for b in cut] == [7, 7, 5]  # 19 members, 7 fit
    assert [m for b in cut for m in b.members] == list(whole[0].members)
    monkeypatch.setattr(sim_settings, "MEMORY_BOUND", traces)  # none fit: a controller's
    _, least = plan(exp, SCENARIOS, NAMES)
    assert [len(b.members) for b in least] == [5, 5, 5, 4]  # ⌈19 / 4⌉ runs per batch


def test_a_realistic_batch_is_cut_by_its_loops_arrays_too(blowup_cfg, monkeypatch):
    """The held traces with q_meas, v_meas (1 + 9n float64, n bools), and per member the
    state, both torques and the noise (5n float64) and the loop's X_seen, sensor noise
    (4n), jitter (1) and clipping flags (n bools), counted by hand."""
    from gtctlc.study.realism_pair import with_realism

    exp = build_experiment(with_realism(blowup_cfg, {"sensing": {"position_noise": 1e-4}}))
    _, whole = plan(exp, SCENARIOS, NAMES)
    samples, n = exp.settings.n_steps + 1, exp.robot.nv
    runs = len(whole[0].members) + 1
    traces = runs * samples * (8 * (1 + 9 * n) + n)
    member = samples * (8 * (5 * n + 4 * n + 1) + n)
    monkeypatch.setattr(sim_settings, "MEMORY_BOUND", traces + 7.5 * member)
    _, cut = plan(exp, SCENARIOS, NAMES)
    assert [len(b.members) for b in cut] == [7, 7, 5]  # 19 members, 7 fit
    assert [m for b in cut for m in b.members] == list(whole[0].members)


def test_progress_files_a_line_per_counted_run_with_todays_labels(blowup_cfg):
    exp = build_experiment(dataclasses.replace(blowup_cfg, seeds=1))
    first, second = plan(exp, ["disturbance", "model_error"], NAMES)

    class Lines:
        def __init__(self):
            self.labels = []

        def step(self, ok, note="", *, label=""):
            self.labels.append((label, note))

    lines, runs = Lines(), {}
    run_serially(exp, first, runs, lines)
    second = with_noise(second, np.zeros((exp.settings.n_steps + 1, exp.robot.nv)))
    run_serially(exp, second, runs, lines)
    assert sorted(lines.labels) == sorted(
        (f"{s}/{n}", "diverged" if runs[s, n][1] else "ok")
        for s in ("disturbance", "model_error") for n in NAMES)
    assert ("disturbance/CTC", "diverged") in lines.labels
    assert set(runs) == {(s, n) for s in ("step", "disturbance", "model_error")
                         for n in NAMES}  # the twins and the signal run filed, uncounted


def test_a_batch_runs_by_plant_each_law_contiguous():
    laws = ["a", "b", "a", "c", "b", "a", "c", "b"]
    plants = [0, 0, 1, 0, 1, 0, 1, 1]
    order = engine_order(laws, plants)
    assert sorted(order) == list(range(8))
    assert [plants[b] for b in order] == [0, 0, 0, 0, 1, 1, 1, 1]
    # plant 0: laws a, b, c as first met; plant 1 reversed: c, b, a (c contiguous across)
    assert [laws[b] for b in order] == ["a", "a", "b", "c", "c", "b", "b", "a"]
    assert order[:2] == [0, 5]  # equal keys keep their order


def test_a_mixed_suite_batch_steps_each_law_contiguously_on_each_plant(blowup_cfg):
    """The order the suite's batch runs in: three plant blocks (the nominal arm, the
    model-error plants of seeds 0 and 1), every law's members contiguous in each."""
    exp = build_experiment(blowup_cfg)
    _, (batch,) = plan(exp, SCENARIOS, NAMES)
    laws = [law_key(exp.controller(m.controller)) for m in batch.members]
    plants = [m.seed if m.scenario == "model_error" else "nominal" for m in batch.members]
    order = engine_order(laws, plants)
    blocks = [plants[b] for b in order]
    assert blocks == sorted(blocks, key=blocks.index)  # each plant's members together
    assert len(set(blocks)) == 3
    for p in set(plants):
        inside = [laws[b] for b in order if plants[b] == p]
        for law in set(inside):
            at = [i for i, x in enumerate(inside) if x == law]
            assert at == list(range(at[0], at[-1] + 1))
