"""Staging folders: named by the process that writes them, found and removed once it is dead.

A run folder is written into a hidden staging folder beside its destination,
``.<name>.partial-<pid>-<start>-<n>``: the writing process's id, its start time (from
``/proc/<pid>/stat``, so that a reused process id is told apart) and a counter. Inside
it, :data:`MARKER` records the same and the host name. A process killed outright
(SIGKILL, a power cut) cannot remove its staging folder; the next run into the same
parent folder does (:func:`remove_stale`), but only a folder that is provably gtctlc's
(its name and its marker agree, on this host) and provably abandoned (its process is
gone, or is a zombie, or its id now belongs to a process started at another time).
Where the start time cannot be read (no ``/proc``), a process that exists counts as
alive: such a folder is left alone.

A run folder that ``--force`` replaces is first renamed aside the same way
(``.<name>.replaced-<pid>-<start>-<n>``), so that a crash in between leaves nothing that
looks like a finished run.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import re
import secrets
import shutil
import socket
import time
from pathlib import Path

__all__ = ["MARKER", "SHORT_NAME", "mark", "own_start", "process_gone", "process_start",
           "remove_stale", "short_name", "stage_name", "unmark"]

#: The marker file inside a staging folder (removed once the folder is in place).
MARKER = ".gtctlc-staging.json"
_NAME = re.compile(r"^\.(?P<dest>.+)\.(?P<kind>partial|replaced)-(?P<pid>\d+)-"
                   r"(?P<start>[0-9a-z]+)-\d+$", re.DOTALL)
#: The longest destination name kept whole in a staging or conflict name [bytes]: the
#: rest of the name (kind, pid, start, counter, time) must fit in NAME_MAX (255).
SHORT_NAME = 160
_COUNTER = itertools.count()


def process_start(pid: int) -> str | None:
    """A process's start time, in clock ticks since boot (``/proc/<pid>/stat`` field 22),
    or None when there is no such process or no ``/proc``."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text[text.rindex(")") + 2:].split()[19]


def _process_state(pid: int) -> str | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text[text.rindex(")") + 2:].split()[0]


def own_start() -> str:
    """This process's start token: its start time, or 'r' + random where unknown."""
    return process_start(os.getpid()) or f"r{secrets.token_hex(4)}"


def short_name(name: str) -> str:
    """``name`` as staging and conflict names hold it: whole up to :data:`SHORT_NAME`
    bytes, else its start and a hash of the whole (so that a 235-character ``--out`` still
    leaves room for the suffix within a file name's 255 bytes)."""
    raw = os.fsencode(name)
    if len(raw) <= SHORT_NAME:
        return name
    kept, size = "", 0
    for char in name:  # whole characters, within the room left for the hash
        size += len(os.fsencode(char))
        if size > SHORT_NAME - 13:
            break
        kept += char
    return f"{kept}~{hashlib.sha256(raw).hexdigest()[:12]}"


def stage_name(dest: Path, kind: str = "partial", parent: Path | None = None) -> Path:
    """A new staging path for ``dest`` for this process (``kind``: partial or replaced):
    beside it, or in ``parent`` (inside ``dest`` when it is a mount point)."""
    where = dest.parent if parent is None else parent
    return where / (f".{short_name(dest.name)}.{kind}-{os.getpid()}-{own_start()}-"
                    f"{next(_COUNTER)}")


def mark(folder: Path, dest: Path) -> None:
    """Write the marker that proves ``folder`` is this process's staging for ``dest``."""
    match = _NAME.match(folder.name)
    assert match is not None, folder
    (folder / MARKER).write_text(json.dumps({
        "gtctlc_staging": 1, "dest": dest.name, "pid": int(match["pid"]),
        "start": match["start"], "host": socket.gethostname(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}) + "\n")


def unmark(folder: Path) -> None:
    """Remove the marker (the folder is now a finished run folder)."""
    try:
        (folder / MARKER).unlink()
    except FileNotFoundError:
        pass


def process_gone(pid: int, start: str) -> bool:
    """Whether the process ``pid`` that had start token ``start`` (:func:`own_start`) is
    provably gone: ended (a zombie counts), or its pid now another process's."""
    if start.startswith("r"):  # made where /proc was not readable: pid alone
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        except PermissionError:
            return False
        return False
    now = process_start(pid)
    if now is None:
        return Path("/proc/self/stat").exists()  # /proc works, and the process is gone
    return now != start or _process_state(pid) in ("Z", "X")


def _is_stale(path: Path) -> bool:
    match = _NAME.match(path.name)
    if match is None or path.is_symlink() or not path.is_dir():
        return False
    try:
        marker = json.loads((path / MARKER).read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(marker, dict):
        return False
    ours = (marker.get("gtctlc_staging") == 1
            and short_name(str(marker.get("dest"))) == match["dest"]
            and marker.get("pid") == int(match["pid"]) and marker.get("start") == match["start"]
            and marker.get("host") == socket.gethostname())
    return ours and process_gone(int(match["pid"]), match["start"])


def remove_stale(parent: Path) -> list[Path]:
    """Remove the abandoned staging folders in ``parent`` (see the module docstring).

    Returns:
        The folders removed.
    """
    removed: list[Path] = []
    try:
        entries = list(parent.iterdir())
    except OSError:
        return removed
    for path in entries:
        if path.name.startswith(".") and _is_stale(path):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed
