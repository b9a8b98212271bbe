"""Run folders that appear only when complete, and never replace what gtctlc did not write.

:func:`staged_run_folder` is the one way ``run``, ``sweep`` and ``tune`` write a folder:

1. The destination is checked by :func:`check_free` (the one guard): an existing one is
   an error, unless ``force`` is given and it is provably a gtctlc run folder
   (:func:`run_folder_problem`: its ``manifest.json`` carries ``"gtctlc_run_folder": 1``
   and lists every file in it). ``--force`` never replaces the current directory, one
   of its parents, a file, a symbolic link, or a folder holding anything else. A path
   with a control character (a newline …) is refused.
2. Before any work, the parent folder is made and a staging folder created in it
   (:mod:`gtctlc.output.staging`), which proves the location writable: a read-only
   file system, a path under a file or a full disk is a one-line
   :class:`~gtctlc.errors.RunFolderError` before anything is simulated. Abandoned
   staging folders of killed runs in that parent are removed, with a line on stderr.
3. On success the manifest is written (every file with its size and SHA-256) and the
   staging folder renamed into place only if the destination does not exist at that
   moment (:func:`~gtctlc.output.rename.rename_noreplace`). If another run created it
   meanwhile, nothing is overwritten: this run's folder is kept beside it as
   ``<name>.conflict-<time>-<pid>`` and the error says so; so it is when ``--force``
   finds, at the end, that the old folder changed or cannot be renamed aside. A
   destination that is a mount point (a bind mount, a container volume) is staged
   inside itself and its contents replaced, never the mount
   (:mod:`gtctlc.output.mounts`).
4. On any failure or interrupt the staging folder is removed; an ``OSError`` from
   writing (``ENOSPC``, ``EROFS`` …) becomes a one-line RunFolderError.

Folders and files get the user's umask (``os.mkdir``, not ``tempfile.mkdtemp``).
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import sys
import time
from collections.abc import Callable, Collection, Iterator
from contextlib import contextmanager
from pathlib import Path

from gtctlc.errors import GtctlcError, RunFolderError
from gtctlc.output.mounts import is_mount_point, replace_contents
from gtctlc.output.rename import rename_noreplace
from gtctlc.output.staging import MARKER, mark, remove_stale, short_name, stage_name, unmark

__all__ = ["MANIFEST", "RUN_FOLDER_MARKER", "check_free", "default_run_folder",
           "run_folder_problem", "staged_run_folder", "write_manifest"]

MANIFEST = "manifest.json"
#: The manifest key that marks a folder as a gtctlc run folder (value 1).
RUN_FOLDER_MARKER = "gtctlc_run_folder"
#: Where run folders go by default, relative to the working directory.
RUNS = Path("runs")
#: errno values of a write that failed for want of space or permission.
_STORAGE = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO,
            errno.EFBIG, errno.ENOTDIR, errno.ENAMETOOLONG}

Proof = Callable[[Path], "str | None"]


def default_run_folder(name: str, suffix: str = "") -> Path:
    """``runs/<YYYYmmdd-HHMMSS>-<name><suffix>``: a new run folder's default path."""
    return RUNS / f"{time.strftime('%Y%m%d-%H%M%S')}-{name}{suffix}"


def _absolute(path: str | Path) -> Path:
    """The path made absolute through its parent's real path (the last part kept as is)."""
    p = Path(path).expanduser()
    if p.name in ("", ".", ".."):
        return p.resolve()
    return p.parent.resolve() / p.name


def _strays(folder: Path, listed: dict[str, int],
            ignore: Collection[str] = ()) -> tuple[list[str], list[str]]:
    """(files or links not in the manifest, files whose size differs from it), leaving out
    the top-level entries in ``ignore`` (this run's own staging folder)."""
    extra, changed = [], []
    for top, dirs, files in os.walk(folder):
        if top == str(folder):
            dirs[:] = [d for d in dirs if d not in ignore]
            files = [f for f in files if f not in ignore]
        for name in dirs + files:
            path = Path(top) / name
            rel = path.relative_to(folder).as_posix()
            if path.is_symlink():
                extra.append(rel)
            elif name in files and rel not in (MANIFEST, MARKER):
                if rel not in listed:
                    extra.append(rel)
                elif path.stat().st_size != listed[rel]:
                    changed.append(rel)
    return sorted(extra), sorted(changed)


