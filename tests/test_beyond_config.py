"""beyond.toml: the paper's six beside the five new laws and FSMC/CTLC with ki.

Its six (and SMC-sgn) are paper.toml's, so the paper's comparison of a beyond run is the
paper run's, row for row (FSMC-I and CTLC-I are not the paper's laws, the new families
have no claim); with ki = "auto" the PUMA step settles with |e_ss| ≤ 1e-4 rad where the
paper's FSMC and CTLC keep the static offset the rest-point solver predicts (0.02 rad on
joint 2).
"""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.analysis.claim_rows import PAPER_SIX
from gtctlc.analysis.static_offset import static_offset
from gtctlc.config import load_config
from gtctlc.study.paper_laws import paper_families, with_integral
from gtctlc.study.suite import run_suite

pytestmark = [pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning"),
              pytest.mark.filterwarnings("ignore::gtctlc.errors.GainSofteningWarning")]

#: The laws beyond the paper in beyond.toml, by name.
BEYOND = ("ISMC", "STSMC", "ASMC", "PBC", "APBC", "FSMC-I", "CTLC-I")


def test_its_six_and_smc_sgn_are_paper_tomls_and_the_rest_is_beyond_the_paper():
    beyond, paper = load_config("beyond"), load_config("paper")
    names = [c.name for c in beyond.controllers]
    assert names == [*[c.name for c in paper.controllers][:6], *BEYOND, "SMC-sgn"]
    for c in paper.controllers:
        assert beyond.controller(c.name) == c, c.name
    assert beyond.paper_experiment and beyond.simulation == paper.simulation
    assert beyond.scenarios == paper.scenarios and beyond.reference == paper.reference
    assert {beyond.controller(n).type for n in ("FSMC-I", "CTLC-I")} == {"FSMC", "CTLC"}
    assert all(beyond.controller(n).gains["ki"] == "auto" for n in ("FSMC-I", "CTLC-I"))


def test_the_papers_comparison_of_a_beyond_run_is_the_paper_runs(processes):
    """At a 2 s horizon, every scenario: the same rows (claims, controllers, numbers,
    verdicts, whys), none naming a law beyond the paper."""
    results = {name: run_suite(load_config(name).with_duration(2.0), executor=processes)
               for name in ("paper", "beyond")}
    exp = results["beyond"].experiment
    assert with_integral(exp) == ["FSMC-I", "CTLC-I"]
    assert paper_families(exp) == {c.name: c.type for c in exp.config.controllers
                                   if c.name not in BEYOND}
    assert set(paper_families(exp).values()) == set(PAPER_SIX)
    rows = results["beyond"].comparison()
    assert rows == results["paper"].comparison() and len(rows) > 20
    text = repr(rows)
    assert not any(f"'{name}'" in text or f"{name} " in text for name in BEYOND)
    beyond_runs = {r["controller"] for r in results["beyond"].records}
    assert set(BEYOND) <= beyond_runs  # they ran beside the six all the same


def test_ki_auto_settles_the_puma_step_where_the_papers_laws_keep_their_offset():
    """The shipped 10 s step: FSMC-I and CTLC-I end within 1e-4 rad of the goal on every
    joint; the paper's FSMC and CTLC end at the static offset the rest-point solver
    predicts (joint 2: 0.0200 rad), to 1e-6 rad."""
    result = run_suite("beyond", scenarios=["step"],
                       controllers=["FSMC", "CTLC", "FSMC-I", "CTLC-I"])
    exp = result.experiment
    goal = exp.home + exp.reference.amplitude
    for name in ("FSMC-I", "CTLC-I"):
        tr = result.trace("step", name)
        assert np.all(np.abs(tr.q_d[-1] - tr.q[-1]) <= 1e-4), (name, tr.q_d[-1] - tr.q[-1])
        ess = [r["steady_state_error_rad"] for r in result.records if r["controller"] == name]
        assert np.all(np.abs(ess) <= 1e-4), (name, ess)
        assert all(r["status"] == "ok" for r in result.records if r["controller"] == name)
    for name in ("FSMC", "CTLC"):
        predicted = static_offset(exp.controller(name), goal, exp.robot.gravity)
        tr = result.trace("step", name)
        np.testing.assert_allclose(tr.q_d[-1] - tr.q[-1], predicted, atol=1e-6)
        assert abs(predicted[1]) > 0.0199
