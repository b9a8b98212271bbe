"""Names that reach files, folders and tables (gtctlc.names): one path component of safe
characters, case-insensitive where a person types them."""

from __future__ import annotations

import os

import pytest

from gtctlc.config import parse_config
from gtctlc.errors import ConfigError, RunFolderError
from gtctlc.names import MAX_NAME, check_name, check_unique, name_from_stem, resolve_name

BAD_NAMES = ["../../x", "a/b", "/abs", "..", ".hidden", "-rf", "a\x00b", "a\nb", "trailing ",
             " lead", "a\tb", "=HYPERLINK(1)", "+cmd", "@x", "", "x" * (MAX_NAME + 1), "naïve",
             "a\\b", "it's", 'say "x"', "a;b", "a|b", "a<b>", 7]


@pytest.mark.parametrize("value", BAD_NAMES, ids=repr)
def test_a_name_that_is_not_one_safe_path_component_is_refused(value):
    with pytest.raises(ConfigError, match=r"^name = .*: expected one path component of "
                                          r"ASCII letters, digits, spaces and _ - . \+ \( \)"):
        check_name(value, "name")


@pytest.mark.parametrize("value", ["paper", "ur10", "double_pendulum", "CTC", "GTFSMC-2",
                                   "v1.2", "9lives", "x" * MAX_NAME, "CTC fast",
                                   "GTFSMC (tuned)", "FSMC+ki", "a.."])
def test_safe_names_pass_and_each_is_one_path_component(value, tmp_path):
    assert check_name(value, "name") == value
    (tmp_path / value).mkdir()  # a real folder of that name, directly under tmp_path
    assert [p.name for p in tmp_path.iterdir()] == [value]
    assert os.path.dirname(os.path.join("runs", value)) == "runs"


def test_the_error_type_is_the_callers():
    with pytest.raises(RunFolderError):
        check_name("a/b", "out", error=RunFolderError)


@pytest.mark.parametrize("stem, expected", [
    ("my arm [v2]", "my arm _v2_"), ("paper", "paper"), ("..", "unnamed"),
    ("___", "unnamed"), ("-x", "x"), ("a\nb", "a_b"), ("é" * 3, "unnamed"),
    ("y" * 100, "y" * MAX_NAME), ("x" * 63 + " y", "x" * 63)])
def test_a_file_stem_is_made_a_safe_name(stem, expected):
    assert name_from_stem(stem) == expected
    check_name(name_from_stem(stem), "name")


@pytest.mark.parametrize("typed, expected", [("CTC", "CTC"), ("ctc", "CTC"), ("Gtfsmc", "GTFSMC"),
                                             ("STEP", "step")])
def test_names_resolve_up_to_case(typed, expected):
    assert resolve_name(typed, ["CTC", "SMC", "GTFSMC", "step"], "name") == expected


def test_an_unknown_name_gets_a_did_you_mean_that_ignores_case():
    with pytest.raises(ConfigError, match=r"^unknown controller 'ctcc' \(did you mean 'CTC'\?\); "
                                          r"expected one of: CTC, SMC$"):
        resolve_name("ctcc", ["CTC", "SMC"], "controller")


def test_an_exact_name_wins_and_two_up_to_case_are_ambiguous():
    assert resolve_name("ab", ["AB", "ab"], "x") == "ab"
    with pytest.raises(ConfigError, match=r"'Ab' matches 'AB', 'ab' up to case"):
        resolve_name("Ab", ["AB", "ab"], "x")


def test_names_equal_up_to_case_are_refused():
    check_unique(["CTC", "SMC"], "controllers")
    for names in (["CTC", "ctc"], ["SMC", "SMC"]):
        with pytest.raises(ConfigError, match=r"controllers '(CTC|SMC)' and '(ctc|SMC)' are "
                                              r"the same name"):
            check_unique(names, "controllers")


ROBOT = {"urdf": "puma560_3dof.urdf"}


@pytest.mark.parametrize("data, match", [
    ({"name": "../../x"}, r"^name = '../../x': expected one path component"),
    ({"name": "a\x00b"}, r"^name = 'a\\x00b': expected one path component"),
    ({"controllers": {"a/b": {"type": "CTC"}}}, r"^controller name = 'a/b'"),
    ({"controllers": {"=cmd": {"type": "CTC"}}}, r"^controller name = '=cmd'"),
    ({"controllers": {"ctc": {}, "CTC": {}}}, r"controllers 'ctc' and 'CTC' are the same name"),
    ({"controllers": {"order": ["CTC", "ctc"], "CTC": {}}},
     r"controllers 'CTC' and 'CTC' are the same name"),
    ({"controllers": {"order": ["CTCC"], "CTC": {}}},
     r"^controllers.order: unknown controller 'CTCC' \(did you mean 'CTC'\?\)"),
    ({"controllers": {"A": {"type": "ctcc"}}},
     r"^controllers.A: unknown controller type 'ctcc' \(did you mean 'CTC'\?\)"),
    ({"scenarios": {"disturbance": {"signal_controller": "smcc"}}},
     r"^scenarios.disturbance.signal_controller: unknown controller 'smcc' \(did you mean "
     r"'SMC'\?\)"),
])
def test_config_names_are_checked_where_they_enter(data, match):
    with pytest.raises(ConfigError, match=match):
        parse_config({"robot": ROBOT, **data})


def test_config_references_are_case_insensitive_and_stored_as_the_config_spells_them():
    cfg = parse_config({"robot": ROBOT, "controllers": {
        "order": ["smc", "Fast"], "Fast": {"type": "ctc"}, "SMC": {}},
        "scenarios": {"disturbance": {"signal_controller": "fast"}}})
    assert [(c.name, c.type) for c in cfg.controllers] == [("SMC", "SMC"), ("Fast", "CTC")]
    assert cfg.scenarios.disturbance.signal_controller == "Fast"
    assert cfg.controller("fAST").name == "Fast"
    assert parse_config({"robot": ROBOT, "controllers": {"ctc": {}}}).controllers[0].type == "CTC"


def test_the_default_name_comes_from_the_file_stem_made_safe(tmp_path):
    path = tmp_path / "my arm [v2].toml"
    path.write_text('[robot]\nurdf = "puma560_3dof.urdf"\n')
    from gtctlc.config import load_config

    assert load_config(path).name == "my arm _v2_"
