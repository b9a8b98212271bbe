"""Run health: is this run's number worth reading? ``ok``, ``flagged`` or ``diverged``.

A run that diverged stopped early (its metrics cover the part it ran). A run that
finished is ``flagged`` with the name of every check it fails, ``ok`` otherwise. The
thresholds are the config's ``[health]`` table (:class:`gtctlc.config.HealthConfig`,
defaults in brackets); T is the run length, τ_max the effort limit, and windows are
consecutive spans of ``window`` [2 s] from t = 0 (a last span shorter than half a
window joins the one before; a run shorter than a window counts against a whole one), so
that a share neither shrinks as the horizon grows nor swells as it shrinks:

* ``saturated``: on some joint, |τ_cmd| > τ_max on more than ``saturated_pct`` [5 %] of
  the samples of some window.
* ``chattering``: on some joint, in the post-transient window of the metrics (from the
  settling time on, else the second half), the share of samples k where the torque
  increment Δτ_k = τ_{k+1} − τ_k reverses sign (Δτ_k·Δτ_{k−1} < 0), is larger than
  ``chattering_step_pct`` [1 %] of τ_max and is not the response to a step of the held
  disturbance at k exceeds ``chattering_share`` [0.10]. A period-2 oscillation scores 1.
* ``unsettled``: an undisturbed run towards a constant final reference in which some
  joint with a step has no settling time, settles only in the last 5 % of the run
  (where the settled value is taken), or still moves over that last 5 % by more than
  the 2 % settling band (a creep that "settles" onto its own end value is not settled).
* ``over_velocity`` (unless ``over_velocity = false``): on some joint with a URDF
  velocity limit, peak |q̇| > ``over_velocity_factor`` [5] × the limit, or |q̇| over the
  limit on more than ``over_velocity_pct`` [50 %] of some window. Loose on purpose: the
  paper's unit step needs 2–5 rad/s where the PUMA's motors allow 1.5–2.4 rad/s, so every
  controller that keeps the paper's rise times exceeds the limit briefly; the share of
  samples over it is reported as the metric ``velocity_limit_pct``.

Health is also a verdict on performance: a run is judged against its controller's design
(:class:`gtctlc.gains.design.ControllerDesign`), where the run is at the design's
operating point (the nominal plant; not under model error):

* ``overshoot``: an undisturbed step on the nominal arm in which some joint overshoots
  (``overshoot_pct``, as stepinfo) by more than max(design·(1 + ``overshoot_share``
  [0.5]), ``overshoot_min_pct`` [5 %]), or ``overshoot_default_pct`` [10 %] for a law
  with no design value (CTC's 6.44 % allows 9.66 %; SMC's 0 % allows 5 %).
* ``offset``: a run on the nominal arm towards a constant reference (disturbed or not) in
  which some joint with a step ends with |e_ss| beyond max(|predicted static offset|,
  the rules' target offset_share·|step|) + ``offset_margin_pct`` [2 %] of its step;
  checked only where e_ss (the mean over the last 5 %) is a rest: the controller's
  undisturbed step on the nominal arm has settled on every joint before the last 5 %
  begin and moves over them by at most a tenth of the limit (:func:`at_rest_by`; a
  disturbed run is checked against that twin: the suite's step run, or the step it runs
  as the twin when it has none, :mod:`gtctlc.study.records`; not at all without one).
* ``softened``: the rules softened this controller's fast mode (R9) at a cost to its
  design (predicted offsets beyond the target, λ lowered to keep R8, or R8 not kept): on
  every scenario of that controller; the warning (warnings.txt) says where and what it
  costs. A softening that costs nothing (UR10's wrist 3, no gravity there) is not
  flagged.

A controller may declare the flags it is expected to raise (``expected_flags`` in its
config table: paper.toml's sign-switching SMC-sgn, ``chattering`` and ``saturated``).
Every flag is still computed and shown, and the run stays ``flagged`` (a bad run never
says ok), but wherever flags are shown an expected one is marked (``saturated*``,
:func:`flags_text`, with :data:`EXPECTED_LEGEND` beside it), the records carry the
declared list as ``expected_flags``, and ``gtctlc run --strict`` does not count a run
whose flags are all expected (:attr:`RunHealth.unhealthy`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from gtctlc.analysis.metrics import post_transient_start
from gtctlc.analysis.stepinfo import SETTLING_BAND, tail_start
from gtctlc.config import HealthConfig
from gtctlc.config.health import HEALTH_FLAGS
from gtctlc.sim.trace import Trace

if TYPE_CHECKING:
    from gtctlc.gains.design import ControllerDesign

__all__ = ["EXPECTED_LEGEND", "EXPECTED_MARK", "FLAGS", "STATUSES", "RunDesign", "RunHealth",
           "at_rest_by", "design_flags", "flags_text", "health_line", "offset_limits",
           "overshoot_limits", "records_with_health", "run_health", "run_statuses",
           "worst_window_pct"]

#: The flags, in the order they are reported.
FLAGS = HEALTH_FLAGS
#: A run's status: ok, flagged (with flags) or diverged.
STATUSES = ("ok", "flagged", "diverged")


def worst_window_pct(mask: np.ndarray, dt: float, window: float) -> np.ndarray:
    """Per column of a (samples, n) bool array: the largest share [%] of True over
    consecutive windows of ``window`` seconds from the first sample.

    A last window shorter than half a window joins the one before; a run shorter than
    one window is a window with its missing samples counted False, so that the share of
    a transient does not depend on the horizon (30 samples in the first 2 s are 1.5 %
    whether the run lasts 0.3 s or 10 s).
    """
    n_samples = mask.shape[0]
    if n_samples == 0:
        return np.zeros(mask.shape[1:])
    w = max(1, int(round(window / dt)))
    edges = [*range(0, n_samples, w), n_samples]
    if len(edges) > 2 and edges[-1] - edges[-2] < w / 2:
        edges.pop(-2)
    return np.max([100.0 * np.sum(mask[a:b], axis=0) / max(b - a, w)
                   for a, b in zip(edges[:-1], edges[1:], strict=True)], axis=0)


def _reversal_share(trace: Trace, j: int, settling: float, step_pct: float) -> float:
    """Share of post-transient samples with a large Δτ reversal not caused by the noise."""
    k0 = post_transient_start(trace.t, settling)
    d = np.diff(trace.tau[k0:, j])  # d[i] = Δτ at sample k0 + i
    if d.size < 2:
        return 0.0
    limit = float(trace.settings["effort_limits"][j])
    reversal = d[1:] * d[:-1] < 0  # at sample m = k0 + i + 1
    large = np.abs(d[1:]) > step_pct / 100.0 * limit
    dist = trace.tau_dist[k0:, j]
    noise_step = dist[1:-1] != dist[:-2]  # the held disturbance stepped at m
    return float(np.mean(reversal & large & ~noise_step))


def _unsettled(trace: Trace, settling: Sequence[float]) -> bool:
    """An undisturbed run to a constant final reference in which a joint with a step has
    no settling time, settles only in the last 5 %, or still drifts over the last 5 % by
    more than the settling band (creeping towards an end it has not reached)."""
    k = tail_start(trace.t.size)
    if np.any(trace.tau_dist != 0) or np.any(trace.q_d[k:] != trace.q_d[-1]):
        return False
    late = 0.95 * float(trace.t[-1] - trace.t[0])
    for j, s in enumerate(settling):
        y = trace.q[:, j]
        if trace.q_d[-1, j] == y[0]:
            continue  # no step
        step = abs(float(np.mean(y[k:])) - y[0])
        drift = float(np.ptp(y[k:]))
        if not math.isfinite(s) or s > late or drift > SETTLING_BAND * step:
            return True
    return False


def _over_velocity(trace: Trace, cfg: HealthConfig) -> bool:
    limits = np.asarray(trace.settings.get("velocity_limits") or [math.inf] * trace.n, float)
    has = np.isfinite(limits) & (limits > 0)
    if not cfg.over_velocity or not np.any(has):
        return False
    speed = np.abs(trace.v[:, has])
    peak = np.max(speed, axis=0) / limits[has]
    share = worst_window_pct(speed > limits[has], trace.dt, cfg.window)
    return bool(np.any(peak > cfg.over_velocity_factor) or np.any(share > cfg.over_velocity_pct))


def run_health(trace: Trace, settling: Sequence[float], cfg: HealthConfig | None = None
               ) -> tuple[str, list[str]]:
    """The status and flags of one run.

    Args:
        trace: The run.
        settling: Each joint's settling time [s] (the metrics'), NaN where it has none.
        cfg: The thresholds (default: :class:`~gtctlc.config.HealthConfig`'s).

    Returns:
        (status, flags): ``("diverged", [])`` for a run that stopped early, else
        ``("flagged", [...])`` or ``("ok", [])``.
    """
    cfg = cfg or HealthConfig()
    if not trace.success:
        return "diverged", []
    if trace.t.size < 2:
        return "ok", []
    flags = []
    sat = worst_window_pct(trace.saturated, trace.dt, cfg.window)
    if np.any(sat > cfg.saturated_pct):
        flags.append("saturated")
    if any(_reversal_share(trace, j, s, cfg.chattering_step_pct) > cfg.chattering_share
           for j, s in enumerate(settling)):
        flags.append("chattering")
    if _unsettled(trace, settling):
        flags.append("unsettled")
    if _over_velocity(trace, cfg):
        flags.append("over_velocity")
    return ("flagged" if flags else "ok"), flags


@dataclass(frozen=True)
class RunDesign:
    """A run's yardstick: its controller's design, and whether the run is at the design's
    operating point (the nominal plant: not a model-error plant).

    Attributes:
        design: The controller's design (:func:`gtctlc.gains.design.controller_design`).
        nominal: The run is on the nominal plant (overshoot and offset apply).
    """

    design: ControllerDesign
    nominal: bool = True


def overshoot_limits(design: ControllerDesign, cfg: HealthConfig) -> np.ndarray:
    """The largest overshoot [%] per joint that is not flagged (module docstring)."""
    n = design.step_rad.size
    if design.overshoot_pct is None:
        return np.full(n, cfg.overshoot_default_pct)
    return np.maximum(design.overshoot_pct * (1.0 + cfg.overshoot_share),
                      cfg.overshoot_min_pct)


def offset_limits(design: ControllerDesign, cfg: HealthConfig) -> np.ndarray:
    """The largest |e_ss| [rad] per joint that is not flagged: max(|predicted offset|,
    target) + offset_margin_pct of the step."""
    predicted = (np.zeros_like(design.step_rad) if design.offset_rad is None
                 else np.abs(design.offset_rad))
    return (np.maximum(predicted, design.offset_target_rad)
            + cfg.offset_margin_pct / 100.0 * design.step_rad)


def _step_reference(trace: Trace) -> bool:
    """The reference jumps at most once (a step), and is constant otherwise."""
    return int(np.count_nonzero(np.any(np.diff(trace.q_d, axis=0) != 0, axis=1))) <= 1


def _undisturbed(trace: Trace) -> bool:
    return not np.any(trace.tau_dist != 0)


def at_rest_by(trace: Trace, records: Sequence[dict], run: RunDesign,
               cfg: HealthConfig) -> float | None:
    """When an undisturbed run on the nominal arm is at rest [s], or None if it is not by
    its last 5 %: every joint with a step settled (its largest settling time), and q
    moves over the last 5 % by at most a tenth of the joint's offset limit (a creep
    towards the reference that stepinfo calls settled is not an offset yet)."""
    if not (run.nominal and trace.success and _undisturbed(trace)):
        return None
    d = run.design
    times = np.array([r["settling_time_s"] for r in records], dtype=float)
    drift = np.ptp(trace.q[tail_start(trace.t.size):], axis=0)
    moving = d.step_rad > 0
    if not np.all(np.isfinite(times[moving])) or not np.any(moving):
        return None
    if np.any(drift[moving] > 0.1 * offset_limits(d, cfg)[moving]):
        return None
    return float(np.max(times[moving]))


def design_flags(trace: Trace, records: Sequence[dict], run: RunDesign,
                 cfg: HealthConfig | None = None, rest: float | None = None) -> list[str]:
    """The flags ``overshoot``, ``offset`` and ``softened`` of one finished run.

    Args:
        trace: The run.
        records: Its metric records, one per joint (``overshoot_pct``,
            ``steady_state_error_rad``, ``settling_time_s``).
        run: Its controller's design and whether the run is on the nominal plant.
        cfg: The thresholds (default: :class:`~gtctlc.config.HealthConfig`'s).
        rest: When the controller's undisturbed step on the nominal arm is at rest [s]
            (:func:`at_rest_by`; for an undisturbed run, its own): e_ss, the mean over
            the last 5 %, is an offset only from then on, so ``offset`` is checked only
            when the last 5 % start after it. None: no offset check.
    """
    cfg = cfg or HealthConfig()
    d, flags = run.design, []
    has_step = d.step_rad > 0
    if run.nominal and _undisturbed(trace) and _step_reference(trace):
        os_ = np.array([r["overshoot_pct"] for r in records], dtype=float)
        if np.any(has_step & (np.nan_to_num(os_) > overshoot_limits(d, cfg))):
            flags.append("overshoot")
    k = tail_start(trace.t.size)
    if (run.nominal and rest is not None and trace.t[k] - trace.t[0] >= rest
            and np.all(trace.q_d[k:] == trace.q_d[-1])):
        e_ss = np.abs(np.array([r["steady_state_error_rad"] for r in records], dtype=float))
        if np.any(has_step & (np.nan_to_num(e_ss) > offset_limits(d, cfg))):
            flags.append("offset")
    if d.softened:
        flags.append("softened")
    return flags


def records_with_health(traces: Sequence[Trace], cfg: HealthConfig | None = None,
                        designs: Mapping[tuple[str, str], RunDesign] | None = None
                        ) -> list[dict]:
    """The metric records of every run (:func:`gtctlc.analysis.metrics.trace_metrics`), each
    joint's record carrying its run's ``status`` and ``flags``.

    Args:
        traces: The runs.
        cfg: The thresholds.
        designs: Each run's yardstick by (scenario, controller); a run without one gets
            no ``overshoot``, ``offset`` or ``softened`` check. A disturbed run's offset
            is checked where its controller's undisturbed nominal run (a twin among
            ``traces``) is at rest by the time its last 5 % begin.
    """
    from gtctlc.analysis.metrics import trace_metrics

    cfg = cfg or HealthConfig()
    designs = designs or {}
    runs = [(trace, trace_metrics(trace), designs.get((trace.scenario, trace.controller)))
            for trace in traces]
    rest = {trace.controller: at_rest_by(trace, records, run, cfg)
            for trace, records, run in runs if run is not None and run.nominal
            and _undisturbed(trace) and _step_reference(trace)}
    out = []
    for trace, records, run in runs:
        status, flags = run_health(trace, [r["settling_time_s"] for r in records], cfg)
        if status != "diverged" and run is not None:
            own = at_rest_by(trace, records, run, cfg) if _undisturbed(trace) else None
            flags = flags + design_flags(trace, records, run, cfg,
                                         own if _undisturbed(trace)
                                         else rest.get(trace.controller))
            status = "flagged" if flags else "ok"
        out += [{**r, "status": status, "flags": list(flags)} for r in records]
    return out


#: How an expected flag is marked wherever flags are shown (:func:`flags_text`).
EXPECTED_MARK = "*"
#: What the mark means, said beside it.
EXPECTED_LEGEND = ("* expected: the controller's expected_flags (still flags: the run stays "
                   "flagged; --strict does not count a run whose flags are all expected)")


class RunHealth(NamedTuple):
    """One run's health, as its records give it.

    Attributes:
        status: ok, flagged or diverged.
        flags: The flags it raised.
        expected: Its controller's ``expected_flags`` (config).
    """

    status: str
    flags: list[str]
    expected: tuple[str, ...] = ()

    @property
    def only_expected(self) -> bool:
        """Flagged, and with nothing its controller is not expected to raise."""
        return self.status == "flagged" and set(self.flags) <= set(self.expected)

    @property
    def unhealthy(self) -> bool:
        """What ``gtctlc run --strict`` counts: diverged, or a flag not expected."""
        return self.status != "ok" and not self.only_expected


def flags_text(flags: Sequence[str], expected: Sequence[str] = ()) -> str:
    """The flags, comma-separated, each expected one marked, e.g. ``saturated*,
    chattering*``."""
    return ", ".join(f + EXPECTED_MARK * (f in expected) for f in flags)


def run_statuses(records: Sequence[dict]) -> dict[tuple, RunHealth]:
    """Each run's :class:`RunHealth`, by (scenario, controller), from its records; with
    ``seeds = N`` > 1 the runs of seed k ≥ 1 by (scenario, controller, k), and the
    aggregate rows (``seed`` = mean, …) are not runs."""
    return {(r["scenario"], r["controller"]) + ((r["seed"],) if r.get("seed") else ()):
            RunHealth(r["status"], r["flags"], tuple(r.get("expected_flags") or ()))
            for r in records if isinstance(r.get("seed", 0), int)}


def health_line(records: Sequence[dict]) -> str:
    """One line: how many runs are ok, flagged (which, and why: each expected flag marked,
    and the mark explained) and diverged."""
    runs = run_statuses(records)
    count = {s: sum(v.status == s for v in runs.values()) for s in STATUSES}
    flagged = [f"{'/'.join(map(str, key[:2]))}{f' seed {key[2]}' if len(key) > 2 else ''}: "
               f"{flags_text(h.flags, h.expected)}" for key, h in runs.items()
               if h.status == "flagged"]
    marked = any(h.status == "flagged" and set(h.flags) & set(h.expected)
                 for h in runs.values())
    return (f"Run health: {count['ok']} ok, {count['flagged']} flagged"
            + (f" ({'; '.join(flagged)})" if flagged else "")
            + f", {count['diverged']} diverged." + (f" {EXPECTED_LEGEND}." if marked else ""))
