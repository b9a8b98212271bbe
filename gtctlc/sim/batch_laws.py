"""The control laws of a batch: each family's array law on its own members.

A batch may mix controller families. Its members are grouped: members that
:meth:`Controller.stack <gtctlc.controllers.base.Controller.stack>` can run as one
controller (the same family on the same model and fuzzy systems, or the very same
object) form one :class:`LawGroup`, whose law holds their gains as rows. At every
control sample each group's law computes the torques of its members only. A group whose
members are next to each other in the batch reads views of the batch's state and
reference (no copy) and writes into its slice of the torque row; a group spread over the
batch gathers its rows and scatters its torques back (``take`` and ``put``: three small
copies per sample). Put a family's members next to each other to avoid them. A
reference that every member follows reaches a group of several members as rows of its
members' shape, all equal, copied a block of samples at a time: NumPy's ufuncs on arrays
of equal shapes cost less than on a (1, n) row broadcast against them.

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
        refs = _GroupReferences(reference, [g.size for g in self.groups])
        if len(self.groups) == 1:  # every member under one law: the whole batch at once
            torque, samples = self.groups[0].law.torque, refs.samples(self.groups[0])

            def control(k: int, t: float) -> None:  # (a single run: no rows to copy)
                rows[k][...] = torque(t, q, v, samples[k])  # (cheaper than np.copyto)

            def control_copying_rows(k: int, t: float) -> None:
                if not refs.start <= k < refs.stop:
                    refs.load(k)
                rows[k][...] = torque(t, q, v, samples[k])

            return control_copying_rows if refs.copies else control
        views = [(g.law.torque, g.members, q[g.members], v[g.members], refs.samples(g))
                 for g in self.groups if isinstance(g.members, slice)]
        spread = [(g.law.torque, g.members, _flat_rows(g.members, q.shape[1]),
                   (g.size, q.shape[1]), refs.samples(g))
                  for g in self.groups if not isinstance(g.members, slice)]

        def control_each_group(k: int, t: float) -> None:
            if not refs.start <= k < refs.stop:
                refs.load(k)
            row = rows[k]
            for torque, members, q_g, v_g, samples in views:
                row[members] = torque(t, q_g, v_g, samples[k])
            for torque, indices, flat, shape, samples in spread:
                # take and put: a third of the cost of q[indices] and row[indices] = τ
                tau = torque(t, q.take(indices, 0), v.take(indices, 0), samples[k])
                if tau.shape == shape:
                    row.put(flat, tau)
                else:  # a law's own shape ((n,) for every member, or a wrong one): as given
                    row[indices] = tau

        return control_each_group


#: Member rows of a shared reference copied at a time for the largest group of a batch
#: (:class:`_GroupReferences`): a block of ``BLOCK_ROWS // size`` samples (at least one),
#: ~0.2 MB per joint whatever the batch.
BLOCK_ROWS = 8192


class _GroupReferences:
    """Each group's reference sample of every time step, in its members' shape.

    A reference that every member follows, (N+1, 1, n), reaches a group of several members
    as rows (size, n), all equal, copied a block of samples at a time into buffers that
    the groups of one size share: a ufunc on arrays of equal shapes has the least overhead
    (e = q_d − q costs ~2.5× as much with q_d (1, n) against q (3, n) as on two (3, n)),
    and a block (:data:`BLOCK_ROWS`) stays small beside the batch's trace. The rows of a
    member's own reference are views of it (a gathered copy for a spread group). The
    arrays a law is handed are read-only and valid during its call (as the state's).

    Args:
        reference: q_d, q̇_d, q̈_d, each (N+1, 1, n) when shared, else (N+1, B, n).
        sizes: The members of each group of the batch.

    Attributes:
        start, stop: The samples whose rows are loaded (:meth:`load` the others first).
    """

    def __init__(self, reference: RefSample, sizes: Sequence[int]) -> None:
        self.reference = reference
        self.shared = reference.q.shape[1] == 1
        self.count = reference.q.shape[0]
        self.block = max(1, BLOCK_ROWS // max(sizes))  # samples per block
        self.start, self.stop = 0, 0 if self.shared else self.count
        self._rows: dict[int, tuple[np.ndarray, ...]] = {}

    def samples(self, group: LawGroup) -> list[RefSample]:
        """The group's reference sample of every time step (load k before reading k)."""
        if not self.shared:
            return _samples(self.reference, group.members)
        if group.size == 1:  # (1, n): the member's own shape
            return _samples(self.reference, slice(None))
        if group.size not in self._rows:
            n = self.reference.q.shape[2]
            self._rows[group.size] = tuple(np.empty((self.block, group.size, n))
                                           for _ in self.reference)
        views = [a.view() for a in self._rows[group.size]]
        for a in views:
            a.flags.writeable = False
        block = _as_samples(views)
        return [block[k % self.block] for k in range(self.count)]

    @property
    def copies(self) -> bool:
        """Whether some group's rows are copies (:meth:`load` them before reading)."""
        return bool(self._rows)

    def load(self, k: int) -> None:
        """Copy the block of samples that holds sample k into every group size's rows."""
        self.start = k - k % self.block
        self.stop = min(self.start + self.block, self.count)
        for rows in self._rows.values():
            for out, a in zip(rows, self.reference, strict=True):
                np.copyto(out[:self.stop - self.start], a[self.start:self.stop])


def _flat_rows(indices: np.ndarray, n: int) -> np.ndarray:
    """The places of these members' rows in a C-ordered (B, n) array, flattened."""
    return (indices[:, None] * n + np.arange(n)).ravel()


def _samples(reference: RefSample, members: Members) -> list[RefSample]:
    """The reference sample of each time step for these members: the shared rows (1, n)
    as they are, else the members' rows (views of a slice; a gathered copy otherwise)."""
    if reference.q.shape[1] != 1:
        reference = RefSample(*(a[:, members] for a in reference))
    return _as_samples(reference)


def _as_samples(arrays) -> list[RefSample]:
    """RefSample(q[k], v[k], a[k]) for every k of three arrays (k first)."""
    # made by tuple.__new__, without the named tuple's Python-level __new__: 6 instead of
    # 15 ms for a 10 s run (~1 µs per sample of a single run)
    return list(map(tuple.__new__, repeat(RefSample), zip(*arrays, strict=True)))
