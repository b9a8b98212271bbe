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

LAWS = '''
import numpy as np
from gtctlc.controllers.base import Controller, gain_vector
from gtctlc.controllers.registry import Gain


def pd_rule(given, ctx):
    kp = np.asarray(given.get("kp", 50.0)) * np.ones(ctx.facts.n)
    return {"kp": kp, "kd": 2 * np.sqrt(kp * ctx.facts.inertia_diag)}


class PDG(Controller):
    """tau = g(q) + kp e + kd de on the nominal model."""
    uses_model = True
    declared_gains = (Gain("kp", "N·m/rad", 50.0), Gain("kd", "N·m·s/rad", 10.0))
    gain_rule = staticmethod(pd_rule)

    def __init__(self, model, kp=50.0, kd=10.0, *, name="PDG"):
        super().__init__(model.nv, name)
        self.model = model
        self.kp = gain_vector(kp, self.n, "kp [N·m/rad]")
        self.kd = gain_vector(kd, self.n, "kd [N·m·s/rad]")

    def torque(self, t, q, v, ref):
        g = np.array([self.model.gravity(row) for row in np.atleast_2d(q)])
        return g + self.kp * (ref.q - q) + self.kd * (ref.v - v)

    def gains(self):
        return {"kp": self.kp.tolist(), "kd": self.kd.tolist()}


class Broken(PDG):
    def torque(self, t, q, v, ref):
        return 1 / 0


class Undeclared(Controller):
    def torque(self, t, q, v, ref):
        return q * 0


class Fussy(PDG):
    def __init__(self, model, kp=50.0, kd=10.0, *, name="Fussy"):
        raise ValueError("kp must be below 40")
'''

PUMA = {"robot": {"urdf": "puma560_3dof.urdf", "home": [-0.5, -0.5, -1.0]},
        "simulation": {"duration": 0.2},
        "scenarios": {"disturbance": {"enabled": False}, "model_error": {"enabled": False}}}


@pytest.fixture
def laws(tmp_path, monkeypatch):
    """A user's module ``my_laws`` on sys.path (forgotten after the test)."""
    (tmp_path / "my_laws.py").write_text(LAWS)
    monkeypatch.syspath_prepend(str(tmp_path))
    user.clear()
    yield tmp_path
    sys.modules.pop("my_laws", None)
    user.clear()


def config(**controllers):
    return parse_config({**PUMA, "controllers": controllers})


def test_a_user_class_runs_beside_the_built_in_ones(laws):
    from gtctlc.study.suite import run_suite

    cfg = config(Mine={"type": "my_laws:PDG", "kp": 80.0}, CTC={})
    fam = family("my_laws:PDG")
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
    ({"type": "my_laws:Nope"}, ConfigError, r"module my_laws has no 'Nope'"),
    ({"type": "my_laws"}, ConfigError, r"unknown controller type 'my_laws'"),
    ({"type": "my_laws:pd_rule"}, ConfigError, r"pd_rule is not a gtctlc Controller class"),
    ({"type": "my_laws:Undeclared"}, ConfigError, r"Undeclared declares no gains: give the "
                                                 r"class declared_gains = "),
    ({"type": "my_laws:PDG", "kq": 1.0}, ConfigError,
     r"unknown key controllers.Mine.kq for a my_laws:PDG controller; expected one of: "
     r"expected_flags, gains, kd, kp"),
    ({"type": "my_laws:PDG", "kd": -1.0}, ConfigError, r"controllers.Mine \(PDG from my_laws\)"
                                                       r": kd \[N·m·s/rad\]"),
])
def test_errors_in_the_user_s_class_are_named(laws, body, error, match):
    with pytest.raises(error, match=match):
        build_experiment(config(Mine=body))


def test_an_exception_in_the_user_s_constructor_is_the_user_s(laws):
    with pytest.raises(UserCodeError, match=r"controllers.Mine \(Fussy from my_laws\) raised "
                                            r"ValueError: kp must be below 40") as info:
        build_experiment(config(Mine={"type": "my_laws:Fussy"}))
    assert isinstance(info.value.__cause__, ValueError)


def test_the_cli_reports_a_raising_torque_in_one_line(laws, tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text('[robot]\nurdf = "puma560_3dof.urdf"\nhome = [-0.5, -0.5, -1.0]\n'
                    '[scenarios.disturbance]\nenabled = false\n'
                    '[controllers.Mine]\ntype = "my_laws:Broken"\n')
    status = main(["run", str(path), "--out", str(tmp_path / "run"), "--duration", "0.05",
                   "--workers", "1", "-q", "--no-animations"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and not (tmp_path / "run").exists()
    line = [e for e in err if e.startswith("gtctlc: error:")]
    assert len(line) == 1 and "Broken.torque" in line[0], err
    assert "ZeroDivisionError: division by zero" in line[0] and "my_laws.py:" in line[0]


def test_config_validate_names_the_user_module_it_imports(laws, tmp_path, capsys):
    path = tmp_path / "mine.toml"
    path.write_text('[robot]\nurdf = "puma560_3dof.urdf"\nhome = [-0.5, -0.5, -1.0]\n'
                    '[scenarios.disturbance]\nenabled = false\n'
                    '[controllers.Mine]\ntype = "my_laws:PDG"\n[controllers.CTC]\n')
    assert main(["config", "validate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "imports user code (importing runs it, as a conftest): my_laws (controllers Mine)" \
        in out


def test_an_entry_point_registers_a_family(laws):
    """A fake installed distribution on sys.path whose entry point (group
    gtctlc.controllers) names my_laws:PDG: a config without [controllers] runs it too."""
    dist = laws / "toyfam-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: toyfam\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text("[gtctlc.controllers]\nPDGEP = my_laws:PDG\n")
    user.clear()
    assert registered_types() == (*TYPES, "PDGEP")
    assert "my_laws" not in sys.modules  # listed, not imported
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
    """README's "Your own controller": its class, as printed, runs from a config; at rest
    on the goal its torque is gravity alone (g from Pinocchio's RNEA at v = a = 0)."""
    import pathlib

    import pinocchio as pin

    from gtctlc.sim.reference import RefSample
    from gtctlc.study.suite import run_suite

    text = (pathlib.Path(__file__).parents[1] / "README.md").read_text()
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
