"""A user's controller family: read from the class's own declarations.

A config names a user's law by ``type = "my_pkg.laws:MyLaw"`` (an importable
``module:Class``), or by the name of an installed package's entry point in the group
``gtctlc.controllers`` (``[project.entry-points."gtctlc.controllers"] MyLaw =
"my_pkg.laws:MyLaw"``). Importing it runs the user's code, as a conftest does. The class
is a :class:`~gtctlc.controllers.base.Controller` that declares::

    class PDGravity(Controller):
        uses_model = True                       # handed the nominal Robot (else n)
        declared_gains = (Gain("kp", "N·m/rad", 100.0), Gain("kd", "N·m·s/rad", 20.0))
        builder_inputs = ("control_dt",)        # optional, among registry.INPUTS
        gain_rule = staticmethod(my_rule)       # optional: (given, ctx) -> {key: value}

        def __init__(self, model, kp=100.0, kd=20.0, *, control_dt=1e-3, name="PDG"):
            ...
        def torque(self, t, q, v, ref):         # (B, n) [N·m]
            ...

``declared_gains`` is required (``()`` for a law without gains); each
:class:`~gtctlc.controllers.registry.Gain` gives its key, unit and default. The optional
``gain_rule(given, ctx)`` gets the gains the config gives and the arm's facts
(:class:`~gtctlc.gains.derive.Context`) and returns the others, a mapping or an
:class:`~gtctlc.gains.derive.AutoGains`. Entry points are read (not imported) only
when a config runs every registered family or names one: ``import gtctlc`` reads none.

Errors in the user's code (an import that fails, missing or bad declarations, an
exception in the constructor, the rule or ``torque``) are raised as
:class:`~gtctlc.errors.UserCodeError` or :class:`~gtctlc.errors.ConfigError`, one line
naming the class and where it raised; the user's exception is the ``__cause__``.
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import traceback
from collections.abc import Iterable, Iterator, Mapping
from importlib import metadata
from typing import Any

from gtctlc.controllers.rows import INPUTS, Family, Gain
from gtctlc.errors import ConfigError, GtctlcError, UserCodeError

__all__ = ["ENTRY_POINT_GROUP", "building", "class_family", "clear", "entry_point_family",
           "entry_point_names", "family_from_class", "guarded", "user_error"]

#: The entry-point group installed packages register their families in.
ENTRY_POINT_GROUP = "gtctlc.controllers"
#: A user family's line colour unless its class says ``color``.
DEFAULT_COLOR = "#444444"
#: Keys a controller entry of a config holds besides its gains.
_RESERVED = ("type", "gains", "expected_flags", "name")

_LOADED: dict[str, Family] = {}


def clear() -> None:
    """Forget the families read so far and the entry points' names (tests; a package
    installed while Python runs)."""
    _LOADED.clear()
    entry_point_names.cache_clear()


@functools.cache
def entry_point_names() -> tuple[str, ...]:
    """The names of the installed packages' families (read from their metadata, nothing
    imported)."""
    return tuple(sorted({ep.name for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}))


def entry_point_family(name: str) -> Family:
    """The family an installed package registers under ``name``.

    Raises:
        UserCodeError: its module cannot be imported; ConfigError: it is not a class
            with the declarations.
    """
    if name not in _LOADED:
        ep = next(ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)
                  if ep.name == name)
        where = f"entry point {name!r} ({ep.value}, group {ENTRY_POINT_GROUP})"
        try:
            cls = ep.load()
        except Exception as exc:
            raise UserCodeError(f"{where}: importing it raised {_said(exc)}") from exc
        _LOADED[name] = family_from_class(cls, name, where)
    return _LOADED[name]


def class_family(spec: str) -> Family:
    """The family of a config's ``type = "module:Class"``.

    Raises:
        ConfigError: not ``module:Class``, no such class, or its declarations are missing
            or wrong; UserCodeError: importing the module raised.
    """
    if spec not in _LOADED:
        module, _, name = spec.partition(":")
        where = f"type = {spec!r}"
        if not module or not name or ":" in name:
            raise ConfigError(f"{where}: expected \"module:Class\", e.g. "
                              "\"my_pkg.laws:MyLaw\" (an importable module and a class in it)")
        try:
            mod = importlib.import_module(module)
        except Exception as exc:
            raise UserCodeError(f"{where}: importing {module} raised {_said(exc)}") from exc
        cls: Any = mod
        for part in name.split("."):
            cls = getattr(cls, part, None)
        if cls is None:
            raise ConfigError(f"{where}: module {module} has no {name!r}")
        _LOADED[spec] = family_from_class(cls, spec, where)
    return _LOADED[spec]


def _is_controller_class(cls: Any) -> bool:
    """Whether ``cls`` is a subclass of :class:`gtctlc.Controller`, read from its MRO by
    name (this module is below controllers/base, which reads the registry)."""
    return isinstance(cls, type) and any(
        c.__module__ == "gtctlc.controllers.base" and c.__qualname__ == "Controller"
        for c in cls.__mro__)


def family_from_class(cls: Any, type_: str, where: str) -> Family:
    """A registry row from a class's declarations (see the module docstring).

    Raises:
        ConfigError: naming ``where`` and the declaration that is missing or wrong.
    """
    label = f"{where}: {getattr(cls, '__qualname__', cls)!s}"
    if not _is_controller_class(cls):
        raise ConfigError(f"{label} is not a gtctlc Controller class (subclass "
                          "gtctlc.Controller and define torque(t, q, v, ref))")
    if getattr(cls, "__abstractmethods__", None):
        raise ConfigError(f"{label} does not define {', '.join(sorted(cls.__abstractmethods__))}")
    gains = _declared_gains(cls, label)
    inputs = tuple(getattr(cls, "builder_inputs", ()))
    for item in inputs:
        if item not in INPUTS:
            raise ConfigError(f"{label}.builder_inputs: {item!r} is not one of "
                              f"{', '.join(INPUTS)}")
    if not isinstance(getattr(cls, "uses_model", False), bool):
        raise ConfigError(f"{label}.uses_model = {cls.uses_model!r}: expected True or False")
    rule = getattr(cls, "gain_rule", None)
    if rule is not None and not callable(rule):
        raise ConfigError(f"{label}.gain_rule = {rule!r}: expected a function "
                          "(given, ctx) -> {key: value}")
    return Family(type_, cls.__module__, gains, color=str(getattr(cls, "color", DEFAULT_COLOR)),
                  cost=int(getattr(cls, "cost", 1)), inputs=inputs,
                  class_name=cls.__qualname__, loaded=cls,
                  loaded_rule=None if rule is None else _user_rule(rule, label))


def _declared_gains(cls: type, label: str) -> tuple[Gain, ...]:
    declared = getattr(cls, "declared_gains", None)
    if declared is None:
        raise ConfigError(f"{label} declares no gains: give the class declared_gains = "
                          "(Gain(\"kp\", \"1/s²\", 100.0), ...) (gtctlc.controllers.registry."
                          "Gain: key, unit, default), or () for a law without gains")
    if not isinstance(declared, Iterable) or isinstance(declared, str | Mapping):
        raise ConfigError(f"{label}.declared_gains = {declared!r}: expected a tuple of Gain")
    gains = tuple(declared)
    keys: list[str] = []
    for g in gains:
        if not isinstance(g, Gain):
            raise ConfigError(f"{label}.declared_gains: {g!r} is not a Gain(key, unit, "
                              "default)")
        if not (isinstance(g.key, str) and g.key.isidentifier()) or g.key in _RESERVED:
            raise ConfigError(f"{label}.declared_gains: key {g.key!r} is not a keyword name "
                              f"(nor one of {', '.join(_RESERVED)})")
        if not isinstance(g.unit, str):
            raise ConfigError(f"{label}.declared_gains: {g.key}'s unit {g.unit!r} is not text")
        if g.key in keys:
            raise ConfigError(f"{label}.declared_gains: {g.key!r} is declared twice")
        keys.append(g.key)
    return gains


def _user_rule(rule: Any, label: str):
    """The user's rule as the registry's ``(given, ctx) -> AutoGains``: its exceptions are
    the user's; what it returns (an AutoGains, or a mapping {gain key: value}) is checked
    and completed by :func:`gtctlc.gains.derive.derive`, which names ``label``."""
    def derive(given: Mapping[str, Any], ctx: Any):
        with guarded(f"{label}.gain_rule", force=True):
            return rule(dict(given), ctx)

    derive.user_label = label  # type: ignore[attr-defined]
    return derive


@contextlib.contextmanager
def building(fam: Family, name: str) -> Iterator[None]:
    """Around a family's constructor: a user's class that raises is reported as the
    user's (a gtctlc error of its own, e.g. a GainError from gain_vector, passes on with
    the controller's name)."""
    if fam.loaded is None:
        yield
        return
    try:
        with guarded(f"controllers.{name} ({fam.class_name} from {fam.module})", force=True):
            yield
    except GtctlcError as exc:
        if isinstance(exc, UserCodeError):
            raise
        raise type(exc)(f"controllers.{name} ({fam.class_name} from {fam.module}): {exc}"
                        ) from None


