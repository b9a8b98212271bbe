"""Run folders that appear only when complete.

A run writes into a hidden staging folder next to its destination
(``.<name>.partial-<random>``) and renames it into place only after every artefact and
the manifest are written, so an interrupted or failed run never leaves a folder that
looks finished. An existing destination is an error unless ``force`` is given, in which
case it is replaced only at the very end.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from gtctlc.errors import RunFolderError

__all__ = ["MANIFEST", "check_free", "default_run_folder", "staged_run_folder",
           "write_manifest"]

MANIFEST = "manifest.json"
#: Where run folders go by default, relative to the working directory.
RUNS = Path("runs")


def default_run_folder(name: str, suffix: str = "") -> Path:
    """``runs/<YYYYmmdd-HHMMSS>-<name><suffix>``: a new run folder's default path."""
    return RUNS / f"{time.strftime('%Y%m%d-%H%M%S')}-{name}{suffix}"


def check_free(dest: str | Path, *, force: bool = False, what: str = "run folder") -> None:
    """Refuse an existing destination unless ``force`` is given.

    Raises:
        RunFolderError: ``"<what> '<dest>' already exists; pass --force to replace it"``.
    """
    if Path(dest).exists() and not force:
        raise RunFolderError(f"{what} {str(dest)!r} already exists; pass --force to replace it")


def write_manifest(folder: Path, extra: dict | None = None) -> Path:
    """List every file below folder with its relative path, size [bytes] and SHA-256."""
    entries = []
    for p in sorted(folder.rglob("*")):
        if p.is_file() and p.name != MANIFEST:
            entries.append({
                "path": p.relative_to(folder).as_posix(),
                "size": p.stat().st_size,
                "sha256": hashlib.sha256(p.read_bytes()).hexdigest(),
            })
    path = folder / MANIFEST
    path.write_text(json.dumps({**(extra or {}), "artefacts": entries}, indent=1) + "\n")
    return path


@contextmanager
def staged_run_folder(dest: str | Path, *, force: bool = False,
                      manifest_extra: dict | None = None) -> Iterator[Path]:
    """Yield a staging folder; on success write the manifest and move it to ``dest``.

    Args:
        dest: The final run folder.
        force: Replace an existing ``dest`` (only once the new run is complete).
        manifest_extra: Extra top-level keys for ``manifest.json``.

    Raises:
        RunFolderError: dest exists and force is False (checked before any work).
    """
    dest = Path(dest).expanduser().resolve()
    check_free(dest, force=force)
    dest.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{dest.name}.partial-", dir=dest.parent))
    try:
        yield staging
        write_manifest(staging, manifest_extra)
        if dest.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{dest.name}.old-", dir=dest.parent))
            os.replace(dest, old / dest.name)
            os.replace(staging, dest)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(staging, dest)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
