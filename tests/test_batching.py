"""How studies cut their runs into batches: equal blocks, a multiple of the workers, each
within the engine's batch limit (members and recorded memory)."""

from __future__ import annotations

import pytest

from gtctlc.sim.settings import SimulationSettings
from gtctlc.study.batching import MAX_BATCH, MAX_BATCH_BYTES, batch_limit, blocks


@pytest.mark.parametrize("count, workers, limit", [
    (100, 2, 64), (100, 1, 64), (12, 2, 64), (3, 2, 64), (1, 2, 64), (7, 3, 2), (64, 2, 64),
    (0, 2, 64), (255, 4, 10)])
def test_blocks_cover_every_item_once_in_order_and_fairly(count, workers, limit):
    parts = blocks(count, workers, limit)
    assert [i for p in parts for i in p] == list(range(count))
    sizes = [len(p) for p in parts]
    assert all(0 < s <= limit for s in sizes) and (not sizes or max(sizes) - min(sizes) <= 1)
    if count >= workers:
        assert len(parts) % workers == 0  # every worker gets as many blocks
    assert len(parts) <= max(1, -(-count // limit)) * workers


def test_the_batch_limit_bounds_members_and_memory():
    short = SimulationSettings(duration=1.0)
    assert batch_limit(short, 3) == MAX_BATCH
    long = SimulationSettings(duration=100.0)
    per_member = (long.n_steps + 1) * 3 * 8 * 5  # q, q̇, τ_cmd, τ, disturbance
    assert batch_limit(long, 3) == MAX_BATCH_BYTES // per_member < MAX_BATCH
    # 1000 s on 7 joints: 280 MB a member, over MAX_BATCH_BYTES (a longer run is refused
    # by the settings' memory bound, gtctlc.sim.settings.MEMORY_BOUND)
    assert batch_limit(SimulationSettings(duration=1e3), 7) == 1
