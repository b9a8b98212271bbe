"""What a suite produced, as plain data computed once: :class:`SuiteResult`.

:func:`gtctlc.study.suite.run_suite` runs the traces and then, once, everything read from
them (:mod:`gtctlc.study.suite_analysis`): each controller's design, the metric records
(metrics, pairs with the undisturbed twin, health, seed statistics), the evidence the
comparison with the paper cites, the comparison itself and the config as it ran. The
result holds them as data: reading ``records`` twice computes nothing, and nothing here
builds a controller or opens a worker pool. Its methods only show the data (a table, a
figure, an animation), through :mod:`gtctlc.output` and :mod:`gtctlc.plots`, as
python-control's ``TimeResponseData.plot()`` calls its plotting module.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from gtctlc.errors import ArgumentError, did_you_mean
from gtctlc.sim.trace import Trace
from gtctlc.study.experiment import Experiment, RunFailure
from gtctlc.study.suite_runs import Runs

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.gains.design import ControllerDesign
    from gtctlc.robot import Robot

__all__ = ["SuiteResult"]


@dataclass
class SuiteResult:
    """Everything a suite produced: traces, failures, the noise, and what they mean.

    Attributes:
        experiment: The Experiment that ran.
        traces: One Trace per (scenario, controller) run, diverged ones truncated.
        twins: The undisturbed step runs made only as the twins of the disturbance and
            model-error runs (:mod:`gtctlc.analysis.pairs`), when the suite did not run the
            step scenario; not among ``traces`` and not written to a run folder.
        failures: Runs that diverged (each keeps its trace, which says why).
        disturbance: The shared noise of scenario 2 [N·m], or None.
        signal_power: The per-joint signal power that scaled it [N²·m²], or None.
        timings: Wall time per phase [s].
        workers: Local processes the simulations ran on.
        warnings: Every warning of the run in full (building the experiment included),
            once each: the run folder's warnings.txt.
        seeded: With ``seeds = N`` > 1, the runs of seeds 1 … N − 1 as (seed, trace), in
            seed, scenario, controller order (``traces`` are seed 0's).
        seed_failures: Those of them that diverged, as (seed, failure).
        plants: The plant of each scenario that ran (seed 0's), by scenario name.
        records: Metric records, scenario × controller × joint: each run's metrics, its
            metrics against its undisturbed twin, its ``status`` and ``flags``, and with
            ``seeds = N`` > 1 each seed's and their mean and 95 % interval rows
            (:mod:`gtctlc.analysis.records`).
        designs: Each controller's design on the nominal arm (:mod:`gtctlc.gains.design`):
            the yardstick of the ``overshoot``, ``offset`` and ``softened`` flags.
        sign_switching: The SMCs with φ = 0 on every joint (K·sgn S): the paper
            comparison's reference for chattering, outside the paper's six.
        paper_evidence: What the comparison's whys cite, per controller
            (:mod:`gtctlc.analysis.paper_evidence`, the K_v search simulated by
            :mod:`gtctlc.study.evidence`); empty unless the config is the paper's
            experiment.
        comparison_rows: The paper's claims beside this suite's runs
            (:func:`gtctlc.analysis.comparison.compare_with_paper`); empty unless the
            config declares itself the paper's experiment.
        config_as_run: The config as it ran (every gain resolved, only what ran, the
            measured signal power): the run folder's config.toml.
        realism_records: With a ``[realism]`` that is not ideal, as ``gtctlc run`` runs
            it: the records of the same suite under the ideal loop and under the
            config's, by the loop's name (:mod:`gtctlc.analysis.realism_ranking`: the
            report's ranking, realism.csv); empty otherwise.
    """

    experiment: Experiment
    traces: list[Trace] = field(default_factory=list)
    twins: list[Trace] = field(default_factory=list)
    failures: list[RunFailure] = field(default_factory=list)
    disturbance: np.ndarray | None = None
    signal_power: np.ndarray | None = None
    timings: dict[str, float] = field(default_factory=dict)
    workers: int = 1
    warnings: list[str] = field(default_factory=list)
    seeded: list[tuple[int, Trace]] = field(default_factory=list)
    seed_failures: list[tuple[int, RunFailure]] = field(default_factory=list)
    plants: dict[str, Robot] = field(default_factory=dict, repr=False)
    records: list[dict] = field(default_factory=list, repr=False)
    designs: dict[str, ControllerDesign] = field(default_factory=dict, repr=False)
    sign_switching: list[str] = field(default_factory=list)
    paper_evidence: dict[str, dict] = field(default_factory=dict, repr=False)
    comparison_rows: list[dict] = field(default_factory=list, repr=False)
    config_as_run: Config | None = field(default=None, repr=False)
    realism_records: dict[str, list[dict]] = field(default_factory=dict, repr=False)

    @property
    def table(self):
        """The metric records as a pandas DataFrame indexed by scenario, controller, joint
        (and seed, with ``seeds = N`` > 1)."""
        import pandas as pd

        index = ["scenario", "controller", "joint"] + (["seed"] if self.seeded else [])
        return pd.DataFrame(self.records).set_index(index)

    @property
    def families(self) -> dict[str, str]:
        """Each controller's family (its config ``type``), by controller name."""
        return {c.name: c.type for c in self.experiment.config.controllers}

    def comparison(self) -> list[dict]:
        """The paper's claims beside this suite's runs, each judged with a ``why``
        (:attr:`comparison_rows`); [] unless the config declares itself the paper's
        experiment (``paper_experiment = true``). With ``seeds = N`` > 1 the claims are
        judged on seed 0, the configured noise and plant (the paper's experiment)."""
        return self.comparison_rows

    def evidence(self) -> dict[str, dict]:
        """What the comparison's whys cite, per controller (:attr:`paper_evidence`)."""
        return self.paper_evidence

    def _repr_html_(self) -> str:
        """Per scenario, one row per controller (its key metrics on its worst joint), as
        Jupyter shows this result; ``result.table`` has every metric and joint."""
        import html

        from gtctlc.output.summary import summary_html
        from gtctlc.robot.units import joint_unit_map

        units = joint_unit_map(self.experiment.robot)
        parts = [f"<p><b>SuiteResult</b>: {html.escape(self.experiment.config.name)} on "
                 f"{html.escape(self.experiment.robot.name)}, {len(self.traces)} runs, "
                 f"{len(self.failures)} diverged</p>"]
        for scenario in self.scenarios():
            parts.append(f"<p><b>{html.escape(scenario)}</b></p>")
            parts.append(summary_html(self.records, scenario, scroll=False, units=units))
        return "".join(parts)

    def runs(self) -> Runs:
        """Every run's (trace, failure or None), by (scenario, controller)."""
        failures = {(f.scenario, f.controller): f for f in self.failures}
        return {(t.scenario, t.controller): (t, failures.get((t.scenario, t.controller)))
                for t in self.traces}

    def trace(self, scenario: str, controller: str) -> Trace:
        """The trace of one run."""
        for t in self.traces:
            if t.scenario == scenario and t.controller == controller:
                return t
        labels = [t.label for t in self.traces]
        raise ArgumentError(f"no run {scenario}/{controller}"
                            f"{did_you_mean(f'{scenario}/{controller}', labels)}")

    def scenarios(self) -> list[str]:
        """Scenarios that ran, in order."""
        return list(dict.fromkeys(t.scenario for t in self.traces))

    def controllers(self) -> list[str]:
        """Controllers that ran, in order."""
        return list(dict.fromkeys(t.controller for t in self.traces))

    def plot(self, scenario: str = "step", **kwargs):
        """Per-joint tracking figure of a scenario (see :func:`gtctlc.plots.plot_tracking`),
        each joint in its unit (rad or m)."""
        from gtctlc.plots import plot_tracking
        from gtctlc.robot.units import joint_units

        units = kwargs.pop("units", None)
        if units is None and self.experiment is not None:
            units = joint_units(self.experiment.robot.model)
        return plot_tracking([t for t in self.traces if t.scenario == scenario], units=units,
                             **kwargs)

    def animate(self, scenario: str = "step", controller: str | Sequence[str] | None = None,
                path=None, fps: float | None = None, height: int = 520):
        """An animation comparing the controllers of a scenario, shown inline in Jupyter.

        The page is standalone (one file: viewer, player and meshes inlined) and goes
        into the notebook itself, so it plays offline and after the folder is gone.

        Args:
            scenario: Which scenario.
            controller: One controller's name, a list of names, or None for all.
            path: Also save the page there (default: not saved; nothing is left behind).
            fps: Frames per second (default: the config's).
            height: Height of the inline view [px].

        Returns:
            An ``IPython.display.HTML`` (the last expression of a cell displays it).
        """
        from gtctlc.output.animations import notebook_animation

        return notebook_animation(self, scenario, controller, path,
                                  fps or self.experiment.config.output.animation_fps, height)
