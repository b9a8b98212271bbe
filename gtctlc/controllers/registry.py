"""The controller families: the one list of them, one row per family.

Everything that treats controllers by family reads this table: the config reader (which
``type`` names exist, which gain keys each accepts, the families a config without
``[controllers]`` runs), the experiment builder
(:func:`gtctlc.study.experiment.make_controller`: which class, what to hand it), the
automatic gains (:func:`gtctlc.gains.derive.derive`: the family's rule), the tuner (which
gains it may change, and their units), the plots (colours), the suite (which runs cost
most, to start them first) and the comparison with the paper (which families are the
gain-tuned ones and which the CTC/SMC baselines).

A row declares each gain once (:class:`Gain`: key, unit, default, whether the rule
derives it, whether ``gtctlc tune`` may change it). This module imports no controller
(nor Pinocchio, nor any user code): a family's class and rule are imported when first
asked for (:attr:`Family.cls`, :attr:`Family.rule_function`); families a user brings
(``type = "module:Class"`` in a config, or a package's entry point in the group
``gtctlc.controllers``) are read from the class's own declarations when a config names
them (:mod:`gtctlc.controllers.user`).

Recipe: add a controller family
-------------------------------
Two places, a third for automatic gains, plus the tests:

1. **The module** ``gtctlc/controllers/<name>.py`` with the class: a
   :class:`~gtctlc.controllers.base.Controller` whose ``torque(t, q, v, ref)`` returns
   (B, n) [N·m], ``uses_model`` (True: it is handed the nominal Robot, else the joint
   count), ``gains()`` and ``rebuild()`` (so that members with other gains run as one
   batch), ``reset()`` if it keeps state; its gain messages take their units from the
   row (:meth:`~gtctlc.controllers.base.Controller.declared`), its keyword defaults
   from :func:`declared_defaults`.
2. **One row** in :data:`FAMILIES` below: the type (= the class name), the module, each
   gain as ``Gain(key, unit, default)``, the colour, the cost rank, the rule as
   ``"module:function"`` (or None: then a config gives every gain), and what the builder
   hands the constructor besides the gains (``inputs``: the fuzzy systems, M̂,
   control_dt, the effort limits).
3. **Its automatic gain rule**, if it has one: a function ``rule(given, ctx) ->
   AutoGains`` (:mod:`gtctlc.gains.derive`) in ``gtctlc/gains/families.py``, beside the
   others (gains/ sits above controllers/: a rule in the controller's module would make
   the two packages import each other).
4. **Tests**: ``tests/test_<name>.py`` against an independent computation; the
   registry-wide tests (tests/test_registry.py, the shipped configs, the automatic
   gains of every family, the plots' colours) iterate :data:`FAMILIES` and pick it up.

Nothing else names a family: a config without ``[controllers] order`` runs every
registered family, the CLI, the report and the benchmarks read the rows.
tests/test_registry.py's ``test_the_recipe_adds_a_family`` follows these steps for a
toy family (a module on ``sys.path``, one row) and runs it from a config to a report.
"""

from __future__ import annotations

import builtins
from typing import Any

from gtctlc.controllers.rows import BASELINE, GAIN_TUNED, INPUTS, Family, Gain, Input, Role
from gtctlc.names import resolve_name

__all__ = ["BASELINE", "FAMILIES", "GAIN_TUNED", "GAIN_UNITS", "INPUTS", "TYPES", "Family",
           "Gain", "declared_default", "declared_defaults", "family", "of_role",
           "registered_types", "unit_of"]

def _sliding_gains(tuned: bool) -> tuple[Gain, ...]:
    """FSMC's (GTFSMC's) gains: S = ė + λe (αλe), τ = os·F(S/is) + K·sat(S/φ)."""
    alpha = (Gain("alpha_input_scale", "rad/s", 10.0),) if tuned else ()
    return (Gain("lam", "1/s", 10.0), Gain("k", "N·m", 50.0), Gain("phi", "rad/s", 0.5),
            Gain("input_scale", "rad/s", 1.0), Gain("output_scale", "1", 1.0),
            *alpha, *_integral("1/s²"))