def user_error(exc: BaseException, modules: Iterable[str], what: str = "") -> UserCodeError | None:
    """A UserCodeError for an exception raised in one of ``modules`` (the innermost such
    frame of its traceback), or None when no frame is theirs."""
    mods = set(modules)
    frames = [(f, line) for f, line in traceback.walk_tb(exc.__traceback__)
              if f.f_globals.get("__name__") in mods]
    if not mods or not frames:
        return None
    frame, line = frames[-1]
    qual = frame.f_code.co_qualname if hasattr(frame.f_code, "co_qualname") \
        else frame.f_code.co_name
    module = frame.f_globals["__name__"]
    head = what or f"user code {module}.{qual}"
    return UserCodeError(f"{head} raised {_said(exc)} (in {qual}, "
                         f"{frame.f_code.co_filename}:{line})")


@contextlib.contextmanager
def guarded(what: str, modules: Iterable[str] = (), *, force: bool = False) -> Iterator[None]:
    """Re-raise an exception of the user's code as a UserCodeError naming ``what``.

    Args:
        what: Who raised, for the message (e.g. ``"controllers.Mine (MyLaw from m)"``).
        modules: The user modules whose frames make an exception the user's (default:
            every user family read so far).
        force: Every exception that is not gtctlc's own is the user's (the call is into
            the user's code: their constructor, their rule).
    """
    try:
        yield
    except GtctlcError:
        raise
    except Exception as exc:
        mods = set(modules) or {f.module for f in _LOADED.values()}
        found = user_error(exc, mods, what)
        if found is None and force:
            found = UserCodeError(f"{what} raised {_said(exc)}")
        if found is None:
            raise
        raise found from exc


def _said(exc: BaseException) -> str:
    """``ValueError: the message`` on one line."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
