"""The [realism] table and its presets: read by name or by parts, the presets' numbers
(the quantum from counts and gears, the PUMA's friction), their assumptions printed by
`gtctlc config show`, bad input as one clear error (exit 2), ideal as today's config."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from gtctlc.config import load_config
from gtctlc.config.reader import parse_config
from gtctlc.config.realism import PRESETS, preset_table
from gtctlc.errors import ConfigError
from gtctlc.sim.realism import Actuation, Realism, Sensing

from conftest import cli, one_error


@pytest.fixture(scope="module")
def paper_data():
    return load_config("paper").to_dict()


def _with(data, realism=None, **simulation):
    out = copy.deepcopy(data)
    if realism is not None:
        out["realism"] = realism
    out["simulation"].update(simulation)
    return out


def test_no_realism_and_ideal_are_todays_config(paper_data):
    """No [realism] and realism = "ideal" both give the ideal loop, and the config's
    tables (what run folders record) do not grow a [realism]."""
    for given in (None, "ideal", {"preset": "ideal"}):
        cfg = parse_config(_with(paper_data, given))
        assert cfg.realism.is_ideal and cfg.realism.name == "ideal"
        assert "realism" not in cfg.to_dict()
    assert parse_config(paper_data).to_toml() == load_config("paper").to_toml()


def test_the_shipped_presets(paper_data):
    assert set(PRESETS) == {"puma-1khz", "cobot-500hz"}
    r = parse_config(_with(paper_data, "puma-1khz")).realism
    assert r.name == "puma-1khz" and r.control_dt == 1e-3 and r.seed == 2011
    assert r.actuation.delay_samples == 1 and r.sensing.velocity == "estimated"
    # the quantum from its numbers: 2π/(4000·|G|) at the joints
    np.testing.assert_allclose(r.sensing.quantum(3),
                               [2 * math.pi / (4000 * g) for g in (62.6111, 107.815, 53.7063)],
                               rtol=1e-15)
    np.testing.assert_allclose(r.sensing.quantum(3), [2.509e-5, 1.457e-5, 2.925e-5],
                               rtol=2e-4)  # as its assumptions state them
    assert r.friction.coulomb_negative[0] / 97.6 == pytest.approx(0.28, abs=0.005)
    assert len(r.assumptions) >= 5


def test_cobot_preset_sets_the_loops_rates(paper_data):
    """A preset's control_dt and plant_dt become the run's where [simulation] gives none;
    18-bit joint encoders: quantum 2π/2^18."""
    data = _with(paper_data, "cobot-500hz")
    for key in ("control_dt", "plant_dt"):
        data["simulation"].pop(key, None)
    cfg = parse_config(data)
    assert cfg.simulation.control_dt == 0.002 and cfg.simulation.substeps == 4
    r = cfg.realism
    np.testing.assert_allclose(r.sensing.quantum(3), 2 * math.pi / 2 ** 18, rtol=1e-15)
    assert r.sensing.delay_samples + r.actuation.delay_samples == 2
    assert r.actuation.lag == 0.001


def test_a_table_overrides_its_preset_key_by_key(paper_data):
    cfg = parse_config(_with(paper_data, {"preset": "puma-1khz", "seed": 5, "jitter": 1e-4,
                                          "sensing": {"position_noise": 1e-6},
                                          "friction": {"scale": 0.5}}))
    r = cfg.realism
    assert r.name == "puma-1khz" and r.seed == 5 and r.jitter == 1e-4
    assert r.sensing.position_noise == 1e-6 and r.sensing.encoder_counts == 4000
    assert r.friction.scale == 0.5 and r.friction.viscous == [5.80, 9.50, 3.98]
    custom = parse_config(_with(paper_data, {"actuation": {"delay_samples": 2}})).realism
    assert custom.name == "custom" and custom.actuation.delay_samples == 2


def test_the_resolved_config_reads_back_to_the_same_loop(paper_data):
    cfg = parse_config(_with(paper_data, "puma-1khz"))
    again = parse_config(cfg.to_dict())
    assert again.realism == cfg.realism


@pytest.mark.parametrize("realism, simulation, match", [
    ({"sensing": {"position_quantum": -1e-4}}, {}, r"position_quantum"),
    ({"sensing": {"delay_samples": -1}}, {}, r"delay_samples"),
    ({"actuation": {"delay_samples": 20000}}, {}, r"delay_samples = 20000: the run has "
                                                  r"10000 control periods"),
    ({"actuation": {"lag": 0.0}}, {}, r"lag"),
    ({"actuation": {"lag": -1e-3}}, {}, r"lag"),
    ({"actuation": {"lag": 1e-3}}, {}, r"lag = 0.001 s needs an RK4 step of at most "
                                       r"T_a/2 = 0.0005 s"),
    ({"sensing": {"velocity": "estimated", "velocity_cutoff": 600.0}}, {},
     r"velocity_cutoff = 600 Hz: expected below the Nyquist frequency 500 Hz"),
    ({"sensing": {"velocity": "estimatd"}}, {}, r"did you mean 'estimated'"),
    ({"jitter": 0.002}, {}, r"jitter = 0.002 s: expected below control_dt"),
    ("puma-1khx", {}, r"realism preset 'puma-1khx' is not one of .*did you mean 'puma-1khz'"),
    ("puma-1khz", {"control_dt": 0.002}, r"runs at control_dt = 0.001 s"),
    ({"actuation": {"ripple": 1.5}}, {}, r"ripple = 1.5"),
    ({"sensing": {"encoder_counts": 4000, "position_quantum": 1e-4}}, {}, r"not both"),
    ({"sensing": {"bogus": 1}}, {}, r"bogus"),
    ({"jitter": 1e-4}, {"integrator": "scipy"}, r"needs integrator = \"rk4\""),
    (3, {}, r"realism = 3: expected a preset's name"),
    ({"preset": 3}, {}, r"realism.preset = 3: expected a preset's name"),
    ({"preset": "puma-1khz", "sensing": 1.0}, {}, r"realism.sensing = 1.0: expected a table"),
    ({"sensing": {"encoder_counts": 4000, "gear_ratio": [1.0, 0.0, 2.0]}}, {},
     r"gear_ratio = \[1.0, 0.0, 2.0\]: expected a non-zero ratio"),
    ({"sensing": {"velocity": "estimated", "velocity_noise": 0.1}}, {},
     r"velocity_noise applies to velocity = \"true\""),
    ({"sensing": {"velocity_cutoff": 50.0}}, {}, r"velocity_cutoff filters an estimated"),
    ({"actuation": {"ripple": 0.1}}, {}, r"ripple > 0 needs ripple_periods"),
    ({"actuation": {"envelope": "motor"}}, {}, r"did you mean 'motoring'"),
])
def test_bad_realism_is_one_clear_error(paper_data, realism, simulation, match):
    with pytest.raises(ConfigError, match=match):
        parse_config(_with(paper_data, realism, **simulation))


def test_per_joint_lengths_are_checked_on_the_arm(paper_data):
    from gtctlc.study.experiment import build_experiment

    cfg = parse_config(_with(paper_data, {"friction": {"viscous": [1.0, 2.0]}}))
    with pytest.raises(ConfigError, match=r"friction.viscous"):
        build_experiment(cfg)


def test_cli_shows_the_assumptions_and_refuses_bad_input(capsys, tmp_path, paper_data):
    from gtctlc.config.schema import Config  # noqa: F401 (the config's TOML writer)

    good = tmp_path / "real.toml"
    good.write_text(parse_config(_with(paper_data, "puma-1khz")).to_toml())
    status, out, _ = cli(capsys, "config", "show", good)
    assert status == 0
    for line in preset_table("puma-1khz")["assumptions"]:
        assert line in out
    bad = tmp_path / "bad.toml"
    bad.write_text(good.read_text().replace("velocity_cutoff = 100.0",
                                            "velocity_cutoff = 900.0"))
    status, _, err = cli(capsys, "config", "validate", bad)
    assert status == 2
    one_error(err, r"velocity_cutoff = 900 Hz: expected below the Nyquist frequency")


def test_is_ideal_of_the_parts():
    assert Realism().is_ideal and Realism(sensing=Sensing(), actuation=Actuation()).is_ideal
    assert not Realism(jitter=1e-4).is_ideal
    assert not Realism(sensing=Sensing(delay_samples=1)).is_ideal
    assert not Realism(actuation=Actuation(ripple=0.1, ripple_periods=3.0)).is_ideal


def test_the_readmes_realism_table_is_a_valid_loop(paper_data):
    """The guide's "A realistic digital loop" (docs/guide/realism.md):
    its TOML block reads on the paper's PUMA
    (at the RK4 step its 1 ms lag needs) and builds there."""
    import tomllib
    from pathlib import Path

    from gtctlc.study.experiment import build_experiment

    readme = (Path(__file__).resolve().parents[1] / "docs/guide/realism.md").read_text()
    section = readme.split("## A realistic digital loop")[1].split("\n## ")[0]
    block = section.split("```toml\n")[1].split("```")[0]
    table = tomllib.loads(block)["realism"]
    cfg = parse_config(_with(paper_data, table, plant_dt=5e-4))
    r = cfg.realism
    assert r.name == "puma-1khz" and r.actuation.lag == 1e-3 and r.friction.static == 30.0
    build_experiment(cfg.with_duration(0.1))


def test_a_presets_plant_dt_is_the_largest_step_it_allows(paper_data):
    data = _with(paper_data, "cobot-500hz", control_dt=0.002, plant_dt=0.00025)
    assert parse_config(data).simulation.substeps == 8
    with pytest.raises(ConfigError, match=r"needs plant_dt ≤ 0.0005 s; the run's is 0.001 s"):
        parse_config(_with(paper_data, "cobot-500hz", control_dt=0.002, plant_dt=0.001))


def test_an_envelope_needs_the_joints_effort_limit():
    from gtctlc.sim.actuation import BatchActuation

    with pytest.raises(ConfigError, match=r"no_load_speed on joint 'a': the torque–speed "
                                          r"envelope needs the joint's effort limit"):
        BatchActuation([Actuation(no_load_speed=1.0)], np.array([[np.inf, 10.0]]), ["a", "b"])
