"""Configs: the schema (frozen dataclasses), the TOML reader, and the shipped configs.

* :mod:`~gtctlc.config.schema`: :class:`Config` and its tables (``[scenarios]`` in
  :mod:`~gtctlc.config.scenarios`, ``[health]`` in :mod:`~gtctlc.config.health`,
  ``[bench]`` in :mod:`~gtctlc.config.bench`).
* :mod:`~gtctlc.config.reader`: :func:`load_config` (a file or a shipped name) and
  :func:`parse_config` (a dict), with did-you-mean errors.
* :mod:`~gtctlc.config.shipped`: ``paper``, ``beyond``, ``ur10``, ``panda7``, ``ur5``,
  ``panda``, ``double_pendulum``, and the benches ``puma_bench``, ``ur5_bench``.

Nothing here imports the simulator's engine (Pinocchio).
"""

from gtctlc.config.reader import load_config, parse_config
from gtctlc.config.schema import (
    SCENARIOS,
    Config,
    ControllerConfig,
    DisturbanceScenario,
    HealthConfig,
    ModelErrorScenario,
    OutputConfig,
    ReferenceConfig,
    RobotConfig,
    ScenariosConfig,
    StepScenario,
)
from gtctlc.config.shipped import shipped_config, shipped_configs

__all__ = ["SCENARIOS", "Config", "ControllerConfig", "DisturbanceScenario", "HealthConfig",
           "ModelErrorScenario", "OutputConfig", "ReferenceConfig", "RobotConfig",
           "ScenariosConfig", "StepScenario", "load_config", "parse_config",
           "shipped_config", "shipped_configs"]
