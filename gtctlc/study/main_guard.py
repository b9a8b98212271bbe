"""Is this call running at the top level of a script, outside ``if __name__ == "__main__":``?

Worker processes start with the forkserver method, and each one imports the script that
started them (as ``__mp_main__``), running its top-level code again: a call to
:func:`gtctlc.study.suite.run_suite` there would start workers from inside each worker
(Python refuses, the pool breaks, and every worker prints the script's warnings). The
parent can tell beforehand: :func:`unguarded_script_call` finds the line of the script's
top level that the call comes from and reads, with :mod:`ast`, whether that line sits
inside an ``if __name__ == "__main__":`` block. Jupyter, ``python -c``, the
interactive prompt and ``python -m package`` (multiprocessing never re-imports a
package's ``__main__``) have no script to re-import: never unguarded.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path
from types import FrameType

__all__ = ["serial_if_unguarded", "unguarded_script_call"]


def _is_main_test(test: ast.expr) -> bool:
    """``__name__ == "__main__"`` (either order)."""
    if not (isinstance(test, ast.Compare) and len(test.ops) == 1
            and isinstance(test.ops[0], ast.Eq)):
        return False
    sides = [test.left, test.comparators[0]]
    names = [s for s in sides if isinstance(s, ast.Name) and s.id == "__name__"]
    consts = [s for s in sides if isinstance(s, ast.Constant) and s.value == "__main__"]
    return len(names) == 1 and len(consts) == 1


def _guarded(tree: ast.Module, line: int) -> bool:
    """Whether the top-level statement holding ``line`` is (inside) a main guard."""
    for node in tree.body:
        end = getattr(node, "end_lineno", node.lineno)
        if node.lineno <= line <= end:
            return isinstance(node, ast.If) and _is_main_test(node.test) and any(
                child.lineno <= line <= getattr(child, "end_lineno", child.lineno)
                for child in node.body)
    return True  # not found: assume the best


def unguarded_script_call() -> tuple[str, int] | None:
    """(the script's file, the line) when the current call comes from the script's top
    level outside a main guard (so worker processes would run it again), else None."""
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if main is None or not path or not Path(path).is_file():
        return None  # Jupyter, python -c, the interactive prompt: nothing re-imported
    spec_name = getattr(getattr(main, "__spec__", None), "name", None) or ""
    if spec_name == "__main__" or spec_name.endswith(".__main__"):
        return None  # python -m package (e.g. gtctlc.cli): multiprocessing skips it
    frame: FrameType | None = sys._getframe(1)
    while frame is not None and not (frame.f_globals is main.__dict__
                                     and frame.f_code.co_name == "<module>"):
        frame = frame.f_back
    if frame is None:
        return None  # not called from the script's top level (e.g. from a thread)
    try:
        tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    except (OSError, SyntaxError, UnicodeDecodeError):
        return None
    return None if _guarded(tree, frame.f_lineno) else (str(path), frame.f_lineno)


def serial_if_unguarded(workers: int, what: str) -> int:
    """``workers``, or 1 with one :class:`~gtctlc.errors.GtctlcWarning` (at the script's
    line) when worker processes would run the calling script again.

    Args:
        workers: The worker processes asked for.
        what: The function being called, for the message (e.g. ``"run_suite"``).
    """
    import warnings

    from gtctlc.errors import GtctlcWarning

    found = unguarded_script_call() if workers > 1 else None
    if found is None:
        return workers
    path, line = found
    warnings.warn_explicit(
        f"{what} is called at the top level of {path}, outside `if __name__ == "
        f"\"__main__\":`, where {workers} worker processes would each run the script "
        "again: running serially instead (same results); put the call under that guard "
        "to use the workers", GtctlcWarning, path, line)
    return 1