def _linear_gains(tuned: bool) -> tuple[Gain, ...]:
    """CTLC's (GTCTLC's) gains; the fuzzy input L = M̂(q̈_d + K_v ė + K_p e) is a torque."""
    alpha = (Gain("alpha_input_scale", "N·m", 50.0),
             Gain("alpha_scales", "names", ("kp", "kv"), auto=False, tunable=False)
             ) if tuned else ()
    return (Gain("kp", "1/s²", 100.0), Gain("kv", "1/s", 13.15),
            Gain("input_scale", "N·m", 50.0), Gain("output_scale", "1", 1.0),
            Gain("m_hat", "kg·m²", auto=False, tunable=False), *alpha, *_integral("1/s³"))


def _integral(unit: str) -> tuple[Gain, ...]:
    """The ``ki`` option (off by default: the paper's law): ż = e inside ki_band."""
    return (Gain("ki", unit, auto=False, tunable=False, asked=True),
            Gain("ki_band", "rad", auto=False, tunable=False, asked=True))


_LAWS = "gtctlc.gains.families:"
_INTEGRAL_INPUTS: tuple[Input, ...] = ("control_dt", "effort_limits")

#: The built-in families: the paper's six in its order, then the five beyond it.
FAMILIES: tuple[Family, ...] = (
    Family("CTC", "gtctlc.controllers.ctc",
           (Gain("kp", "1/s²", 100.0), Gain("kv", "1/s", 13.15)),
           color="#1f77b4", cost=0, role=BASELINE, rule=_LAWS + "ctc_gains"),
    Family("SMC", "gtctlc.controllers.smc",
           (Gain("lam", "1/s", 10.0), Gain("k", "N·m", 30.0), Gain("phi", "rad/s", 1.0)),
           color="#ff7f0e", cost=1, role=BASELINE, rule=_LAWS + "smc_gains"),
    Family("FSMC", "gtctlc.controllers.fsmc", _sliding_gains(False), color="#2ca02c",
           cost=2, inputs=("tau_fuzzy", *_INTEGRAL_INPUTS), rule=_LAWS + "fsmc_gains"),
    Family("CTLC", "gtctlc.controllers.ctlc", _linear_gains(False), color="#d62728",
           cost=3, inputs=("tau_fuzzy", "m_hat", *_INTEGRAL_INPUTS),
           rule=_LAWS + "ctlc_gains"),
    Family("GTFSMC", "gtctlc.controllers.tuned", _sliding_gains(True), color="#9467bd",
           cost=4, role=GAIN_TUNED, inputs=("tau_fuzzy", "alpha", *_INTEGRAL_INPUTS),
           rule=_LAWS + "gtfsmc_gains"),
    Family("GTCTLC", "gtctlc.controllers.tuned", _linear_gains(True), color="#8c564b",
           cost=5, role=GAIN_TUNED, inputs=("tau_fuzzy", "alpha", "m_hat", *_INTEGRAL_INPUTS),
           rule=_LAWS + "gtctlc_gains"),
    Family("ISMC", "gtctlc.controllers.ismc",
           (Gain("lam", "1/s", 5.0), Gain("k", "N·m", 20.0), Gain("phi", "rad/s", 1.0),
            Gain("z_max", "rad·s", 1.0)),
           color="#637939", cost=1, inputs=("control_dt",), rule=_LAWS + "ismc_gains"),
    Family("STSMC", "gtctlc.controllers.stsmc",
           (Gain("lam", "1/s", 5.0), Gain("k1", "√(rad/s³)", 7.5),
            Gain("k2", "rad/s³", 27.5), Gain("w_max", "rad/s²", 25.0),
            Gain("eps", "rad/s", 0.0)),
           color="#8c6d31", cost=1, inputs=("control_dt",), rule=_LAWS + "stsmc_gains"),
    Family("ASMC", "gtctlc.controllers.asmc",
           (Gain("lam", "1/s", 5.0), Gain("k_min", "N·m", 5.0), Gain("k_max", "N·m", 50.0),
            Gain("gamma", "N·m/rad", 50.0), Gain("sigma", "1/s", 1.0),
            Gain("phi", "rad/s", 1.0)),
           color="#843c39", cost=1, inputs=("control_dt",), rule=_LAWS + "asmc_gains"),
    Family("PBC", "gtctlc.controllers.pbc",
           (Gain("lam", "1/s", 5.0), Gain("kd", "N·m·s/rad", 20.0)),
           color="#7b4173", cost=1, rule=_LAWS + "pbc_gains"),
    Family("APBC", "gtctlc.controllers.apbc",
           (Gain("lam", "1/s", 5.0), Gain("kd", "N·m·s/rad", 20.0),
            Gain("gamma", "θ²/J", 0.1, tunable=False)),
           color="#393b79", cost=6, inputs=("control_dt",), rule=_LAWS + "apbc_gains"),
)

