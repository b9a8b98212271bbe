"""The registry: the one list of controller families, consistent with the classes."""

from __future__ import annotations

import inspect
import subprocess
import sys

import numpy as np
import pytest

from gtctlc.config import ControllerConfig, load_config, parse_config
from gtctlc.controllers import registry
from gtctlc.controllers.registry import (
    BASELINE,
    FAMILIES,
    GAIN_TUNED,
    INPUTS,
    TYPES,
    Family,
    Gain,
    family,
    of_role,
    registered_types,
)
from gtctlc.errors import ConfigError
from gtctlc.study.experiment import build_experiment, make_controller

pytestmark = [pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning"),
              pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")]
#: The paper's arm, a step and no disturbance (whose signal controller is CTC).
PUMA = {"robot": {"urdf": "puma560_3dof.urdf", "home": [-0.5, -0.5, -1.0]},
        "scenarios": {"disturbance": {"enabled": False}}}


@pytest.fixture(scope="module")
def paper():
    return build_experiment(load_config("paper"))


def test_eleven_families_each_its_own_class_colour_and_role():
    assert TYPES == ("CTC", "SMC", "FSMC", "CTLC", "GTFSMC", "GTCTLC", "ISMC", "STSMC",
                     "ASMC", "PBC", "APBC")
    assert [f.cls.__name__ for f in FAMILIES] == list(TYPES)
    assert len({f.color for f in FAMILIES}) == len(FAMILIES)
    assert [f.type for f in FAMILIES if f.uses_model] == ["CTC", "SMC", "ISMC", "STSMC",
                                                         "ASMC", "PBC", "APBC"]
    assert of_role(BASELINE) == ("CTC", "SMC") and of_role(GAIN_TUNED) == ("GTFSMC", "GTCTLC")
    # the paper's six keep their cost ranks (the suite's start order), the others rank too
    assert [f.cost for f in FAMILIES[:6]] == list(range(6))
    assert all(isinstance(f.cost, int) and f.cost >= 0 for f in FAMILIES)
    assert all(set(f.inputs) <= set(INPUTS) and f.has_rule for f in FAMILIES)


@pytest.mark.parametrize("fam", FAMILIES, ids=lambda f: f.type)
def test_the_row_declares_the_constructor_s_defaults(fam):
    """Each declared gain is a keyword of the constructor, defaulting to the declared
    value (the class modules read their defaults from the row: inspect reads them back)."""
    params = {}
    for cls in fam.cls.__mro__:  # GTFSMC's **gains go on to FSMC's keywords
        if "__init__" in vars(cls):
            for p in inspect.signature(vars(cls)["__init__"]).parameters.values():
                params.setdefault(p.name, p.default)
    for g in fam.gains:
        assert g.key in params, (fam.type, g.key)
        want = params[g.key]
        if g.default is None:
            assert want is None or want is inspect.Parameter.empty, (fam.type, g.key)
        else:
            assert np.array_equal(np.asarray(g.default), np.asarray(want)), (fam.type, g.key)
        assert g.unit and (g.tunable <= (g.auto or g.unit == "names") or not g.tunable)


@pytest.mark.parametrize("fam", FAMILIES, ids=lambda f: f.type)
def test_every_gain_key_is_a_constructor_argument(fam, paper):
    """A config entry setting every key of the family builds it (ki only when given)."""
    assert set(fam.tunable) <= set(fam.gain_keys)
    default = make_controller(ControllerConfig("x", fam.type, {}), paper.robot, paper).gains()
    asked = {g.key for g in fam.gains if g.asked}
    assert set(default) == set(fam.gain_keys) - asked
    ctrl = make_controller(ControllerConfig("x", fam.type, default), paper.robot, paper)
    assert ctrl.gains() == default


@pytest.mark.parametrize("fam", FAMILIES, ids=lambda f: f.type)
def test_every_family_s_rule_derives_its_automatic_gains(fam):
    """On the paper's arm with nothing given, the rule derives every key it declares
    ``auto`` (and each with a rule line)."""
    exp = build_experiment(parse_config({**PUMA, "controllers": {"order": [fam.type]}}))
    derived = exp.auto_gains[fam.type]
    assert set(fam.auto_keys) <= set(derived.gains) == set(derived.rules)


def test_a_gain_s_message_carries_its_declared_unit(paper):
    """Controller.declared names the unit of the row (a subclass: its family's row)."""
    from gtctlc.controllers import CTC, STSMC
    from gtctlc.errors import GainError

    class Stiffer(CTC):
        pass

    with pytest.raises(GainError, match=r"'mine' kp \[1/s²\]|mine kp \[1/s²\]"):
        Stiffer(paper.robot, kp=-1.0, name="mine")
    with pytest.raises(GainError, match=r"STSMC k1 \[√\(rad/s³\)\]"):
        STSMC(paper.robot, k1=[1.0, 2.0])


def test_ki_auto_asks_for_the_integral_rule():
    """``ki = "auto"`` on FSMC: k_i = λ·ω/4 (B6) with the λ of R1 (λ = ω), and
    ki_band = max(0.1·|step|, 2·|predicted offset|); without ki, no ki at all."""
    data = {"robot": {"urdf": "puma560_3dof.urdf", "home": [-0.5, -0.5, -1.0],
                      "armature": [0.784, 2.325, 0.577]},
            "controllers": {"F": {"type": "FSMC", "ki": "auto"}, "G": {"type": "FSMC"}},
            "scenarios": PUMA["scenarios"]}
    exp = build_experiment(parse_config(data))
    auto = exp.auto_gains["F"]
    lam = auto.gains["lam"]
    np.testing.assert_allclose(auto.gains["ki"], lam * lam / 4, rtol=1e-12)
    np.testing.assert_allclose(auto.gains["ki_band"],
                               np.maximum(0.1, 2 * np.abs(auto.offsets)), rtol=1e-12)
    assert exp.controller("F").integrates and "ki" not in exp.controller("G").gains()
    assert exp.controller("F").integral.control_dt == exp.config.simulation.control_dt


@pytest.mark.parametrize("body, match", [
    ({"type": "CTC", "kp": "auto", "m_hat": "auto"}, r"unknown key controllers.x.m_hat"),
    ({"type": "CTLC", "m_hat": "auto"}, r"controllers.x.m_hat = \"auto\": the CTLC family "
                                        r"has no rule for m_hat; give a number \(its unit: "
                                        r"kg·m²\)"),
])
def test_auto_only_where_the_rule_derives(body, match):
    with pytest.raises(ConfigError, match=match):
        parse_config({"robot": {"urdf": "puma560_3dof.urdf"}, "controllers": {"x": body}})


def test_a_config_without_controllers_runs_every_registered_family():
    cfg = parse_config({"robot": {"urdf": "puma560_3dof.urdf"}})
    assert [c.type for c in cfg.controllers] == list(registered_types()) == list(TYPES)


def test_an_unknown_type_names_the_families():
    with pytest.raises(ConfigError, match=r"unknown controller type 'GTFMSC' \(did you mean "
                                          r"'GTFSMC'\?\); expected one of: APBC, ASMC, CTC"):
        family("GTFMSC")


def test_the_registry_needs_no_pinocchio_and_reads_no_entry_points():
    code = ("import sys, gtctlc, gtctlc.controllers.registry as r, gtctlc.config; "
            "assert r.family('CTC').gain_keys == ('kp', 'kv'); "
            "print([m for m in ('pinocchio', 'matplotlib', 'gtctlc.controllers.user') "
            "if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "[]"


def test_the_recipe_adds_a_family(toy_laws, tmp_path, monkeypatch):
    """The docstring's recipe: a module with the class and its rule, one row; then a config
    naming it runs config → suite → records → report."""
    from gtctlc.output.writer import write_run
    from gtctlc.study.suite import run_suite

    row = Family("PDG", "toy_laws", (Gain("kp", "N·m/rad", 50.0), Gain("kd", "N·m·s/rad", 10.0)),
                 color="#000000", cost=0, rule="toy_laws:pdg_gains")
    monkeypatch.setattr(registry, "FAMILIES", (*FAMILIES, row))
    cfg = parse_config({**PUMA, "simulation": {"duration": 0.3},
                        "controllers": {"order": ["PDG", "CTC"]}})
    result = run_suite(cfg, scenarios=["step"], workers=1)
    exp = result.experiment
    m_jj = np.diag(exp.robot.mass_matrix(exp.home))
    np.testing.assert_allclose(exp.controller("PDG").kd, 2 * np.sqrt(100.0 * m_jj), rtol=1e-9)
    rows = [r for r in result.records if r["controller"] == "PDG"]
    assert len(rows) == 3 and all(np.isfinite(r["rms_error_rad"]) for r in rows)
    out = write_run(result, tmp_path / "run", figures=False, animations=False)
    assert "PDG" in (out / "report.html").read_text()
    assert "[controllers.PDG]" in (out / "config.toml").read_text()
    assert exp.auto_gains["PDG"].rules["kd"] == "kd = 2·√(kp·M_jj)"
