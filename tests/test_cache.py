"""The per-process Experiment cache: built once per config, bounded, shared by the studies."""

from __future__ import annotations

import threading

import pytest

from gtctlc.config import load_config
from gtctlc.study import cache

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")


def test_one_experiment_per_config_text(monkeypatch):
    monkeypatch.setattr(cache, "_CACHE", {})
    cfg = load_config("paper").with_duration(0.1)
    first = cache.experiment_for(cfg)
    assert cache.experiment_for(load_config("paper").with_duration(0.1)) is first
    assert cache.experiment_for(cfg.with_duration(0.2)) is not first
    built = cache.build_and_cache(cfg.with_duration(0.3))
    assert cache.experiment_for(cfg.with_duration(0.3)) is built


def test_threads_build_a_config_once(monkeypatch):
    monkeypatch.setattr(cache, "_CACHE", {})
    cfg = load_config("paper").with_duration(0.4)
    got: list = []
    threads = [threading.Thread(target=lambda: got.append(cache.experiment_for(cfg)))
               for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len({id(e) for e in got}) == 1


def test_the_cache_is_bounded(monkeypatch):
    monkeypatch.setattr(cache, "_CACHE", {})
    monkeypatch.setattr(cache, "MAX_ENTRIES", 2)
    cfg = load_config("paper")
    for d in (0.1, 0.2, 0.3):
        cache.experiment_for(cfg.with_duration(d))
    assert len(cache._CACHE) <= 2
