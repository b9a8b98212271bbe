"""Videos of a run folder: `gtctlc animate RUN_FOLDER --video` and `[output] video = true`.

One short paper run (0.25 s, two controllers, small frames) serves the module: the MP4
and the GIF decode (imageio) with the expected frame count and size; the frames show
each controller's colour and the ghost's; the manifest lists the new files at their
sizes and SHA-256, and `run --force` still accepts the folder; bad input is one line
and exit 2; an interrupted export leaves the folder as it was.
"""

from __future__ import annotations

import hashlib
import json
import math
import shutil
import sys
from dataclasses import replace

import numpy as np
import pytest

from gtctlc.cli import main
from gtctlc.output.runfolder import run_folder_problem

imageio = pytest.importorskip("imageio.v3")

W, H, DURATION, FPS = 160, 96, 0.25, 30.0
N_FRAMES = math.floor(DURATION * FPS + 1e-9) + 1  # frame k at k / fps, both ends
RUN = ["--duration", str(DURATION), "--controllers", "CTC,SMC", "--scenarios",
       "step,model_error", "--no-figures", "--quiet"]


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("videos") / "run"
    assert main(["run", "paper", "--out", str(out), *RUN]) == 0
    return out


@pytest.fixture(scope="module")
def animated(run_folder, tmp_path_factory):
    folder = tmp_path_factory.mktemp("animated") / "run"
    shutil.copytree(run_folder, folder)
    before = json.loads((folder / "manifest.json").read_text())
    assert main(["animate", str(folder), "--video", "--width", str(W), "--height", str(H),
                 "--scenarios", "STEP", "-q"]) == 0
    return folder, before


