"""The sampled-data engine: B closed loops stepped at once, controller at control_dt.

Like a real digital controller, the controller runs every ``control_dt`` (default 1 ms)
on the measured state, and its torque is held until the next sample (zero-order hold).
Torques saturate at the plant's effort limits (recorded in the Trace); a disturbance
torque is added after saturation. The plant is integrated between samples by RK4 with
``plant_dt`` dividing ``control_dt``, or by SciPy's adaptive DOP853
(``integrator="scipy"``) (:mod:`gtctlc.sim.integrator`).

:func:`simulate_batch` steps a batch of B runs: states are (2, B, n) arrays, the
controllers compute (B, n) torques in array form, and Pinocchio evaluates the dynamics
of every member that shares a model in one call per RK4 stage
(:mod:`gtctlc.sim.dynamics`). Members may differ in plant, controller family, gains,
reference, initial state, disturbance and scenario; they share the settings. The
members of one family (on one model and fuzzy systems) run as one array law on their
slice of the batch (:mod:`gtctlc.sim.batch_laws`). Each member equals the same run
simulated alone, bit for bit, and a member that diverges (NaN/inf, or a state outside
the sane bound |q| ≤ ``max_position``, |q̇| ≤ ``max_velocity``) stops alone, recorded
with its time and joint, while the others go on (:mod:`gtctlc.sim.divergence`).

A member may carry a realistic digital loop (``realism=``: encoders, noise, a velocity
estimate and delays, a torque lag and envelope, friction, jitter:
:mod:`gtctlc.sim.realism`); a batch with one runs :mod:`gtctlc.sim.digital_loop`'s loop.
Off by default: ``realism=None`` (or the ideal one) is the loop here, bit for bit.

:func:`simulate` is one run: a batch of one. It returns the run's Trace, or raises
:class:`~gtctlc.errors.SimulationDiverged` naming time, joint and controller, carrying
the trace up to that point.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.checks import joint_vector
from gtctlc.errors import ArgumentError, ShapeError
from gtctlc.robot import Robot
from gtctlc.sim.batch import BatchResult, Member
from gtctlc.sim.batch_laws import BatchLaws
from gtctlc.sim.divergence import CHECK_EVERY, DivergenceWatch
from gtctlc.sim.dynamics import DEFAULT_THREADS
from gtctlc.sim.integrator import Integrator, make_integrator
from gtctlc.sim.plant import BatchPlant
from gtctlc.sim.realism import Realism
from gtctlc.sim.reference import Reference, RefSample
from gtctlc.sim.settings import SimulationSettings
from gtctlc.sim.trace import Trace

if TYPE_CHECKING:  # the engine sits below the controllers: it only calls them
    from gtctlc.controllers.base import Controller

__all__ = ["simulate", "simulate_batch"]


def simulate(
    plant: Robot,
    controller: Controller,
    reference: Reference,
    settings: SimulationSettings | None = None,
    *,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    disturbance: np.ndarray | None = None,
    scenario: str = "step",
    realism: Realism | None = None,
) -> Trace:
    """Run one closed-loop simulation (a batch of one).

    Args:
        plant: The arm being controlled (its dynamics integrate the motion; may be a
            perturbed copy of the controller's model).
        controller: The control law, called every control period.
        reference: The desired trajectory (evaluated once on the sample grid).
        settings: Time steps, integrator, saturation, bounds. Defaults as in
            :class:`SimulationSettings`.
        q0: Initial joint positions (n,) [rad]; defaults to the reference's start.
        v0: Initial joint velocities (n,) [rad/s]; defaults to zero.
        disturbance: Joint torque disturbance [N·m], shape (N+1, n), value k held over
            [t_k, t_{k+1}) and added to the applied (saturated) torque.
        scenario: Scenario name recorded in the Trace.
        realism: The digital loop (sensing, actuation, friction, jitter:
            :class:`~gtctlc.sim.realism.Realism`); None or ideal: the ideal loop.

    Returns:
        The Trace of the run.

    Raises:
        ShapeError: inconsistent joint counts or a disturbance of the wrong shape.
        ArgumentError: a non-finite initial state.
        SimulationDiverged: NaN/inf or a state outside the sane bound.
    """
    for name, value in (("q0", q0), ("v0", v0)):
        if value is not None and np.ndim(value) > 1:
            raise ShapeError(f"{name} has shape {np.shape(value)}; a single run takes one "
                             "value per joint (simulate_batch takes one row per member)")
    result = simulate_batch([plant], [controller], reference, settings, q0=q0, v0=v0,
                            disturbance=None if disturbance is None else [disturbance],
                            scenario=scenario, realism=realism)
    error = result.error(0)
    if error is not None:
        raise error
    return result.trace(0)


def simulate_batch(
    plants: Robot | Sequence[Robot] | BatchPlant,
    controllers: Controller | Sequence[Controller],
    reference: Reference | Sequence[Reference],
    settings: SimulationSettings | None = None,
    *,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    disturbance: np.ndarray | Sequence[np.ndarray | None] | None = None,
    scenario: str | Sequence[str] = "step",
    threads: int = DEFAULT_THREADS,
    realism: Realism | Sequence[Realism | None] | None = None,
) -> BatchResult:
    """Run B closed loops at once; member b is the run of ``controllers[b]`` on ``plants[b]``.

    Shapes: every per-member argument is either one value shared by all members or a
    sequence of B values (B is their common length; 1 when nothing is a sequence).

    Args:
        plants: One Robot, or B. Members given the same Robot object share its model in
            one Pinocchio call; put them next to each other. Or a
            :class:`~gtctlc.sim.plant.BatchPlant` of B, built once to run several
            controllers on the same plants (``threads`` is then the plant's).
        controllers: One controller, or B of any families. Members of one family on
            the same model and fuzzy systems run as one law (:meth:`Controller.stack`):
            put them next to each other (a family spread over the batch gathers its
            members' rows at every sample).
        reference: One reference, or B.
        settings: Shared by all members.
        q0: Initial positions, (n,) shared or (B, n) [rad]; default each reference's start.
        v0: Initial velocities, (n,) or (B, n) [rad/s]; default zero.
        disturbance: Torque added after saturation [N·m]: (N+1, n) shared, (B, N+1, n),
            or a sequence of B entries each None or (N+1, n).
        scenario: One name, or B, recorded in the Traces.
        threads: OpenMP threads inside each Pinocchio call of the plant (keep 1 when
            other processes share the CPUs).
        realism: One digital loop, or B (:class:`~gtctlc.sim.realism.Realism`; None:
            ideal). When every member's is ideal, the ideal loop runs; else the realistic
            one (:mod:`gtctlc.sim.digital_loop`), in which an ideal member gets the same
            bits.

    Returns:
        The :class:`~gtctlc.sim.batch.BatchResult`: ``result.trace(b)`` is member b's
        Trace, ``result.diverged`` the members that stopped early.

    Raises:
        ShapeError: inconsistent joint counts, member counts or disturbance shapes.
        ArgumentError: a non-finite initial state.
        ConfigError: a realism the settings or the arm cannot run.
    """
    s = settings or SimulationSettings()
    built = plants if isinstance(plants, BatchPlant) else None
    members = _members(plants if built is None else built.robots, controllers, reference,
                       disturbance, scenario, q0, v0, s, realism)
    x0 = _initial_state(members, q0, v0)
    return _run(members, x0, built or BatchPlant([m.plant for m in members], threads), s)


def _run(members: list[Member], x0: np.ndarray, plant: BatchPlant,
         s: SimulationSettings) -> BatchResult:
    """Set up the batch's buffers, run the loop, and collect the result."""
    n, B, N = members[0].plant.nv, len(members), s.n_steps
    if not all(m.realism is None or m.realism.is_ideal for m in members):
        from gtctlc.sim.digital_loop import run_digital

        return run_digital(members, x0, plant, s, _reference_rows(members, s),
                           _disturbance_rows(members, N, n))
    laws = BatchLaws([m.controller for m in members])
    q_d, v_d, a_d = _reference_rows(members, s)
    limit = plant.effort if s.saturate else np.full((B, n), np.inf)
    U = np.empty((B, n))  # the torque held over the control period
    integrator = make_integrator(plant, U, s)
    integrator.x[:] = x0
    X = np.empty((N + 1, 2, B, n))
    tau_cmd = np.empty((N + 1, B, n))
    watch = DivergenceWatch(X, tau_cmd, integrator.x, s.times, s)
    q, v = integrator.x[0].view(), integrator.x[1].view()
    q.flags.writeable = v.flags.writeable = False  # controllers read the state only
    control = laws.bind(q, v, RefSample(q_d, v_d, a_d), tau_cmd)
    laws.reset()  # the one place a run clears its laws' state
    _loop(control, integrator, _disturbance_rows(members, N, n), limit, U, X, tau_cmd,
          watch, s)
    tau = np.maximum(np.minimum(tau_cmd, limit), -limit)  # as applied, in one pass
    return BatchResult(s, members, s.times, X, tau_cmd, tau, limit, q_d, v_d, watch.found)


def _loop(control: Callable[[int, float], None], integrator: Integrator,
          dist: np.ndarray | None, limit: np.ndarray, U: np.ndarray, X: np.ndarray,
          tau_cmd: np.ndarray, watch: DivergenceWatch, s: SimulationSettings) -> None:
    """The sampled-data loop: record, check, control, saturate, disturb, integrate."""
    x = integrator.x
    N = s.n_steps
    advance, hold, dead = integrator.advance, watch.hold, watch.dead
    minimum, maximum, add = np.minimum, np.maximum, np.add
    neg_limit = -limit
    times = s.times.tolist()
    x_rows, cmd_rows = list(X), list(tau_cmd)
    dist_rows = None if dist is None else list(dist)
    last = 0
    for k in range(N + 1):
        x_rows[k][...] = x  # (assigning costs less than np.copyto's dispatch)
        if k - last >= CHECK_EVERY:
            watch.check(last, k + 1)
            last = k  # torque k is computed below: the next block starts with it
        control(k, times[k])
        if k < N:
            minimum(cmd_rows[k], limit, out=U)
            maximum(U, neg_limit, out=U)
            if dist_rows is not None:
                add(U, dist_rows[k], out=U)
            advance()
            if dead:
                hold()
    watch.check(last, N + 2)


def _is_many(value) -> bool:
    """One value per member (a sequence, not a string); Robot, Controller and Reference
    are not sequences."""
    return isinstance(value, Sequence) and not isinstance(value, str)


def _members(plants, controllers, reference, disturbance, scenario, q0, v0,
             s: SimulationSettings, realism=None) -> list[Member]:
    """Every member's plant, controller, reference, scenario, disturbance and realism,
    checked."""
    many = {"plants": _is_many(plants), "controllers": _is_many(controllers),
            "reference": _is_many(reference), "scenario": _is_many(scenario),
            "realism": _is_many(realism),
            "disturbance": disturbance is not None and (
                not isinstance(disturbance, np.ndarray) or disturbance.ndim == 3),
            "q0": np.ndim(q0) == 2, "v0": np.ndim(v0) == 2}
    given = {"plants": plants, "controllers": controllers, "reference": reference,
             "scenario": scenario, "disturbance": disturbance, "q0": q0, "v0": v0,
             "realism": realism}
    sizes = {k: len(given[k]) for k, is_many in many.items() if is_many}
    if len(set(sizes.values())) > 1:
        raise ShapeError("members per argument differ: "
                         + ", ".join(f"{k} {b}" for k, b in sizes.items()))
    B = next(iter(sizes.values()), 1)
    if B < 1:
        raise ShapeError("a batch needs at least one member; got empty sequences")

    def each(key: str) -> list:
        return list(given[key]) if many[key] else [given[key]] * B

    members = []
    for p, c, r, sc, d, rl in zip(each("plants"), each("controllers"), each("reference"),
                                  each("scenario"), each("disturbance"), each("realism"),
                                  strict=True):
        if rl is not None and not isinstance(rl, Realism):
            raise ArgumentError(f"realism = {rl!r}: expected a gtctlc.sim.realism.Realism "
                                "or None (the ideal loop); a config's preset by name is read "
                                "by gtctlc.config (realism = \"puma-1khz\")")
        members.append(Member(p, c, r, str(sc), _checked_disturbance(d, s, p), rl))
        if c.n != p.nv or r.n != p.nv or p.nv != members[0].plant.nv:
            raise ShapeError(f"controller {c.name!r} has {c.n} joints and the reference "
                             f"{r.n}; the plant {p.name!r} has {p.nv}"
                             + ("" if p.nv == members[0].plant.nv else
                                f" (and the first plant {members[0].plant.nv})"))
    return members


def _checked_disturbance(d, s: SimulationSettings, plant: Robot) -> np.ndarray | None:
    if d is None:
        return None
    d = np.asarray(d, dtype=float)
    N, n = s.n_steps, plant.nv
    if d.shape != (N + 1, n):
        raise ShapeError(f"disturbance has shape {d.shape}; expected ({N + 1}, {n}) for "
                         f"{N} control periods of {n} joints")
    return d


def _initial_state(members: list[Member], q0, v0) -> np.ndarray:
    """x0 = [q0, v0], (2, B, n): given, or each reference's start and rest."""
    B, n = len(members), members[0].plant.nv
    names = members[0].plant.joint_names
    x0 = np.zeros((2, B, n))
    for i, (name, given) in enumerate((("q0", q0), ("v0", v0))):
        rows = ([m.reference.start for m in members] if given is None and i == 0
                else [np.zeros(n)] * B if given is None
                else list(given) if np.ndim(given) == 2 else [given] * B)
        checked: dict[int, np.ndarray] = {}  # a row shared by members is checked once
        for b, row in enumerate(rows):
            if id(row) not in checked:
                checked[id(row)] = joint_vector(
                    np.asarray(row).reshape(-1), n, name, error=ArgumentError,
                    shape_error=ShapeError, names=names, broadcast=False)
            x0[i, b] = checked[id(row)]
    return x0


def _reference_rows(members: list[Member], s: SimulationSettings
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q_d, q̇_d, q̈_d on the sample grid: (N+1, 1, n) when shared, else (N+1, B, n)."""
    refs = [m.reference for m in members]
    if all(r is refs[0] for r in refs):
        return tuple(np.ascontiguousarray(a[:, None, :])  # type: ignore[return-value]
                     for a in refs[0].evaluate(s.times))
    each = [r.evaluate(s.times) for r in refs]
    return tuple(np.ascontiguousarray(np.stack([e[i] for e in each], axis=1))  # type: ignore
                 for i in range(3))


def _disturbance_rows(members: list[Member], N: int, n: int) -> np.ndarray | None:
    """The disturbance per sample, (N+1, B, n), or None when no member has one."""
    if all(m.disturbance is None for m in members):
        return None
    rows = np.zeros((N + 1, len(members), n))
    for b, m in enumerate(members):
        if m.disturbance is not None:
            rows[:, b] = m.disturbance
    return rows
