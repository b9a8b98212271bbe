"""How many runs go into one batch of the engine, and how a study splits its runs.

A batch's cost per run falls with its size (NumPy's and Pinocchio's per-call overhead
shared by more members) until about 64 members, and its memory grows with it: the
engine records (N+1) × B × n doubles for the states (two arrays), the commanded and
applied torques and the disturbance. A study (sweep, tuning) therefore cuts its runs
into blocks of at most :func:`batch_limit` members, and into a multiple of the worker
count, of equal size, so that every worker gets the same work.
"""

from __future__ import annotations

import math

from gtctlc.sim.settings import SimulationSettings

__all__ = ["MAX_BATCH", "MAX_BATCH_BYTES", "batch_limit", "blocks"]

#: Members per batch at most (past it the cost per run barely falls).
MAX_BATCH = 256
#: Memory the engine may record for one batch [bytes].
MAX_BATCH_BYTES = 192 * 2**20
#: Arrays of (N+1) × B × n doubles the engine records (q, q̇, τ_cmd, τ, disturbance).
_RECORDED = 5


def batch_limit(settings: SimulationSettings, n: int) -> int:
    """Members one batch may hold: at most MAX_BATCH and within MAX_BATCH_BYTES.

    Args:
        settings: The runs' settings (their horizon sets the samples N + 1).
        n: Joints per run.
    """
    per_member = (settings.n_steps + 1) * n * 8 * _RECORDED
    return max(1, min(MAX_BATCH, MAX_BATCH_BYTES // per_member))


def blocks(count: int, workers: int, limit: int) -> list[range]:
    """Split ``count`` items into consecutive blocks of at most ``limit``, as equal as can
    be, their number a multiple of ``workers`` (while there are items for it)."""
    n_blocks = max(1, math.ceil(count / max(1, limit)))
    n_blocks = min(count, math.ceil(n_blocks / workers) * workers) if count else 0
    edges = [round(i * count / n_blocks) for i in range(n_blocks + 1)] if n_blocks else [0]
    return [range(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
