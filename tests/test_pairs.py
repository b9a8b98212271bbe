"""Disturbance rejection and model error measured against the undisturbed twin: by hand
from the simulated traces, and the twins a suite runs when it has no step scenario."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from gtctlc.analysis.pairs import disturbance_effect, with_pairs
from gtctlc.config import load_config
from gtctlc.study.suite import check_suite_memory, run_suite

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

CONTROLLERS = ["CTC", "GTFSMC"]


@pytest.fixture(scope="module")
def cfg():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_config("paper").with_duration(1.2).with_controllers(CONTROLLERS)


@pytest.fixture(scope="module")
def suite(cfg):
    return run_suite(cfg)


def _record(records, scenario, controller, joint):
    return next(r for r in records if (r["scenario"], r["controller"], r["joint"])
                == (scenario, controller, joint))


def test_the_disturbances_effect_by_hand(suite):
    """dist_rms, dist_peak: q_dist − q_undist sample by sample; the post-transient RMS
    error: e of the disturbed run from the first sample at or after the twin's settling
    time."""
    records = suite.records
    for c in CONTROLLERS:
        dist, step = suite.trace("disturbance", c), suite.trace("step", c)
        for j, joint in enumerate(dist.joint_names):
            rec = _record(records, "disturbance", c, joint)
            diffs = [dist.q[k, j] - step.q[k, j] for k in range(dist.t.size)]
            assert rec["dist_rms_rad"] == pytest.approx(
                math.sqrt(sum(d * d for d in diffs) / len(diffs)), rel=1e-12)
            assert rec["dist_peak_rad"] == max(abs(d) for d in diffs)
            settle = _record(records, "step", c, joint)["settling_time_s"]
            k0 = min(k for k in range(step.t.size) if step.t[k] >= settle)
            tail = [dist.q_d[k, j] - dist.q[k, j] for k in range(k0, dist.t.size)]
            assert rec["post_transient_rms_rad"] == pytest.approx(
                math.sqrt(sum(e * e for e in tail) / len(tail)), rel=1e-12)
            # a real effect, and not the step's error: 2-22 mrad where the RMS is 0.1 rad
            assert 5e-4 < rec["dist_rms_rad"] < 0.1 * rec["rms_error_rad"]
            own = _record(records, "step", c, joint)
            k_own = min(k for k in range(step.t.size) if step.t[k] >= own["settling_time_s"])
            assert own["post_transient_rms_rad"] == pytest.approx(
                math.sqrt(np.mean(step.e[k_own:, j] ** 2)), rel=1e-12)


def test_model_error_as_degradation_by_hand(suite):
    records = suite.records
    for r in (r for r in records if r["scenario"] == "model_error"):
        nominal = _record(records, "step", r["controller"], r["joint"])
        for key in ("overshoot_pct", "steady_state_error_rad", "rms_error_rad"):
            assert r[f"delta_{key}"] == r[key] - nominal[key]
        assert "dist_rms_rad" not in r and "delta_rms_error_rad" not in nominal
    ctc = _record(records, "model_error", "CTC", "joint2")
    assert ctc["delta_steady_state_error_rad"] > 0.05  # the payload CTC's model ignores


def test_health_stays_last_in_each_record(suite):
    for r in suite.records:
        assert list(r)[-2:] == ["status", "flags"]


def test_a_suite_without_the_step_runs_each_twin(cfg, suite):
    """--scenarios disturbance,model_error: each controller's step runs in its batch as
    the twin, uncounted and not among the traces; the paired numbers are those of the
    suite that ran the step."""
    alone = run_suite(cfg, scenarios=["disturbance", "model_error"])
    assert [t.label for t in alone.traces] == [
        "disturbance/CTC", "disturbance/GTFSMC", "model_error/CTC", "model_error/GTFSMC"]
    assert [t.label for t in alone.twins] == ["step/CTC", "step/GTFSMC"]
    assert not suite.twins
    full = [r for r in suite.records if r["scenario"] != "step"]
    assert repr(alone.records) == repr(full)  # NaN-safe, key order included
    for twin in alone.twins:
        np.testing.assert_array_equal(twin.q, suite.trace("step", twin.controller).q)


def test_narrowed_to_the_disturbance_the_twin_still_runs(tmp_path):
    """--scenarios disturbance --controllers smc-sgn (config/selection narrows the config
    before it is built): SMC-sgn's step runs as its twin, CTC is built for the noise but
    not run, the expected flags are kept, and the numbers are those of a suite of the
    two controllers that ran everything."""
    from gtctlc.study.run import run_and_write

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        paper = load_config("paper").with_duration(1.2)
        narrow, folder = run_and_write(paper, tmp_path / "r", scenarios=["Disturbance"],
                                       controllers=["smc-sgn"], figures=False,
                                       animations=False)
        whole = run_suite(paper.with_controllers(["CTC", "SMC-sgn"]))
    assert [t.label for t in narrow.traces] == ["disturbance/SMC-sgn"]
    assert [t.label for t in narrow.twins] == ["step/SMC-sgn"]
    assert [c.name for c in narrow.experiment.config.controllers] == ["CTC", "SMC-sgn"]
    expected = [r for r in whole.records if (r["scenario"], r["controller"])
                == ("disturbance", "SMC-sgn")]
    assert repr(narrow.records) == repr(expected)  # the paired metrics included
    assert all(r["expected_flags"] == ["chattering", "saturated"] for r in narrow.records)
    assert all(math.isfinite(r["dist_rms_rad"]) for r in narrow.records)
    written = load_config(folder / "config.toml")
    assert [c.name for c in written.controllers] == ["SMC-sgn", "CTC"]  # CTC: the signal
    assert [s for s in ("step", "disturbance", "model_error")
            if getattr(written.scenarios, s).enabled] == ["disturbance"]


def test_the_twins_count_against_the_trace_memory(cfg):
    from gtctlc.errors import ConfigError
    from gtctlc.study.experiment import build_experiment

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        long = build_experiment(cfg.with_duration(4000.0))  # one 4000 s run: 0.72 GB
    check_suite_memory(long, ["step", "model_error"], CONTROLLERS)  # 4 runs: 2.9 GB
    with pytest.raises(ConfigError, match="a suite of 6 runs"):  # and 2 twins: 4.3 GB
        check_suite_memory(long, ["disturbance", "model_error"], CONTROLLERS)


def test_a_twin_that_diverged_counts_up_to_where_it_stopped(suite):
    dist, step = suite.trace("disturbance", "CTC"), suite.trace("step", "CTC")
    short = step.__class__(**{**step.__dict__, **{k: getattr(step, k)[:500] for k in (
        "t", "q", "v", "q_d", "v_d", "tau_cmd", "tau", "tau_dist", "saturated")},
        "success": False})
    got = disturbance_effect(dist, short, [math.nan] * 3)
    diff = dist.q[:500] - step.q[:500]
    np.testing.assert_allclose([g["dist_rms_rad"] for g in got],
                               np.sqrt(np.mean(diff**2, axis=0)), rtol=1e-12)
    other = step.__class__(**{**step.__dict__, "t": step.t * 2})
    with pytest.raises(ValueError, match="not sampled alike"):
        disturbance_effect(dist, other, [math.nan] * 3)


def test_without_a_twin_nothing_is_paired(suite):
    records = [r for r in suite.records if r["scenario"] != "step"]
    bare = [{k: v for k, v in r.items() if not k.startswith(("dist_", "delta_", "post_"))}
            for r in records]
    alone = with_pairs(bare, [t for t in suite.traces if t.scenario != "step"])
    assert alone == bare
