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


@pytest.fixture(scope="module")
def saved(tmp_path_factory, puma):
    """A short trace saved both ways, and the trace."""
    folder = tmp_path_factory.mktemp("trace")
    tr = simulate(puma, CTC(puma), Step(PUMA_HOME, 1.0), SimulationSettings(duration=0.02))
    return tr.save_npz(folder / "t.npz"), tr.to_csv(folder / "t.csv"), tr


def _npz_with(path, tr, **changes):
    import json

    arrays = {name: getattr(tr, name) for name in ARRAYS}
    meta = {"controller": tr.controller, "scenario": tr.scenario,
            "joint_names": tr.joint_names, "settings": {}, "success": True, "message": ""}
    meta_text = changes.pop("meta_text", None)
    meta.update(changes.pop("meta", {}))
    arrays.update(changes)
    np.savez(path, **arrays, meta=np.array(meta_text if meta_text is not None
                                            else json.dumps(meta)))
    return path


@pytest.mark.parametrize("make, match", [
    (lambda p, tr: p.write_bytes(b"not a zip file") and p, r"is not a gtctlc trace: "),
    (lambda p, tr: p.write_bytes(b"PK\x03\x04" + b"\0" * 40) and p, r"is not a gtctlc trace"),
    (lambda p, tr: _npz_with(p, tr, meta_text="{not json"), r"is not a gtctlc trace: "),
    (lambda p, tr: _npz_with(p, tr, meta={"colour": "red"}), r"its metadata is not a trace's"),
    (lambda p, tr: _npz_with(p, tr, q=tr.q[:-1]), r"q has shape \(20, 3\), dtype float64; "
                                                   r"expected \(21, 3\) floats"),
    (lambda p, tr: _npz_with(p, tr, meta={"joint_names": ["a", "b"]}),
     r"q has shape \(21, 3\).*expected \(21, 2\) floats \(21 samples, 2 joints\)"),
    (lambda p, tr: _npz_with(p, tr, saturated=tr.saturated.astype(float)),
     r"saturated has shape \(21, 3\), dtype float64; expected \(21, 3\) bools"),
    (lambda p, tr: _npz_with(p, tr, t=tr.t.reshape(-1, 1)), r"t has shape \(21, 1\)"),
    (lambda p, tr: _npz_with(p, tr, tau_dist=np.array(["x"] * 63).reshape(21, 3)),
     r"tau_dist has shape \(21, 3\), dtype <U1; expected \(21, 3\) floats"),
], ids=["not a zip", "a broken zip", "metadata not JSON", "unknown metadata",
        "a short array", "wrong joint count", "flags not bools", "t not 1-D", "text"])
def test_a_file_that_is_not_a_trace_is_a_trace_file_error(saved, tmp_path, make, match):
    """Issue 24 saw: Trace.load raised raw numpy, zip and JSON errors and accepted arrays
    of mismatched length."""
    path = make(tmp_path / "bad.npz", saved[2])
    with pytest.raises(TraceFileError, match=match):
        Trace.load(path)


@pytest.mark.parametrize("edit, match", [
    (lambda lines: [lines[0], lines[1], "1,2,x"], r"is not a gtctlc trace CSV: ValueError"),
    (lambda lines: [lines[0], lines[1].replace("q[joint1]", "q[other]"), *lines[2:]],
     r"is not a gtctlc trace CSV: KeyError\('q\[joint1\]'\)"),
    (lambda lines: ["# {bad json", *lines[1:]], r"is not a gtctlc trace CSV: JSONDecodeError"),
    (lambda lines: [lines[0], lines[1], *[line.rsplit(",", 3)[0] for line in lines[2:]]],
     r"is not a gtctlc trace CSV: IndexError"),
])
def test_a_csv_that_is_not_a_trace_is_a_trace_file_error(saved, tmp_path, edit, match):
    lines = saved[1].read_text().splitlines()
    path = tmp_path / "bad.csv"
    path.write_text("\n".join(edit(lines)) + "\n")
    with pytest.raises(TraceFileError, match=match):
        Trace.load(path)


def test_good_files_still_load(saved):
    for path in saved[:2]:
        back = Trace.load(path)
        np.testing.assert_array_equal(back.q, saved[2].q)
