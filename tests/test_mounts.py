"""Mount points (gtctlc.output.mounts): found in mountinfo, their contents swapped by renames."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from gtctlc.output.mounts import is_mount_point, replace_contents
from gtctlc.output.staging import MARKER, mark, stage_name


@pytest.mark.skipif(not Path("/proc/self/mountinfo").exists(), reason="reads mountinfo")
def test_mount_points_are_those_mountinfo_lists(tmp_path):
    listed = {line.split(" ")[4] for line in Path("/proc/self/mountinfo").read_text().splitlines()}
    assert is_mount_point(Path("/")) and "/" in listed
    assert not is_mount_point(tmp_path)
    for point in sorted(listed)[:5]:
        if "\\" not in point:
            assert is_mount_point(Path(point))


def test_contents_are_swapped_with_the_manifest_moved_first_and_last(tmp_path, monkeypatch):
    dest = tmp_path / "mnt"
    dest.mkdir()
    for name, text in (("manifest.json", "old"), ("metrics.json", "old"), ("keep", "old")):
        (dest / name).write_text(text)
    staging = stage_name(dest, parent=dest)
    staging.mkdir()
    mark(staging, dest)
    for name in ("manifest.json", "metrics.json", "report.html"):
        (staging / name).write_text("new")
    moves: list[tuple[str, str]] = []
    real = os.rename

    def record(src, dst):
        moves.append((Path(src).name, Path(dst).parent.name))
        real(src, dst)

    monkeypatch.setattr(os, "rename", record)
    replace_contents(staging, dest, "manifest.json")
    assert sorted(p.name for p in dest.iterdir()) == ["manifest.json", "metrics.json",
                                                      "report.html"]
    assert all((dest / n).read_text() == "new" for n in ("manifest.json", "metrics.json"))
    assert moves[0][0] == "manifest.json" and moves[0][1].startswith(".mnt.replaced-")
    assert moves[-1] == ("manifest.json", "mnt")
    assert len(moves) == 6
    assert not list(dest.glob(f"**/{MARKER}"))
