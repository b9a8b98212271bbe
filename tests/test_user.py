"""User families (issue 27): ``type = "module:Class"`` and entry points, errors as the user's."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from gtctlc.cli import main
from gtctlc.config import parse_config
from gtctlc.controllers import user
from gtctlc.controllers.registry import TYPES, family, registered_types
from gtctlc.errors import ConfigError, UserCodeError
from gtctlc.study.experiment import build_experiment

pytestmark = [pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning"),
              pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")]


PUMA = {"robot": {"urdf": "puma560_3dof.urdf", "home": [-0.5, -0.5, -1.0]},
        "simulation": {"duration": 0.2},
        "scenarios": {"disturbance": {"enabled": False}, "model_error": {"enabled": False}}}


def config(**controllers):
    return parse_config({**PUMA, "controllers": controllers})


def test_a_user_class_runs_beside_the_built_in_ones(toy_laws):
    from gtctlc.study.suite import run_suite

    cfg = config(Mine={"type": "toy_laws:PDG", "kp": 80.0}, CTC={})
    fam = family("toy_laws:PDG")
    assert fam.gain_keys == ("kp", "kd") and fam.unit("kd") == "N·m·s/rad" and fam.uses_model
    result = run_suite(cfg, scenarios=["step"], workers=1)
    exp = result.experiment
    m_jj = np.diag(exp.robot.mass_matrix(exp.home))
    ctrl = exp.controller("Mine")
    assert ctrl.model is exp.robot  # uses_model: handed the nominal robot
    np.testing.assert_array_equal(ctrl.kp, [80.0] * 3)  # the given gain wins
    np.testing.assert_allclose(ctrl.kd, 2 * np.sqrt(80.0 * m_jj), rtol=1e-12)  # the rule's
    assert [r["controller"] for r in result.records].count("Mine") == 3


@pytest.mark.parametrize("body, error, match", [
    ({"type": "no_such_mod:X"}, UserCodeError,
     r"controllers.Mine: type = 'no_such_mod:X': importing no_such_mod raised "
     r"ModuleNotFoundError: No module named 'no_such_mod'"),
    ({"type": "toy_laws:Nope"}, ConfigError, r"module toy_laws has no 'Nope'"),
    ({"type": "toy_laws"}, ConfigError, r"unknown controller type 'toy_laws'"),
    ({"type": "toy_laws:pd_rule"}, ConfigError, r"pd_rule is not a gtctlc Controller class"),
    ({"type": "toy_laws:Undeclared"}, ConfigError, r"Undeclared declares no gains: give the "
                                                 r"class declared_gains = "),
    ({"type": "toy_laws:PDG", "kq": 1.0}, ConfigError,
     r"unknown key controllers.Mine.kq for a toy_laws:PDG controller; expected one of: "
     r"expected_flags, gains, kd, kp"),
    ({"type": "toy_laws:PDG", "kd": -1.0}, ConfigError, r"controllers.Mine \(PDG from toy_laws\)"
                                                       r": kd \[N·m·s/rad\]"),
])
def test_errors_in_the_user_s_class_are_named(toy_laws, body, error, match):
    with pytest.raises(error, match=match):
        build_experiment(config(Mine=body))


def test_an_exception_in_the_user_s_constructor_is_the_user_s(toy_laws):
    with pytest.raises(UserCodeError, match=r"controllers.Mine \(Fussy from toy_laws\) raised "
                                            r"ValueError: kp must be below 40") as info:
        build_experiment(config(Mine={"type": "toy_laws:Fussy"}))
    assert isinstance(info.value.__cause__, ValueError)


def test_the_cli_reports_a_raising_torque_in_one_line(toy_laws, tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text('[robot]\nurdf = "puma560_3dof.urdf"\nhome = [-0.5, -0.5, -1.0]\n'
                    '[scenarios.disturbance]\nenabled = false\n'
                    '[controllers.Mine]\ntype = "toy_laws:Broken"\n')
    status = main(["run", str(path), "--out", str(tmp_path / "run"), "--duration", "0.05",
                   "--workers", "1", "-q", "--no-animations"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and not (tmp_path / "run").exists()
    line = [e for e in err if e.startswith("gtctlc: error:")]
    assert len(line) == 1 and "Broken.torque" in line[0], err
    assert "ZeroDivisionError: division by zero" in line[0] and "toy_laws.py:" in line[0]


def test_config_validate_names_the_user_module_it_imports(toy_laws, tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text('[robot]\nurdf = "puma560_3dof.urdf"\nhome = [-0.5, -0.5, -1.0]\n'
                    '[scenarios.disturbance]\nenabled = false\n'
                    '[controllers.Mine]\ntype = "toy_laws:PDG"\n[controllers.CTC]\n')
    assert main(["config", "validate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "imports user code (importing runs it, as a conftest): toy_laws (controllers Mine)" \
        in out


def test_an_entry_point_registers_a_family(toy_laws):
    """A fake installed distribution on sys.path whose entry point (group
    gtctlc.controllers) names toy_laws:PDG: a config without [controllers] runs it too."""
    dist = toy_laws / "toyfam-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: toyfam\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[gtctlc.controllers]\nPDGEP = toy_laws:PDG\n")
    user.clear()
    assert registered_types() == (*TYPES, "PDGEP")
    assert "toy_laws" not in sys.modules  # listed, not imported
    fam = family("PDGEP")
    assert fam.cls.__name__ == "PDG" and fam.type == "PDGEP"
    cfg = parse_config({**PUMA, "controllers": {"order": ["PDGEP", "CTC"]}})
    exp = build_experiment(cfg)
    assert set(exp.auto_gains["PDGEP"].gains) == {"kp", "kd"}  # both from the user's rule
    assert type(exp.controller("PDGEP")).__name__ == "PDG"


def test_import_gtctlc_loads_no_entry_point():
    code = ("import sys, gtctlc, gtctlc.config; print('gtctlc.controllers.user' in sys.modules,"
            " 'importlib.metadata' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[0] == "False"


def test_the_readme_s_example_runs(tmp_path, monkeypatch):
    """The guide's "Your own controller" (docs/guide/own-controller.md):
    its class, as printed, runs from a config; at rest
    on the goal its torque is gravity alone (g from Pinocchio's RNEA at v = a = 0)."""
    import pathlib

    import pinocchio as pin

    from gtctlc.sim.reference import RefSample
    from gtctlc.study.suite import run_suite

    text = (pathlib.Path(__file__).parents[1] / "docs/guide/own-controller.md").read_text()
    code = text[text.index("import numpy as np\nfrom gtctlc import Controller"):]
    (tmp_path / "readme_law.py").write_text(code[:code.index("```")])
    monkeypatch.syspath_prepend(str(tmp_path))
    user.clear()
    try:
        cfg = config(Mine={"type": "readme_law:PDGravity"})
        result = run_suite(cfg, scenarios=["step"], workers=1)
        assert [r["controller"] for r in result.records] == ["Mine"] * 3
        exp = result.experiment
        ctrl, q = exp.controller("Mine"), exp.home[None, :] + 0.3
        ref = RefSample(q, np.zeros((1, 3)), np.zeros((1, 3)))
        model = exp.robot.model
        g = pin.rnea(model, model.createData(), q[0], np.zeros(3), np.zeros(3))
        np.testing.assert_allclose(ctrl.torque(0.0, q, np.zeros((1, 3)), ref)[0], g,
                                   atol=1e-9)
    finally:
        sys.modules.pop("readme_law", None)
        user.clear()
