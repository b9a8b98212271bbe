"""The control laws of a batch: each family's array law on its own members.

A batch may mix controller families. Its members are grouped: members that
:meth:`Controller.stack <gtctlc.controllers.base.Controller.stack>` can run as one
controller (the same family on the same model and fuzzy systems, or the very same
object) form one :class:`LawGroup`, whose law holds their gains as rows. At every
control sample each group's law computes the torques of its members only. A group whose
members are next to each other in the batch reads views of the batch's state and
reference (no copy) and writes into its slice of the torque row; a group spread over the
batch gathers its rows and scatters its torques back (two small copies per sample).
Put a family's members next to each other to avoid them.

The plant is stepped for the whole batch all the same, once per RK4 stage for every
member that shares a model (:mod:`gtctlc.sim.plant`). Every law is element-wise over
members, so a member's torque does not depend on which others share its group: a
member of a mixed batch equals its run alone, bit for bit.

:meth:`BatchLaws.reset` is the one place where a run clears its laws' state: the engine
calls it once before the first sample, and it resets every group's law once.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from itertools import repeat
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from gtctlc.sim.reference import RefSample

if TYPE_CHECKING:  # the engine sits below the controllers: it only calls them
    from gtctlc.controllers.base import Controller

__all__ = ["BatchLaws", "LawGroup", "law_key"]

#: Which members of a batch a group holds: a slice (members next to each other) or their
#: indices in increasing order.
Members = slice | np.ndarray


class LawGroup(NamedTuple):
    """One law and the members it runs.

    Attributes:
        members: The members' places in the batch (a slice when they are contiguous).
        law: One controller for all of them (:meth:`Controller.stack`).
    """

    members: Members
    law: Controller

    @property
    def size(self) -> int:
        """How many members the law runs."""
        m = self.members
        return m.stop - m.start if isinstance(m, slice) else int(m.size)


def law_key(controller: Controller) -> Hashable:
    """What members must share to run as one law: the family (class), the parts it
    shares (its model, its fuzzy systems, by identity) and its settings that are not
    numbers (e.g. GTCTLC's ``alpha_scales``); for a law that cannot be rebuilt with other
    gains (or has none), the object itself."""
    gains = controller.gains()
    if not controller.rebuilds or not gains:
        return ("object", id(controller))
    settings = tuple((k, repr(v)) for k, v in gains.items() if not _is_numbers(v))
    return (type(controller), controller.n, *map(id, controller.shared()), settings)


def _is_numbers(value) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def _members(indices: list[int]) -> Members:
    if indices[-1] - indices[0] + 1 == len(indices):
        return slice(indices[0], indices[-1] + 1)
    return np.array(indices, dtype=np.intp)


class BatchLaws:
    """Every law of a batch, grouped by :func:`law_key`, in the order first met.

    Args:
        controllers: One per member (the same object may serve several members).

    Raises:
        ArgumentError, ShapeError: as :meth:`Controller.stack` (members of one group
            whose gains cannot be stacked).
    """

    def __init__(self, controllers: Sequence[Controller]) -> None:
        controllers = list(controllers)
        by_key: dict[Hashable, list[int]] = {}
        for b, c in enumerate(controllers):
            by_key.setdefault(law_key(c), []).append(b)
        self.groups = [LawGroup(_members(idx), type(controllers[idx[0]]).stack(
            [controllers[b] for b in idx])) for idx in by_key.values()]

    def reset(self) -> None:
        """Forget every law's state before a new run (each law reset once)."""
        for group in self.groups:
            group.law.reset()

    def bind(self, q: np.ndarray, v: np.ndarray, reference: RefSample,
             tau_cmd: np.ndarray) -> Callable[[int, float], None]:
        """A call ``control(k, t)`` writing every member's torque at sample k into
        ``tau_cmd[k]``.

        Args:
            q, v: The batch's live state, (B, n) [rad, rad/s] (read-only views).
            reference: q_d, q̇_d, q̈_d on the sample grid, each (N+1, 1, n) when shared,
                else (N+1, B, n).
            tau_cmd: The commanded torques, (N+1, B, n) [N·m], written row by row.
        """
        rows = list(tau_cmd)
        if len(self.groups) == 1:  # every member under one law: the whole batch at once
            torque, refs = self.groups[0].law.torque, _samples(reference, slice(None))

            def control(k: int, t: float) -> None:
                rows[k][...] = torque(t, q, v, refs[k])  # (cheaper than np.copyto)

            return control
        shared = _samples(reference, slice(None)) if reference.q.shape[1] == 1 else None
        views = [(g.law.torque, g.members, q[g.members], v[g.members],
                  shared or _samples(reference, g.members)) for g in self.groups
                 if isinstance(g.members, slice)]
        spread = [(g.law.torque, g.members, shared or _samples(reference, g.members))
                  for g in self.groups if not isinstance(g.members, slice)]

        def control_each_group(k: int, t: float) -> None:
            row = rows[k]
            for torque, members, q_g, v_g, refs in views:
                row[members] = torque(t, q_g, v_g, refs[k])
            for torque, indices, refs in spread:
                row[indices] = torque(t, q[indices], v[indices], refs[k])

        return control_each_group


def _samples(reference: RefSample, members: Members) -> list[RefSample]:
    """The reference sample of each time step for these members: the shared rows (1, n)
    as they are, else the members' rows (views of a slice; a gathered copy otherwise)."""
    if reference.q.shape[1] != 1:
        reference = RefSample(*(a[:, members] for a in reference))
    # RefSample(q, v, a) made by tuple.__new__, without the named tuple's Python-level
    # __new__: 6 instead of 15 ms for a 10 s run (~1 µs per sample of a single run)
    return list(map(tuple.__new__, repeat(RefSample), zip(*reference, strict=True)))
