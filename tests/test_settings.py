"""SimulationSettings: the time grid, and every bad value named."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.errors import ConfigError
from gtctlc.sim.settings import SimulationSettings


@pytest.mark.parametrize("kwargs, match", [
    (dict(control_dt=1e-3, plant_dt=3e-4), "not a whole multiple of plant_dt"),
    (dict(duration=-1.0), "duration"),
    (dict(control_dt=0.0), "control_dt"),
    (dict(integrator="euler"), "euler.*rk4, scipy"),
    (dict(duration=0.0105, control_dt=1e-3), "whole number of control periods"),
])
def test_bad_settings(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        SimulationSettings(**kwargs)


def test_the_time_grid():
    s = SimulationSettings(duration=0.05, control_dt=0.01, plant_dt=0.0025)
    assert (s.n_steps, s.substeps) == (5, 4)
    np.testing.assert_allclose(s.times, np.arange(6) * 0.01)


def test_engine_only_settings_are_not_config_keys():
    """Tolerances and divergence bounds keep their defaults in a config, read or written."""
    import copy
    import tomllib

    from gtctlc.config import load_config, parse_config, shipped_config
    from gtctlc.config.schema import config_fields

    assert config_fields(SimulationSettings) == ["duration", "control_dt", "plant_dt",
                                                 "integrator", "saturate"]
    cfg = load_config("paper")
    assert list(cfg.to_dict()["simulation"]) == config_fields(SimulationSettings)
    data = copy.deepcopy(tomllib.loads(shipped_config("paper").read_text()))
    data["simulation"]["max_velocity"] = 5.0
    with pytest.raises(ConfigError, match=r"unknown key simulation.max_velocity"):
        parse_config(data)


def _arrays_bytes(*objects) -> int:
    """The nbytes of every distinct ndarray among the objects' fields (an ideal Trace's
    q_meas is its q: counted once)."""
    import dataclasses

    seen = {}
    for obj in objects:
        for f in dataclasses.fields(obj):
            value = getattr(obj, f.name)
            if isinstance(value, np.ndarray):
                seen[id(value)] = value.nbytes
    return sum(seen.values())


def test_the_memory_estimates_are_what_a_realistic_batch_allocates(puma, monkeypatch):
    """A realistic batch with every part that allocates (position and velocity noise,
    jitter, the envelope's clipping): the Traces' arrays and the loop's arrays (X_seen,
    clipped, the sensor's noise, the jitter, caught from the engine) summed by nbytes,
    against trace_bytes_per_sample and loop_bytes_per_sample."""
    from gtctlc.controllers import CTC, SMC
    from gtctlc.sim import digital_loop, simulate_batch
    from gtctlc.sim.realism import Actuation, Realism, Sensing
    from gtctlc.sim.reference import Step
    from gtctlc.sim.settings import (
        loop_bytes_per_sample,
        realistic_run_bytes_per_sample,
        trace_bytes_per_sample,
    )

    from conftest import PUMA_HOME

    caught = []

    class Parts(digital_loop._Parts):
        def __init__(self, *args):
            super().__init__(*args)
            caught.append(self)

    monkeypatch.setattr(digital_loop, "_Parts", Parts)
    loop = Realism(seed=2, jitter=3e-4, sensing=Sensing(position_noise=1e-4,
                                                        velocity_noise=1e-3),
                   actuation=Actuation(no_load_speed=3.0))
    s = SimulationSettings(duration=0.05, control_dt=1e-3)
    B, n, samples = 3, puma.nv, s.n_steps + 1
    batch = simulate_batch([puma] * B, [CTC(puma), SMC(puma), CTC(puma)],
                           Step(PUMA_HOME, 1.0), s, q0=PUMA_HOME, realism=loop)
    parts = caught[0]
    traces = [batch.trace(b) for b in range(B)]
    for tr in traces:
        assert _arrays_bytes(tr) == samples * trace_bytes_per_sample(n, measured=True)
    engine = (batch.X_seen.nbytes + batch.clipped.nbytes + parts.sensing.noise_q.nbytes
              + parts.sensing.noise_v.nbytes + parts.jitter.nbytes)
    assert batch.X_seen.shape == (samples, 2, B, n) and batch.clipped.dtype == bool
    # the jitter is drawn per period, N of the N + 1 samples: 8 B per member fewer
    assert B * samples * loop_bytes_per_sample(n) - engine == 8 * B
    whole = sum(_arrays_bytes(tr) for tr in traces) + engine
    assert B * samples * realistic_run_bytes_per_sample(n) - whole == 8 * B
    ideal = simulate_batch([puma], [CTC(puma)], Step(PUMA_HOME, 1.0), s, q0=PUMA_HOME)
    assert _arrays_bytes(ideal.trace(0)) == samples * trace_bytes_per_sample(n)


def test_the_guard_counts_a_realistic_loop(monkeypatch):
    """A bound between the ideal runs' traces and the realistic runs' needs: the ideal
    runs pass, the realistic ones are refused, the message naming the bytes per sample."""
    from gtctlc.sim import settings as sim_settings

    s = SimulationSettings(duration=1.0, control_dt=1e-3)  # 1001 samples
    ideal, realistic = 1001 * (8 * 22 + 3), 1001 * (8 * 28 + 3 + 8 * 13 + 3)  # 3 joints
    monkeypatch.setattr(sim_settings, "MEMORY_BOUND", 4 * ideal)
    sim_settings.check_trace_memory(s, 3, 4, "four runs")
    sim_settings.check_trace_memory(s, 3, 4, "four runs", measured=0)
    # 3 · 179 179 + 334 334 = 871 871 B = 851 KiB > 4 · 179 179 B = 700 KiB
    with pytest.raises(ConfigError, match=r"four runs would need 851 KiB of traces "
                       r"\(334 B per sample on 3 joints in a realistic loop: the trace with "
                       r"q_meas, v_meas and the loop's arrays; 179 B per sample on 3 joints "
                       r"for the 3 others\)"):
        sim_settings.check_trace_memory(s, 3, 4, "four runs", measured=1)
    monkeypatch.setattr(sim_settings, "MEMORY_BOUND", 2 * realistic)
    sim_settings.check_trace_memory(s, 3, 2, "two runs", measured=2)
    with pytest.raises(ConfigError, match=r"\(334 B per sample on 3 joints in a realistic "
                       r"loop: the trace with q_meas, v_meas and the loop's arrays\)"):
        sim_settings.check_trace_memory(s, 3, 3, "three runs", measured=3)
