"""rename_noreplace: into place only if nothing is there, whichever way it is done."""

from __future__ import annotations

import threading

import pytest

from gtctlc.output.rename import rename_checked, rename_noreplace


@pytest.mark.parametrize("rename", [rename_noreplace, rename_checked], ids=["renameat2",
                                                                             "fallback"])
@pytest.mark.parametrize("target", ["run folder", "file", "empty folder"])
def test_an_existing_target_is_never_replaced(tmp_path, rename, target):
    src = tmp_path / "new"
    src.mkdir()
    (src / "manifest.json").write_text("new")
    dst = tmp_path / "dest"
    if target == "run folder":
        dst.mkdir()
        (dst / "manifest.json").write_text("old")
    elif target == "file":
        dst.write_text("old")
    else:
        dst.mkdir()
    with pytest.raises(FileExistsError):
        rename(src, dst)
    assert (src / "manifest.json").read_text() == "new"
    if target != "empty folder":
        assert (dst / "manifest.json" if dst.is_dir() else dst).read_text() == "old"


@pytest.mark.parametrize("rename", [rename_noreplace, rename_checked])
def test_a_free_target_is_renamed(tmp_path, rename):
    src = tmp_path / "new"
    src.mkdir()
    (src / "a").write_text("x")
    rename(src, tmp_path / "dest")
    assert (tmp_path / "dest" / "a").read_text() == "x" and not src.exists()


def test_of_many_racing_renames_exactly_one_wins(tmp_path):
    sources = []
    for i in range(16):
        src = tmp_path / f"s{i}"
        src.mkdir()
        (src / "who").write_text(str(i))
        sources.append(src)
    barrier, won, lost = threading.Barrier(len(sources)), [], []

    def race(src):
        barrier.wait()
        try:
            rename_noreplace(src, tmp_path / "dest")
            won.append(src.name)
        except FileExistsError:
            lost.append(src.name)

    threads = [threading.Thread(target=race, args=(s,)) for s in sources]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(won) == 1 and len(lost) == 15
    assert (tmp_path / "dest" / "who").read_text() == won[0].removeprefix("s")


def test_linux_uses_the_kernels_primitive():
    import sys

    from gtctlc.output.rename import _renameat2

    if sys.platform.startswith("linux"):
        assert _renameat2() is not None
