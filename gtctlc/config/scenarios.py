"""The ``[scenarios]`` table: the paper's three scenarios' settings, and the others'.

:class:`ScenariosConfig` is a config's ``[scenarios]`` table (re-exported by
:mod:`gtctlc.config.schema`): the step, the disturbance (band-limited white noise at
the torque input) and the model error (a plant that differs from the nominal model),
and the tables of the other registered scenarios the config writes
(:mod:`gtctlc.config.scenario_registry`, whose rows say what each scenario is). Every
table may carry the scenario's own ``reference`` and ``realism`` (default: the config's).
The reader
(:mod:`gtctlc.config.reader`) checks what the types cannot. Like the other tables it
imports nothing heavy.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Union

from gtctlc.config.references import ReferenceConfig

__all__ = ["SCENARIOS", "DisturbanceScenario", "ModelErrorScenario", "PerJoint",
           "ScenarioTable", "ScenariosConfig", "StepScenario"]

#: The paper's scenarios, in run order (the fields of :class:`ScenariosConfig`; every
#: registered one: :func:`gtctlc.config.scenario_registry.scenario_names`).
SCENARIOS = ("step", "disturbance", "model_error")
#: Scalar or one value per joint (the schema's tables use it too).
PerJoint = Union[float, list[float]]  # noqa: UP007 (runtime introspection by the reader)


@dataclass(frozen=True)
class ScenarioTable:
    """A registered scenario's ``[scenarios.<name>]`` table, unless its row names another
    (:class:`~gtctlc.config.scenario_registry.Scenario`).

    Attributes:
        enabled: Run it.
        reference: Its own ``[scenarios.<name>.reference]`` (None: the config's).
        realism: Its own digital loop, a preset's name or a table as ``[realism]`` takes
            (None: its registry row's, else the config's ``[realism]``).
    """

    enabled: bool = True
    reference: ReferenceConfig | None = None
    realism: str | dict | None = None


@dataclass(frozen=True)
class StepScenario(ScenarioTable):
    """Scenario 1: step tracking, no disturbance: a scenario table and nothing more.

    Attributes:
        enabled: Run it.
        reference: Its own reference (None: the config's ``[reference]``).
        realism: Its own digital loop, a preset's name or a table as ``[realism]`` takes
            (None: its registry row's, else the config's ``[realism]``).
    """


@dataclass(frozen=True)
class DisturbanceScenario:
    """Scenario 2: band-limited white noise at the torque input.

    Like Simulink's Band-Limited White Noise block: a new Gaussian sample every
    ``sample_time`` T_s, held in between, with variance = noise power / T_s. The noise
    power is chosen so that the noise's variance is ``power_fraction`` times "the
    signal's power" P_signal of each joint's applied torque in the undisturbed step run
    of ``signal_controller`` (a per-joint value [N²·m²]), as ``power_of`` defines it: its
    variance (the default) or its mean square (the constant part, gravity's, included);
    i.e. the Simulink power parameter is power_fraction · P_signal · T_s.

    The signal is measured once per config, over the config's own horizon
    (:attr:`Config.horizon`), never over a ``--duration`` override: a shorter run sees the
    first samples of the same noise. A run folder's config.toml carries the power it
    used as ``signal_power``, so that the folder's config reproduces the same noise.

    Attributes:
        enabled: Run it.
        power_fraction: Noise variance / signal power (0.4 in the paper).
        sample_time: T_s [s], a whole multiple of control_dt.
        signal_controller: Controller whose undisturbed torque defines the signal.
        signal_power: P_signal per joint [N²·m²], used as given instead of measured
            (None: measure it).
        power_of: What P_signal is: ``"variance"`` (default) or ``"mean_square"``
            (:data:`gtctlc.sim.disturbance.POWER_OF`). The variance is the default
            because it measures what the controller does: the mean square also counts
            the constant torque of the goal pose (gravity), so that the same step would
            get a larger noise on a more heavily loaded pose.
        reference: Its own reference (None: the config's ``[reference]``).
        realism: Its own digital loop, a preset's name or a table as ``[realism]`` takes
            (None: its registry row's, else the config's ``[realism]``).
    """

    enabled: bool = True
    power_fraction: float = 0.4
    sample_time: float = 0.01
    signal_controller: str = "CTC"
    signal_power: PerJoint | None = None
    power_of: str = "variance"
    reference: ReferenceConfig | None = None
    realism: str | dict | None = None


@dataclass(frozen=True)
class ModelErrorScenario:
    """Scenario 3: the plant differs from the nominal model CTC and SMC use.

    Attributes:
        enabled: Run it.
        mass_scale: Plant link mass factor per joint body.
        inertia_scale: Plant link inertia factor (default: mass_scale).
        payload_mass: Payload mass [kg] (0: none).
        payload_frame: Frame the payload is attached to.
        payload_offset: Payload COM in that frame [m].
        seed_spread: With ``seeds = N`` > 1, plant k ≥ 1 multiplies each deviation from
            the nominal (mass_scale − 1 and inertia_scale − 1 per joint, payload_mass) by
            its own factor drawn uniformly in [1 − seed_spread, 1 + seed_spread]: the
            same kind of error, of another size (:mod:`gtctlc.study.seeds`).
        reference: Its own reference (None: the config's ``[reference]``).
        realism: Its own digital loop, a preset's name or a table as ``[realism]`` takes
            (None: its registry row's, else the config's ``[realism]``).
    """

    enabled: bool = True
    mass_scale: PerJoint = 1.2
    inertia_scale: PerJoint | None = None
    payload_mass: float = 0.0
    payload_frame: str | None = None
    payload_offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    seed_spread: float = 0.5
    reference: ReferenceConfig | None = None
    realism: str | dict | None = None


@dataclass(frozen=True)
class ScenariosConfig:
    """The paper's three scenarios, and the tables of other registered ones the config
    writes (``others``, by name)."""

    step: StepScenario = field(default_factory=StepScenario)
    disturbance: DisturbanceScenario = field(default_factory=DisturbanceScenario)
    model_error: ModelErrorScenario = field(default_factory=ModelErrorScenario)
    others: dict[str, Any] = field(default_factory=dict, metadata={"config": False})

    def get(self, name: str) -> Any:
        """A scenario's table, or None if the config has none (a registered scenario it
        does not write: :func:`gtctlc.config.scenario_registry.scenario_table`)."""
        if name in SCENARIOS:
            return getattr(self, name)
        return self.others.get(name)

    def written(self) -> list[str]:
        """The scenarios with a table: the paper's three, then the others as written."""
        return [*SCENARIOS, *self.others]

    def replaced(self, name: str, table: Any) -> ScenariosConfig:
        """A copy with a scenario's table replaced."""
        if name in SCENARIOS:
            return dataclasses.replace(self, **{name: table})
        return dataclasses.replace(self, others={**self.others, name: table})
