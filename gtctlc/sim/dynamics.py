"""Batched rigid-body dynamics: Pinocchio's ABA and RNEA for B members in one call.

Arrays are (B, n), one row per member (or (n,) for one member). Pinocchio wants (n, B),
one column per member: the transpose of a C-ordered (B, n) array is exactly that, and
Pinocchio writes its result in place through it.

* :class:`SharedModel`: members that share one ``pin.Model`` (a sweep's nominal CTC
  model, a tuning population on one plant): ``pin.abaInParallel`` /
  ``pin.rneaInParallel`` on a ``pin.ModelPool``. A pool holds one model per OpenMP
  thread, not per member, so it serves only members with the same model.
* :class:`StackedModels`: members with a model each (perturbed plants): C arms become C
  independent subtrees of one stacked ``pin.Model``, and one ``pin.aba`` evaluates them
  all. Its Data holds nv × nv × nv tensors (about 15 MB at nv = 64, 46 MB at 96), so
  members are stacked in chunks of at most :data:`STACK_NV` joints.
* :class:`Grouped`: consecutive groups of members, each with one of the above;
  :func:`batch_dynamics` picks them from the members' models.

Every backend computes ABA in Pinocchio's WORLD convention (what ``abaInParallel``
uses), so a member gets the same bits from a pool, a stack or alone. Pinocchio holds the
GIL during a call; parallelism comes from worker processes, with ``threads = 1`` here
(:data:`DEFAULT_THREADS`): an OpenMP fork-join inside every ABA call stalls whenever
the partner thread is descheduled on a shared machine.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from functools import partial

import numpy as np
import pinocchio as pin

from gtctlc.checks import integer, usable_cpus
from gtctlc.errors import ArgumentError

__all__ = ["DEFAULT_THREADS", "STACK_NV", "WORLD", "BatchDynamics", "Grouped", "SharedModel",
           "StackedModels", "batch_dynamics", "check_threads", "stack_models"]

WORLD = pin.Convention.WORLD
#: OpenMP threads inside one Pinocchio call, unless told otherwise.
DEFAULT_THREADS = 1
#: Most joints in one stacked model (its Data grows like nv³).
STACK_NV = 64


def check_threads(threads) -> int:
    """An OpenMP thread count: an integer in [1, usable CPUs] (ArgumentError otherwise)."""
    t = integer(threads, "threads", minimum=1)
    assert t is not None
    if t > usable_cpus():
        raise ArgumentError(f"threads = {t}: this process may use {usable_cpus()} CPUs; "
                            "more threads than CPUs only oversubscribe them")
    return t


class BatchDynamics(ABC):
    """ABA and RNEA for the members of a batch, on (B, n) arrays [rad, rad/s, N·m]."""

    @abstractmethod
    def aba(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, out: np.ndarray) -> None:
        """out ← q̈ = M(q)⁻¹(τ − N(q, q̇)) [rad/s²], every member."""

    @abstractmethod
    def rnea(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, out: np.ndarray) -> None:
        """out ← τ = M(q)a + N(q, q̇) [N·m], every member (``out`` may be ``a``)."""

    def bind_aba(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                 out: np.ndarray) -> Callable[[], None]:
        """A call with no arguments doing ``aba(q, v, tau, out)`` on these fixed buffers."""
        return partial(self.aba, q, v, tau, out)


class SharedModel(BatchDynamics):
    """Members sharing one model: ``pin.abaInParallel`` / ``pin.rneaInParallel``.

    One member alone (a single run) is Pinocchio's own ``pin.aba`` / ``pin.rnea`` on its
    row: the same bits (the pool calls them column by column), without the pool's
    per-call cost (~0.3 µs of ~2.4 for ABA and ~0.8 of ~2.3 for RNEA on the PUMA).

    Args:
        model: The shared ``pin.Model``.
        threads: OpenMP threads per call (1 unless the machine is yours alone).
    """

    def __init__(self, model: pin.Model, threads: int = DEFAULT_THREADS) -> None:
        self.model = model
        self.threads = check_threads(threads)
        self.pool = pin.ModelPool(model, self.threads)  # its default size is not the CPUs
        self.data = model.createData()  # for one member's calls

    def aba(self, q, v, tau, out) -> None:
        if q.ndim == 2 and q.shape[0] == 1:  # one member (inlined: a law's hot path)
            out[...] = pin.aba(self.model, self.data, q[0], v[0], tau[0], WORLD)
        else:
            pin.abaInParallel(self.threads, self.pool, q.T, v.T, tau.T, out.T)

    def rnea(self, q, v, a, out) -> None:
        if q.ndim == 2 and q.shape[0] == 1:  # one member (as in aba)
            out[...] = pin.rnea(self.model, self.data, q[0], v[0], a[0])
        else:
            pin.rneaInParallel(self.threads, self.pool, q.T, v.T, a.T, out.T)

    def bind_aba(self, q, v, tau, out) -> Callable[[], None]:
        if not _one_member(q):
            # the transposed views made once: at one member they cost ~15 % of a call
            return partial(pin.abaInParallel, self.threads, self.pool, q.T, v.T, tau.T, out.T)
        aba, model, data, q0, v0, tau0, out0 = pin.aba, self.model, self.data, q[0], v[0], \
            tau[0], out[0]

        def aba_of_one_member() -> None:
            out0[...] = aba(model, data, q0, v0, tau0, WORLD)  # (cheaper than [:])

        return aba_of_one_member


def _one_member(q: np.ndarray) -> bool:
    """Whether these are the rows of one member, (1, n)."""
    return q.ndim == 2 and q.shape[0] == 1


def stack_models(models: Sequence[pin.Model]) -> pin.Model:
    """One ``pin.Model`` holding the given fixed-base arms as independent subtrees.

    ABA and RNEA on it give every member the same bits as the call on its own model:
    the same operations on each subtree. Inertias are copied exactly (appending a body
    to a joint re-derives its centre of mass, which rounds).
    """
    out = pin.Model()
    out.gravity = models[0].gravity
    armature = []
    for b, m in enumerate(models):
        ids = {0: 0}
        for j in range(1, m.njoints):
            jm = m.joints[j]
            iq, iv = jm.idx_q, jm.idx_v
            jid = out.addJoint(ids[m.parents[j]], jm, m.jointPlacements[j], f"m{b}_{m.names[j]}",
                               m.effortLimit[iv:iv + jm.nv], m.velocityLimit[iv:iv + jm.nv],
                               m.lowerPositionLimit[iq:iq + jm.nq],
                               m.upperPositionLimit[iq:iq + jm.nq])
            out.appendBodyToJoint(jid, m.inertias[j], pin.SE3.Identity())
            out.inertias[jid] = m.inertias[j]
            ids[j] = jid
        armature.append(np.asarray(m.armature))
    out.armature[:] = np.concatenate(armature)
    return out


class StackedModels(BatchDynamics):
    """Members with a model each, stacked in chunks of at most ``max_nv`` joints.

    Args:
        models: One ``pin.Model`` per member, all with the same nv.
        max_nv: Most joints per stacked model.
    """

    def __init__(self, models: Sequence[pin.Model], max_nv: int = STACK_NV) -> None:
        self.n = int(models[0].nv)
        chunk = max(1, max_nv // self.n)
        self.parts = []
        for s0 in range(0, len(models), chunk):
            s1 = min(s0 + chunk, len(models))
            stacked = stack_models(models[s0:s1])
            self.parts.append((slice(s0, s1), stacked, stacked.createData()))

    def aba(self, q, v, tau, out) -> None:
        for sl, model, data in self.parts:
            out[sl] = pin.aba(model, data, q[sl].reshape(-1), v[sl].reshape(-1),
                              tau[sl].reshape(-1), WORLD).reshape(-1, self.n)

    def rnea(self, q, v, a, out) -> None:
        for sl, model, data in self.parts:
            out[sl] = pin.rnea(model, data, q[sl].reshape(-1), v[sl].reshape(-1),
                               a[sl].reshape(-1)).reshape(-1, self.n)


class Grouped(BatchDynamics):
    """Consecutive groups of members, each group with its own backend.

    Args:
        groups: ``(slice of members, backend)`` pairs covering the batch in order.
    """

    def __init__(self, groups: Sequence[tuple[slice, BatchDynamics]]) -> None:
        self.groups = list(groups)

    def aba(self, q, v, tau, out) -> None:
        for sl, dyn in self.groups:
            dyn.aba(q[sl], v[sl], tau[sl], out[sl])

    def rnea(self, q, v, a, out) -> None:
        for sl, dyn in self.groups:
            dyn.rnea(q[sl], v[sl], a[sl], out[sl])

    def bind_aba(self, q, v, tau, out) -> Callable[[], None]:
        calls = [dyn.bind_aba(q[sl], v[sl], tau[sl], out[sl]) for sl, dyn in self.groups]

        def aba_of_every_group() -> None:
            for call in calls:
                call()

        return aba_of_every_group


def batch_dynamics(models: Sequence[pin.Model],
                   threads: int = DEFAULT_THREADS) -> BatchDynamics:
    """The backend for B members given their models, one per member.

    Consecutive members on the same model object share a pool; members that stand alone
    between them are stacked together (one such member alone gets a pool of its own).
    Put members that share a plant next to each other to get the most out of a pool.
    """
    models = list(models)
    if not models:
        raise ArgumentError("a batch needs at least one member")
    runs: list[tuple[int, int]] = []
    start = 0
    for b in range(1, len(models) + 1):
        if b == len(models) or models[b] is not models[start]:
            runs.append((start, b))
            start = b
    groups: list[tuple[slice, BatchDynamics]] = []
    loose: list[int] = []  # consecutive single members, stacked together

    def flush() -> None:
        if len(loose) == 1:
            groups.append((slice(loose[0], loose[0] + 1), SharedModel(models[loose[0]],
                                                                       threads)))
        elif loose:
            groups.append((slice(loose[0], loose[-1] + 1),
                           StackedModels(models[loose[0]:loose[-1] + 1])))
        loose.clear()

    for s0, s1 in runs:
        if s1 - s0 == 1:
            loose.append(s0)
            continue
        flush()
        groups.append((slice(s0, s1), SharedModel(models[s0], threads)))
    flush()
    return groups[0][1] if len(groups) == 1 else Grouped(groups)
