"""gtctlc's version: the installed distribution's, read on first use.

``gtctlc.__version__`` and a run folder's versions.json read it here, so that no module
of the package imports the package's top level (which re-exports every module).
"""

from __future__ import annotations

from functools import cache

__all__ = ["installed_version"]


@cache
def installed_version() -> str:
    """The installed metadata's version, or ``"0+unknown"`` for a source tree that was
    never installed."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("gtctlc")
    except PackageNotFoundError:
        return "0+unknown"
