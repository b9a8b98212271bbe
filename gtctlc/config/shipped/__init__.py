"""The configs shipped with gtctlc (``paper`` is the default experiment).

``paper.toml`` (PUMA 560, 3 DOF), ``beyond.toml`` (paper.toml with the laws beyond the
paper beside its six), the whole arms ``ur10.toml`` (6 joints) and
``panda7.toml`` (7 joints), the reduced ``ur5.toml`` and ``panda.toml`` (3 joints) and
``double_pendulum.toml``, and the robustness benches ``puma_bench.toml`` and
``ur5_bench.toml`` (``gtctlc bench``: every registered family, a ``[bench]`` table) live
in this folder and travel in the wheel as package data.
"""

from __future__ import annotations

from pathlib import Path

from gtctlc.errors import ConfigError, did_you_mean

__all__ = ["shipped_config", "shipped_configs"]


def shipped_configs() -> dict[str, Path]:
    """The configs shipped with gtctlc, by name (file stem)."""
    import importlib.resources

    root = Path(str(importlib.resources.files(__name__)))
    return {p.stem: p for p in sorted(root.glob("*.toml"))}


def shipped_config(name: str = "paper") -> Path:
    """Path of a shipped config (``paper`` is the default experiment)."""
    configs = shipped_configs()
    if name not in configs:
        raise ConfigError(f"no shipped config named {name!r}{did_you_mean(name, configs)}")
    return configs[name]
