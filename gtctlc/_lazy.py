"""Lazy re-exports (PEP 562): a package names its public API without importing it.

``import gtctlc`` and the subpackages whose modules pull in Pinocchio or matplotlib stay
cheap; the module that defines a name is imported on its first use::

    __getattr__, __dir__ = lazy_exports(__name__, {"simulate": "gtctlc.sim.engine"})
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(package: str, where: Mapping[str, str]
                 ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A module ``__getattr__`` and ``__dir__`` that import each name from its module.

    Args:
        package: The package's ``__name__`` (for the error message).
        where: Public name → the module defining it.
    """
    def __getattr__(name: str) -> Any:
        try:
            module = where[name]
        except KeyError:
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        return getattr(importlib.import_module(module), name)

    def __dir__() -> list[str]:
        return sorted(where)

    return __getattr__, __dir__