#: The built-in family names, i.e. the config ``type`` values that need no import.
TYPES: tuple[str, ...] = tuple(f.type for f in FAMILIES)
#: Each gain key's unit in the first built-in family that has it, for messages that know
#: the key but not the family (a family's own unit: :meth:`Family.unit`).
GAIN_UNITS: dict[str, str] = {}
for _fam in FAMILIES:
    for _gain in _fam.gains:
        GAIN_UNITS.setdefault(_gain.key, _gain.unit)


def family(type_: str) -> Family:
    """The family of a config ``type``: a built-in one exactly or up to case (``"ctc"``
    is CTC's), a user's class ``"module:Class"``, or an installed package's entry point
    in the group ``gtctlc.controllers``.

    Raises:
        ConfigError: an unknown type, with a did-you-mean and the valid names; a user's
            class that cannot be imported or lacks its declarations (naming it).
    """
    rows = {f.type: f for f in FAMILIES}  # read at each call: a row added at run time counts
    if type_ in rows:
        return rows[type_]
    from gtctlc.controllers import user

    if ":" in type_:
        return user.class_family(type_)
    if type_ in user.entry_point_names():
        return user.entry_point_family(type_)
    name = resolve_name(type_, (*rows, *user.entry_point_names()), "controller type")
    return family(name)


def registered_types() -> tuple[str, ...]:
    """Every registered family's type: the built-in ones, then the installed packages'
    (their entry points' names; nothing is imported until a config builds them)."""
    from gtctlc.controllers import user

    types = tuple(f.type for f in FAMILIES)
    return (*types, *(n for n in user.entry_point_names() if n not in types))


def declared_default(type_: str, key: str) -> Any:
    """A built-in family's declared default of one gain: what its constructor defaults to
    (the class modules read their keyword defaults here)."""
    return family(type_).gain(key).default


def declared_defaults(type_: str) -> dict[str, Any]:
    """A built-in family's declared defaults, key → value (:func:`declared_default`)."""
    return {g.key: g.default for g in family(type_).gains}


def unit_of(cls: builtins.type, key: str) -> str:
    """The unit of a controller class's gain: from its own ``declared_gains`` (a user's
    class), else from the row of the first built-in family in its MRO (``"gain unit"``
    for a key it does not declare)."""
    declared = getattr(cls, "declared_gains", None)
    if declared is not None:
        return next((g.unit for g in declared if g.key == key), "gain unit")
    rows = {(f.module, f.class_name or f.type): f for f in FAMILIES}
    for klass in cls.__mro__:
        row = rows.get((klass.__module__, klass.__name__))
        if row is not None:
            return row.unit(key)
    return "gain unit"


def of_role(role: Role) -> tuple[str, ...]:
    """The family names with a role in the paper's comparison, in table order."""
    return tuple(f.type for f in FAMILIES if f.role == role)
