"""APBC's θ̂(t) and its figure: recovered from a run folder's trace, drawn in the folder.

An unknown 2 kg payload at the wrist on a Fourier reference: the estimated mass of the
link that carries it moves toward the plant's (nominal + 2 kg, from the config's payload)
and never past it; the figure draws those numbers; only adaptive runs get one.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

from gtctlc.cli import main
from gtctlc.errors import ArgumentError
from gtctlc.output.estimates import parameter_estimates, plot_estimates
from gtctlc.sim.trace import Trace

pytestmark = pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")

PAYLOAD = 2.0  # [kg] at the wrist centre, unknown to the controllers

CONFIG = """
name = "apbc_fourier"
[robot]
urdf = "puma560_3dof.urdf"
home = [-0.5, -0.2, -0.5]
armature = [0.784, 2.325, 0.577]
known_nonphysical_inertias = ["link1", "link3"]
[simulation]
duration = 10.0
[reference]
kind = "fourier"
base_frequency = 0.2
a = [[0.4, -0.25, -0.15], [-0.3, 0.45, -0.15], [0.35, -0.1, -0.25]]
b = [[0.2, -0.3, 0.1], [0.3, 0.1, -0.2], [-0.25, 0.2, 0.15]]
[controllers]
order = ["APBC", "PBC"]
[scenarios.step]
enabled = false
[scenarios.disturbance]
enabled = false
[scenarios.model_error]
mass_scale = 1.0
payload_mass = {payload}
payload_frame = "wrist_centre"
[output]
animations = false
"""


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    """A run of APBC and PBC (the rules' PUMA gains, written out: a Fourier reference has
    no gain rule) under the unknown payload, written by ``gtctlc run``."""
    from gtctlc import build_experiment

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gains = build_experiment("beyond").controller("APBC").gains()
    tmp = tmp_path_factory.mktemp("estimates")
    text = CONFIG.format(payload=PAYLOAD)
    text += "[controllers.APBC]\n" + "".join(f"{k} = {v}\n" for k, v in gains.items())
    text += "[controllers.PBC]\n" + "".join(f"{k} = {gains[k]}\n" for k in ("lam", "kd"))
    (tmp / "apbc.toml").write_text(text)
    assert main(["run", str(tmp / "apbc.toml"), "--out", str(tmp / "run"), "-q",
                 "--workers", "1"]) == 0
    return tmp


def _estimates(run_folder):
    from gtctlc import build_experiment

    exp = build_experiment(str(run_folder / "apbc.toml"))
    trace = Trace.load_npz(run_folder / "run" / "traces" / "model_error-APBC.npz")
    return exp, trace, parameter_estimates(exp.controller("APBC"), trace, exp.reference,
                                           exp.plant("model_error"))


def test_the_folder_has_the_figure_of_its_adaptive_run_only(run_folder):
    figures = sorted(p.name for p in (run_folder / "run" / "figures").iterdir())
    assert figures == ["estimates-model_error-APBC.png", "model_error.png"]
    manifest = json.loads((run_folder / "run" / "manifest.json").read_text())
    assert "figures/estimates-model_error-APBC.png" in json.dumps(manifest)


def test_the_estimated_payload_mass_moves_toward_the_true_one(run_folder):
    exp, trace, est = _estimates(run_folder)
    assert est.t.shape == (10001,) and est.theta.shape == (10001, 30)
    np.testing.assert_array_equal(est.theta[0], est.nominal)  # θ̂(0): the nominal model
    m0, true = est.masses(est.nominal), est.masses(est.true)
    np.testing.assert_allclose(true - m0, [0.0, 0.0, PAYLOAD], atol=1e-12)  # link 3 carries it
    mass = est.masses()[:, 2]
    assert mass[-1] > m0[2] + 0.25  # moved toward the true mass ...
    assert np.all(mass < true[2])  # ... never past it
    late = est.t >= 5.0
    assert np.all(mass[late] > m0[2] + 0.2)  # and stays moved
    np.testing.assert_array_equal(est.masses()[:, :2], np.tile(m0[:2], (10001, 1)))


def test_the_figure_draws_the_estimates(run_folder):
    _, _, est = _estimates(run_folder)
    fig = plot_estimates(est)
    mass_axes, moment_axes = fig.axes
    lines = [ln for ln in mass_axes.get_lines() if ln.get_linestyle() == "-"
             and len(ln.get_ydata()) == est.t.size]
    assert len(lines) == 3
    np.testing.assert_array_equal(lines[2].get_ydata(),
                                  est.masses()[:, 2] - est.masses(est.nominal)[2])
    dotted = [ln.get_ydata()[0] for ln in mass_axes.get_lines() if ln.get_linestyle() == ":"]
    np.testing.assert_allclose(sorted(dotted), [0.0, 0.0, PAYLOAD], atol=1e-12)
    assert "kg·m" in moment_axes.get_ylabel() and "kg" in mass_axes.get_ylabel()


def test_estimates_of_another_controllers_trace_are_refused(run_folder):
    exp, trace, _ = _estimates(run_folder)
    other = exp.controller("APBC").with_gains(lam=1.0)
    with pytest.raises(ArgumentError, match="differs from the recorded one"):
        parameter_estimates(other, trace, exp.reference)
