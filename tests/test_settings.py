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
