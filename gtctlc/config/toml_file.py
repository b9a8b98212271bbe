"""Reading a TOML input file (a config, a tune's bounds) with clear errors."""

from __future__ import annotations

import tomllib
from pathlib import Path

from gtctlc.checks import read_input_file
from gtctlc.errors import ConfigError

__all__ = ["read_toml"]


def read_toml(path: Path, what: str) -> dict:
    """A TOML file's data: a regular file of bounded size (checks.read_input_file), UTF-8,
    valid TOML, nested less deeply than Python's recursion allows.

    Raises:
        ConfigError: naming the file and what is wrong with it.
    """
    data = read_input_file(path, what, error=ConfigError)
    try:
        return tomllib.loads(data.decode("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path.name} is not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path.name} is not UTF-8 text: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{path.name}: its arrays or tables are nested too deeply for a "
                          "config") from None
