"""The registry: the one list of controller families, consistent with the classes."""

from __future__ import annotations

import subprocess
import sys

import pytest

from gtctlc.config import ControllerConfig, load_config
from gtctlc.controllers.registry import (
    BASELINE,
    FAMILIES,
    GAIN_TUNED,
    GAIN_UNITS,
    TYPES,
    family,
    of_role,
)
from gtctlc.errors import ConfigError
from gtctlc.study.experiment import build_experiment, make_controller


def test_six_families_each_its_own_class_colour_and_cost():
    assert TYPES == ("CTC", "SMC", "FSMC", "CTLC", "GTFSMC", "GTCTLC")
    assert [f.cls.__name__ for f in FAMILIES] == list(TYPES)
    assert len({f.color for f in FAMILIES}) == 6
    assert sorted(f.cost for f in FAMILIES) == list(range(6))
    assert [f.type for f in FAMILIES if f.uses_model] == ["CTC", "SMC"]
    assert of_role(BASELINE) == ("CTC", "SMC") and of_role(GAIN_TUNED) == ("GTFSMC", "GTCTLC")


@pytest.mark.parametrize("fam", FAMILIES, ids=lambda f: f.type)
def test_every_gain_key_is_a_constructor_argument(fam):
    """A config entry setting every key of the family builds it; units are known."""
    assert set(fam.tunable) <= set(fam.gain_keys) <= set(GAIN_UNITS)
    exp = build_experiment(load_config("paper"))
    default = make_controller(ControllerConfig("x", fam.type, {}), exp.robot, exp).gains()
    assert set(default) == set(fam.gain_keys)
    ctrl = make_controller(ControllerConfig("x", fam.type, default), exp.robot, exp)
    assert ctrl.gains() == default


def test_an_unknown_type_names_the_families():
    with pytest.raises(ConfigError, match=r"unknown controller type 'GTFMSC' \(did you mean "
                                          r"'GTFSMC'\?\); expected one of: CTC, CTLC"):
        family("GTFMSC")


def test_the_registry_needs_no_pinocchio():
    code = ("import sys, gtctlc.controllers.registry as r, gtctlc.config; "
            "assert r.family('CTC').gain_keys == ('kp', 'kv'); "
            "print([m for m in ('pinocchio', 'matplotlib') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"
