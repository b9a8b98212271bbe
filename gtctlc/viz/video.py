"""Comparison animations as MP4 and GIF, rendered offline from the page's scene.

:func:`export_video` lays the arms out with :func:`~gtctlc.viz.scene.compose_scene`
(what the HTML page shows: side by side in their colours, each over the translucent
reference, the legend, the labels, the time), renders every frame with
:class:`~gtctlc.viz.frames.FrameRenderer` (NumPy, no browser, no display) and encodes
them with the ffmpeg of the imageio-ffmpeg wheel (no system ffmpeg): H.264 MP4 at
the animation's frame rate, and a GIF (one palette for the whole clip) at half the size
and at most :data:`GIF_FPS` frames/s. Each file is written under a temporary name and
renamed into place when complete, so an interrupted or failed export leaves nothing
behind. Needs the ``video`` extra (``pip install 'gtctlc[video]'``).

Units: times [s], frame rates [frames/s], sizes [px].
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gtctlc.errors import VizError
from gtctlc.viz.frames import FrameRenderer, check_size
from gtctlc.viz.geometry import GeometryCache
from gtctlc.viz.scene import Arm, Layout, compose_scene
from gtctlc.viz.trajectory import check_fps

if TYPE_CHECKING:  # pragma: no cover - typing only
    import pinocchio as pin

__all__ = ["GIF_FPS", "MP4_CRF", "export_video", "video_modules"]

#: The GIF's highest frame rate [frames/s] (it keeps every k-th frame of the MP4's).
GIF_FPS = 15.0
#: x264's constant rate factor (lower: better and larger; 23 is ffmpeg's default).
MP4_CRF = 23


def video_modules() -> Any:
    """imageio-ffmpeg (the ffmpeg binary in a wheel), or VizError saying how to get it."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise VizError("videos need imageio-ffmpeg, which is not installed: pip install "
                       "'gtctlc[video]'") from None
    return imageio_ffmpeg


def _partial(path: Path) -> Path:
    return path.with_name(f".{path.stem}.partial-{os.getpid()}{path.suffix}")


class _Writer:
    """One ffmpeg process fed RGB frames (imageio-ffmpeg's ``write_frames``)."""

    def __init__(self, ffmpeg: Any, path: Path, size: tuple[int, int], fps: float,
                 codec: str, pix_fmt: str, params: list[str]) -> None:
        self.size = size
        self._gen = ffmpeg.write_frames(str(path), size, fps=fps, codec=codec,
                                        pix_fmt_out=pix_fmt, quality=None, macro_block_size=1,
                                        ffmpeg_log_level="error", output_params=params)
        self._gen.send(None)

    def add(self, frame: np.ndarray) -> None:
        self._gen.send(np.ascontiguousarray(frame, dtype=np.uint8).tobytes())

    def close(self) -> None:
        """Finish the file: ffmpeg encodes what it holds and exits (waited for)."""
        self._gen.close()

    def kill(self) -> None:
        """Stop ffmpeg at once, its file thrown away (an interrupt must act within 1 s,
        and an ffmpeg fed half a frame would print its complaint on the console)."""
        import subprocess

        frame = self._gen.gi_frame  # the generator's process, to reap it once killed
        process = frame.f_locals.get("p") if frame is not None else None
        with contextlib.suppress(KeyboardInterrupt, StopIteration):
            self._gen.throw(KeyboardInterrupt())  # imageio-ffmpeg's "kill" stop policy
        if isinstance(process, subprocess.Popen):
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(timeout=1.0)  # no zombie left behind


#: (codec, pixel format, ffmpeg options): H.264 (streamable), and a GIF with one palette.
_MP4 = ("libx264", "yuv420p", ["-crf", str(MP4_CRF), "-preset", "medium",
                               "-movflags", "+faststart"])
_GIF = ("gif", "pal8", ["-vf", "split[a][b];[a]palettegen=stats_mode=full[p];"
                        "[b][p]paletteuse=dither=bayer:bayer_scale=4:diff_mode=rectangle",
                        "-loop", "0"])