def run_folder_problem(path: Path, ignore: Collection[str] = ()) -> str | None:
    """Why ``path`` is not provably a gtctlc run folder, or None when it is.

    It is one when its ``manifest.json`` carries the marker and lists every file in it,
    each with the size it has (the files' contents are not hashed); top-level entries
    named in ``ignore`` are left out.
    """
    if path.is_symlink():
        return "it is a symbolic link"
    if not path.is_dir():
        return "it is a file, not a gtctlc run folder" if path.exists() else "it is not a folder"
    try:
        manifest = json.loads((path / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return f"it has no {MANIFEST}, so it is not a gtctlc run folder"
    except (OSError, ValueError):
        return f"its {MANIFEST} cannot be read"
    if not isinstance(manifest, dict) or manifest.get(RUN_FOLDER_MARKER) != 1:
        return f"its {MANIFEST} does not mark it as a gtctlc run folder"
    try:
        listed = {a["path"]: int(a["size"]) for a in manifest.get("artefacts", [])}
    except (TypeError, KeyError, ValueError):
        return f"its {MANIFEST} does not list its files"
    extra, changed = _strays(path, listed, ignore)
    if extra:
        more = f" and {len(extra) - 3} more" if len(extra) > 3 else ""
        return f"it holds files gtctlc did not write ({', '.join(extra[:3])}{more})"
    if changed:
        return f"{changed[0]!r} changed since gtctlc wrote it"
    return None


def check_free(dest: str | Path, *, force: bool = False, what: str = "run folder",
               proof: Proof = run_folder_problem) -> None:
    """The one guard of an output path: absent, or replaceable with ``force``.

    Args:
        dest: The path as the user gave it.
        force: Replacing is asked for.
        what: Its name in messages (``"run folder"``, ``"config file"``).
        proof: Why the existing path is not gtctlc's to replace (None: it is).

    Raises:
        RunFolderError: it exists and force is False; or force would replace the current
            directory, a parent of it, or something the proof refuses.
    """
    odd = sorted({repr(c)[1:-1] for c in str(dest) if ord(c) < 32 or ord(c) == 127})
    if odd:
        raise RunFolderError(f"{what} {str(dest)!r}: the path holds control characters "
                             f"({', '.join(odd)}); expected a path without them")
    path = _absolute(dest)
    if not os.path.lexists(path):
        return
    if not force:
        raise RunFolderError(f"{what} {str(dest)!r} already exists; pass --force to replace it")
    cwd, real = Path.cwd().resolve(), path.resolve()
    problem = ("it is the current directory" if real == cwd else
               "it is a parent of the current directory" if real in cwd.parents else
               proof(path))
    if problem is not None:
        raise RunFolderError(f"--force will not replace {what} {str(dest)!r}: {problem}")


def write_manifest(folder: Path, extra: dict | None = None) -> Path:
    """List every file below folder with its relative path, size [bytes] and SHA-256."""
    entries = []
    for p in sorted(folder.rglob("*")):
        if p.is_file() and p.name not in (MANIFEST, MARKER):
            entries.append({
                "path": p.relative_to(folder).as_posix(),
                "size": p.stat().st_size,
                "sha256": hashlib.sha256(p.read_bytes()).hexdigest(),
            })
    path = folder / MANIFEST
    path.write_text(json.dumps({**(extra or {}), "artefacts": entries}, indent=1) + "\n")
    return path


def _prepare(dest: Path, shown: str, what: str, inside: bool) -> Path:
    """Make dest's parent, remove abandoned staging folders there, create the staging
    (inside dest when it is a mount point whose contents are replaced)."""
    for folder in (dest.parent, *dest.parent.parents):
        if os.path.lexists(folder):
            if not folder.is_dir():
                raise RunFolderError(f"cannot create {what} {shown!r}: {str(folder)!r} is a "
                                     "file, not a folder")
            break
    staging = stage_name(dest, parent=dest if inside else None)
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        for old in [*remove_stale(dest.parent), *(remove_stale(dest) if inside else [])]:
            print(f"gtctlc: removed {str(old)!r}, the staging folder of a run that was "
                  "killed", file=sys.stderr)
        os.mkdir(staging)
        mark(staging, dest)
    except OSError as exc:
        shutil.rmtree(staging, ignore_errors=True)
        raise RunFolderError(f"cannot write {what} {shown!r}: {exc.strerror} "
                             f"({exc.filename or dest.parent})") from None
    return staging


def _keep(staging: Path, dest: Path, where: Path) -> Path:
    """This run's finished folder kept in ``where`` as ``<name>.conflict-<time>-<pid>``."""
    kept = where / (f"{short_name(dest.name)}.conflict-{time.strftime('%Y%m%d-%H%M%S')}-"
                    f"{os.getpid()}")
    rename_noreplace(staging, kept)
    unmark(kept)
    return kept


def _commit(staging: Path, dest: Path, force: bool, shown: str, what: str,
            inside: bool) -> None:
    """Rename the finished staging folder into place (see the module docstring), or, for
    a mount point, replace its contents (:mod:`gtctlc.output.mounts`)."""
    aside = None
    if force and os.path.lexists(dest):
        # again: it may have changed since the start
        problem = run_folder_problem(dest, ignore=(staging.name,) if inside else ())
        if problem is not None:
            kept = _keep(staging, dest, dest if inside else dest.parent)
            raise RunFolderError(f"--force will not replace {what} {shown!r}: {problem}; "
                                 f"this run's results are in {str(kept)!r}")
        if inside:
            replace_contents(staging, dest, MANIFEST)
            return
        aside = stage_name(dest, "replaced")
        try:
            rename_noreplace(dest, aside)
        except OSError as exc:  # EBUSY: a mount point /proc did not show, …
            kept = _keep(staging, dest, dest.parent)
            raise RunFolderError(f"--force cannot replace {what} {shown!r}: {exc.strerror}; "
                                 f"this run's results are in {str(kept)!r}") from None
        mark(aside, dest)
    try:
        rename_noreplace(staging, dest)
        unmark(dest)
    except FileExistsError:
        kept = _keep(staging, dest, dest.parent)
        raise RunFolderError(f"{what} {shown!r} was created by another run while this one "
                             f"ran; nothing was overwritten, and this run's results are in "
                             f"{str(kept)!r}") from None
    finally:
        if aside is not None:
            shutil.rmtree(aside, ignore_errors=True)


def _storage_error(exc: BaseException, staging: Path) -> OSError | None:
    if not isinstance(exc, OSError) or isinstance(exc, GtctlcError):
        return None
    name = str(exc.filename or "")
    return exc if exc.errno in _STORAGE or name.startswith(str(staging)) else None


@contextmanager
def staged_run_folder(dest: str | Path, *, force: bool = False, command: str = "python",
                      manifest_extra: dict | None = None,
                      what: str = "run folder") -> Iterator[Path]:
    """Yield a staging folder; on success write the manifest and move it to ``dest``.

    Args:
        dest: The final run folder.
        force: Replace an existing gtctlc run folder at ``dest`` (only at the very end).
        command: What wrote it (``"run"``, ``"sweep"``, ``"tune"``; ``"python"`` for the
            API), recorded in the manifest beside the marker.
        manifest_extra: Extra top-level keys for ``manifest.json``, read when the folder
            is complete (the caller may fill it in meanwhile).
        what: The folder's name in messages.

    Raises:
        RunFolderError: dest exists (without force) or is not replaceable, its location
            cannot be written (checked before the block runs), writing failed, or
            another run created dest meanwhile (see the module docstring).
    """
    shown = str(dest)
    check_free(dest, force=force, what=what)
    final = _absolute(dest)
    inside = force and final.is_dir() and not final.is_symlink() and is_mount_point(final)
    staging = _prepare(final, shown, what, inside)
    try:
        yield staging
        write_manifest(staging, {RUN_FOLDER_MARKER: 1, "command": command,
                                 **(manifest_extra or {})})
        _commit(staging, final, force, shown, what, inside)
    except BaseException as exc:
        shutil.rmtree(staging, ignore_errors=True)
        failed = _storage_error(exc, staging)
        if failed is None:
            raise
        where = str(failed.filename or "").removeprefix(str(staging)).lstrip("/")
        raise RunFolderError(f"cannot write {what} {shown!r}: {failed.strerror}"
                             f"{f' ({where})' if where else ''}; nothing was left "
                             "behind") from None
