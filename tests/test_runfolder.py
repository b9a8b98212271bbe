"""Run folders: complete or absent, never overwritten without --force."""

from __future__ import annotations

import json

import pytest

from gtctlc.cli import main
from gtctlc.errors import RunFolderError
from gtctlc.output.runfolder import MANIFEST, staged_run_folder


def test_a_failed_run_leaves_nothing_that_looks_complete(tmp_path):
    dest = tmp_path / "run"
    with pytest.raises(RuntimeError, match="boom"):
        with staged_run_folder(dest) as folder:
            (folder / "metrics.json").write_text("[]")
            raise RuntimeError("boom")
    assert not dest.exists()
    assert list(tmp_path.iterdir()) == []


def test_interrupt_mid_suite_leaves_no_folder(tmp_path, monkeypatch, capsys):
    """A run that raises mid-suite (here: Ctrl-C during the 3rd batch of simulations)
    leaves nothing."""
    import gtctlc.study.experiment as experiments

    real = experiments.simulate_batch
    calls = {"n": 0}

    def flaky(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(experiments, "simulate_batch", flaky)
    out = tmp_path / "run"
    status = main(["run", "--out", str(out), "--duration", "0.1", "--quiet",
                   "--no-animations", "--no-figures"])
    assert status == 130 and calls["n"] == 3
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


def test_manifest_lists_every_file_with_size(tmp_path):
    dest = tmp_path / "run"
    with staged_run_folder(dest, manifest_extra={"seed": 7}) as folder:
        (folder / "a.txt").write_text("hello")
        (folder / "sub").mkdir()
        (folder / "sub" / "b.bin").write_bytes(b"\0" * 10)
    manifest = json.loads((dest / MANIFEST).read_text())
    assert manifest["seed"] == 7
    assert {(a["path"], a["size"]) for a in manifest["artefacts"]} == {
        ("a.txt", 5), ("sub/b.bin", 10)}


def test_one_default_name_and_one_existence_check(tmp_path):
    from gtctlc.output.runfolder import check_free, default_run_folder

    path = default_run_folder("paper", "-sweep")
    assert path.parent.name == "runs" and path.name.endswith("-paper-sweep")
    check_free(tmp_path / "new")  # absent: fine
    with pytest.raises(RunFolderError, match=r"config file '.*' already exists; pass --force"):
        check_free(tmp_path, what="config file")
    check_free(tmp_path, force=True)
