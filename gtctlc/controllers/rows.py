"""A controller family's registry row: :class:`Family` and its :class:`Gain` declarations.

Data only (the registry, :mod:`gtctlc.controllers.registry`, holds the rows; a user's
class becomes a row in :mod:`gtctlc.controllers.user`); a family's class and rule are
imported when first asked for.
"""

from __future__ import annotations

import builtins
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Final, Literal

if TYPE_CHECKING:
    from gtctlc.controllers.base import Controller

__all__ = ["BASELINE", "GAIN_TUNED", "INPUTS", "Family", "Gain", "Input", "Role"]

Role = Literal["baseline", "gain_tuned"]
#: Role of CTC and SMC in the paper's comparison.
BASELINE: Final = "baseline"
#: Role of GTFSMC and GTCTLC in the paper's comparison.
GAIN_TUNED: Final = "gain_tuned"

#: What the experiment builder can hand a family's constructor besides its gains: the
#: fuzzy systems, the default inertia estimate (a config may set it as a gain), the
#: control period [s] (stateful laws), the nominal effort limits [N·m] (None when the
#: simulation does not saturate).
Input = Literal["tau_fuzzy", "alpha", "m_hat", "control_dt", "effort_limits"]
INPUTS: Final = ("tau_fuzzy", "alpha", "m_hat", "control_dt", "effort_limits")


@dataclass(frozen=True)
class Gain:
    """One gain key of a family, declared once.

    Attributes:
        key: The config key and the constructor's keyword, e.g. ``"kp"``.
        unit: Its unit, for tables, messages and ``config show`` (``"1/s²"``).
        default: The constructor's default (used where neither the config nor the rule
            gives it); None: off unless given (``ki``), or handed by the builder (M̂).
        auto: Whether the family's rule derives it when the config leaves it out.
        asked: Whether the rule derives it when the config says ``key = "auto"`` (an
            option that is off unless given, e.g. ``ki``).
        tunable: Whether ``gtctlc tune`` may change it.
    """

    key: str
    unit: str
    default: Any = None
    auto: bool = True
    tunable: bool = True
    asked: bool = False


@dataclass(frozen=True)
class Family:
    """One controller family.

    Attributes:
        type: The config ``type``: the class name for a built-in family, ``module:Class``
            or the entry point's name for a user's.
        module: The module defining the class.
        gains: Its gains (:class:`Gain`), in the constructor's order.
        color: Its line colour in figures (a controller named like the family); none of
            :mod:`gtctlc.plots`' fallback colours (tab10's last four), which other names get.
        cost: Rank of its cost per simulated second, 0 the cheapest (ties allowed): the
            suite starts the costliest runs first so that no worker idles at the end.
        role: Its part in the paper's comparison, or None.
        inputs: What the builder hands the constructor besides the gains (:data:`INPUTS`).
            Model-based families (:attr:`uses_model`) get the nominal Robot first, the
            others the joint count.
        rule: Its automatic gain rule as ``"module:function"``, the function
            ``(given, ctx) -> AutoGains`` (:mod:`gtctlc.gains.derive`), or None.
        class_name: The class's name in :attr:`module` (default: :attr:`type`).
        loaded: The class itself, for a family read from a class (a user's).
        loaded_rule: The rule itself, for a family read from a class.
    """

    type: str
    module: str
    gains: tuple[Gain, ...]
    color: str
    cost: int
    role: Role | None = None
    inputs: tuple[Input, ...] = ()
    rule: str | None = None
    class_name: str | None = None
    loaded: builtins.type[Controller] | None = None
    loaded_rule: Callable[..., Any] | None = None

    @property
    def gain_keys(self) -> tuple[str, ...]:
        """The keys a config entry of this type accepts (besides ``type``)."""
        return tuple(g.key for g in self.gains)

    @property
    def tunable(self) -> tuple[str, ...]:
        """The gains ``gtctlc tune`` may change."""
        return tuple(g.key for g in self.gains if g.tunable)

    @property
    def auto_keys(self) -> tuple[str, ...]:
        """The gains the rule derives when the config leaves them out (none without a
        rule)."""
        return tuple(g.key for g in self.gains if g.auto) if self.has_rule else ()

    @property
    def has_rule(self) -> bool:
        """Whether the family has an automatic gain rule."""
        return self.rule is not None or self.loaded_rule is not None

    def derivable(self, key: str) -> bool:
        """Whether the config may give ``key = "auto"`` (the rule derives it)."""
        g = self.gain(key)
        return self.has_rule and (g.auto or g.asked)

    def gain(self, key: str) -> Gain:
        """The declaration of one of its gains (KeyError for a key it does not have)."""
        return {g.key: g for g in self.gains}[key]

    def unit(self, key: str) -> str:
        """The unit of one of this family's gain keys (``"gain unit"`` for another key)."""
        return next((g.unit for g in self.gains if g.key == key), "gain unit")

    @property
    def cls(self) -> builtins.type[Controller]:
        """The controller class (imported on first use)."""
        if self.loaded is not None:
            return self.loaded
        cls: builtins.type[Controller] = getattr(importlib.import_module(self.module),
                                                 self.class_name or self.type)
        return cls

    @property
    def rule_function(self) -> Callable[..., Any] | None:
        """The automatic gain rule (imported on first use), or None."""
        if self.loaded_rule is not None or self.rule is None:
            return self.loaded_rule
        module, _, name = self.rule.partition(":")
        rule: Callable[..., Any] = getattr(importlib.import_module(module), name)
        return rule

    @property
    def uses_model(self) -> bool:
        """Whether the law needs the robot's M and N at run time (the class says)."""
        return self.cls.uses_model