def _sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_the_mp4_and_gif_decode_with_the_expected_frames_and_size(animated):
    folder, _ = animated
    mp4 = imageio.imread(folder / "videos" / "step.mp4", index=None)
    assert mp4.shape == (N_FRAMES, H, W, 3)
    gif = imageio.imread(folder / "videos" / "step.gif", index=None)
    every = math.ceil(FPS / 15.0)  # the GIF keeps every k-th frame, at most 15 frames/s
    assert gif.shape[0] == math.ceil(N_FRAMES / every)
    assert gif.shape[1:3] == (H // 2, W // 2)
    assert not (folder / "videos" / "model_error.mp4").exists()  # --scenarios STEP only


def test_the_manifest_lists_the_new_files_and_force_still_accepts_the_folder(animated,
                                                                              tmp_path):
    folder, before = animated
    after = json.loads((folder / "manifest.json").read_text())
    listed = {a["path"]: a for a in after["artefacts"]}
    for name in ("videos/step.mp4", "videos/step.gif"):
        path = folder / name
        assert listed[name]["size"] == path.stat().st_size
        assert listed[name]["sha256"] == _sha(path)
    old = {a["path"]: a for a in before["artefacts"]}
    assert {k: v for k, v in listed.items() if k in old} == old  # the rest unchanged
    assert {k: v for k, v in after.items() if k != "artefacts"} == \
        {k: v for k, v in before.items() if k != "artefacts"}
    assert run_folder_problem(folder) is None
    assert not [p for p in folder.parent.iterdir() if p.name.startswith(".")]  # no staging
    again = tmp_path / "run"
    shutil.copytree(folder, again)
    assert main(["run", "paper", "--out", str(again), "--force", *RUN]) == 0
    assert not (again / "videos").exists()  # replaced by the new run's folder


def _colour_share(frame: np.ndarray, color: str, tol: float = 0.04) -> float:
    """The share of pixels whose RGB direction is that of ``color`` (shading scales a
    colour; the direction stays) and that are not dark."""
    rgb = np.array([int(color[k:k + 2], 16) for k in (1, 3, 5)], float)
    px = frame.reshape(-1, 3).astype(float)
    norm = np.linalg.norm(px, axis=1)
    ok = norm > 60
    cos = (px[ok] @ rgb) / (norm[ok] * np.linalg.norm(rgb))
    return float(np.mean(cos > 1 - tol)) * ok.mean()


def test_frames_show_each_arm_in_its_colour_and_the_ghost(run_folder):
    from gtctlc.config import load_config
    from gtctlc.output.videos import folder_arms
    from gtctlc.plots import controller_color
    from gtctlc.study.experiment import build_robot
    from gtctlc.viz.frames import FrameRenderer
    from gtctlc.viz.geometry import GeometryCache
    from gtctlc.viz.scene import REFERENCE_COLOR, compose_scene

    robot = build_robot(load_config(run_folder / "config.toml"))
    arms, ref = folder_arms(run_folder, "step", ["CTC", "SMC"], {})
    cache = GeometryCache("triangles")

    scene = compose_scene(robot.model, robot.visual_model, arms, reference=(ref.t, ref.q),
                          cache=cache, fps=FPS)
    arms_only = replace(scene, bodies=[b for b in scene.bodies if b.opacity == 1])
    assert len(arms_only.bodies) == 2 and len(scene.bodies) == 4  # a ghost on each arm
    # the same camera, backdrop and legend: only the ghosts differ
    with_ghost = FrameRenderer(scene, width=320, height=192)
    without = FrameRenderer(arms_only, width=320, height=192)
    for i, name in enumerate(["CTC", "SMC"]):
        assert _colour_share(without.picture(0), controller_color(name, i)) > 0.005, name
    last = with_ghost.n_frames - 1
    a, b = with_ghost.picture(last).astype(float), without.picture(last).astype(float)
    changed = np.abs(a - b).sum(-1) > 30
    assert changed.mean() > 0.002  # the ghost is drawn where the arms are not on target
    gold = np.array([int(REFERENCE_COLOR[k:k + 2], 16) for k in (1, 3, 5)], float)
    towards = np.einsum("pi,pi->p", (a - b)[changed], gold - b[changed])
    assert np.mean(towards > 0) > 0.9  # those pixels moved towards the ghost's gold
    assert np.abs(a - with_ghost.picture(0).astype(float)).mean() > 1.0  # the arms moved


def test_run_with_video_true_writes_the_videos_into_its_folder(tmp_path):
    from gtctlc.config.shipped import __file__ as shipped

    text = (__import__("pathlib").Path(shipped).parent / "paper.toml").read_text()
    assert "\n[output]\n" in text
    cfg = tmp_path / "video.toml"
    cfg.write_text(text.replace("\n[output]\n", f"\n[output]\nvideo = true\nvideo_width = {W}"
                                f"\nvideo_height = {H}\nvideo_gif = false\n"))
    out = tmp_path / "run"
    assert main(["run", str(cfg), "--out", str(out), "--duration", "0.1", "--controllers",
                 "CTC", "--scenarios", "step", "--no-figures", "--no-animations",
                 "--quiet"]) == 0
    mp4 = imageio.imread(out / "videos" / "step.mp4", index=None)
    assert mp4.shape == (4, H, W, 3)
    assert not (out / "videos" / "step.gif").exists()
    assert run_folder_problem(out) is None


@pytest.mark.parametrize("args, message", [
    (["--video", "--scenarios", "stpe"], "did you mean 'step'"),
    (["--video", "--width", "161"], "width=161 px; expected an even number"),
    (["--video", "--scenarios", "disturbance"], "disturbance"),
    ([], "pass --video"),
])
def test_bad_input_is_one_line_and_exit_2(run_folder, capsys, args, message):
    assert main(["animate", str(run_folder), *args, "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("gtctlc: error: ") and "\n" not in err and message in err


def test_not_a_run_folder_missing_traces_and_existing_videos(run_folder, animated,
                                                             tmp_path, capsys):
    (tmp_path / "stray.txt").write_text("x")
    assert main(["animate", str(tmp_path), "--video"]) == 2
    assert "no manifest.json" in capsys.readouterr().err
    missing = tmp_path / "missing"
    shutil.copytree(run_folder, missing)
    (missing / "traces" / "step-SMC.npz").unlink()
    assert main(["animate", str(missing), "--video", "--scenarios", "step", "-q"]) == 2
    assert "has no trace 'step-SMC.npz'" in capsys.readouterr().err
    folder, _ = animated
    assert main(["animate", str(folder), "--video", "--scenarios", "step", "-q"]) == 2
    assert "already has videos/step.mp4" in capsys.readouterr().err


def test_an_interrupted_export_leaves_the_folder_as_it_was(run_folder, tmp_path,
                                                           monkeypatch, capsys):
    from gtctlc.viz import frames

    folder = tmp_path / "run"
    shutil.copytree(run_folder, folder)
    manifest = (folder / "manifest.json").read_bytes()
    calls = {"n": 0}
    real = frames.FrameRenderer.frame

    def interrupted(self, k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(self, k)

    monkeypatch.setattr(frames.FrameRenderer, "frame", interrupted)
    assert main(["animate", str(folder), "--video", "--width", str(W), "--height", str(H),
                 "-q"]) == 130
    assert (folder / "manifest.json").read_bytes() == manifest
    assert not (folder / "videos").exists()
    assert [p.name for p in tmp_path.iterdir()] == ["run"]  # no staging folder left
    assert run_folder_problem(folder) is None


def test_a_missing_imageio_ffmpeg_says_how_to_install_it(run_folder, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    assert main(["animate", str(run_folder), "--video"]) == 2
    assert "pip install 'gtctlc[video]'" in capsys.readouterr().err


def test_an_interrupt_kills_ffmpeg_instead_of_waiting_for_it(run_folder, tmp_path,
                                                             monkeypatch):
    """An interrupt must act within 1 s (issue 24): ffmpeg, fed two frames, is killed and
    its files removed, not left to encode what it holds (closing it, as a finished video
    does, lets it end with status 0 after encoding)."""
    import signal
    import subprocess

    from gtctlc.config import load_config
    from gtctlc.output.videos import folder_arms
    from gtctlc.study.experiment import build_robot
    from gtctlc.viz import frames
    from gtctlc.viz.video import export_video

    robot = build_robot(load_config(run_folder / "config.toml"))
    arms, ref = folder_arms(run_folder, "step", ["CTC", "SMC"], {})
    started: list[subprocess.Popen] = []

    class Recorded(subprocess.Popen):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            started.append(self)

    real, calls = frames.FrameRenderer.frame, {"n": 0}

    def interrupted(self, k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(self, k)

    monkeypatch.setattr(subprocess, "Popen", Recorded)
    monkeypatch.setattr(frames.FrameRenderer, "frame", interrupted)
    with pytest.raises(KeyboardInterrupt):
        export_video(robot.model, robot.visual_model, arms, tmp_path / "v.mp4",
                     reference=(ref.t, ref.q), width=W, height=H, gif=True)
    encoders = [p for p in started if str(tmp_path) in " ".join(map(str, p.args))]
    assert len(encoders) == 2  # the MP4's ffmpeg and the GIF's
    assert [p.returncode for p in encoders] == [-signal.SIGKILL] * 2  # killed and reaped
    assert list(tmp_path.iterdir()) == []  # no partial file


@pytest.mark.parametrize("key, names, message", [
    ("controllers", ["../../etc/x"], "lists a controller: name = '../../etc/x': expected one "
                                     "path component"),
    ("scenarios", ["step/../../x"], "lists the scenario 'step/../../x'; expected some of"),
    ("controllers", "CTC", "does not list its scenarios and controllers"),
])
def test_names_a_manifest_lists_are_checked_before_they_name_files(run_folder, tmp_path,
                                                                   capsys, key, names,
                                                                   message):
    """The manifest's scenarios and controllers name the traces read and the videos
    written: checked as a config's names are (gtctlc.names); one line, exit 2, nothing
    written."""
    folder = tmp_path / "run"
    shutil.copytree(run_folder, folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    (folder / "manifest.json").write_text(json.dumps({**manifest, key: names}))
    assert main(["animate", str(folder), "--video", "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gtctlc: error: run folder ") and message in err, err
    assert err.count("\n") == 1 and not (folder / "videos").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_trace_of_another_run_is_refused(run_folder, tmp_path):
    from gtctlc.errors import TraceFileError
    from gtctlc.output.videos import folder_arms

    folder = tmp_path / "run"
    shutil.copytree(run_folder, folder)
    shutil.copy(folder / "traces" / "step-CTC.npz", folder / "traces" / "step-SMC.npz")
    with pytest.raises(TraceFileError, match="holds the run 'step/CTC'; expected step/SMC"):
        folder_arms(folder, "step", ["CTC", "SMC"], {})


def test_animate_on_a_full_console_keeps_its_videos(run_folder, tmp_path):
    """The videos are in the folder (and its manifest) before animate prints where they
    are: a console that fails (stdout to /dev/full) loses nothing; one note, status 0."""
    import subprocess

    folder = tmp_path / "run"
    shutil.copytree(run_folder, folder)
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "gtctlc.cli", "animate", str(folder),
                               "--video", "--width", str(W), "--height", str(H),
                               "--scenarios", "step", "--no-gif", "-q"], stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=300)
    assert done.returncode == 0
    assert done.stderr == ("gtctlc: note: the console failed (stdout: No space left on "
                           "device); what it shows is incomplete, the files written are not\n")
    assert imageio.imread(folder / "videos" / "step.mp4", index=None).shape == (
        N_FRAMES, H, W, 3)
    assert run_folder_problem(folder) is None  # the manifest lists it
