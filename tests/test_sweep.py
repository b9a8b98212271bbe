"""Monte Carlo sweeps: identical tables on every backend, a plant perturbation that
CTC's nominal model feels, failures recorded per run, Ctrl-C, the CLI."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import tomllib

import numpy as np
import pytest

from gtctlc.analysis.metrics import trace_metrics
from gtctlc.cli import main
from gtctlc.config import parse_config, shipped_config
from gtctlc.errors import ArgumentError, ConfigError
from gtctlc.sim.engine import simulate
from gtctlc.study.cache import experiment_for
from gtctlc.study.executors import DaskExecutor, SerialExecutor
from gtctlc.study.plants import PlantSpec, SweepSpec, draw_plants
from gtctlc.study.suite import run_suite
from gtctlc.study.sweep import run_sweep
from gtctlc.study.sweep_result import summarize

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

PAPER = tomllib.loads(shipped_config("paper").read_text())


def short_config(duration: float = 0.3, amplitude: float | None = None, **top):
    """paper.toml on a short horizon (optionally a smaller step)."""
    data = copy.deepcopy(PAPER)
    data["simulation"]["duration"] = duration
    if amplitude is not None:
        data["reference"]["amplitude"] = amplitude
    data.update(top)
    return parse_config(data, source=shipped_config("paper"))


CFG = short_config()
TWO = ["CTC", "GTCTLC"]


# ---------------------------------------------------------------------- backends
def test_same_sweep_same_tables_serial_processes_dask(processes, dask_client, tmp_path):
    spec = SweepSpec(n=4)
    serial = run_sweep(CFG, spec, controllers=TWO)
    local = run_sweep(CFG, spec, controllers=TWO, executor=processes)
    with DaskExecutor(client=dask_client) as ex:
        dask = run_sweep(CFG, spec, controllers=TWO, executor=ex)
    assert serial.backend == "serial×1" and local.backend == "process×2"
    assert dask.backend.startswith("dask")
    assert len(serial.rows) == 4 * 2 * 3  # plants × controllers × joints
    assert set(serial.table.status) == {"ok"}
    texts = []
    for i, res in enumerate((serial, local, dask)):
        assert res.finished_runs == res.total_runs == 8 and not res.interrupted
        folder = tmp_path / str(i)
        res.write(folder, figures=i == 0)
        texts.append([(folder / f).read_text() for f in ("sweep.csv", "summary.csv",
                                                        "plants.csv")])
    assert serial.table.equals(local.table) and serial.table.equals(dask.table)
    assert texts[0] == texts[1] == texts[2]
    assert (tmp_path / "0" / "sweep_box.png").stat().st_size > 0
    assert (tmp_path / "0" / "sweep_box.svg").is_file()
    # rows come in plant × controller × joint order whatever order the runs finished in
    keys = [(r["plant"], r["controller"], r["joint"]) for r in local.rows]
    assert keys == [(p, c, j) for p in range(4) for c in TWO for j in ("joint1", "joint2",
                                                                         "joint3")]


def test_the_sweep_perturbs_the_plant_not_ctcs_model():
    # a 0.2 rad step stays clear of the torque limits, so CTC on an exact model keeps the
    # same error whatever the masses; on the nominal model its error must grow with them
    cfg = short_config(duration=0.5, amplitude=0.2)
    levels = (1.0, 1.3, 1.6, 2.0)
    plants = [PlantSpec(mass_scale=s, label=f"mass x{s}") for s in levels]
    res = run_sweep(cfg, plants=plants, controllers=["CTC"])
    table = res.table
    assert list(table.groupby("plant").mass_scale.first()) == list(levels)
    rms = table.groupby("plant").rms_error_rad.mean().to_numpy()
    assert np.all(np.diff(rms) > 0), rms
    per_joint = table.pivot_table(index="joint", columns="plant", values="rms_error_rad")
    assert np.all(np.diff(per_joint.to_numpy(), axis=1) > 0)
    # the same plants with CTC given the exact (perturbed) model: flat
    exp = experiment_for(cfg)
    exact = []
    for p in plants:
        plant = p.build(exp)
        tr = simulate(plant, exp.controller("CTC", model=plant), exp.reference, exp.settings,
                      q0=exp.home)
        exact.append(np.mean([m["rms_error_rad"] for m in trace_metrics(tr)]))
    growth = rms[-1] / rms[0] - 1
    spread = max(exact) / min(exact) - 1
    assert growth > 0.1 and spread < growth / 5, (growth, spread)
    assert rms[0] == pytest.approx(exact[0], rel=1e-9)  # scale 1 is the nominal plant


# ---------------------------------------------------------------------- failures
def test_a_raising_worker_and_a_diverging_plant_are_recorded_per_run(processes):
    plants = [
        PlantSpec(label="nominal"),
        PlantSpec(extra_viscous_friction=-200.0, label="unstable"),  # injects energy
        PlantSpec(payload_mass=1.0, payload_frame="wrist_center", label="typo"),  # raises
        PlantSpec(mass_scale=1.1, label="heavier"),
    ]
    res = run_sweep(CFG, plants=plants, controllers=TWO, executor=processes)
    assert res.finished_runs == res.total_runs == 8 and not res.interrupted
    status = res.table.groupby(["plant", "controller"]).status.first().unstack()
    assert list(status.loc[0]) == list(status.loc[3]) == ["ok", "ok"]
    assert list(status.loc[1]) == ["diverged", "diverged"]
    assert list(status.loc[2]) == ["error", "error"]
    rows = res.table.set_index(["plant", "controller", "joint"])
    diverged = rows.loc[(1, "CTC", "joint1")]
    assert "diverged at t =" in diverged.message and math.isnan(diverged.rms_error_rad)
    error = rows.loc[(2, "GTCTLC", "joint2")]
    assert error.message.startswith("RobotError: unknown frame 'wrist_center'")
    assert "did you mean 'wrist_centre'" in error.message
    assert math.isnan(error.itae)
    assert res.status_counts() == {c: {"ok": 2, "diverged": 1, "error": 1} for c in TWO}
    summ = [r for r in res.summary() if r["joint"] == "all" and r["metric"] == "itae"]
    assert [(r["failure_rate"], r["divergence_rate"], r["n_values"]) for r in summ] == [
        (0.5, 0.25, 6), (0.5, 0.25, 6)]


def test_ctrl_c_keeps_the_finished_runs(tmp_path):
    class Interrupted(SerialExecutor):
        """A serial executor whose user presses Ctrl-C after two tasks."""

        def imap(self, fn, items):
            for k, pair in enumerate(super().imap(fn, items)):
                if k == 2:
                    raise KeyboardInterrupt
                yield pair

    # one plant per task: two tasks are two plants × two controllers = 4 runs
    res = run_sweep(CFG, SweepSpec(n=3), controllers=TWO, executor=Interrupted(),
                    batch_size=1)
    assert res.interrupted and res.finished_runs == 4 and res.total_runs == 6
    assert len(res.rows) == 4 * 3 and {r["plant"] for r in res.rows} == {0, 1}
    res.write(tmp_path, figures=False)
    meta = json.loads((tmp_path / "sweep.json").read_text())
    assert meta["complete"] is False and meta["interrupted"] is True
    assert meta["finished_runs"] == 4


def test_the_table_does_not_depend_on_the_blocks():
    """One plant per task, two, or all in one batch: the same rows (a batch member
    equals its run alone)."""
    spec = SweepSpec(n=5)
    tables = [run_sweep(CFG, spec, controllers=TWO, batch_size=b).table for b in (1, 2, 5)]
    assert tables[0].equals(tables[1]) and tables[0].equals(tables[2])
    assert set(tables[0].status) == {"ok"}


def test_a_block_runs_every_controller_as_one_batch_and_each_row_is_its_run_alone(
        monkeypatch):
    """The paper's seven controllers on four plants (one with its own noise, one
    diverging) in one block, one batch of 28 members: every row's metrics are those of
    its run alone."""
    from gtctlc.analysis.metrics import METRIC_KEYS
    from gtctlc.study import experiment
    from gtctlc.study.sweep import plant_noise, signal_noise_power

    plants = [PlantSpec(label="nominal"), PlantSpec(mass_scale=1.2, disturbance_seed=3),
              PlantSpec(extra_viscous_friction=-200.0), PlantSpec(mass_scale=[0.9, 1.1, 1.0],
                                                                  payload_mass=0.5)]
    sizes = []
    batch = experiment.simulate_batch
    monkeypatch.setattr(experiment, "simulate_batch", lambda p, c, *a, **k: (
        sizes.append(len(c)), batch(p, c, *a, **k))[1])
    res = run_sweep(CFG, plants=plants)
    exp = experiment_for(CFG)
    assert sizes[-1] == 4 * len(exp.controller_names) == 28
    power = signal_noise_power(exp)
    rows = res.table.set_index(["plant", "controller", "joint"]).sort_index()
    for key, spec in enumerate(plants):
        plant = spec.build(exp)
        for name in exp.controller_names:
            alone = batch(plant, exp.controller(name), exp.reference, exp.settings,
                          q0=exp.home, disturbance=[plant_noise(exp, spec, power)]).trace(0)
            got = rows.loc[(key, name)]
            if not alone.success:
                assert key == 2 and set(got.status) == {"diverged"}
                assert set(got.message) == {alone.message}
                continue
            if name != "SMC-sgn":  # the sign-switching reference's health is its own
                assert set(got.status) == {"ok"}
            for j, m in enumerate(trace_metrics(alone)):
                for k in METRIC_KEYS:  # the same bits, so the same numbers (NaN where NaN)
                    assert got[k].iloc[j] == m[k] or (math.isnan(got[k].iloc[j])
                                                      and math.isnan(m[k])), (key, name, k)


# ---------------------------------------------------------------------- distribution
def test_draws_are_seeded_bounded_and_prefix_stable():
    spec = SweepSpec(n=5, mass_spread=0.3, payload_max=1.5, friction_max=0.8)
    a = draw_plants(CFG, spec, 3)
    assert a == draw_plants(CFG, spec, 3)
    assert draw_plants(CFG, SweepSpec(n=2, mass_spread=0.3, payload_max=1.5,
                                      friction_max=0.8), 3) == a[:2]
    assert draw_plants(CFG, SweepSpec(n=5, mass_spread=0.3, payload_max=1.5,
                                      friction_max=0.8, seed=7), 3) != a
    ms = np.array([p.mass_scale for p in a])
    assert np.all((ms >= 0.7) & (ms <= 1.3)) and len(set(ms.ravel())) == ms.size
    assert all(p.inertia_scale is None for p in a)  # inertia follows the mass
    assert all(0 <= p.payload_mass <= 1.5 for p in a)
    fr = np.array([p.extra_viscous_friction for p in a])
    assert np.all((fr >= 0) & (fr <= 0.8))
    assert all(p.disturbance_seed is not None for p in a)  # paper.toml: disturbance on
    assert len({p.disturbance_seed for p in a}) == 5
    # the switches change what is used, not the stream: same masses, same noise seeds
    other = draw_plants(CFG, dataclasses.replace(spec, inertia_spread=0.1), 3)
    assert [p.mass_scale for p in other] == [p.mass_scale for p in a]
    assert [p.disturbance_seed for p in other] == [p.disturbance_seed for p in a]
    assert all(p.inertia_scale is not None for p in other)
    quiet = draw_plants(CFG, dataclasses.replace(spec, disturbance=False), 3)
    assert all(p.disturbance_seed is None for p in quiet)
    no_frame = copy.deepcopy(PAPER)
    no_frame["scenarios"]["model_error"] = {"enabled": True, "mass_scale": 1.2}
    cfg = parse_config(no_frame, source=shipped_config("paper"))
    assert all(p.payload_mass == 0 for p in draw_plants(cfg, SweepSpec(n=3), 3))


def test_disturbed_plants_get_their_own_noise():
    plants = [PlantSpec(label="quiet"), PlantSpec(disturbance_seed=1),
              PlantSpec(disturbance_seed=2)]
    res = run_sweep(CFG, plants=plants, controllers=["CTC"])
    # the power by DESIGN's formula, fraction · mean(τ_signal²) · T_s, in NumPy
    d = CFG.scenarios.disturbance
    signal = run_suite(CFG, scenarios=["step"]).trace("step", d.signal_controller)
    by_hand = d.power_fraction * np.mean(signal.tau**2, axis=0) * d.sample_time
    assert res.noise_power is not None
    np.testing.assert_allclose(res.noise_power, by_hand, rtol=1e-12, atol=0)
    itae = res.table.groupby("plant").itae.sum().to_numpy()
    assert len(set(np.round(itae, 12))) == 3


def test_summary_statistics_match_numpy():
    rows = [{"plant": p, "controller": "C", "joint": j, "status": "ok",
             **{k: float(p + 10 * i) for k in ("itae", "rms_error_rad")}}
            for p in range(5) for i, j in enumerate(("a", "b"))]
    rows.append({"plant": 5, "controller": "C", "joint": "a", "status": "diverged",
                 "itae": math.nan, "rms_error_rad": math.nan})
    out = {(r["joint"], r["metric"]): r for r in summarize(rows)}
    a = out[("a", "itae")]
    vals = np.arange(5.0)
    assert a["n_runs"] == 6 and a["n_diverged"] == 1 and a["failure_rate"] == 1 / 6
    assert a["mean"] == vals.mean() and a["std"] == pytest.approx(vals.std(ddof=1))
    assert (a["p5"], a["p50"], a["p95"]) == tuple(np.percentile(vals, [5, 50, 95]))
    pooled = out[("all", "itae")]
    assert pooled["n_values"] == 10 and pooled["max"] == 14.0


def test_summary_is_bit_for_bit_numpy_group_by_group():
    """The statistics computed a block of metrics at a time equal NumPy's on each group's
    finite values alone (==, not approx): groups of 1, 7 and 300 values (pairwise sums
    from 8 on), a NaN and an infinity in a metric, a controller with no ok run."""
    rng = np.random.default_rng(5)
    rows = []
    for c, plants in (("one", 1), ("seven", 7), ("many", 300), ("none", 3)):
        for p in range(plants):
            for j in ("a", "b"):
                itae = math.nan if (c == "many" and p % 11 == 4) else float(rng.lognormal())
                rows.append({"plant": p, "controller": c, "joint": j,
                             "status": "diverged" if c == "none" else "ok", "itae": itae,
                             "chattering": math.inf if p == 2 and c == "seven" else
                             float(rng.normal(0, 1e-6)), "rms_error_rad": float(p)})
    for r in summarize(rows):
        sel = [x[r["metric"]] for x in rows if x["controller"] == r["controller"]
               and x["status"] == "ok" and r["joint"] in (x["joint"], "all")]
        vals = np.array(sel, dtype=float)
        vals = vals[np.isfinite(vals)]
        assert r["n_values"] == vals.size
        if not vals.size:
            assert math.isnan(r["mean"]) and math.isnan(r["p50"]) and math.isnan(r["max"])
            continue
        assert (r["mean"], r["min"], r["max"]) == (vals.mean(), vals.min(), vals.max())
        assert math.isnan(r["std"]) if vals.size == 1 else r["std"] == vals.std(ddof=1)
        assert [r[f"p{q}"] for q in (5, 25, 50, 75, 95)] == \
            np.percentile(vals, [5, 25, 50, 75, 95]).tolist()


# ---------------------------------------------------------------------- validation
@pytest.mark.parametrize("make, match", [
    (lambda: SweepSpec(n=0), r"sweep n = 0: expected an integer ≥ 1"),
    (lambda: SweepSpec(mass_spread=1.0), r"mass_spread = 1.0: expected a number in \[0, 1\)"),
    (lambda: SweepSpec(mass_spread=-0.1), r"mass_spread = -0.1"),
    (lambda: SweepSpec(inertia_spread=float("nan")), r"inertia_spread = nan"),
    (lambda: SweepSpec(payload_max=-1.0), r"payload_max = -1.0: expected a finite number ≥ 0"),
    (lambda: SweepSpec(friction_max=float("inf")), r"friction_max = inf"),
    (lambda: PlantSpec(mass_scale=0.0), r"mass_scale = 0.0 must be finite and > 0"),
    (lambda: PlantSpec(payload_mass=-2.0), r"payload_mass = -2.0"),
    (lambda: PlantSpec(disturbance_seed=-1), r"disturbance_seed = -1"),
    (lambda: run_sweep(CFG, SweepSpec(n=1), controllers=["GTCTCL"]),
     r"unknown controller 'GTCTCL' \(did you mean 'GTCTLC'\?\)"),
    (lambda: run_sweep(CFG, SweepSpec(n=1), controllers=["CTC", "CTC"]),
     r"controllers 'CTC' and 'CTC' are the same name"),
])
def test_bad_input_is_rejected(make, match):
    with pytest.raises(ConfigError, match=match):
        make()


def test_bad_plants_are_argument_errors():
    with pytest.raises(ArgumentError, match=r"the plant list is empty"):
        run_sweep(CFG, plants=[])
    with pytest.raises(ArgumentError, match=r"plants\[0\] = 1.2: expected a PlantSpec"):
        run_sweep(CFG, plants=[1.2])


# ---------------------------------------------------------------------- CLI
def test_cli_sweep_starts_its_workers_before_it_imports_numpy(tmp_path):
    """The workers' start-up (the forkserver's preload, ~1 s) overlaps this process's own
    imports: in a fresh interpreter, neither NumPy (which reading the config imports)
    nor Pinocchio is imported yet when the executor starts (Executor.start recorded; one
    worker, so no process is started)."""
    import subprocess
    import sys

    code = ("import sys\n"
            "from gtctlc.study.executors import base\n"
            "seen = []\n"
            "base.Executor.start = lambda self: seen.append(sorted(\n"
            "    {'numpy', 'pinocchio', 'matplotlib'} & set(sys.modules)))\n"
            "from gtctlc.cli import main\n"
            "status = main(['sweep', sys.argv[1], '--n', '1', '--duration', '0.02',\n"
            "               '--controllers', 'CTC', '--workers', '1', '--no-figures',\n"
            "               '-q', '--out', sys.argv[2]])\n"
            "print(status, seen, 'numpy' in sys.modules)\n")
    done = subprocess.run([sys.executable, "-c", code, str(shipped_config("paper")),
                           str(tmp_path / "sw")], capture_output=True, text=True, timeout=300)
    assert done.stdout.splitlines()[-1] == "0 [[]] True", done.stderr


def test_cli_sweep_refuses_an_existing_folder_before_its_workers_start(tmp_path, monkeypatch,
                                                                      capsys):
    """An existing --out is refused at once: no executor started (whose workers' start-up
    the refusal would then wait for), one line, exit 2, the folder untouched."""
    from gtctlc.cli import main
    from gtctlc.study.executors import base, process

    started = []
    for cls in (base.Executor, process.ProcessExecutor):
        monkeypatch.setattr(cls, "start", lambda self: started.append(self))
    out = tmp_path / "taken"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    status = main(["sweep", str(shipped_config("paper")), "--n", "1", "--workers", "2",
                   "-q", "--out", str(out)])
    assert status == 2 and started == []
    assert "already exists" in capsys.readouterr().err
    assert (out / "mine.txt").read_text() == "keep"


def test_cli_sweep_writes_the_folder(tmp_path, capsys):
    out = tmp_path / "sw"
    args = ["sweep", str(shipped_config("paper")), "--n", "2", "--duration", "0.2",
            "--controllers", "CTC", "--workers", "1", "--no-disturbance", "--out", str(out),
            "--quiet"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "| CTC | rms_error_rad | 2 |" in printed and "2/2 runs complete" in printed
    for name in ("sweep.csv", "summary.csv", "plants.csv", "sweep.json", "config.toml",
                 "sweep_box.png", "sweep_box.svg", "manifest.json"):
        assert (out / name).is_file(), name
    lines = (out / "sweep.csv").read_text().splitlines()
    assert len(lines) == 1 + 2 * 3
    assert main(args) == 2  # the folder exists now
    assert "already exists; pass --force" in capsys.readouterr().err
    assert main(args + ["--force", "--no-figures"]) == 0


@pytest.mark.parametrize("extra, match", [
    (["--mass-spread", "1.5"], "mass_spread = 1.5: expected a number in [0, 1)"),
    (["--controllers", "SMCC"], "unknown controller 'SMCC' (did you mean 'SMC'?)"),
    (["--n", "0"], "argument --n: '0' must be ≥ 1"),
])
def test_cli_sweep_bad_input_is_one_line_and_exit_2(extra, match, tmp_path, capsys):
    if extra[0] == "--n":  # argparse's own errors exit 2 through SystemExit
        with pytest.raises(SystemExit) as exc:
            main(["sweep", "paper", *extra])
        assert exc.value.code == 2 and match in capsys.readouterr().err
        return
    args = ["sweep", "paper", "--n", "1", "--duration", "0.1", "--out",
            str(tmp_path / "x"), "--quiet", *extra]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("gtctlc: error: ") and match in err and "\n" not in err
    assert not (tmp_path / "x").exists()
