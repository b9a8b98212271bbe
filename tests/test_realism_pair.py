"""A config's suite under two loops: both sets of records, the ideal one today's."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from gtctlc.config import load_config
from gtctlc.errors import PhysicalInertiaWarning
from gtctlc.study.realism_pair import run_realism_pair, with_realism
from gtctlc.study.suite import run_suite


@pytest.fixture(scope="module")
def short_paper():
    return load_config("paper").with_duration(0.3).with_controllers(["CTC", "SMC"])


def test_both_sets_of_records_and_the_ideal_one_is_todays(short_paper):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PhysicalInertiaWarning)
        pair = run_realism_pair(short_paper, scenarios=["step"], workers=1)
        today = run_suite(short_paper, scenarios=["step"], workers=1)
    ideal, real = pair.records
    assert pair.names == ("ideal", "puma-1khz")
    assert [(r["controller"], r["joint"]) for r in ideal] == \
        [(r["controller"], r["joint"]) for r in real] == \
        [(r["controller"], r["joint"]) for r in today.records]
    assert ideal == today.records
    for a, b in zip(pair.results[0].traces, today.traces, strict=True):
        np.testing.assert_array_equal(a.q, b.q)
    real_traces = pair.results[1].traces
    assert all(t.measured and t.settings["realism"]["name"] == "puma-1khz"
               for t in real_traces)
    # the PUMA's Coulomb friction (24.7 N·m on joint 1) leaves CTC a visible offset
    assert any(abs(a["iae"] - b["iae"]) > 1e-3 * abs(a["iae"])
               for a, b in zip(ideal, real, strict=True))


def test_a_preset_fixing_the_rate_gives_it_to_both(short_paper):
    cobot = with_realism(short_paper, "cobot-500hz")
    assert cobot.simulation.control_dt == 0.002 and cobot.realism.name == "cobot-500hz"
    ideal = with_realism(short_paper, "ideal", {"control_dt": 0.002, "plant_dt": 0.0005})
    assert ideal.realism.is_ideal and ideal.simulation.control_dt == 0.002
    assert ideal.simulation.substeps == 4
