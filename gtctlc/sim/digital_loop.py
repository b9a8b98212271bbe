"""The realistic sampled-data loop: the engine's loop with sensors, actuators and friction.

:func:`run_digital` steps a batch whose members carry a
:class:`~gtctlc.sim.realism.Realism` (the engine calls it when one is not ideal). At
sample k, for every member at once:

1. record the true state x_k = [q, q̇] (divergence checks as in the ideal loop);
2. measure: the controller's view of x (:mod:`gtctlc.sim.sensing`), recorded;
3. control: the controller's torque from what it sees, recorded as commanded;
4. saturate at the effort limits and queue for d_a samples (:mod:`gtctlc.sim.actuation`);
5. record the torque acting at t_k (after lag, envelope, ripple: the Trace's ``tau``);
6. integrate over [t_k, t_{k+1}] by RK4 (:mod:`gtctlc.sim.drive`), the new torque from
   t_k, or with jitter from t_k + δ_k (the torque before it until then), the
   disturbance held over the period.

Each member's parameters and random streams are its own, so a member equals its run
alone, bit for bit, and a member whose Realism is ideal equals its ideal run.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gtctlc.robot import Robot
from gtctlc.sim.actuation import BatchActuation
from gtctlc.sim.batch import BatchResult, Member
from gtctlc.sim.batch_laws import BatchLaws
from gtctlc.sim.divergence import CHECK_EVERY, DivergenceWatch
from gtctlc.sim.drive import DrivePlant, DriveRK4
from gtctlc.sim.friction import joint_friction
from gtctlc.sim.plant import BatchPlant
from gtctlc.sim.realism import IDEAL, Realism
from gtctlc.sim.reference import RefSample
from gtctlc.sim.sensing import BatchSensing, member_streams
from gtctlc.sim.settings import SimulationSettings

__all__ = ["check_on_arm", "run_digital"]


def check_on_arm(realism: Realism, robot: Robot, settings: SimulationSettings) -> None:
    """Everything a realism asks of an arm and a run, checked before running: its
    per-joint values' lengths, an envelope's effort limits, the friction it resolves to,
    and what :meth:`Realism.check` asks of the settings.

    Raises:
        ConfigError: naming the key, the joints and what was expected.
    """
    realism.check(settings)
    names = robot.joint_names
    BatchSensing([realism.sensing], robot.nv, names, settings.control_dt, 0,
                 [member_streams(realism.seed)])  # no samples: nothing is drawn
    BatchActuation([realism.actuation], np.where(robot.effort_limits > 0, robot.effort_limits,
                                                 np.inf)[None], names)
    joint_friction([realism.friction], [robot])


class _Parts:
    """A batch's sensors, actuators, friction and jitter, from its members' realisms."""

    def __init__(self, members: list[Member], plant: BatchPlant, s: SimulationSettings) -> None:
        realisms = [m.realism or IDEAL for m in members]
        for r in realisms:
            r.check(s)
        robot = members[0].plant
        streams = [member_streams(r.seed) for r in realisms]
        self.realisms = realisms
        self.sensing = BatchSensing([r.sensing for r in realisms], robot.nv, robot.joint_names,
                                    s.control_dt, s.n_steps + 1, streams)
        self.actuation = BatchActuation([r.actuation for r in realisms], plant.effort,
                                        robot.joint_names)
        self.friction = joint_friction([r.friction for r in realisms], plant.robots)
        jitter = np.array([r.jitter for r in realisms])
        self.jitter = None
        if np.any(jitter):  # δ_k ~ U[0, jitter) per member, (N, B) [s]
            self.jitter = np.zeros((s.n_steps, len(members)))
            for b, r in enumerate(realisms):
                if r.jitter:
                    self.jitter[:, b] = streams[b]["jitter"].uniform(0.0, r.jitter, s.n_steps)


def run_digital(members: list[Member], x0: np.ndarray, plant: BatchPlant,
                s: SimulationSettings, reference: Sequence[np.ndarray],
                disturbance: np.ndarray | None) -> BatchResult:
    """Run a batch through the realistic loop (see the module's steps).

    Args:
        members: What each member runs (its ``realism`` None: the ideal loop's parts).
        x0: The initial state [q, q̇], (2, B, n).
        plant: The batch's arms.
        s: The settings they share.
        reference: q_d, q̇_d, q̈_d on the sample grid, (N+1, 1 or B, n) each.
        disturbance: The disturbance per sample, (N+1, B, n) [N·m], or None.

    Raises:
        ConfigError: a realism that the settings or an arm cannot run.
    """
    n, B, N = members[0].plant.nv, len(members), s.n_steps
    parts = _Parts(members, plant, s)
    limit = plant.effort if s.saturate else np.full((B, n), np.inf)
    U, due, D = np.empty((B, n)), np.empty((B, n)), None if disturbance is None else \
        np.zeros((B, n))
    drive = DrivePlant(plant, parts.actuation, parts.friction, D)
    integrator = DriveRK4(drive, U, s.control_dt / s.substeps, s.substeps)
    integrator.x[:] = x0
    X, X_seen = np.empty((N + 1, 2, B, n)), np.empty((N + 1, 2, B, n))
    tau_cmd, tau = np.empty((N + 1, B, n)), np.empty((N + 1, B, n))
    clipped = np.zeros((N + 1, B, n), dtype=bool) if parts.actuation.bounded.any() else None
    watch = DivergenceWatch(X, tau_cmd, integrator.x, s.times, s)
    seen = np.empty((2, B, n))
    q_seen, v_seen = seen[0].view(), seen[1].view()
    q_seen.flags.writeable = v_seen.flags.writeable = False  # controllers read the state only
    laws = BatchLaws([m.controller for m in members])
    control = laws.bind(q_seen, v_seen, RefSample(*reference), tau_cmd)
    laws.reset()
    loop = _Loop(parts, integrator, watch, U, due, D, limit, s)
    loop.run(control, seen, X, X_seen, tau_cmd, tau, clipped, disturbance)
    return BatchResult(s, members, s.times, X, tau_cmd, tau, limit, reference[0], reference[1],
                       watch.found, X_seen=X_seen, clipped=clipped)


class _Loop:
    """The per-sample steps of :func:`run_digital`, bound to a batch's buffers."""

    def __init__(self, parts: _Parts, integrator: DriveRK4, watch: DivergenceWatch,
                 U: np.ndarray, due: np.ndarray, D: np.ndarray | None, limit: np.ndarray,
                 s: SimulationSettings) -> None:
        self.parts, self.integrator, self.watch, self.s = parts, integrator, watch, s
        self.U, self.due, self.D, self.limit = U, due, D, limit
        self.sat = np.empty_like(U)
        self.enqueue = parts.actuation.queue(self.sat, due)
        x, lagged = integrator.x, parts.actuation.lagged
        self.mixed = integrator.tau_a is not None and not lagged.all()
        self.tau_a = due if integrator.tau_a is None else integrator.tau_a
        self.base = (due if integrator.tau_a is None else
                     np.empty_like(U) if self.mixed else integrator.tau_a)
        self.acting = np.empty_like(U) if parts.actuation.shapes else self.base
        self.clipped_now = np.zeros(U.shape, dtype=bool)
        self.shape = parts.actuation.bind(x[0], x[1], self.base, self.acting,
                                          self.clipped_now) if parts.actuation.shapes else None
        if parts.jitter is not None:
            T, k = s.control_dt, s.substeps
            self.first, self.rest = parts.jitter / k, (T - parts.jitter) / k  # (N, B) [s]

    def run(self, control, seen, X, X_seen, tau_cmd, tau, clipped, disturbance) -> None:
        """Every sample k = 0 … N, in order."""
        x, s, watch, integrator = self.integrator.x, self.s, self.watch, self.integrator
        N, times = s.n_steps, s.times.tolist()
        measure = self.parts.sensing.bind(x, seen)
        copyto, minimum, maximum = np.copyto, np.minimum, np.maximum
        U, due, sat, D, limit, neg_limit = self.U, self.due, self.sat, self.D, self.limit, \
            -self.limit
        jitter, dead, last = self.parts.jitter is not None, watch.dead, 0
        for k in range(N + 1):
            copyto(X[k], x)
            if k - last >= CHECK_EVERY:
                watch.check(last, k + 1)
                last = k
            measure(k)
            copyto(X_seen[k], seen)
            control(k, times[k])
            minimum(tau_cmd[k], limit, out=sat)
            maximum(sat, neg_limit, out=sat)
            self.enqueue(k)
            if k == 0:
                self._start()
            if self.mixed:  # the torque acting: the lag's where a member has one
                copyto(self.base, due)
                copyto(self.base, self.tau_a, where=self.parts.actuation.lagged)
            if self.shape is not None:
                self.shape()
                if clipped is not None:
                    copyto(clipped[k], self.clipped_now)
            copyto(tau[k], self.acting)
            if k == N:
                break
            if D is not None:
                copyto(D, disturbance[k])
            if jitter:
                integrator.set_step(self.first[k])
                integrator.advance()  # the torque before the update, until t_k + δ_k
                copyto(U, due)
                integrator.set_step(self.rest[k])
            else:
                copyto(U, due)
            integrator.advance()
            if dead:
                watch.hold()
        watch.check(last, N + 2)

    def _start(self) -> None:
        """At t_0 the first command is taken as acting already (the loop running before
        t = 0 on the state it starts in): the torque before the first update, and the
        lag's state."""
        np.copyto(self.U, self.due)
        if self.integrator.tau_a is not None:
            np.copyto(self.integrator.tau_a, self.due)