def export_video(model: pin.Model, visual_model: pin.GeometryModel, arms: Sequence[Arm],
                 path: str | os.PathLike[str], *,
                 reference: tuple[np.ndarray, np.ndarray] | None = None, title: str = "",
                 subtitle: str = "", layout: Layout = "side", fps: float = 30.0,
                 width: int = 1280, height: int = 720, gif: bool = True,
                 view: tuple[float, float] = (20.0, 15.0), cache: GeometryCache | None = None,
                 on_frame: Callable[[int, int], None] | None = None) -> list[Path]:
    """Write one comparison as an MP4 (``path``) and a GIF beside it (``.gif``).

    Args:
        model, visual_model: The robot every arm is (kinematics and visual geometry).
        arms: One :class:`~gtctlc.viz.scene.Arm` per controller, in legend order.
        path: The MP4 to write (``.mp4``); parent folders are created.
        reference: (t (N,) [s], q_d (N, nq)) drawn as the translucent ghost, or None.
        title, subtitle: The legend's heading and the line beside it.
        layout: ``"side"`` (a row of arms) or ``"overlay"``.
        fps: The MP4's frame rate [frames/s]; the GIF keeps every k-th frame, k the
            smallest that brings it to at most :data:`GIF_FPS`.
        width, height: The MP4's size [px] (even, 64 to 3840); the GIF is half as large
            (rounded down to even numbers).
        gif: Write the GIF too.
        view: Camera azimuth off the row's normal and elevation [deg], as the page's.
        cache: Lowered geometries (default: a new one; meshes as coal's triangles).
        on_frame: Called with (frames done, frames in all) after each frame.

    Returns:
        The files written (the MP4, then the GIF).

    Raises:
        VizError: imageio-ffmpeg is missing, or the encoder failed.
        ArgumentError, ShapeError, RobotError: as for the HTML page, or a bad size.
    """
    ffmpeg = video_modules()
    fps = check_fps(fps)
    width, height = check_size(width, height)
    mp4 = Path(path)
    if mp4.suffix.lower() != ".mp4":
        raise VizError(f"video path {str(mp4)!r}; expected a name ending in .mp4")
    scene = compose_scene(model, visual_model, arms, reference=reference,
                          cache=cache if cache is not None else GeometryCache("triangles"),
                          fps=fps, layout=layout, view=view)
    renderer = FrameRenderer(scene, width=width, height=height, title=title,
                             subtitle=subtitle)
    every = max(1, int(np.ceil(fps / GIF_FPS - 1e-9)))
    targets = [mp4] + ([mp4.with_suffix(".gif")] if gif else [])
    mp4.parent.mkdir(parents=True, exist_ok=True)
    _write_files(ffmpeg, renderer, targets, fps, every, on_frame)
    return targets


def _write_files(ffmpeg: Any, renderer: FrameRenderer, targets: list[Path], fps: float,
                 every: int, on_frame: Callable[[int, int], None] | None) -> None:
    """Encode every frame under temporary names, then rename them into place (on any
    failure or interrupt, remove them)."""
    partials = [_partial(p) for p in targets]
    size = (renderer.camera.width, renderer.camera.height)
    writers: list[_Writer] = []
    try:
        try:
            writers.append(_Writer(ffmpeg, partials[0], size, fps, *_MP4))
            if len(partials) > 1:
                gif_size = (size[0] // 4 * 2, size[1] // 4 * 2)  # half, even
                writers.append(_Writer(ffmpeg, partials[1], gif_size, fps / every, *_GIF))
            _encode(renderer, writers, every, on_frame)
            while writers:  # each file finished, in turn
                writers[0].close()
                writers.pop(0)
        except BaseException:
            for writer in writers:  # failed or interrupted: nothing is kept, nor waited for
                writer.kill()
            raise
        for partial, target in zip(partials, targets, strict=True):
            os.replace(partial, target)
    except BaseException as exc:
        for partial in partials:
            partial.unlink(missing_ok=True)
        if isinstance(exc, OSError | RuntimeError) and not isinstance(exc, VizError) \
                and "ffmpeg" in str(exc).lower():
            raise VizError(f"encoding {str(targets[0])!r} failed: "
                           f"{' '.join(str(exc).split())}") from None
        raise


def _encode(renderer: FrameRenderer, writers: list[_Writer], every: int,
            on_frame: Callable[[int, int], None] | None) -> None:
    from PIL import Image

    n = renderer.n_frames
    for k in range(n):
        frame = renderer.frame(k)
        writers[0].add(frame)
        if len(writers) > 1 and k % every == 0:
            small = Image.fromarray(frame).resize(writers[1].size, Image.Resampling.LANCZOS)
            writers[1].add(np.asarray(small))
        if on_frame is not None:
            on_frame(k + 1, n)
