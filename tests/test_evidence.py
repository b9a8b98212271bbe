"""The suite's evidence (gtctlc.study.evidence): what it simulates, and that its simulations
on worker processes give the numbers this process gives, to the last bit, in the same
order; warnings issued there are issued here."""

from __future__ import annotations

import json
import warnings
from concurrent.futures import Future

import numpy as np
import pytest

from gtctlc.config import load_config
from gtctlc.study.evidence import (
    EvidenceTask,
    Simulations,
    evidence_tasks,
    simulated_evidence,
    suite_evidence,
)
from gtctlc.study.suite import run_suite

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")


@pytest.fixture(scope="module")
def short_suite():
    """The paper's suite over 2 s, serially."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return run_suite(load_config("paper").with_duration(2.0), workers=1)


def _steps(result):
    return [t for t in (*result.twins, *result.traces) if t.scenario == "step"]


def test_the_tasks_are_the_kv_search_then_the_decoupled_models_in_one_batch(short_suite):
    """On the paper's arm: GTCTLC's K_v search (it alone has a K_v among the gain-tuned
    model-free laws) over three times its slowest settling time (at least 2 s), then one
    batch of GTFSMC's and GTCTLC's decoupled models."""
    from gtctlc.analysis.metrics import trace_metrics

    exp = short_suite.experiment
    tasks = evidence_tasks(exp, _steps(short_suite))
    assert [(t.kind, t.controllers) for t in tasks] == [
        ("kv", ("GTCTLC",)), ("decoupled", ("GTFSMC", "GTCTLC"))]
    gtctlc = next(t for t in _steps(short_suite) if t.controller == "GTCTLC")
    settling = max(r["settling_time_s"] for r in trace_metrics(gtctlc))
    assert tasks[0].horizon == max(2.0, 3 * settling)
    assert tasks[1].horizon is None and all(t.config is exp.config for t in tasks)


def test_a_failed_run_or_a_reference_that_is_no_step_simulates_nothing(short_suite):
    import dataclasses

    from gtctlc.sim.reference import Sine

    exp = short_suite.experiment
    steps = _steps(short_suite)
    failed = [dataclasses.replace(t, success=False) if t.controller == "GTCTLC" else t
              for t in steps]
    assert [(t.kind, t.controllers) for t in evidence_tasks(exp, failed)] == [
        ("decoupled", ("GTFSMC",))]
    wave = dataclasses.replace(exp, reference=Sine(exp.home, 0.5, 0.5))
    assert evidence_tasks(wave, steps) == []


def test_on_workers_the_evidence_is_this_processes_to_the_last_bit(short_suite, processes):
    """The same dictionary (its JSON text: every float's bits, every key in order) whether
    the K_v search and decoupled models run here or on two worker processes; the evidence
    of a gain-tuned law keeps its keys in the documented order."""
    exp, steps = short_suite.experiment, _steps(short_suite)
    args = (exp, steps, short_suite.scenarios(), short_suite.disturbance,
            short_suite.plants)
    here = suite_evidence(*args)
    there = suite_evidence(*args, simulated_evidence(exp, steps, processes))
    assert json.dumps(there) == json.dumps(here)
    assert list(here["GTCTLC"]) == [
        "rest_offset_rad", "zeta", "kp", "alpha_min", "alpha_rest",
        "decoupled_overshoot_pct", "kv_for_claim", "dist_rms_predicted_rad",
        "rest_offset_on_plant_rad"]
    assert json.dumps(here) == json.dumps(short_suite.paper_evidence)  # what analyse gave
    kv = here["GTCTLC"]["kv_for_claim"]
    np.testing.assert_allclose(kv["overshoot_pct"], kv["target"], atol=0.05)


def test_a_workers_warnings_are_issued_again_here(short_suite):
    """The warnings the simulations issued on a worker come back with the evidence and are
    issued in this process (where the suite's log records them)."""
    from gtctlc.errors import GtctlcWarning

    exp, steps = short_suite.experiment, _steps(short_suite)
    done: Future[Simulations] = Future()
    done.set_result(Simulations({}, [("the search's grid member ×1/8 diverged",
                                      GtctlcWarning)]))
    with pytest.warns(GtctlcWarning, match="grid member ×1/8 diverged"):
        out = suite_evidence(exp, steps, ["step"], None, {}, done)
    assert "kv_for_claim" not in out["GTCTLC"] and "alpha_min" in out["GTCTLC"]


def test_a_task_runs_on_its_configs_experiment(short_suite):
    """A task names its controllers; its result is keyed by them."""
    from gtctlc.study.evidence import run_evidence_task

    exp = short_suite.experiment
    out = run_evidence_task(exp, EvidenceTask(exp.config, "decoupled", ("GTFSMC",)))
    assert list(out) == ["GTFSMC"] and len(out["GTFSMC"]["decoupled_overshoot_pct"]) == 3
