"""``gtctlc bench``: the scores from bench.csv by hand, the verdicts that must hold, the
same tables on every backend, the folder, and bad input.

The bench is kept small: the PUMA's three joints, 2.5 s runs (the post-transient window
from 1.5 s), 3 levels, a 0.5 rad travel (a 1 s quintic).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math

import numpy as np
import pytest

from gtctlc.bench import run_bench
from gtctlc.bench.criteria import CRITERIA, CRITERION_NAMES, PENDING
from gtctlc.config import parse_config
from gtctlc.config.bench import BenchConfig
from gtctlc.errors import ConfigError
from gtctlc.study.executors import Completed, DaskExecutor, TaskError

from conftest import cli, one_error

pytestmark = [pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning"),
              pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning")]

#: A controller that always diverges: K_v·dt = 2.3 > 2 rings up at 1 kHz (unsaturated).
WILD = {"type": "CTC", "kp": 100.0, "kv": 2300.0}


def _config(controllers=None, saturate=True, **bench):
    return parse_config({
        "robot": {"urdf": "puma560_3dof.urdf", "home": [-0.5, -0.5, -1.0],
                  "armature": [0.784, 2.325, 0.577],
                  "known_nonphysical_inertias": ["link1", "link3"]},
        "simulation": {"duration": 2.5, "saturate": saturate},
        "reference": {"amplitude": 0.5},
        "controllers": controllers or {"CTC": {}, "SMC": {}},
        # Corke's friction for the friction criterion (the URDF gives none: refused)
        "bench": {"levels": 3, "quintic_duration": 1.0, "transient": 1.5,
                  "friction_preset": "puma-1khz", **bench}})


def _read(path):
    with open(path, encoding="utf-8") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """The small bench through the CLI, serially: its folder."""
    tmp = tmp_path_factory.mktemp("bench")
    (tmp / "small.toml").write_text(_config().to_toml(), encoding="utf-8")
    from gtctlc.cli import main

    assert main(["bench", str(tmp / "small.toml"), "--out", str(tmp / "out"),
                 "--workers", "1", "-q"]) == 0
    return tmp / "out"


def test_the_score_from_bench_csv_by_hand(folder):
    rows, score = _read(folder / "bench.csv"), _read(folder / "score.csv")
    assert len(rows) == len(CRITERIA) * 3 * 3 * 2  # criteria × levels × tasks × controllers
    for name in ("CTC", "SMC"):
        per = []
        for crit in CRITERION_NAMES:
            mine = [r for r in rows if r["controller"] == name and r["criterion"] == crit]
            assert len(mine) == 9
            passed = sum(r["success"] == "True" for r in mine)
            assert all((r["reason"] == "") == (r["success"] == "True") for r in mine)
            s = next(s for s in score if (s["controller"], s["criterion"]) == (name, crit))
            assert (int(s["runs"]), int(s["passed"])) == (9, passed)
            assert float(s["score_pct"]) == pytest.approx(100 * passed / 9, abs=1e-12)
            per.append(100 * passed / 9)
        overall = next(s for s in score if (s["controller"], s["criterion"]) ==
                       (name, "overall"))
        assert float(overall["score_pct"]) == pytest.approx(sum(per) / len(CRITERIA), abs=1e-12)


def test_ctc_on_the_exact_model_passes_its_nominal_level(folder):
    rows = [r for r in _read(folder / "bench.csv") if r["controller"] == "CTC"]
    at_nominal = [r for r in rows if float(r["level"]) == (1.0 if r["criterion"] == "mass"
                                                            else 0.0)]
    assert len(at_nominal) == len(CRITERIA) * 3 and all(r["success"] == "True" for r in at_nominal)
    # the far ends of the model error leave CTC's gravity compensation off: it fails there
    far = [r for r in rows if r["criterion"] == "mass" and r["level_index"] in ("0", "2")]
    assert not any(r["success"] == "True" for r in far)
    assert all("RMS error" in r["reason"] for r in far)


def test_a_known_payload_gives_ctc_its_exact_model_back():
    known = run_bench(_config({"CTC": {}}, payload_known=True), criteria=["payload"])
    unknown = run_bench(_config({"CTC": {}}), criteria=["payload"])
    assert all(r["success"] for r in known.rows)
    assert not all(r["success"] for r in unknown.rows)  # 2 kg unknown at the wrist


def test_a_controller_that_always_diverges_scores_zero():
    mixed = run_bench(_config({"CTC": {}, "Wild": WILD}, saturate=False),
                      criteria=["mass", "pushes"])
    wild = [r for r in mixed.rows if r["controller"] == "Wild"]
    assert len(wild) == 2 * 3 * 3
    assert all(r["reason"].startswith("diverged at t = ") and not r["success"] for r in wild)
    board = {r["controller"]: r for r in mixed.leaderboard()}
    assert board["Wild"]["overall"] == 0.0 and board["CTC"]["overall"] > 0
    alone = run_bench(_config({"CTC": {}}, saturate=False), criteria=["mass", "pushes"])
    assert repr([r for r in mixed.rows if r["controller"] == "CTC"]) == repr(alone.rows)


def test_the_same_tables_serially_on_processes_and_on_dask(processes, dask_client):
    cfg = _config(criteria=["noise", "payload"])
    serial = run_bench(cfg)
    local = run_bench(cfg, executor=processes)
    with DaskExecutor(client=dask_client) as ex:
        dask = run_bench(cfg, executor=ex)
    assert (serial.backend, local.backend) == ("serial×1", "process×2")
    assert repr(serial.rows) == repr(local.rows) == repr(dask.rows)  # NaN-safe
    assert serial.scores() == local.scores() == dask.scores()
    noisy = [r for r in serial.rows if r["criterion"] == "noise" and r["level"] > 0]
    assert noisy and len({r["rms_pct"] for r in noisy}) == len(noisy)  # the noise is there


def test_an_interrupt_keeps_the_criteria_that_finished():
    from gtctlc.bench.result import BenchResult
    from gtctlc.bench.runs import BenchBlock

    cfg = _config()
    blocks = [BenchBlock(cfg, task, crit, ((0, 0.0),), ("CTC",))
              for crit in ("payload", "noise") for task in ("step", "sines")]
    row = {"success": True, "reason": "", "controller": "CTC", "level_index": 0}
    done = Completed(4, {0: [{**row, "criterion": "payload", "task": "step"}],
                         1: [{**row, "criterion": "payload", "task": "sines"}],
                         3: [{**row, "criterion": "noise", "task": "sines"}]},
                     interrupted=True)
    result = BenchResult.collect(cfg, blocks, done, "serial×1")
    assert result.criteria == ["payload"] and result.not_run == ["noise"]
    assert [r["task"] for r in result.rows] == ["step", "sines"] and result.interrupted
    errored = Completed(4, {i: TaskError(i, "RuntimeError", "boom") for i in range(4)})
    failed = BenchResult.collect(cfg, blocks, errored, "serial×1")
    assert len(failed.rows) == 4 and all(r["reason"] == "error: RuntimeError: boom"
                                         for r in failed.rows)


def test_the_folder(folder):
    names = {p.name for p in folder.iterdir()}
    assert {"bench.csv", "score.csv", "report.html", "config.toml", "manifest.json",
            "figures"} <= names
    assert sorted(p.name for p in (folder / "figures").iterdir()) == sorted(
        f"bench_{c}.png" for c in CRITERION_NAMES)
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert "Leaderboard" in html and "overall [%]" in html
    for name in PENDING:
        assert f"{name} (" in html and "not yet available" in html
    if not PENDING:
        assert "Every criterion of the protocol is in this score" in html
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["command"] == "bench" and "interrupted" not in manifest
    from gtctlc.config import load_config

    again = load_config(folder / "config.toml")  # the config as it ran, gains explicit
    assert again.bench.levels == 3 and again.controller("CTC").gains["kp"]


def test_mass_levels_are_geometric_and_the_others_linear():
    b = BenchConfig()
    mass = CRITERIA[CRITERION_NAMES.index("mass")].levels(b, 11)
    np.testing.assert_allclose(mass, [0.5 * 4 ** (k / 10) for k in range(11)], rtol=1e-14)
    assert mass[5] == pytest.approx(1.0, abs=1e-15)
    pushes = CRITERIA[CRITERION_NAMES.index("pushes")].levels(b, 5)
    np.testing.assert_allclose(pushes, [0, 0.125, 0.25, 0.375, 0.5], atol=1e-15)


@pytest.mark.parametrize("bench, match", [
    ({"levels": 1}, r"bench.levels = 1: expected an integer ≥ 2"),
    ({"tasks": ["stpe"]}, r"bench.tasks: 'stpe' is not a task \(did you mean 'step'\?\)"),
    ({"criteria": ["mas"]}, r"bench.criteria: 'mas' is not a criterion \(did you mean "
                            r"'mass'\?\)"),
    ({"transient": 3.0}, r"bench.transient = 3.0 s: expected less than the run's duration"),
    ({"noise_max": -0.1}, r"bench.noise_max = -0.1: expected a number > 0"),
    ({"rms_pct": -1.0}, r"bench.rms_pct = -1.0: expected a share ≥ 0 %"),
    ({"fail_flags": ["chatter"]}, r"'chatter' is not a health flag of a run \(did you mean "
                                  r"'chattering'\?\)"),
    ({"mass_scale_min": 2.0}, r"expected 0 < min < max"),
    ({"sine_frequencies": [0.2]}, r"expected two frequencies > 0 Hz"),
    ({"levles": 3}, r"unknown key bench.levles \(did you mean 'levels'\?\)"),
])
def test_bad_bench_input_is_one_line_and_exit_2(tmp_path, capsys, bench, match):
    text = _config().to_toml()
    data = {**__import__("tomllib").loads(text)}
    data["bench"] = {**data.get("bench", {}), **bench}
    import tomli_w

    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    status, _, err = cli(capsys, "bench", path, "--out", tmp_path / "out", "-q")
    assert status == 2
    one_error(err, match)
    assert not (tmp_path / "out").exists()


def test_bad_options(tmp_path, capsys):
    status, _, err = cli(capsys, "bench", "puma_bench", "--criteria", "mass,pushs",
                         "--out", tmp_path / "o", "-q")
    assert status == 2
    one_error(err, r"'pushs' is not a criterion \(did you mean 'pushes'\?\)")
    with pytest.raises(ConfigError, match="bench.levels = 1"):
        run_bench(_config(), levels=1)


def test_a_task_the_arm_cannot_follow_is_a_config_error():
    from gtctlc.errors import TrajectoryError

    with pytest.raises(TrajectoryError, match=r"bench task 'quintic': reference \(quintic\) on "
                                        r"joint '.*' needs \|q̇_d\|"):
        run_bench(dataclasses.replace(_config(), bench=dataclasses.replace(
            _config().bench, quintic_duration=0.2)))


def test_the_shipped_benches():
    from gtctlc.config import load_config
    from gtctlc.controllers.registry import TYPES

    for name, payload in (("puma_bench", 2.5), ("ur5_bench", 5.0)):
        cfg = load_config(name)
        assert [c.type for c in cfg.controllers] == list(TYPES)  # every registered family
        assert cfg.bench.levels == 11 and cfg.bench.payload_max == payload
        assert math.isclose(cfg.bench.rms_pct, 3.0)


def test_a_shipped_bench_scores_friction_only_where_it_has_friction_to_scale():
    """puma_bench scales Corke's Puma560 friction (the puma-1khz preset's); ur5_bench leaves
    the criterion out, its URDF giving no friction (each level would be the nominal run)."""
    import numpy as np

    from gtctlc.bench.loop_levels import reference_friction
    from gtctlc.config import load_config
    from gtctlc.robot.configured import build_robot

    puma = load_config("puma_bench")
    assert puma.bench.criteria is None or "friction" in puma.bench.criteria
    ref = reference_friction(puma.realism, puma.bench)
    assert np.all(np.asarray(ref.coulomb_positive) > 0)  # Corke's F_c+ [N·m]
    ur5 = load_config("ur5_bench")
    assert "friction" not in ur5.bench.criteria and "delay" in ur5.bench.criteria
    model = build_robot(ur5).model
    assert not np.any(model.friction) and not np.any(model.damping)


def test_sigterm_keeps_the_criteria_that_finished(tmp_path):
    """SIGTERM once the first criterion's block is done: exit 143, a folder with that
    criterion scored whole, the others named as not run; no staging folder left."""
    import signal

    from conftest import gtctlc_process

    cfg = _config({"CTC": {}}, tasks=["step"], criteria=["payload", "noise", "pushes"],
                  duration=6.0)
    (tmp_path / "b.toml").write_text(cfg.to_toml(), encoding="utf-8")
    proc = gtctlc_process(["bench", "b.toml", "--out", "out", "--workers", "1"], tmp_path)
    assert proc.stderr is not None
    lines = []
    for line in proc.stderr:
        lines.append(line)
        if line.startswith("[1/3] payload/step: "):
            proc.send_signal(signal.SIGTERM)
            break
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, (lines, err)
    assert "gtctlc: bench interrupted by SIGTERM; the criteria that finished (payload)" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.toml", "out"]
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["interrupted"] is True
    assert manifest["criteria_not_run"] == ["noise", "pushes"]
    assert {r["criterion"] for r in _read(tmp_path / "out" / "score.csv")} == {"payload",
                                                                               "overall"}
    assert len(_read(tmp_path / "out" / "bench.csv")) == 3
    assert "INTERRUPTED" in (tmp_path / "out" / "report.html").read_text(encoding="utf-8")
