"""Rename a finished folder into place only if nothing is there at that moment.

On Linux, :func:`rename_noreplace` is ``renameat2(..., RENAME_NOREPLACE)`` (glibc 2.28+,
called through ctypes): the kernel checks and renames in one step, so of two runs that
finish at once into one folder, exactly one succeeds. Where that call is missing or the
file system does not support it, a plain ``rename`` follows a check; it still never
replaces another run's folder, because POSIX ``rename`` refuses to replace a non-empty
directory (``ENOTEMPTY``/``EEXIST``) or a file with a directory (``ENOTDIR``), and a run
folder is never empty (it holds its manifest). Only an empty directory created in the
instant between the check and the rename could be replaced; it holds nothing.
"""

from __future__ import annotations

import ctypes
import errno
import os
import sys
from functools import cache
from pathlib import Path

__all__ = ["rename_checked", "rename_noreplace"]

_AT_FDCWD = -100
_RENAME_NOREPLACE = 1
#: errno values of renameat2 meaning "not here": use the portable fallback.
_UNSUPPORTED = {errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP}
#: errno values of rename meaning "the target is there".
_TAKEN = {errno.EEXIST, errno.ENOTEMPTY, errno.ENOTDIR, errno.EISDIR}


@cache
def _renameat2():
    if not sys.platform.startswith("linux"):
        return None
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    return fn


def _taken(dst: Path) -> FileExistsError:
    return FileExistsError(errno.EEXIST, os.strerror(errno.EEXIST), str(dst))


def rename_noreplace(src: Path, dst: Path) -> None:
    """Rename ``src`` to ``dst`` unless ``dst`` exists (see the module docstring).

    Raises:
        FileExistsError: ``dst`` exists; nothing was renamed.
        OSError: any other failure of the rename.
    """
    fn = _renameat2()
    if fn is not None:
        if fn(_AT_FDCWD, os.fsencode(src), _AT_FDCWD, os.fsencode(dst), _RENAME_NOREPLACE) == 0:
            return
        code = ctypes.get_errno()
        if code == errno.EEXIST:
            raise _taken(dst)
        if code not in _UNSUPPORTED:
            raise OSError(code, os.strerror(code), str(src), None, str(dst))
    rename_checked(src, dst)


def rename_checked(src: Path, dst: Path) -> None:
    """The portable fallback: check, then ``os.rename`` (which refuses to replace content)."""
    if os.path.lexists(dst):
        raise _taken(dst)
    try:
        os.rename(src, dst)
    except OSError as exc:
        if exc.errno in _TAKEN and os.path.lexists(dst):
            raise _taken(dst) from None
        raise
