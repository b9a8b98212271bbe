"""Adding files to a finished run folder, which stays a valid gtctlc run folder.

:func:`adding_to_run_folder` is how ``gtctlc animate RUN_FOLDER --video`` writes into a
folder that ``gtctlc run`` finished:

1. The folder must be provably a gtctlc run folder
   (:func:`~gtctlc.output.runfolder.run_folder_problem`), else a one-line
   :class:`~gtctlc.errors.RunFolderError`; a file it would add that exists already is
   one too, unless ``force`` (the folder's own files are gtctlc's to replace).
2. The new files are written into a staging folder beside the run folder (the same
   ``.<name>.partial-…`` folders and markers as a run's, :mod:`gtctlc.output.staging`,
   so a killed command's leftovers are removed by the next one), never into it; a run
   folder that is a mount point (a bind mount, a container volume, which nothing can be
   renamed into from outside: ``EXDEV``) gets its staging folder inside itself, hidden
   and left out of the checks, as ``run --force`` does (:mod:`gtctlc.output.mounts`).
3. When all are written: with SIGINT, SIGTERM and SIGHUP held back, the new manifest
   (the old one's entries, the new files' sizes and SHA-256 added) is renamed over
   ``manifest.json``, then each file into place. Any failure or interrupt before that
   removes the staging folder and leaves the run folder as it was; an ``OSError`` of a
   full disk or a read-only file system becomes a one-line RunFolderError.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import signal
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from gtctlc.errors import GtctlcError, RunFolderError
from gtctlc.output.mounts import is_mount_point
from gtctlc.output.runfolder import MANIFEST, run_folder_problem
from gtctlc.output.staging import mark, remove_stale, stage_name

__all__ = ["adding_to_run_folder"]

_HELD = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
_STORAGE = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO,
            errno.EFBIG}


def _checked(folder: Path, names: Sequence[str], force: bool, ignore: Sequence[str] = ()
             ) -> Path:
    """The run folder's real path, after the checks of step 1 (top-level entries named in
    ``ignore`` left out: a staging folder inside it)."""
    problem = run_folder_problem(folder, ignore)
    if problem is not None:
        raise RunFolderError(f"cannot add to {str(folder)!r}: {problem}")
    there = [name for name in names if (folder / name).exists()]
    if there and not force:
        more = f" and {len(there) - 1} more" if len(there) > 1 else ""
        raise RunFolderError(f"run folder {str(folder)!r} already has {there[0]}{more}; pass "
                             "--force to replace")
    return folder.resolve()


def _entry(path: Path, rel: str) -> dict:
    return {"path": rel, "size": path.stat().st_size,
            "sha256": hashlib.sha256(path.read_bytes()).hexdigest()}


def _commit(folder: Path, staging: Path, names: Sequence[str]) -> None:
    """Steps 3: the new manifest, then the files, with the signals of _HELD held back."""
    manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    new = {name: _entry(staging / name, name) for name in names}
    kept = [a for a in manifest.get("artefacts", []) if a["path"] not in new]
    manifest["artefacts"] = sorted(kept + list(new.values()), key=lambda a: a["path"])
    (staging / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n")
    for name in names:
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        os.replace(staging / MANIFEST, folder / MANIFEST)
        for name in names:
            os.replace(staging / name, folder / name)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextmanager
def adding_to_run_folder(folder: str | Path, names: Sequence[str], *,
                         force: bool = False) -> Iterator[Path]:
    """Yield a staging folder in which to write ``names`` (paths relative to the run
    folder, e.g. ``videos/step.mp4``); on success they join the run folder and its
    manifest (see the module docstring).

    Raises:
        RunFolderError: not a gtctlc run folder, a file exists (without ``force``), a
            name not written, or the disk is full or read-only.
    """
    shown, path = str(folder), Path(folder).expanduser()
    inside = path.is_dir() and is_mount_point(path)  # staged inside: renames stay in it
    stale = remove_stale(path) if inside else []
    real = _checked(path, names, force)
    for old in [*remove_stale(real.parent), *stale]:
        print(f"gtctlc: removed {str(old)!r}, the staging folder of a run that was killed",
              file=sys.stderr)
    staging = stage_name(real, parent=real if inside else None)
    try:
        os.mkdir(staging)
        mark(staging, real)
        yield staging
        missing = [name for name in names if not (staging / name).is_file()]
        if missing:
            raise RunFolderError(f"{missing[0]} was not written; {shown!r} is unchanged")
        _checked(real, [], force, (staging.name,))  # again: it may have changed meanwhile
        _commit(real, staging, names)
    except OSError as exc:
        if isinstance(exc, GtctlcError) or exc.errno not in _STORAGE:
            raise
        raise RunFolderError(f"cannot add to run folder {shown!r}: {exc.strerror}; it is "
                             "unchanged") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)
