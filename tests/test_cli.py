"""The command line: bad input gives one line and exit 2; help; robots; config show."""

from __future__ import annotations

import copy
import subprocess
import sys
import tomllib

import pytest
import tomli_w

from gtctlc.cli import main
from gtctlc.config import load_config, shipped_config

PAPER = tomllib.loads(shipped_config("paper").read_text())


def _mutate(path: tuple, value):
    """A copy of paper.toml's data with data[path] = value (None deletes the key)."""
    data = copy.deepcopy(PAPER)
    node = data
    for key in path[:-1]:
        node = node.setdefault(key, {})
    if value is None:
        node.pop(path[-1], None)
    else:
        node[path[-1]] = value
    return data


class _PumaEdit:
    """paper.toml on a copy of the shipped PUMA URDF (tmp/arm/arm.urdf) with text edits,
    and edits of the config data (None deletes a key)."""

    def __init__(self, edits: dict[str, str], config: dict | None = None) -> None:
        self.edits, self.config = edits, config or {}

    def write(self, tmp_path) -> dict:
        from gtctlc.robot import shipped_urdf

        text = shipped_urdf("puma560_3dof.urdf").read_text()
        for old, new in self.edits.items():
            assert old in text, old
            text = text.replace(old, new)
        (tmp_path / "arm").mkdir()
        (tmp_path / "outside.stl").write_text("solid x\nendsolid x\n")
        (tmp_path / "arm" / "arm.urdf").write_text(text)
        data = _mutate(("robot", "urdf"), "arm/arm.urdf")
        _merge(data, self.config)
        return data


def _merge(data: dict, edits: dict) -> None:
    for key, value in edits.items():
        if value is None:
            data.pop(key, None)
        elif isinstance(value, dict):
            _merge(data.setdefault(key, {}), value)
        else:
            data[key] = value


_MESH = ('<link name="wrist_centre"><visual><geometry><mesh filename="{}"/></geometry>'
         '</visual></link>')

