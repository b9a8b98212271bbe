"""Trace: a run's time series, saved and loaded losslessly (npz, CSV), and bad files."""

from __future__ import annotations

import numpy as np
import pytest

from gtctlc.controllers import CTC
from gtctlc.errors import TraceFileError
from gtctlc.sim import SimulationSettings, Step, simulate
from gtctlc.sim.trace import Trace

from conftest import PUMA_HOME


def test_trace_roundtrips_npz_and_csv(puma, tmp_path):
    tr = simulate(puma, CTC(puma), Step(PUMA_HOME, 1.0), SimulationSettings(duration=0.05))
    back = Trace.load_npz(tr.save_npz(tmp_path / "t.npz"))
    for name in ("t", "q", "v", "q_d", "v_d", "tau_cmd", "tau", "tau_dist", "saturated"):
        np.testing.assert_array_equal(getattr(back, name), getattr(tr, name))
    assert back.settings["gains"]["kp"] == [100.0] * 3 and back.joint_names == tr.joint_names
    path = tr.to_csv(tmp_path / "t.csv")
    csv = np.loadtxt(path, delimiter=",", skiprows=2)  # metadata line, header
    assert csv.shape == (tr.t.size, 1 + 8 * 3)
    np.testing.assert_array_equal(csv[:, 1:4], tr.q)
    again = Trace.load_csv(path)
    for name in ("t", "q", "v", "q_d", "v_d", "tau_cmd", "tau", "tau_dist", "saturated"):
        np.testing.assert_array_equal(getattr(again, name), getattr(tr, name))
    assert (again.controller, again.scenario, again.joint_names) == (
        tr.controller, tr.scenario, tr.joint_names)


ARRAYS = ("t", "q", "v", "q_d", "v_d", "tau_cmd", "tau", "tau_dist", "saturated")


def test_compressed_npz_loads_back_bit_for_bit(puma, tmp_path):
    """The run folder's traces: zlib-deflated .npz members, read back with the same
    dtype, shape and bytes (so also -0.0 and every last bit of the noise)."""
    import zipfile

    rng = np.random.default_rng(7)
    noise = rng.normal(0.0, 5.0, (51, 3))  # incompressible digits in tau_dist and q, v
    tr = simulate(puma, CTC(puma), Step(PUMA_HOME, 0.05), SimulationSettings(duration=0.05),
                  disturbance=noise)
    tr.tau_dist[0, 0] = -0.0
    path = tr.save_npz(tmp_path / "t.npz")
    with zipfile.ZipFile(path) as zf:
        members = zf.infolist()
    assert not tr.saturated.any()  # so tau is tau_cmd, left out of the file
    assert {m.filename for m in members} == {f"{a}.npy" for a in ARRAYS if a != "tau"} | {
        "meta.npy"}
    assert all(m.compress_type == zipfile.ZIP_DEFLATED for m in members)
    assert sum(m.compress_size for m in members) < sum(m.file_size for m in members)
    back = Trace.load(path)
    for name in ARRAYS:
        ours, theirs = getattr(back, name), getattr(tr, name)
        assert ours.dtype == theirs.dtype and ours.shape == theirs.shape, name
        assert ours.tobytes() == theirs.tobytes(), name
    assert np.signbit(back.tau_dist[0, 0])
    assert back._meta() == tr._meta()
    assert Trace.load(tr.to_csv(tmp_path / "t.csv")).q.tobytes() == tr.q.tobytes()
    with pytest.raises(TraceFileError, match="expected .npz or .csv"):
        Trace.load(tmp_path / "t.txt")


def test_a_saturated_run_keeps_its_own_tau(puma, tmp_path):
    """tau differs from tau_cmd where the effort limit clipped it: then it is stored."""
    import zipfile

    tr = simulate(puma, CTC(puma, kp=5e4, kv=400.0), Step(PUMA_HOME, 1.0),
                  SimulationSettings(duration=0.02))
    assert tr.saturated.any() and not np.array_equal(tr.tau, tr.tau_cmd)
    path = tr.save_npz(tmp_path / "sat.npz")
    assert "tau.npy" in zipfile.ZipFile(path).namelist()
    back = Trace.load(path)
    assert back.tau.tobytes() == tr.tau.tobytes()
    assert back.tau_cmd.tobytes() == tr.tau_cmd.tobytes()
    np.testing.assert_array_equal(np.abs(back.tau).max(axis=0) <= puma.effort_limits, True)


def test_a_missing_or_foreign_file_is_a_trace_file_error(tmp_path):
    with pytest.raises(TraceFileError, match="trace file not found"):
        Trace.load_npz(tmp_path / "nope.npz")
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(TraceFileError, match="is not a gtctlc trace: missing"):
        Trace.load_npz(tmp_path / "other.npz")
    (tmp_path / "other.csv").write_text("t,q\n0,0\n")
    with pytest.raises(TraceFileError, match="not a gtctlc trace CSV"):
        Trace.load_csv(tmp_path / "other.csv")
    assert issubclass(TraceFileError, OSError)
