"""Docstrings as the code writes them, read by docutils without misreading them.

gtctlc's docstrings are written for ``help()`` and the editor first: ``|e|`` is an
absolute value (reStructuredText reads a substitution), a rule list wraps its lines
under a hanging indent (reStructuredText wants a blank line where the indent changes).
This hook (``autodoc-process-docstring``, after napoleon) escapes the bars outside
inline literals and puts a blank line where an indented run of lines starts after a
paragraph of several lines or ends without one. It changes no word of a docstring.
"""

from __future__ import annotations

import re
import sys
import types
from typing import Any

_LITERAL = re.compile(r"(``.+?``)")


def _escape_bars(line: str) -> str:
    """``|`` → ``\\|`` outside ``inline literals`` (a ``# `` literal ending in a space is
    written as a literal ``#`` with its space after)."""
    line = line.replace("``# ``", "``#``")
    parts = _LITERAL.split(line)
    return "".join(p if i % 2 else re.sub(r"(?<!\\)\|", r"\\|", p) for i, p in enumerate(parts))


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def _blank_where_indent_changes(lines: list[str]) -> list[str]:
    out: list[str] = []
    in_literal = False
    literal_indent = 0
    for line in lines:
        if in_literal and line.strip() and _indent(line) <= literal_indent:
            in_literal = False
        if out and line.strip() and out[-1].strip() and not in_literal:
            before, now = _indent(out[-1]), _indent(line)
            paragraph = len(out) > 1 and out[-2].strip() and _indent(out[-2]) == before
            open_role = out[-1].count("`") % 2 == 1  # a role whose target wraps
            if not open_role and (now < before or (now > before and paragraph)):
                out.append("")
        if line.rstrip().endswith("::"):
            in_literal, literal_indent = True, _indent(line)
        out.append(line)
    return out


def process(app, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    fixed = _blank_where_indent_changes([_escape_bars(line) for line in lines])
    lines[:] = fixed


def skip_main(app, what: str, name: str, obj: Any, skip: bool, options: Any) -> bool | None:
    """Leave out ``__main__`` modules: importing one runs the command line."""
    if name.endswith("__main__"):
        return True
    return None


def setup(app) -> dict[str, Any]:
    # autosummary imports every module it lists: ``python -m gtctlc.cli``'s module runs
    # the command line when imported; a stand-in marked as Sphinx's own mock is skipped.
    stand_in = types.ModuleType("gtctlc.cli.__main__")
    stand_in.__sphinx_mock__ = True  # type: ignore[attr-defined]
    sys.modules.setdefault("gtctlc.cli.__main__", stand_in)
    app.setup_extension("sphinx.ext.napoleon")
    app.connect("autodoc-process-docstring", process, priority=600)
    app.connect("autodoc-skip-member", skip_main)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
