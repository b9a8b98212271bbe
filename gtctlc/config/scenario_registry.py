"""The scenario registry: a scenario is one row, :class:`Scenario`; nothing else names one.

Each row says everything the suite, the analysis and the output need of a scenario:

* ``name`` (its ``[scenarios.<name>]`` table, its traces' and records' ``scenario``),
  ``heading`` (the report's and console's section heading), ``title`` (what it shows, in
  a few words: figure titles and animation subtitles) and ``note`` (what its summary
  measures, after the report's sentence on its rows);
* ``plant``: ``"nominal"`` (the config's arm) or ``"perturbed"`` (the model-error plant
  of ``[scenarios.model_error]``: scaled masses and inertias, a payload; per seed with
  ``seeds = N`` > 1);
* ``disturbance``: ``"none"`` or ``"noise"`` (the suite's shared band-limited white
  noise at the torque input, as ``[scenarios.disturbance]`` sets it);
* the reference: the config's ``[reference]``, unless the scenario's table carries its
  own ``[scenarios.<name>.reference]`` (the same keys; built by
  :func:`gtctlc.study.references.reference_from_config`);
* ``realism``: how its loop is closed: None (the config's ``[realism]``, the default),
  ``"ideal"`` or a shipped preset's name (:data:`REALISMS`); a config's
  ``[scenarios.<name>] realism = …`` (a name or a table) overrides it;
* ``metrics`` (its summary's columns; ``tracking_metrics`` for a reference that is not a
  step) and ``twin``: the run of the same controller it is compared against,
  ``"step"`` (its undisturbed run on the nominal plant: the disturbance's effect for a
  noisy scenario, the deltas of overshoot, e_ss and RMS error for the others,
  :mod:`gtctlc.analysis.pairs`) or None (the step itself);
* ``table``: the dataclass of its ``[scenarios.<name>]`` table (default
  :class:`ScenarioTable`: ``enabled`` and ``reference``).

Registered scenarios run in registration order (the paper's three first). A config runs
the paper's three unless it disables them, and a registered scenario of its own only if
it has a ``[scenarios.<name>]`` table.

Recipe: add a scenario
----------------------
1. Register its row, in a module of yours imported before the config is read::

       from gtctlc.config.scenario_registry import Scenario, register_scenario

       register_scenario(Scenario(
           name="noisy_model_error", heading="Noise on the wrong plant",
           title="step tracking on the model-error plant with the torque noise",
           plant="perturbed", disturbance="noise",
           metrics=("rms_error_rad", "effort", "chattering")))

2. Enable it in a config: ``[scenarios.noisy_model_error]`` (optionally with its own
   ``[scenarios.noisy_model_error.reference]``).

That is all: the suite runs it (its plant, its noise, its reference), the records,
health and its pairs with the twin come from the row, and the console, report, figures
and animations title it from the row. Test it as
``tests/test_scenario_registry.py::test_a_registered_scenario_runs_through_to_the_report``
does. A new kind of plant or disturbance is code: a value of :data:`PLANTS` or
:data:`DISTURBANCES` and its branch in :meth:`gtctlc.study.experiment.Experiment.plant`
or :func:`gtctlc.study.suite_runs.run_suite_batch`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from gtctlc.config.realism import IDEAL_NAME, PRESETS
from gtctlc.config.references import REFERENCE_KINDS
from gtctlc.config.scenarios import (
    SCENARIOS,
    DisturbanceScenario,
    ModelErrorScenario,
    ScenariosConfig,
    ScenarioTable,
    StepScenario,
)
from gtctlc.errors import ConfigError, did_you_mean

if TYPE_CHECKING:
    from gtctlc.config.schema import Config

__all__ = ["BUILTIN", "DISTURBANCES", "PLANTS", "REALISMS", "Scenario", "ScenarioTable",
           "enabled_scenarios", "ensure_registered", "in_run_order", "known",
           "read_scenario_realisms", "read_scenario_tables", "register_scenario",
           "registered_scenarios", "scenario_names", "scenario_row", "scenario_table",
           "unregister_scenario"]

#: The plants a scenario may run on.
PLANTS = ("nominal", "perturbed")
#: The disturbances a scenario may apply.
DISTURBANCES = ("none", "noise")
#: How a scenario's loop may be closed (None: the config's ``[realism]``).
REALISMS = (IDEAL_NAME, *PRESETS)


@dataclass(frozen=True)
class Scenario:
    """One scenario: what it runs and how it is shown (module docstring)."""

    name: str
    heading: str
    title: str
    plant: str = "nominal"
    disturbance: str = "none"
    metrics: tuple[str, ...] = ()
    tracking_metrics: tuple[str, ...] | None = None
    twin: str | None = "step"
    note: str = ""
    realism: str | None = None
    table: type = ScenarioTable

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ConfigError(f"scenario name {self.name!r}: expected an identifier "
                              "(letters, digits, underscores)")
        for key, value, allowed in (("plant", self.plant, PLANTS),
                                    ("disturbance", self.disturbance, DISTURBANCES),
                                    ("realism", self.realism, (None, *REALISMS))):
            if value not in allowed:
                raise ConfigError(f"scenario {self.name!r}: {key} = {value!r}"
                                  f"{did_you_mean(str(value), [a for a in allowed if a])}")
        if not self.metrics:
            raise ConfigError(f"scenario {self.name!r}: expected the metrics that summarise it")
        if self.twin not in (None, "step") or self.twin == self.name:
            raise ConfigError(f"scenario {self.name!r}: twin = {self.twin!r}: expected "
                              "'step' (its undisturbed run on the nominal plant) or None")

    @property
    def random(self) -> bool:
        """Whether it draws anything (a noise, a perturbed plant): with ``seeds = N`` > 1
        it runs once per seed."""
        return self.plant == "perturbed" or self.disturbance == "noise"

    def summary_metrics(self, tracking: bool = False) -> tuple[str, ...]:
        """Its summary's metrics (with ``tracking``: for a reference that is not a step)."""
        return (self.tracking_metrics or self.metrics) if tracking else self.metrics

    def default_table(self, enabled: bool = True):
        """Its table as a config that does not write it has it."""
        return dataclasses.replace(self.table(), enabled=enabled)


