"""Names that reach file names, paths, tables and pages: checked where they enter.

A config's ``name`` names its run folder (``runs/<time>-<name>``) and a controller's name
its trace files (``traces/<scenario>-<controller>.npz``), so both are one path
component of safe characters (:func:`check_name`): ASCII letters, digits, spaces and
``_ - . + ( )``, starting with a letter or a digit, not ending with a space, at most
:data:`MAX_NAME` characters. No slash or backslash, no ``..`` at the start, no control
character, no quote, nothing a spreadsheet reads as a formula. A config file's stem, the
default name, is made one (:func:`name_from_stem`).

Controller and scenario names are case-insensitive where a person types them (the
command line, ``controllers.order``, ``signal_controller``, a controller's ``type``):
:func:`resolve_name` finds the one name meant, exactly or up to case, and otherwise
raises with a did-you-mean (``ctcc`` → ``CTC``). Two controllers whose names differ only
in case are therefore refused (:func:`check_unique`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence

from gtctlc.errors import ConfigError, GtctlcError, did_you_mean

__all__ = ["MAX_NAME", "SAFE_CHARACTERS", "check_name", "check_unique", "name_from_stem",
           "resolve_name"]

#: The longest name [characters]: a run folder's name adds a time stamp and a suffix.
MAX_NAME = 64
#: What a name may hold, in words (for messages).
SAFE_CHARACTERS = ("ASCII letters, digits, spaces and _ - . + ( ), starting with a letter "
                   f"or a digit, not ending with a space, at most {MAX_NAME} characters")
_SAFE = re.compile(rf"(?=.{{1,{MAX_NAME}}}$)"  # the length, then the characters
                   r"[A-Za-z0-9]([A-Za-z0-9_.+() -]*[A-Za-z0-9_.+()-])?")


def check_name(value, what: str, *, error: type[GtctlcError] = ConfigError) -> str:
    """A name that may become one path component, a CSV cell and an HTML text.

    Args:
        value: The name given.
        what: Its label in the message, e.g. ``"name"`` or ``"controller name"``.
        error: The error type to raise.

    Raises:
        error: ``"<what> = '../x': expected one path component of ASCII letters, …"``.
    """
    if not isinstance(value, str) or _SAFE.fullmatch(value) is None:
        raise error(f"{what} = {value!r}: expected one path component of {SAFE_CHARACTERS} "
                    "(it names files and folders)")
    return value


def name_from_stem(stem: str) -> str:
    """A config file's stem made a safe name: every other character becomes ``_``
    (``"my arm [v2]"`` → ``"my arm _v2_"``); ``"unnamed"`` when nothing is left."""
    name = re.sub(r"[^A-Za-z0-9_.+() -]", "_", stem).lstrip("_.+() -")[:MAX_NAME].rstrip()
    return name or "unnamed"


def resolve_name(name: str, choices: Sequence[str], what: str, *,
                 error: type[GtctlcError] = ConfigError) -> str:
    """The one of ``choices`` that ``name`` means: itself, or the one equal up to case.

    Args:
        name: As typed (``"ctc"``).
        choices: The valid names (``["CTC", "SMC"]``).
        what: Its label in the message (``"controller"``, ``"scenario"``).
        error: The error type to raise.

    Raises:
        error: no match (with a did-you-mean and the valid names), or several up to case.
    """
    if name in choices:
        return name
    folded = [c for c in choices if isinstance(name, str) and c.casefold() == name.casefold()]
    if len(folded) == 1:
        return folded[0]
    if folded:
        raise error(f"{what} {name!r} matches {', '.join(map(repr, folded))} up to case; "
                    "give one of them exactly")
    raise error(f"unknown {what} {name!r}{did_you_mean(str(name), choices)}")


def check_unique(names: Iterable[str], what: str) -> None:
    """Refuse names that are the same up to case (they are case-insensitive).

    Raises:
        ConfigError: naming the two.
    """
    seen: dict[str, str] = {}
    for n in names:
        key = n.casefold()
        if key in seen:
            raise ConfigError(f"{what} {seen[key]!r} and {n!r} are the same name (names are "
                              "case-insensitive on the command line and in configs)")
        seen[key] = n
