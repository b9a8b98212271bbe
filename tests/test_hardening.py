"""The probes of issue 24 (hardening), one test or one table row each.

Each docstring (or row id) says what the issue saw on main; each test checks what must
hold now: a clear line and exit 2 for bad input, nothing lost, nothing written outside
the output folder, nothing a spreadsheet or a Markdown viewer would run. The CLI runs
in-process through ``main`` where it can, in real processes where a console, a signal
or a file descriptor is the fault.
"""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path

import pytest

from gtctlc.robot import shipped_urdf

from conftest import cli, one_error

SHORT = ["--duration", "0.05", "--quiet", "--no-animations", "--no-figures",
         "--controllers", "CTC"]



@pytest.fixture(autouse=True)
def _in_tmp_path(tmp_path, monkeypatch):
    """Every probe runs in its own empty folder (relative paths land there)."""
    monkeypatch.chdir(tmp_path)


def paper_text() -> str:
    from gtctlc.config import shipped_config

    return shipped_config("paper").read_text()


def user_arm(tmp_path: Path, urdf_edits: dict[str, str] | None = None,
             config_edits: dict[str, str] | None = None) -> Path:
    """paper.toml on a copy of the PUMA URDF (the user's arm), both edited."""
    text = shipped_urdf("puma560_3dof.urdf").read_text()
    for old, new in (urdf_edits or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    (tmp_path / "arm").mkdir(exist_ok=True)
    (tmp_path / "arm" / "arm.urdf").write_text(text)
    config = paper_text().replace('urdf = "puma560_3dof.urdf"', 'urdf = "arm/arm.urdf"')
    for old, new in (config_edits or {}).items():
        assert old in config, old
        config = config.replace(old, new)
    (tmp_path / "arm.toml").write_text(config)
    return tmp_path / "arm.toml"


# ---------------------------------------------------------------------- names
@pytest.mark.parametrize("name", ["../../x", "a/b", "a\\u0000b"])
def test_the_config_name_is_not_a_path(tmp_path, capsys, name):
    """The issue saw: name = "../../x" (no --out) made the run folder anywhere the user can
    write; a / nested folders; a NUL gave a traceback."""
    (tmp_path / "deep" / "er").mkdir(parents=True)
    config = tmp_path / "deep" / "er" / "c.toml"
    config.write_text(paper_text().replace('name = "paper"', f'name = "{name}"'))
    for command in (["config", "validate", config], ["run", config, *SHORT]):
        status, out, err = cli(capsys, *command)
        assert status == 2 and out == ""
        one_error(err, r"name = '.*': expected one path component of ASCII letters, digits")
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["c.toml", "deep", "er"]


def test_a_controller_name_with_a_slash_is_refused_before_simulating(tmp_path, capsys):
    """The issue saw: a controller name with / passed validate and failed after simulating."""
    config = tmp_path / "c.toml"
    config.write_text(paper_text().replace("[controllers.CTC]", '[controllers."x/CTC"]\ntype = '
                                           '"CTC"').replace('"CTC", "SMC", "FSMC"',
                                                            '"x/CTC", "SMC", "FSMC"'))
    for command in (["config", "validate", config], ["run", config, *SHORT[:-2]]):
        status, out, err = cli(capsys, *command)
        assert status == 2 and out == ""
        one_error(err, r"controller name = 'x/CTC': expected one path component")
    assert list(tmp_path.iterdir()) == [config]


HOSTILE = {"joint1": "=HYPERLINK(&quot;http://evil.example/?&quot;&amp;A1,&quot;click&quot;)",
           "joint2": "&lt;img src=x onerror=alert(1)&gt;",
           "joint3": "+cmd|' /C calc'!A0"}
#: The names as the URDF's XML decodes them.
DECODED = {'=HYPERLINK("http://evil.example/?"&A1,"click")', "<img src=x onerror=alert(1)>",
           "+cmd|' /C calc'!A0"}


def _hostile_arm(tmp_path: Path) -> Path:
    return user_arm(tmp_path, {f'<joint name="{j}"': f'<joint name="{n}"'
                               for j, n in HOSTILE.items()})


def _text_cells(path: Path) -> list[str]:
    return [c for row in csv.reader(io.StringIO(path.read_text())) for c in row]


def _spreadsheet_would_run(cell: str) -> bool:
    if not cell or cell[0] not in "=+-@\t\r":
        return False
    try:
        float(cell)
        return False
    except ValueError:
        return True


def test_hostile_joint_names_are_quoted_in_every_csv_and_escaped_in_markdown(tmp_path, capsys):
    """The issue saw: joint names went unescaped into metrics.csv, sweep.csv and summary.csv
    (=HYPERLINK(…), +cmd|…) and raw HTML (<img src=x onerror=…>) into metrics.md."""
    config = _hostile_arm(tmp_path)
    status, out, err = cli(capsys, "run", config, *SHORT, "--out", "r")
    assert status == 0, err
    status, out, err = cli(capsys, "sweep", config, "--n", "2", "--duration", "0.05",
                            "--quiet", "--workers", "1", "--controllers", "CTC",
                            "--no-figures", "--out", "s")
    assert status == 0, err
    for path in (tmp_path / "r" / "metrics.csv", tmp_path / "s" / "sweep.csv",
                 tmp_path / "s" / "summary.csv", tmp_path / "s" / "plants.csv"):
        cells = _text_cells(path)
        assert not [c for c in cells if _spreadsheet_would_run(c)], path.name
        quoted = {"'" + n if _spreadsheet_would_run(n) else n for n in DECODED}
        assert quoted <= set(cells) or path.name == "plants.csv", (path.name, cells[:40])
    # numbers stay numbers: every metric still reads as one (none quoted)
    from gtctlc.output.metrics import METRIC_KEYS

    rows = list(csv.DictReader(io.StringIO((tmp_path / "r" / "metrics.csv").read_text())))
    assert len(rows) == 9 and all(float(r[k]) == float(r[k]) or r[k] == "nan"
                                  for r in rows for k in METRIC_KEYS)
    md = (tmp_path / "r" / "metrics.md").read_text()
    assert "<img" not in md and "&lt;img src=x onerror=alert(1)>" in md
    assert "+cmd\\|' /C calc'!A0" in md  # the | escaped: the table keeps its columns
    widths = {len(re.findall(r"(?<!\\)\|", line)) for line in md.splitlines()}
    assert len(widths) == 1
    report = (tmp_path / "r" / "report.html").read_text()
    assert "<img src=x" not in report