_STEP_METRICS = ("overshoot_pct", "rise_time_s", "settling_time_s", "steady_state_error_rad",
                 "rms_error_rad", "effort", "chattering", "transient_torque_d2_rms")
_DISTURBANCE_METRICS = ("dist_rms_rad", "dist_peak_rad", "post_transient_rms_rad", "effort",
                        "chattering")
_REGISTRY: dict[str, Scenario] = {}


def register_scenario(row: Scenario, *, replace: bool = False) -> Scenario:
    """Add a scenario to the registry (after those there), or replace one of its name
    with ``replace``; returns the row."""
    if row.name in _REGISTRY and not replace:
        raise ConfigError(f"scenario {row.name!r} is registered already")
    if row.twin is not None and row.twin not in _REGISTRY:
        raise ConfigError(f"scenario {row.name!r}: twin {row.twin!r} is not registered"
                          f"{did_you_mean(row.twin, list(_REGISTRY))}")
    _REGISTRY[row.name] = row
    return row


def ensure_registered(rows: Iterable[Scenario]) -> None:
    """Register those of these rows whose names are not registered (a worker process
    handed the rows of the scenarios it runs, which its parent registered)."""
    for row in rows:
        if row.name not in _REGISTRY:
            register_scenario(row)


def unregister_scenario(name: str) -> None:
    """Remove a scenario registered by :func:`register_scenario` (not the paper's three)."""
    if name in BUILTIN:
        raise ConfigError(f"scenario {name!r} is one of the paper's; it cannot be removed")
    scenario_row(name)
    del _REGISTRY[name]


def scenario_row(name: str) -> Scenario:
    """The registry's row of a scenario."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ConfigError(f"unknown scenario {name!r}"
                          f"{did_you_mean(str(name), list(_REGISTRY))}") from None


def known(name: str) -> Scenario | None:
    """The row of a scenario, or None for a name the registry does not know (a trace made
    by hand): what shows a result's scenarios falls back on the name itself."""
    return _REGISTRY.get(name)


def in_run_order(names: Iterable[str]) -> list[str]:
    """These scenarios in the registry's order, any it does not know after them."""
    names = list(names)
    return [s for s in _REGISTRY if s in names] + [s for s in names if s not in _REGISTRY]


def scenario_names() -> tuple[str, ...]:
    """Every registered scenario's name, in run order."""
    return tuple(_REGISTRY)


def registered_scenarios(names: Iterable[str] | None = None) -> list[Scenario]:
    """The rows of these scenarios (default: all), in the registry's order."""
    wanted = None if names is None else set(names)
    return [row for row in _REGISTRY.values() if wanted is None or row.name in wanted]


