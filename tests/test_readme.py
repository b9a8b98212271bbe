"""The README is a front door (issue 30): short, every link leads somewhere, its config
and its leaderboard are true to the code."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from gtctlc.config import parse_config
from gtctlc.controllers.registry import registered_types

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_it_is_at_most_150_lines():
    assert len(README.splitlines()) <= 150


@pytest.mark.parametrize("target", sorted(set(re.findall(r"\]\(([^)#]+)\)", README))))
def test_every_local_link_and_picture_exists(target):
    if target.startswith(("http://", "https://")):
        pytest.skip("a web link")
    assert (ROOT / target).is_file(), target


def test_its_config_for_another_arm_reads_and_runs_every_registered_family():
    block = README.split("```toml\n")[1].split("```")[0]
    cfg = parse_config(tomllib.loads(block))
    assert cfg.robot.example_robot_data == "ur3" and cfg.reference.amplitude == 0.5
    # no [controllers] order: every registered family (tests/test_auto_gains runs them)
    assert [c.type for c in cfg.controllers] == list(registered_types())


def test_the_leaderboard_names_registered_families_with_scores_that_add_up():
    board = README.split("<!-- leaderboard -->\n")[1].split("<!-- end leaderboard -->")[0]
    rows = [[c.strip() for c in line.strip("|").split("|")]
            for line in board.strip().splitlines()[2:]]
    assert rows
    for name, *scores in rows:
        assert name in registered_types(), name
        values = [float(v) for v in scores]
        assert all(0.0 <= v <= 100.0 for v in values)
        # overall = the mean of the criteria, as rounded in the table
        assert abs(values[-1] - sum(values[:-1]) / len(values[:-1])) <= 0.06, name


def test_the_commands_it_names_exist():
    from gtctlc.cli import parser

    choices = parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    for command in re.findall(r"(?m)(?:`|^    )gtctlc (\w+)", README):
        assert command in choices, command
    makefile = (ROOT / "Makefile").read_text()
    for target in re.findall(r"`make (\w+)", README):
        assert re.search(rf"(?m)^{target}:", makefile), target


@pytest.mark.no_cover  # its lines are the suite's, measured by tests/test_suite.py
def test_its_python_example_runs_as_printed():
    """The README's Python block, executed as printed: a table of the two controllers on
    the three scenarios, the paper's claims judged, an animation for Jupyter."""
    block = README.split("```python\n")[1].split("```")[0]
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)  # noqa: S102 - the README's own code
    result = namespace["result"]
    table = result.table
    assert set(table.index.get_level_values("controller")) == {"CTC", "GTFSMC"}
    assert set(table.index.get_level_values("scenario")) == {"step", "disturbance",
                                                             "model_error"}
    assert result.comparison() and all("verdict" in row for row in result.comparison())
    assert "<iframe" in result.animate("step").data
