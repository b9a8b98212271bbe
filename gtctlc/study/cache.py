"""One Experiment per config and process: what every worker builds once and reuses.

A task shipped to a worker carries its (small, frozen) config; the worker builds the
config's :class:`~gtctlc.study.experiment.Experiment` (the arm, the fuzzy tables) the
first time and then reuses it. The cache is keyed by the config's source and TOML text,
bounded (at most :data:`MAX_ENTRIES` configs; it starts afresh when full) and locked, so
that threads of one process build a config once. The suite, the sweep and the tuner all
use it.
"""

from __future__ import annotations

import threading
import warnings
from typing import TYPE_CHECKING

from gtctlc.errors import GainSofteningWarning, PhysicalInertiaWarning

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.study.experiment import Experiment

__all__ = ["MAX_ENTRIES", "build_and_cache", "experiment_for"]

#: Configs kept per process.
MAX_ENTRIES = 8

_CACHE: dict[str, Experiment] = {}
_LOCK = threading.Lock()


def _key(config: Config) -> str:
    return f"{config.source}\n{config.to_toml()}"


def experiment_for(config: Config) -> Experiment:
    """The Experiment of a config, built once per process (cached by its TOML text).

    The link-inertia and gain-softening warnings are not repeated here: the process that
    made the tasks showed them when it built the config.
    """
    key = _key(config)
    with _LOCK:
        exp = _CACHE.get(key)
        if exp is None:
            from gtctlc.study.experiment import build_experiment

            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PhysicalInertiaWarning)
                warnings.simplefilter("ignore", GainSofteningWarning)
                exp = build_experiment(config)
            _store(key, exp)
    return exp


def build_and_cache(config: Config) -> Experiment:
    """Build (and validate) a config's Experiment here, and cache it for this process."""
    from gtctlc.study.experiment import build_experiment

    exp = build_experiment(config)
    with _LOCK:
        _store(_key(exp.config), exp)  # the serial backend reuses it
    return exp


def _store(key: str, exp: Experiment) -> None:
    if len(_CACHE) >= MAX_ENTRIES:
        _CACHE.clear()
    _CACHE[key] = exp
