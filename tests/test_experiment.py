"""Building an experiment: the model-error plant, controllers by family, no robot for the
fuzzy laws, the config as it ran."""

from __future__ import annotations

import numpy as np

from gtctlc.config import load_config
from gtctlc.controllers import CTC, SMC
from gtctlc.study.experiment import build_experiment


def test_model_error_plant_differs_while_ctc_smc_keep_the_nominal_model():
    exp = build_experiment(load_config("paper"))
    plant = exp.plant("model_error")
    q = exp.home
    assert not np.allclose(plant.mass_matrix(q), exp.robot.mass_matrix(q))
    assert not np.allclose(plant.gravity(q), exp.robot.gravity(q))
    for name in ("CTC", "SMC"):
        ctrl = exp.controller(name)
        assert isinstance(ctrl, CTC | SMC)
        assert ctrl.model is exp.robot
        np.testing.assert_array_equal(ctrl.model.mass_matrix(q), exp.robot.mass_matrix(q))
    # and the nominal robot itself was not modified by building the plant
    fresh = build_experiment(load_config("paper")).robot
    np.testing.assert_array_equal(fresh.mass_matrix(q), exp.robot.mass_matrix(q))


def test_fuzzy_controllers_are_never_handed_a_robot():
    exp = build_experiment(load_config("paper"))
    for name in ("FSMC", "CTLC", "GTFSMC", "GTCTLC"):
        ctrl = exp.controller(name)
        assert not ctrl.uses_model
        assert not any(type(v).__name__ == "Robot" for v in vars(ctrl).values())


def test_make_controller_builds_each_family_as_the_registry_says():
    from gtctlc.controllers.registry import family

    exp = build_experiment(load_config("paper"))
    for cc in exp.config.controllers:
        ctrl = exp.controller(cc.name)
        fam = family(cc.type)
        assert type(ctrl) is fam.cls and ctrl.name == cc.name
        assert ctrl.uses_model == fam.uses_model
        assert (getattr(ctrl, "model", None) is exp.robot) == fam.uses_model
        assert set(ctrl.gains()) <= set(fam.gain_keys) | {"alpha_input_scale"}
    np.testing.assert_array_equal(exp.controller("CTLC").m_hat, np.diag(exp.m_hat))


def test_the_resolved_config_runs_the_same_gains():
    from gtctlc.study.experiment import resolved_config

    exp = build_experiment(load_config("paper"))
    cfg = resolved_config(exp, scenarios=["step"], controllers=["GTCTLC"])
    assert [c.name for c in cfg.controllers] == ["GTCTLC"]  # no disturbance: no signal one
    assert not cfg.scenarios.disturbance.enabled and set(cfg.fuzzy) == {"tau", "alpha"}
    again = build_experiment(cfg).controller("GTCTLC").gains()
    for key, value in exp.controller("GTCTLC").gains().items():
        np.testing.assert_array_equal(again[key], value, err_msg=key)