BAD_CONFIGS = [
    # (what, config data or raw text, message that must appear)
    ("typo'd top key", _mutate(("simulaton",), {"duration": 1.0}),
     r"unknown key paper.toml: simulaton \(did you mean 'simulation'\?\)"),
    ("typo'd nested key", _mutate(("simulation", "contrl_dt"), 0.001),
     r"unknown key simulation.contrl_dt \(did you mean 'control_dt'\?\)"),
    ("wrong type", _mutate(("simulation", "duration"), "ten"),
     r"simulation.duration = 'ten': expected a number"),
    ("wrong gain length", _mutate(("controllers", "CTC", "kp"), [100.0, 100.0]),
     r"CTC kp \[1/s²\] has 2 values; expected a scalar or 3 values"),
    ("non-positive gain", _mutate(("controllers", "SMC", "k"), -1.0),
     r"SMC k \[N·m\] = \[-1.0, -1.0, -1.0\] must be finite and > 0"),
    ("unknown gain key", _mutate(("controllers", "CTC", "kvv"), 1.0),
     r"unknown key controllers.CTC.kvv for a CTC controller \(did you mean 'kv'\?\)"),
    ("unknown robot", _mutate(("robot",), {"example_robot_data": "ur55"}),
     r"example-robot-data has no robot named 'ur55' \(did you mean"),
    ("unknown joint", _mutate(("robot",), {"example_robot_data": "ur5",
                                          "joints": ["shoulder_pan_joint", "elbo_joint"]}),
     r"unknown joint 'elbo_joint'.*did you mean 'elbow_joint'"),
    ("missing URDF", _mutate(("robot", "urdf"), "no/such/arm.urdf"),
     r"URDF file not found: .*no/such/arm.urdf"),
    ("negative time step", _mutate(("simulation", "control_dt"), -0.001),
     r"control_dt = -0.001: expected a finite number > 0"),
    ("control_dt not a multiple of plant_dt", _mutate(("simulation", "plant_dt"), 0.0003),
     r"control_dt = 0.001 s is not a whole multiple of plant_dt = 0.0003 s"),
    ("unknown controller type", _mutate(("controllers", "PID"), {"kp": 1.0}),
     r"controllers.PID: unknown controller type 'PID'"),
    ("order names an unknown controller", _mutate(("controllers", "order"), ["CTC", "SMCC"]),
     r"controllers.order: unknown controller 'SMCC' \(did you mean 'SMC'\?\)"),
    ("NaN in home pose", _mutate(("robot", "home"), [float("nan"), 0.0, 0.0]),
     r"robot.home.*expected"),
    ("home pose of wrong length", _mutate(("robot", "home"), [0.0, 0.0]),
     r"robot.home has 2 values; expected a scalar or 3 values, one per joint "
     r"\(joint1, joint2, joint3\)"),
    ("home pose outside the joint limits", _mutate(("robot", "home"), [0.0, -1.0, 0.0]),
     r"robot.home on joint 'joint2' = -1 rad is outside the joint limits \[-0.7854, 3.927\] "
     r"rad: give robot.home = \[...\] inside them, one position per kept joint \[rad or m\]"),
    ("step leaves the joint limits", _mutate(("robot", "home"), [0.0, 0.0, 0.0]),
     r"reference on joint 'joint3' spans \[0, 1\] rad, outside the joint limits"),
    ("unknown reference kind", _mutate(("reference", "kind"), "ramp"),
     r"reference.kind = 'ramp'; expected one of: circle, fourier, quintic, sine, sines, "
     r"step, trapezoid"),
    ("rule naming an unknown set", _mutate(("fuzzy",), {"tau": {
        "input": {"universe": [-1.0, 1.0], "evenly_spaced": ["N", "Z", "P"]},
        "output": {"universe": [-85.0, 85.0], "evenly_spaced": ["L", "Z", "R"]},
        "rules": {"N": "L", "Z": "Z", "P": "RR"}}}),
     r"fuzzy.tau: .*'RR'"),
    ("disturbance sample time off the grid",
     _mutate(("scenarios", "disturbance", "sample_time"), 0.0105),
     r"sample_time = 0.0105: expected a whole multiple of simulation.control_dt"),
    ("payload on an unknown frame",
     _mutate(("scenarios", "model_error", "payload_frame"), "wrist_center"),
     r"unknown frame 'wrist_center'.*did you mean 'wrist_centre'"),
    ("bad seed", _mutate(("seed",), -3), r"seed = -3: expected an integer ≥ 0"),
    ("quintic amplitude of wrong length", _mutate(("reference",), {
        "kind": "quintic", "amplitude": [0.5, 0.5], "duration": 1.0}),
     r"reference.amplitude has 2 values; expected a scalar or 3 values"),
    ("ragged m_hat", _mutate(("controllers", "CTLC", "m_hat"), [[1.0, 0.0], [0.0]]),
     r"CTLC m_hat = \[\[1.0, 0.0\], \[0.0\]\] is not a vector or a square matrix"),
    ("alpha_scales naming an unknown gain", _mutate(("controllers", "GTCTLC", "alpha_scales"),
                                                    ["kp", "lam"]),
     r"GTCTLC alpha_scales = \['kp', 'lam'\]: expected a non-empty list of distinct names "
     r"from \['kp', 'kv'\]"),
    ("alpha_scales of numbers", _mutate(("controllers", "GTCTLC", "alpha_scales"), [1.0]),
     r"controllers.GTCTLC.alpha_scales\[0\] = 1.0: expected a string"),
    ("alpha supervisor outside (0, 1]", _mutate(("fuzzy",), {"alpha": {
        "input": {"universe": [-1.0, 1.0], "evenly_spaced": ["N", "Z", "P"]},
        "output": {"universe": [-2.0, 3.0], "evenly_spaced": ["S", "M", "L"]},
        "rules": {"N": "S", "Z": "L", "P": "S"}}}),
     r"fuzzy.alpha: output universe \[-2, 3\] must lie within \[0, 1\]"),
    ("not TOML", "name = [unclosed", r"is not valid TOML"),
    ("malformed URDF", _PumaEdit({"<link name=\"wrist_centre\"/>": "<link name='a'>"}),
     r"malformed URDF .*mismatched tag"),
    ("NaN mass in the URDF", _PumaEdit({'<mass value="17.4"/>': '<mass value="nan"/>'}),
     r"link 'link2' of arm.urdf: mass = nan kg; expected a finite number ≥ 0"),
    ("negative mass in the URDF", _PumaEdit({'<mass value="4.8"/>': '<mass value="-4.8"/>'}),
     r"link 'link3' of arm.urdf: mass = -4.8 kg is negative"),
    ("negative inertia in the URDF", _PumaEdit({'ixx="0.13"': 'ixx="-0.13"'}),
     r"link 'link2' of arm.urdf: inertia has a negative principal moment \(-0.13, "),
    ("a mass only yourdfpy reads", _PumaEdit({'<mass value="17.4"/>': '<mass value="17_4"/>'}),
     r"the URDF parser does not fully understand .*arm.urdf': Inertial: mass \[17_4\] is not "
     r"a float; Could not parse inertial element for Link \[link2\]$"),
    ("a mesh in a system folder", _PumaEdit({"<link name=\"wrist_centre\"/>": _MESH.format(
        "file:///etc/shadow")}),
     r"mesh 'file:///etc/shadow' of link 'wrist_centre' in arm.urdf leads to '/etc/shadow', "
     r"outside the URDF's folder .*robot.allow_external_meshes"),
    ("a mesh above the URDF's folder", _PumaEdit({"<link name=\"wrist_centre\"/>": _MESH.format(
        "../outside.stl")}), r"mesh '../outside.stl' .* outside the URDF's folder"),
    ("a mesh above the URDF's folder that is not there", _PumaEdit(
        {"<link name=\"wrist_centre\"/>": _MESH.format("../../nowhere/x.stl")}),
     r"mesh '../../nowhere/x.stl' .* leads to '.*/nowhere/x.stl', outside the URDF's folder"),
    ("a package path with ..", _PumaEdit({"<link name=\"wrist_centre\"/>": _MESH.format(
        "package://x/../../etc/shadow")}), r"a package path may not contain '.' or '..' parts"),
    ("a DOCTYPE in the URDF", _PumaEdit({"<robot name": '<!DOCTYPE r [<!ENTITY x SYSTEM '
                                                        '"file:///etc/shadow">]><robot name'}),
     r"has a DOCTYPE declaration"),
    ("zero-mass arm, CTC only", _PumaEdit(
        {'<mass value="17.4"/>': '<mass value="0"/>', '<mass value="4.8"/>': '<mass value="0"/>',
         'izz="0.35"': 'izz="0"', 'ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"':
         'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"', 'ixx="0.066" ixy="0" ixz="0" '
         'iyy="0.0125" iyz="0" izz="0.086"': 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'},
        config={"robot": {"armature": None, "known_nonphysical_inertias": None},
                "controllers": {"order": ["CTC"], "SMC": None, "FSMC": None, "CTLC": None,
                                "GTFSMC": None, "GTCTLC": None},
                "scenarios": {"disturbance": {"enabled": False}}}),
     r"arm: M\(q\) at the home pose \[-0.5, -0.5, -1.0\] rad is singular: joint\(s\) "
     r"joint1, joint2, joint3 move no mass, inertia or armature"),
    ("acknowledging a link that does not exist",
     _mutate(("robot", "known_nonphysical_inertias"), ["link1", "link9"]),
     r"known_nonphysical_inertias names 'link9', which is not a link of puma560_3dof.urdf "
     r"\(did you mean 'link3'\?\)"),
    ("acknowledging a physical link",
     _mutate(("robot", "known_nonphysical_inertias"), ["link1", "link2", "link3"]),
     r"names link 'link2', whose inertia in puma560_3dof.urdf is physical"),
    ("a duration no memory holds", _mutate(("simulation", "duration"), 1e9),
     r"duration = 1e\+09 s at control_dt = 0.001 s is 1e\+12 samples per run: one run would "
     r"need at least 59.1 TiB of traces \(65 B per sample on one joint\), over the bound of "
     r"4 GiB"),
    ("a suite no memory holds", _mutate(("simulation", "duration"), 3000.0),
     r"a suite of 21 runs would need 10.5 GiB of traces \(179 B per sample on 3 joints\), over "
     r"the bound of 4 GiB"),
]


def _write(tmp_path, data):
    p = tmp_path / "paper.toml"
    if isinstance(data, _PumaEdit):
        data = data.write(tmp_path)
    if isinstance(data, str):
        p.write_text(data)
    else:
        p.write_text(tomli_w.dumps(data))
    return p


@pytest.mark.parametrize("what, data, match", BAD_CONFIGS, ids=[b[0] for b in BAD_CONFIGS])
def test_bad_config_one_line_exit_2(tmp_path, capsys, what, data, match):
    import re

    path = _write(tmp_path, data)
    status = main(["config", "validate", str(path)])
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and err.startswith("gtctlc: error: ")
    assert re.search(match, err), err
    assert "Traceback" not in err


def test_bad_config_in_run_leaves_no_folder(tmp_path, capsys):
    path = _write(tmp_path, _mutate(("controllers", "CTC", "kp"), 0.0))
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 2
    assert not out.exists()
    assert not list(tmp_path.glob(".out.partial-*"))


@pytest.mark.no_cover  # main() and its parser: measured in-process by the other tests
def test_console_script_help_and_exit_code(tmp_path):
    exe = [sys.executable, "-m", "gtctlc.cli"]
    help_text = subprocess.run([*exe, "--help"], capture_output=True, text=True, check=True)
    for cmd in ("run", "config", "robots"):
        assert cmd in help_text.stdout
    run_help = subprocess.run([*exe, "run", "--help"], capture_output=True, text=True,
                              check=True).stdout
    for opt in ("--out", "--duration", "--controllers", "--force", "--quiet"):
        assert opt in run_help
    bad = subprocess.run([*exe, "config", "validate", str(tmp_path / "nope.toml")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1
    assert "config file not found" in bad.stderr and "Traceback" not in bad.stderr


def test_robots_lists_example_robot_data(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    assert "ur5" in out and "panda" in out and "double_pendulum" in out


def test_config_show_round_trips(tmp_path, capsys):
    """The resolved config builds the same controllers, fuzzy systems and scenarios."""
    import numpy as np

    from gtctlc.study.experiment import build_experiment

    assert main(["config", "show", "paper"]) == 0
    text = capsys.readouterr().out
    p = tmp_path / "resolved.toml"
    p.write_text(text)
    again = load_config(p)
    original = load_config("paper")
    assert [c.name for c in again.controllers] == [c.name for c in original.controllers]
    assert again.simulation == original.simulation
    assert again.scenarios == original.scenarios
    assert set(again.fuzzy) == {"tau", "alpha"}  # the default tables, written out
    a, b = build_experiment(again), build_experiment(original)
    for name in a.controller_names:
        ga, gb = a.controller(name).gains(), b.controller(name).gains()
        assert ga.keys() == gb.keys()
        for key in ga:
            if key == "alpha_scales":  # names, not numbers
                assert ga[key] == gb[key] == ["kp", "kv"]
                continue
            np.testing.assert_allclose(ga[key], gb[key], rtol=1e-15, err_msg=f"{name}.{key}")
    x = np.linspace(-1.2, 1.2, 97)
    np.testing.assert_allclose(a.tau_fuzzy(x), b.tau_fuzzy(x), atol=1e-12)
    np.testing.assert_allclose(a.alpha(x), b.alpha(x), atol=1e-12)


@pytest.mark.parametrize("args, match", [
    (["run", "--duration", "0"], r"--duration: '0' must be > 0"),
    (["run", "--duration", "abc"], r"'abc' is not a number"),
    (["run", "--bogus"], r"unrecognized arguments: --bogus"),
    (["config", "validate"], r"the following arguments are required: file"),
])
def test_usage_errors_are_one_line_exit_2(capsys, args, match):
    import re

    with pytest.raises(SystemExit) as info:
        main(args)
    err = capsys.readouterr().err
    assert info.value.code == 2 and err.count("\n") == 1 and re.search(match, err), err


@pytest.mark.parametrize("option", ["--scenarios", "--controllers"])
def test_empty_subset_is_an_error(tmp_path, capsys, option):
    out = tmp_path / "run"
    assert main(["run", option, ",", "--out", str(out), "--quiet", "--duration", "0.05"]) == 2
    assert "no " in capsys.readouterr().err and not out.exists()


def test_run_folder_config_is_what_ran(tmp_path, capsys):
    """config.toml: resolved gains, skipped scenarios disabled, only the run controllers."""
    out = tmp_path / "run"
    assert main(["run", "--out", str(out), "--quiet", "--duration", "0.05", "--no-figures",
                 "--no-animations", "--scenarios", "step,model_error",
                 "--controllers", "SMC,GTFSMC"]) == 0
    cfg = load_config(out / "config.toml")
    assert [c.name for c in cfg.controllers] == ["SMC", "GTFSMC"]
    assert not cfg.scenarios.disturbance.enabled and cfg.scenarios.model_error.enabled
    assert cfg.controller("GTFSMC").gains["alpha_input_scale"] == [4.59512, 5.28895, 9.96937]
    manifest = __import__("json").loads((out / "manifest.json").read_text())
    assert manifest["scenarios"] == ["step", "model_error"]
    assert manifest["controllers"] == ["SMC", "GTFSMC"]


# ---------------------------------------------------------------------- random edits
def _key_paths(data: dict, prefix: tuple = ()) -> list[tuple]:
    """Every key path of a TOML document, tables and values alike."""
    paths = []
    for key, value in data.items():
        paths.append((*prefix, key))
        if isinstance(value, dict):
            paths += _key_paths(value, (*prefix, key))
    return paths


def _random_edits():
    """(shipped config name, its data with 1-3 random edits): mostly a value replaced by one
    a user might type instead (a scaled, negated, zero, huge, NaN number, a list of another
    length, another type), sometimes a key deleted or a new key added."""
    from hypothesis import strategies as st

    from gtctlc.config import shipped_configs

    shipped = {name: tomllib.loads(path.read_text()) for name, path in shipped_configs().items()}
    scalars = st.one_of(st.booleans(), st.integers(-2**63, 2**63 - 1), st.floats(),
                        st.text(max_size=12))
    anything = st.one_of(scalars, st.lists(scalars, max_size=4),
                         st.dictionaries(st.text(max_size=6), scalars, max_size=2))
    numbers = st.one_of(st.sampled_from([0.0, -1.0, 1e-12, 1e9, 1e300, float("nan"),
                                         float("inf")]), st.floats(-1e3, 1e3))

    def near(value):
        if isinstance(value, bool):
            return st.one_of(st.booleans(), anything)
        if isinstance(value, int | float):
            return st.one_of(numbers, numbers.map(lambda f: value * f), st.integers(-5, 5),
                             st.lists(numbers, min_size=1, max_size=7))
        if isinstance(value, list):
            return st.one_of(st.lists(numbers, max_size=7), st.lists(st.text(max_size=8),
                                                                      max_size=4), numbers)
        if isinstance(value, str):
            return st.one_of(st.text(max_size=12), st.sampled_from(["", "CTC", "step", "rk4"]))
        return anything

    # the fast arms more often: ur5 and panda load Collada meshes (about 1.5 s each)
    names = st.sampled_from(["paper"] * 6 + ["double_pendulum"] * 3 + ["ur5", "panda"])

    @st.composite
    def edited(draw):
        name = draw(names)
        data = copy.deepcopy(shipped[name])
        for _ in range(draw(st.integers(1, 3))):
            path = draw(st.sampled_from(_key_paths(data) or [("name",)]))
            how = draw(st.sampled_from(["near"] * 6 + ["delete", "new key", "anything"]))
            if how == "new key" and isinstance(_get(data, path[:-1]), dict):
                path = (*path[:-1], draw(st.text(min_size=1, max_size=8)))
            value = (None if how == "delete" else draw(anything) if how != "near"
                     else draw(near(_get(data, path))))
            _set(data, path, value)
        return name, data

    return edited()


def _get(data, path):
    for key in path:
        data = data.get(key) if isinstance(data, dict) else None
    return data


def _set(data, path, value):
    node = _get(data, path[:-1])
    if not isinstance(node, dict):
        return
    if value is None:
        node.pop(path[-1], None)
    else:
        node[path[-1]] = value


def test_random_edits_of_the_shipped_configs_never_give_a_traceback(tmp_path, capsys):
    """`config validate` on any edit: exit 0, or exit 2 and one line; never an exception."""
    from hypothesis import HealthCheck, given, settings

    @settings(max_examples=30, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.function_scoped_fixture,
                                     HealthCheck.too_slow])
    @given(_random_edits())
    def check(case):
        name, data = case
        path = tmp_path / f"{name}.toml"
        path.write_text(tomli_w.dumps(data))
        status = main(["config", "validate", str(path)])
        out, err = capsys.readouterr()
        assert status in (0, 2), (status, err)
        if status == 0:
            assert err == "" and out.startswith(f"{path}: ok (")
        else:
            assert err.count("\n") == 1 and err.startswith("gtctlc: error: "), err
            assert "Traceback" not in err

    check()


@pytest.mark.parametrize("workers", [1, 2])
def test_the_timing_line_splits_the_total_into_its_phases(workers):
    """setup is what simulation, analysis and writing leave of the total (never below 0);
    the analysis phase is named, not hidden in setup; the parts of writing follow."""
    import re
    from types import SimpleNamespace

    from gtctlc.cli.run import CONSOLE_WIDTH, timing_line

    timings = {"simulation": 3.5, "analysis": 1.25, "writing": 2.75, "tables": 0.5,
               "figures": 2.0, "animations": 0.25}
    line = timing_line(SimpleNamespace(timings=timings, workers=workers), 13.7)
    head = line.split("\n")[0]
    assert head.startswith("13.7 s in all: setup 6.2 s, simulation 3.5 s, "
                           "analysis 1.2 s, writing 2.8 s"), line
    alongside = " on 2 workers alongside" if workers == 2 else ""
    assert re.search(rf"\(tables, traces 0\.5 s, animations 0\.2 s, figures 2\.0 s"
                     rf"{alongside}\)$", line), line
    assert all(len(part) <= CONSOLE_WIDTH for part in line.split("\n"))
    short = timing_line(SimpleNamespace(timings=timings, workers=1), 7.0)
    assert "setup 0.0 s" in short  # the phases overlap the total by rounding: not < 0
