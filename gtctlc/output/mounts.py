"""A run folder that is a mount point: ``--force`` replaces its contents, never the mount.

A bind mount or a container volume cannot be renamed (``EBUSY``), and nothing can be
renamed into it from another mount (``EXDEV``, even from the same disk). So when the
destination is a mount point (:func:`is_mount_point`, from ``/proc/self/mountinfo``:
``os.path.ismount`` misses a bind mount of a folder on the same file system), the run
is staged inside it, and :func:`replace_contents` swaps the contents by renames within
the mount: the old entries move into a hidden ``replaced`` folder (its ``manifest.json``
first, so that from then on the folder is not a finished run folder), the new ones move
in (the new ``manifest.json`` last), and both hidden folders are removed. A crash in
between leaves the old contents and the new ones each in a marked hidden folder inside
the mount, and the mount without a manifest, which ``--force`` then refuses to touch:
nothing is lost, nothing looks complete.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from gtctlc.output.staging import MARKER, mark, stage_name

__all__ = ["is_mount_point", "replace_contents"]


def _unescape(field: str) -> str:
    """A mountinfo path: spaces, tabs, newlines and backslashes are octal escapes."""
    for code, char in (("\\040", " "), ("\\011", "\t"), ("\\012", "\n"), ("\\134", "\\")):
        field = field.replace(code, char)
    return field


def is_mount_point(path: Path) -> bool:
    """Whether ``path`` (resolved) is where a file system or a bind mount is mounted."""
    real = os.path.realpath(path)
    try:
        with open("/proc/self/mountinfo", encoding="utf-8", errors="surrogateescape") as f:
            return any(_unescape(line.split(" ")[4]) == real for line in f
                       if line.count(" ") >= 4)
    except OSError:  # no /proc (not Linux): a mount of another device at least
        return os.path.ismount(real)


def replace_contents(staging: Path, dest: Path, manifest: str) -> None:
    """Replace ``dest``'s contents with ``staging``'s (both in the same mount; ``staging``
    inside ``dest``), as the module docstring says; ``staging`` is removed."""
    aside = stage_name(dest, "replaced", parent=dest)
    os.mkdir(aside)
    mark(aside, dest)
    old = [n for n in os.listdir(dest) if n not in (staging.name, aside.name)]
    for name in sorted(old, key=lambda n: n != manifest):  # the manifest first
        os.rename(dest / name, aside / name)
    new = [n for n in os.listdir(staging) if n != MARKER]
    for name in sorted(new, key=lambda n: n == manifest):  # the manifest last
        os.rename(staging / name, dest / name)
    shutil.rmtree(staging, ignore_errors=True)
    shutil.rmtree(aside, ignore_errors=True)
