"""Run folders: complete or absent, never overwritten without --force."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from gtctlc.cli import main
from gtctlc.errors import RunFolderError
from gtctlc.output.runfolder import (
    MANIFEST,
    check_free,
    default_run_folder,
    run_folder_problem,
    staged_run_folder,
)


def test_a_failed_run_leaves_nothing_that_looks_complete(tmp_path):
    dest = tmp_path / "run"
    with pytest.raises(RuntimeError, match="boom"):
        with staged_run_folder(dest) as folder:
            (folder / "metrics.json").write_text("[]")
            raise RuntimeError("boom")
    assert not dest.exists()
    assert list(tmp_path.iterdir()) == []


def test_interrupt_mid_suite_leaves_no_folder(tmp_path, monkeypatch, capsys):
    """A run that raises mid-suite (here: Ctrl-C during the suite's batch of every
    controller's runs, after the signal run, or without it when this process has its
    power already) leaves nothing."""
    import gtctlc.study.experiment as experiments

    real = experiments.simulate_batch
    calls = {"n": 0, "interrupted": 0}

    def flaky(plants, controllers, *args, **kwargs):
        calls["n"] += 1
        if len(controllers) > 1:  # the mixed batch (the signal run is one member)
            calls["interrupted"] += 1
            raise KeyboardInterrupt
        return real(plants, controllers, *args, **kwargs)

    monkeypatch.setattr(experiments, "simulate_batch", flaky)
    out = tmp_path / "run"
    status = main(["run", "--out", str(out), "--duration", "0.1", "--quiet",
                   "--no-animations", "--no-figures"])
    assert status == 130 and calls["interrupted"] == 1 and calls["n"] <= 2
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_failure_while_writing_artefacts_leaves_no_folder(tmp_path, monkeypatch):
    import gtctlc.output.writer as writer

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(writer, "write_figures", broken)
    out = tmp_path / "run"
    with pytest.raises(OSError, match="disk full"):
        main(["run", "--out", str(out), "--duration", "0.05", "--quiet", "--no-animations",
              "--controllers", "CTC"])
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_second_run_does_not_overwrite_the_first(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["run", "--out", str(out), "--duration", "0.05", "--quiet", "--no-animations",
            "--no-figures", "--controllers", "CTC,SMC"]
    assert main(args) == 0
    first = (out / MANIFEST).read_text()
    assert main(args) == 2
    assert "already exists" in capsys.readouterr().err
    assert (out / MANIFEST).read_text() == first
    assert main([*args, "--force"]) == 0
    assert json.loads((out / MANIFEST).read_text())["artefacts"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_existing_destination_is_refused_before_any_work(tmp_path):
    (tmp_path / "run").mkdir()
    with pytest.raises(RunFolderError, match="already exists"):
        with staged_run_folder(tmp_path / "run"):
            pytest.fail("must not get here")


def test_manifest_lists_every_file_with_size_and_marks_the_folder(tmp_path):
    import hashlib

    dest = tmp_path / "run"
    with staged_run_folder(dest, command="sweep", manifest_extra={"seed": 7}) as folder:
        (folder / "a.txt").write_text("hello")
        (folder / "sub").mkdir()
        (folder / "sub" / "b.bin").write_bytes(b"\0" * 10)
    manifest = json.loads((dest / MANIFEST).read_text())
    assert manifest["seed"] == 7
    assert manifest["gtctlc_run_folder"] == 1 and manifest["command"] == "sweep"
    assert {(a["path"], a["size"], a["sha256"]) for a in manifest["artefacts"]} == {
        ("a.txt", 5, hashlib.sha256(b"hello").hexdigest()),
        ("sub/b.bin", 10, hashlib.sha256(b"\0" * 10).hexdigest())}
    assert sorted(p.name for p in dest.iterdir()) == ["a.txt", MANIFEST, "sub"]  # no marker


def test_one_default_name_and_one_existence_check(tmp_path):
    path = default_run_folder("paper", "-sweep")
    assert path.parent.name == "runs" and path.name.endswith("-paper-sweep")
    check_free(tmp_path / "new")  # absent: fine
    with pytest.raises(RunFolderError, match=r"config file '.*' already exists; pass --force"):
        check_free(tmp_path, what="config file")
    with pytest.raises(RunFolderError, match=r"--force will not replace run folder '.*': it "
                                             r"has no manifest.json"):
        check_free(tmp_path, force=True)


def _run_folder(path, files=None, force=False):
    with staged_run_folder(path, force=force) as folder:
        for name, text in (files or {"metrics.json": "[]", "figures/a.svg": "<svg/>"}).items():
            (folder / name).parent.mkdir(parents=True, exist_ok=True)
            (folder / name).write_text(text)
    return path


def _legacy(path):
    _run_folder(path)
    manifest = json.loads((path / MANIFEST).read_text())
    del manifest["gtctlc_run_folder"]
    (path / MANIFEST).write_text(json.dumps(manifest))
    return path


# (what is at DEST, how to make it, the refusal, or None when --force may replace it)
FORCE_TARGETS = [
    ("a folder holding src/main.py", lambda d: (d / "src").mkdir(parents=True)
     or (d / "src" / "main.py").write_text("print(1)"), r"it has no manifest.json"),
    ("a plain file", lambda d: d.write_text("notes"), r"it is a file, not a gtctlc run folder"),
    ("an empty folder", lambda d: d.mkdir(), r"it has no manifest.json"),
    ("a symbolic link to a run folder", lambda d: d.symlink_to(_run_folder(d.parent / "real")),
     r"it is a symbolic link"),
    ("a manifest without the marker", _legacy,
     r"its manifest.json does not mark it as a gtctlc run folder"),
    ("a manifest that is not JSON", lambda d: d.mkdir() or (d / MANIFEST).write_text("{"),
     r"its manifest.json cannot be read"),
    ("a run folder with a file added", lambda d: (_run_folder(d) / "notes.txt").write_text("x"),
     r"it holds files gtctlc did not write \(notes.txt\)"),
    ("a run folder with a folder added", lambda d: (_run_folder(d) / "mine").mkdir()
     or (d / "mine" / "a.py").write_text("x"),
     r"it holds files gtctlc did not write \(mine/a.py\)"),
    ("a run folder with a file changed", lambda d: (_run_folder(d) / "metrics.json")
     .write_text("[1, 2]"), r"'metrics.json' changed since gtctlc wrote it"),
    ("a run folder", _run_folder, None),
    ("a run folder with a file deleted", lambda d: (_run_folder(d) / "figures" / "a.svg")
     .unlink(), None),
]


@pytest.mark.parametrize("what, make, refusal", FORCE_TARGETS, ids=[t[0] for t in FORCE_TARGETS])
def test_force_replaces_only_a_gtctlc_run_folder(tmp_path, what, make, refusal):
    dest = tmp_path / "dest"
    make(dest)
    before = sorted((p.relative_to(tmp_path), p.is_dir() or p.read_bytes())
                    for p in tmp_path.rglob("*"))
    if refusal is None:
        _run_folder(dest, {"new.txt": "new"}, force=True)
        assert sorted(p.name for p in dest.iterdir()) == [MANIFEST, "new.txt"]
        assert sorted(p.name for p in tmp_path.iterdir()) == ["dest"]  # nothing aside
        return
    with pytest.raises(RunFolderError, match=f"--force will not replace run folder '.*dest': "
                                             f"{refusal}"):
        with staged_run_folder(dest, force=True):
            pytest.fail("refused before any work")
    after = sorted((p.relative_to(tmp_path), p.is_dir() or p.read_bytes())
                   for p in tmp_path.rglob("*"))
    assert after == before


@pytest.mark.parametrize("dest, where, match", [
    (".", "inside", r"it is the current directory"),
    ("..", "inside", r"it is a parent of the current directory"),
    ("..", "run folder inside", r"it is a parent of the current directory"),
    (".", "run folder", r"it is the current directory"),  # even a real run folder
])
def test_force_never_replaces_the_working_directory_or_its_parents(tmp_path, monkeypatch, dest,
                                                                    where, match):
    cwd = tmp_path / "inside"
    if where.startswith("run folder"):
        _run_folder(tmp_path / "run folder")
        cwd = tmp_path / where
    cwd.mkdir(exist_ok=True)
    monkeypatch.chdir(cwd)
    with pytest.raises(RunFolderError, match=match):
        check_free(dest, force=True)


def test_folders_and_files_get_the_users_umask(tmp_path):
    import os
    import stat

    for umask, folder_mode, file_mode in ((0o022, 0o755, 0o644), (0o002, 0o775, 0o664),
                                         (0o077, 0o700, 0o600)):
        old = os.umask(umask)
        try:
            dest = _run_folder(tmp_path / f"run{umask:o}")
        finally:
            os.umask(old)
        assert stat.S_IMODE(dest.stat().st_mode) == folder_mode
        assert stat.S_IMODE((dest / "figures").stat().st_mode) == folder_mode
        assert stat.S_IMODE((dest / MANIFEST).stat().st_mode) == file_mode
        assert stat.S_IMODE((dest / "metrics.json").stat().st_mode) == file_mode


def test_disk_full_while_writing_is_one_error_and_leaves_nothing(tmp_path):
    import errno

    with pytest.raises(RunFolderError, match=r"cannot write run folder '.*run': No space left "
                                             r"on device \(traces/x.npz\); nothing was left "
                                             r"behind$"):
        with staged_run_folder(tmp_path / "run") as folder:
            (folder / "metrics.json").write_text("[]")
            raise OSError(errno.ENOSPC, "No space left on device",
                          str(folder / "traces" / "x.npz"))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("code, text", [(30, "Read-only file system"), (13, "Permission denied"),
                                        (28, "No space left on device")])
def test_an_unwritable_location_is_refused_before_the_block_runs(tmp_path, monkeypatch, code,
                                                                 text):
    import os

    real = os.mkdir

    def refuse(path, *args, **kwargs):
        if ".partial-" in str(path):
            raise OSError(code, text, str(path))
        return real(path, *args, **kwargs)

    monkeypatch.setattr(os, "mkdir", refuse)
    with pytest.raises(RunFolderError, match=f"cannot write run folder '.*run': {text}"):
        with staged_run_folder(tmp_path / "run"):
            pytest.fail("must not get here")
    assert list(tmp_path.iterdir()) == []


def test_a_path_under_a_file_is_refused(tmp_path):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(RunFolderError, match=r"cannot create run folder '.*afile/a/run': "
                                             r"'.*afile' is a file, not a folder"):
        with staged_run_folder(tmp_path / "afile" / "a" / "run"):
            pytest.fail("must not get here")


def test_a_folder_created_meanwhile_is_kept_and_ours_set_beside_it(tmp_path):
    dest = tmp_path / "run"
    with pytest.raises(RunFolderError, match=r"run folder '.*run' was created by another run "
                                             r"while this one ran; nothing was overwritten, and "
                                             r"this run's results are in '(.*run.conflict-.*)'"
                       ) as info:
        with staged_run_folder(dest) as folder:
            (folder / "mine.txt").write_text("mine")
            _run_folder(dest, {"theirs.txt": "theirs"})  # another run finishes first
    assert (dest / "theirs.txt").read_text() == "theirs" and not (dest / "mine.txt").exists()
    kept = Path(re.search(r"results are in '(.*)'", str(info.value))[1])
    assert (kept / "mine.txt").read_text() == "mine"
    assert run_folder_problem(kept) is None and run_folder_problem(dest) is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", kept.name]


def test_force_checks_again_at_the_end(tmp_path):
    """A file added to the old folder while the new run ran: not replaced after all, and
    the new run's folder is kept beside it (issue 24: new results are never lost)."""
    dest = _run_folder(tmp_path / "run", {"old.txt": "old"})
    with pytest.raises(RunFolderError, match=r"holds files gtctlc did not write \(notes.txt\); "
                                             r"this run's results are in '.*run.conflict-"):
        with staged_run_folder(dest, force=True) as folder:
            (folder / "new.txt").write_text("new")
            (dest / "notes.txt").write_text("the user's")
    assert sorted(p.name for p in dest.iterdir()) == [MANIFEST, "notes.txt", "old.txt"]
    run, kept = sorted(tmp_path.iterdir())
    assert run == dest and kept.name.startswith("run.conflict-")
    assert run_folder_problem(kept) is None and (kept / "new.txt").read_text() == "new"


def test_a_killed_runs_staging_is_removed_by_the_next_run_with_a_line(tmp_path, capsys):
    import subprocess
    import sys

    from gtctlc.output.staging import MARKER, process_start

    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    start = process_start(child.pid)
    child.kill()
    child.wait()
    stale = tmp_path / f".old.partial-{child.pid}-{start}-0"
    stale.mkdir()
    (stale / "traces.npz").write_bytes(b"\0" * 100)
    (stale / MARKER).write_text(json.dumps({"gtctlc_staging": 1, "dest": "old",
                                            "pid": child.pid, "start": start,
                                            "host": __import__("socket").gethostname()}))
    _run_folder(tmp_path / "new")
    err = capsys.readouterr().err
    assert err == (f"gtctlc: removed {str(stale)!r}, the staging folder of a run that was "
                   "killed\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new"]
