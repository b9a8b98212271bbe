"""APBC's estimated parameters over a run, θ̂(t), and their figure.

A Trace records what the plant saw, not the law's memory: :func:`parameter_estimates`
replays the run's own controller on its trace
(:func:`~gtctlc.controllers.run_state.replay`, which checks the replayed torques against
the recorded ones bit for bit) and returns θ̂ at every sample, beside θ of the nominal
model (θ̂(0)) and, when the plant is given, the plant's true θ.

:func:`plot_estimates` draws, per body (the link each joint moves), how far the estimated
mass m̂ [kg] and the size of the estimated first moment ‖m̂ĉ‖ [kg·m] have moved from the
nominal model's over the run, and (dotted) how far the plant's true ones are from it.
Only combinations of the parameters move the torques, so an estimate need not reach its
true value; under an unknown payload the ones that carry its weight move toward it on an
exciting trajectory (a Fourier reference), and on a plain step they barely move.

:func:`write_estimates` draws ``figures/estimates-<scenario>-<controller>.png`` for every
APBC run of a suite (a run folder has them when it has an APBC run).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.controllers.run_state import replay
from gtctlc.sim.passivity import PER_BODY, inertial_parameters

if TYPE_CHECKING:
    from gtctlc.controllers.base import Controller
    from gtctlc.robot import Robot
    from gtctlc.sim.reference import Reference
    from gtctlc.sim.trace import Trace
    from gtctlc.study.suite import SuiteResult

__all__ = ["ADAPTIVE_FAMILIES", "Estimates", "parameter_estimates", "plot_estimates",
           "write_estimates"]

#: The families whose state is an estimate of the inertial parameters (``theta``).
ADAPTIVE_FAMILIES = ("APBC",)


@dataclass(frozen=True)
class Estimates:
    """θ̂ over one run.

    Attributes:
        controller, scenario: The run's.
        bodies: The joint moving each body, in θ's order.
        t: Sample times, (N+1,) [s].
        theta: θ̂ in force over [t_k, t_k+1), (N+1, p) (row 0 the nominal θ).
        nominal: θ of the controller's model, (p,).
        true: θ of the plant, (p,), or None when not given.
    """

    controller: str
    scenario: str
    bodies: tuple[str, ...]
    t: np.ndarray
    theta: np.ndarray
    nominal: np.ndarray
    true: np.ndarray | None = None

    @staticmethod
    def _per_body(theta: np.ndarray) -> np.ndarray:
        """θ reshaped to (…, bodies, 10)."""
        return theta.reshape(*theta.shape[:-1], -1, PER_BODY)

    def masses(self, theta: np.ndarray | None = None) -> np.ndarray:
        """Each body's mass [kg]: θ̂'s over the run (N+1, bodies), or of a given θ."""
        return self._per_body(self.theta if theta is None else theta)[..., 0]

    def first_moments(self, theta: np.ndarray | None = None) -> np.ndarray:
        """Each body's ‖m·c‖ [kg·m], as :meth:`masses`."""
        return np.linalg.norm(self._per_body(self.theta if theta is None else theta)[..., 1:4],
                              axis=-1)


def parameter_estimates(controller: Controller, trace: Trace, reference: Reference,
                        plant: Robot | None = None) -> Estimates:
    """θ̂(t) of an adaptive law's run, recovered from its Trace.

    Args:
        controller: The run's controller, an adaptive one holding ``theta0`` and
            ``theta`` as APBC does (a copy is replayed).
        trace: The run's Trace.
        reference: The run's reference.
        plant: The arm the run drove, for its true θ (optional).

    Raises:
        ArgumentError: the replayed torques differ from the trace's (not the run's
            controller, reference or inputs).
    """
    after = replay(controller, trace, reference, "theta")  # row k: θ̂ after sample k
    theta0 = np.array(getattr(controller, "theta0"))  # noqa: B009 - any adaptive law
    theta = np.vstack([theta0[None, :], after[:-1]])
    true = None if plant is None else inertial_parameters(plant.model)
    return Estimates(trace.controller, trace.scenario, tuple(trace.joint_names),
                     np.asarray(trace.t), theta, theta0, true)


def plot_estimates(est: Estimates, title: str | None = None):
    """The estimated mass and first moment of every body over the run (module
    docstring); returns the Figure (a matplotlib Figure outside pyplot's state, so that
    a run folder may draw it on a thread; Jupyter shows it as a cell's value)."""
    from matplotlib.figure import Figure

    from gtctlc.plots import controller_color

    fig = Figure(figsize=(11, 4))
    axes = fig.subplots(1, 2, squeeze=False)
    colors = [controller_color(f"body{i}", i) for i in range(len(est.bodies))]
    for ax, values, label in ((axes[0, 0], est.masses, "Δ mass m̂ − m₀ [kg]"),
                              (axes[0, 1], est.first_moments,
                               "Δ first moment ‖m̂ĉ‖ − ‖m₀c₀‖ [kg·m]")):
        start = values(est.nominal)
        for i, body in enumerate(est.bodies):
            ax.plot(est.t, values()[:, i] - start[i], color=colors[i], label=f"link of {body}")
            if est.true is not None:
                ax.axhline(values(est.true)[i] - start[i], color=colors[i], ls=":", lw=1.2)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize="small", title="estimate" + ("; ·· plant's" if est.true
                                                             is not None else ""),
                      title_fontsize="small")
    fig.suptitle(title or f"{est.controller}, {est.scenario}: estimated parameters θ̂(t)")
    fig.tight_layout()
    return fig


def write_estimates(result: SuiteResult, folder: Path,
                    formats: Sequence[str] = ("png",)) -> list[Path]:
    """``estimates-<scenario>-<controller>.<fmt>`` in ``folder`` for every run of an
    adaptive family (:data:`ADAPTIVE_FAMILIES`) in the suite; the files written."""
    from gtctlc.plots import save_figure

    exp = result.experiment
    paths: list[Path] = []
    for trace in result.traces:
        if exp.config.controller(trace.controller).type not in ADAPTIVE_FAMILIES:
            continue
        est = parameter_estimates(exp.controller(trace.controller), trace, exp.reference,
                                  exp.plant(trace.scenario))
        paths += save_figure(plot_estimates(est), folder,
                             f"estimates-{trace.scenario}-{trace.controller}",
                             formats=tuple(formats))
    return paths
