"""The controller families: the one list of them.

Everything that treats controllers by family reads this table: the config reader (which
``type`` names exist, which gain keys each accepts), the experiment builder
(:func:`gtctlc.study.experiment.make_controller`: which class, what to hand it), the
tuner (which gains it may change, and their units), the plots (colours), the suite
(which runs cost most, to start them first) and the comparison with the paper (which
families are the gain-tuned ones and which the CTC/SMC baselines).

A new family is one more :class:`Family` row here and one module with its class. This
module imports no controller (nor Pinocchio): a family's class is imported when first
asked for (:attr:`Family.cls`).
"""

from __future__ import annotations

import builtins
import importlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Final, Literal

from gtctlc.names import resolve_name

if TYPE_CHECKING:
    from gtctlc.controllers.base import Controller

__all__ = ["BASELINE", "FAMILIES", "GAIN_TUNED", "GAIN_UNITS", "TYPES", "Family", "family",
           "of_role"]

Role = Literal["baseline", "gain_tuned"]
#: Role of CTC and SMC in the paper's comparison.
BASELINE: Final = "baseline"
#: Role of GTFSMC and GTCTLC in the paper's comparison.
GAIN_TUNED: Final = "gain_tuned"

#: Units of every gain key, for tables and messages (a family may override some:
#: :meth:`Family.unit`; CTLC's fuzzy input is a torque).
GAIN_UNITS = {"kp": "1/s²", "kv": "1/s", "lam": "1/s", "k": "N·m", "phi": "rad/s",
              "input_scale": "rad/s", "output_scale": "1", "alpha_input_scale": "rad/s",
              "m_hat": "kg·m²", "alpha_scales": "names"}

#: What the experiment builder can hand a family's constructor besides its gains.
Input = Literal["tau_fuzzy", "alpha", "m_hat"]


@dataclass(frozen=True)
class Family:
    """One controller family.

    Attributes:
        type: The config ``type`` and the class name, e.g. ``"CTC"``.
        module: The module defining the class.
        gain_keys: The keys a config entry of this type accepts (besides ``type``).
        tunable: The gains ``gtctlc tune`` may change (a subset of gain_keys).
        color: Its line colour in figures (a controller named like the family).
        cost: Rank of its cost per simulated second, 0 the cheapest: the suite starts
            the costliest runs first so that no worker idles at the end.
        role: Its part in the paper's comparison, or None.
        inputs: What the builder hands the constructor besides the gains: the fuzzy
            systems (``tau_fuzzy``, ``alpha``) and the default inertia estimate
            (``m_hat``, which a config may set as a gain). Model-based families
            (:attr:`uses_model`) get the nominal Robot, the others the joint count.
        units: (key, unit) pairs where this family's unit differs from GAIN_UNITS.
    """

    type: str
    module: str
    gain_keys: tuple[str, ...]
    tunable: tuple[str, ...]
    color: str
    cost: int
    role: Role | None = None
    inputs: tuple[Input, ...] = ()
    units: tuple[tuple[str, str], ...] = ()

    def unit(self, key: str) -> str:
        """The unit of one of this family's gain keys."""
        return dict(self.units).get(key, GAIN_UNITS.get(key, "gain unit"))

    @property
    def cls(self) -> builtins.type[Controller]:
        """The controller class (imported on first use)."""
        cls: builtins.type[Controller] = getattr(importlib.import_module(self.module),
                                                 self.type)
        return cls

    @property
    def uses_model(self) -> bool:
        """Whether the law needs the robot's M and N at run time (the class says)."""
        return self.cls.uses_model


_FSMC_GAINS = ("lam", "k", "phi", "input_scale", "output_scale")
_CTLC_GAINS = ("kp", "kv", "input_scale", "output_scale")
#: CTLC's fuzzy input (and GTCTLC's α input) is L = M̂(q̈_d + K_v ė + K_p e), a torque.
_CTLC_UNITS = (("input_scale", "N·m"), ("alpha_input_scale", "N·m"))

#: The six families, in the paper's order.
FAMILIES: tuple[Family, ...] = (
    Family("CTC", "gtctlc.controllers.ctc", ("kp", "kv"), ("kp", "kv"),
           color="#1f77b4", cost=0, role=BASELINE),
    Family("SMC", "gtctlc.controllers.smc", ("lam", "k", "phi"), ("lam", "k", "phi"),
           color="#ff7f0e", cost=1, role=BASELINE),
    Family("FSMC", "gtctlc.controllers.fsmc", _FSMC_GAINS, _FSMC_GAINS,
           color="#2ca02c", cost=2, inputs=("tau_fuzzy",)),
    Family("CTLC", "gtctlc.controllers.ctlc", (*_CTLC_GAINS, "m_hat"), _CTLC_GAINS,
           color="#d62728", cost=3, inputs=("tau_fuzzy", "m_hat"), units=_CTLC_UNITS),
    Family("GTFSMC", "gtctlc.controllers.tuned", (*_FSMC_GAINS, "alpha_input_scale"),
           (*_FSMC_GAINS, "alpha_input_scale"),
           color="#9467bd", cost=4, role=GAIN_TUNED, inputs=("tau_fuzzy", "alpha")),
    Family("GTCTLC", "gtctlc.controllers.tuned",
           (*_CTLC_GAINS, "m_hat", "alpha_input_scale", "alpha_scales"),
           (*_CTLC_GAINS, "alpha_input_scale"), color="#8c564b", cost=5, role=GAIN_TUNED,
           inputs=("tau_fuzzy", "alpha", "m_hat"), units=_CTLC_UNITS),
)

#: The family names, i.e. the valid config ``type`` values.
TYPES: tuple[str, ...] = tuple(f.type for f in FAMILIES)
_BY_TYPE = {f.type: f for f in FAMILIES}


def family(type_: str) -> Family:
    """The family of a config ``type``, exactly or up to case (``"ctc"`` is CTC's).

    Raises:
        ConfigError: an unknown type, with a did-you-mean and the valid names.
    """
    return _BY_TYPE[resolve_name(type_, TYPES, "controller type")]


def of_role(role: Role) -> tuple[str, ...]:
    """The family names with a role in the paper's comparison, in table order."""
    return tuple(f.type for f in FAMILIES if f.role == role)