def scenario_table(scenarios: ScenariosConfig, name: str) -> Any:
    """A scenario's table in a config's ``[scenarios]``; a registered scenario the config
    does not write has its default table, disabled."""
    table = scenarios.get(name)
    return scenario_row(name).default_table(enabled=False) if table is None else table


def enabled_scenarios(cfg: Config) -> list[str]:
    """The registered scenarios a config enables, in run order."""
    return [s for s in scenario_names() if scenario_table(cfg.scenarios, s).enabled]


def read_scenario_realisms(scenarios: ScenariosConfig, simulation: Any, seed: int,
                           read: Callable[..., Any]) -> dict[str, Any]:
    """Each registered scenario's own loop (a :class:`~gtctlc.sim.realism.Realism`), as
    its config table or else its row names it, for those that have one (the others run
    the config's ``[realism]``); each read with ``read`` as ``[realism]`` is and checked
    against the run's rates (``simulation``)."""
    from gtctlc.config.realism import realism_table
    from gtctlc.sim.realism import Realism

    out = {}
    for name in scenario_names():
        own = getattr(scenario_table(scenarios, name), "realism", None)
        value = own if own is not None else scenario_row(name).realism
        if value is None:
            continue
        where = f"scenarios.{name}.realism"
        try:
            table = realism_table(value, seed)
        except ConfigError as exc:
            raise type(exc)(f"{where}: {exc}") from None
        loop = read(Realism, table, where)
        try:
            loop.check(simulation)
        except ConfigError as exc:
            raise type(exc)(f"{where}: {exc}") from None
        out[name] = loop
    return out


def read_scenario_tables(table: Any, read: Callable[..., Any]) -> ScenariosConfig:
    """A config's ``[scenarios]`` read with ``read(cls, table, where, **extra)`` (the
    reader's: unknown keys refused), every registered scenario's by its row's table
    type, and each own ``reference`` of a known kind."""
    if not isinstance(table, dict):
        raise ConfigError(f"scenarios = {table!r}: expected a table")
    others = {}
    for key, value in table.items():
        if key not in SCENARIOS:
            if key not in _REGISTRY:
                raise ConfigError(f"unknown key scenarios.{key}"
                                  f"{did_you_mean(key, scenario_names())}")
            others[key] = read(_REGISTRY[key].table, value, f"scenarios.{key}")
    out = read(ScenariosConfig, {k: v for k, v in table.items() if k in SCENARIOS},
               "scenarios", others=others)
    for name in out.written():
        ref = getattr(out.get(name), "reference", None)
        if ref is not None and ref.kind not in REFERENCE_KINDS:
            raise ConfigError(f"scenarios.{name}.reference.kind = {ref.kind!r}"
                              f"{did_you_mean(ref.kind, REFERENCE_KINDS)}")
    return out


def _register_the_papers() -> tuple[str, ...]:
    """The paper's three scenarios (their tables in :mod:`gtctlc.config.scenarios`)."""
    register_scenario(Scenario(
        "step", "Step tracking", "step tracking from the home pose, no disturbance",
        metrics=_STEP_METRICS, twin=None, table=StepScenario,
        tracking_metrics=("ise", "iae", "itae", "rms_error_rad", "max_abs_error_rad",
                          "effort", "chattering")))
    register_scenario(Scenario(
        "disturbance", "Disturbance rejection",
        "step tracking with band-limited white noise at the torque input",
        disturbance="noise", metrics=_DISTURBANCE_METRICS, table=DisturbanceScenario,
        note=" The disturbance's effect is measured against each controller's "
             "undisturbed twin (its step run on the same plant and horizon): the RMS "
             "and peak of q − q⁰, and the RMS error after the twin's settling time. "
             "A noise-driven run's overshoot, settling time and e_ss describe the "
             "noise, not the controller: they are left to the full table."))
    register_scenario(Scenario(
        "model_error", "Model error",
        "step tracking on a plant with model error (CTC and SMC keep the nominal model)",
        plant="perturbed", table=ModelErrorScenario,
        metrics=("delta_overshoot_pct", "delta_steady_state_error_rad",
                 "delta_rms_error_rad", "effort"),
        tracking_metrics=("delta_rms_error_rad", "rms_error_rad", "max_abs_error_rad",
                          "ise", "effort"),
        note=" Each Δ is this run's metric minus the same controller's on the "
             "nominal plant (its step run): how much the model error degrades it."))
    return scenario_names()


#: The paper's scenarios, in run order (always registered, always in a config).
BUILTIN = _register_the_papers()
