"""What a video frame shows besides the arms: Meshcat's background and grid, the legend,
the labels over the arms and the time, drawn with Pillow.

:func:`backdrop` is drawn once per video (the camera does not move): Meshcat's gradient
(sky blue to midnight blue), its floor grid (20 m, a line every 0.5 m), a legend band at
the top (the title, the subtitle, a swatch and a name per legend row, and the row's
note) and each arm's label above it, as the page places them. :func:`stamp_time` writes
``t = 1.23 s / 10.00 s`` into a frame's top right corner. Text is DejaVu Sans, the font
matplotlib ships. Everything is drawn at twice the size and reduced (antialiased).

Units: pixels [px], lengths [m], times [s].
"""

from __future__ import annotations

from functools import cache

import numpy as np

from gtctlc.viz.raster import Camera

__all__ = ["backdrop", "legend_height", "stamp_time"]

#: Meshcat's background gradient, top then bottom (RGB 0-255).
TOP, BOTTOM = (135, 206, 250), (25, 25, 112)
#: three.js GridHelper(20, 40): the centre lines, then the others.
GRID_CENTRE, GRID_LINE = (68, 68, 68), (136, 136, 136)
_PANEL = (255, 255, 255, 215)
_INK = (20, 20, 30)
_NOTE = (90, 90, 100)


@cache
def _font(size: int):
    from matplotlib import font_manager
    from PIL import ImageFont

    return ImageFont.truetype(font_manager.findfont("DejaVu Sans"), size)


def _text_size(height: int) -> int:
    """The legend's font size [px] for an image ``height`` px high."""
    return max(9, round(height / 42))


def _rows(legend: list[dict], width: int, size: int) -> list[tuple[int, int]]:
    """Where each legend row starts, (x, line), wrapped to ``width`` [px] at font
    ``size`` [px]."""
    from PIL import Image, ImageDraw

    draw = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    pad, x, line, places = size // 2, size // 2, 0, []
    for row in legend:
        note = row.get("note", "")
        need = size * 1.6 + draw.textlength(row["label"], font=_font(size)) + (
            draw.textlength(f" ({note})", font=_font(size - 1)) if note else 0) + size
        if x > pad and x + need > width:
            x, line = pad, line + 1
        places.append((int(x), line))
        x = int(x + need)
    return places


def legend_height(legend: list[dict], width: int, height: int) -> int:
    """The legend band's height [px] in a ``width`` × ``height`` px frame."""
    size = _text_size(height) * 2
    lines = 1 + max((line for _, line in _rows(legend, width * 2, size)), default=0)
    return int(size * (2.2 + 1.4 * lines) / 2)


def _grid(draw, cam: Camera, scale: int) -> None:
    """The floor grid's lines, clipped in front of the camera."""
    ticks = np.arange(-10.0, 10.0 + 1e-9, 0.5)
    for axis in (0, 1):
        for tick in ticks:
            a, b = np.zeros(3), np.zeros(3)
            a[axis] = b[axis] = tick
            a[1 - axis], b[1 - axis] = -10.0, 10.0
            ends = _clip_near(cam, a, b)
            if ends is None:
                continue
            x, y, _ = cam.project(np.array(ends))
            color = GRID_CENTRE if abs(tick) < 1e-9 else GRID_LINE
            draw.line([(x[0] * scale, y[0] * scale), (x[1] * scale, y[1] * scale)],
                      fill=color, width=scale)


def _clip_near(cam: Camera, a: np.ndarray, b: np.ndarray, near: float = 0.05):
    """The part of segment ab at least ``near`` [m] in front of the eye, or None."""
    da, db = (float(-(p - cam.eye) @ cam.back) for p in (a, b))
    if da < near and db < near:
        return None
    if da < near or db < near:
        s = (near - da) / (db - da)
        cut = a + s * (b - a)
        a, b = (cut, b) if da < near else (a, cut)
    return [a, b]


def _legend(draw, legend: list[dict], title: str, subtitle: str, width: int,
            band: int, size: int) -> None:
    draw.rectangle([0, 0, width, band], fill=_PANEL)
    pad = size // 2
    draw.text((pad, pad // 2), title, font=_font(size + size // 4), fill=_INK)
    if subtitle:
        x = pad + draw.textlength(title, font=_font(size + size // 4)) + size
        draw.text((x, pad // 2 + size // 5), subtitle, font=_font(size), fill=_NOTE)
    top = int(pad // 2 + 1.7 * size)
    for row, (x, line) in zip(legend, _rows(legend, width, size), strict=True):
        y = top + int(1.4 * size) * line
        label, note = row["label"], row.get("note", "")
        rgb = tuple(int(row["color"][k:k + 2], 16) for k in (1, 3, 5))
        alpha = int(255 * max(float(row.get("opacity", 1.0)), 0.45))
        draw.rectangle([x, y + size // 8, x + size, y + size + size // 8], fill=(*rgb, alpha),
                       outline=_INK)
        draw.text((x + 1.4 * size, y), label, font=_font(size), fill=_INK)
        if note:
            end = x + 1.4 * size + draw.textlength(label, font=_font(size))
            draw.text((end, y + 1), f" ({note})", font=_font(size - 1), fill=_NOTE)


def _tags(draw, cam: Camera, tags: list[dict], scale: int, size: int) -> None:
    """Each arm's label centred above it (the reference's follows a link: the legend
    names it instead)."""
    for tag in tags:
        if tag.get("reference") or "at" not in tag:
            continue
        x, y, depth = cam.project(np.asarray(tag["at"], dtype=float))
        if depth <= 0:
            continue
        font = _font(size)
        w = draw.textlength(tag["text"], font=font)
        cx, cy = float(x) * scale, float(y) * scale - size
        box = [cx - w / 2 - size / 3, cy - size * 0.65, cx + w / 2 + size / 3, cy + size * 0.65]
        draw.rounded_rectangle(box, radius=size / 4, fill=tag["color"])
        draw.text((cx, cy), tag["text"], font=font, fill=(255, 255, 255), anchor="mm")


def backdrop(cam: Camera, *, legend: list[dict], tags: list[dict], title: str,
             subtitle: str, band: int) -> np.ndarray:
    """The still part of every frame (H, W, 3) float in [0, 1]: background, grid,
    labels, and the legend in a band ``band`` px high at the top."""
    from PIL import Image, ImageDraw

    scale = 2
    w, h = cam.width * scale, cam.height * scale
    ramp = np.linspace(0.0, 1.0, h)[:, None, None]
    rgb = (1 - ramp) * np.array(TOP) + ramp * np.array(BOTTOM)
    image = Image.fromarray(np.broadcast_to(rgb, (h, w, 3)).round().astype(np.uint8))
    draw = ImageDraw.Draw(image, "RGBA")
    _grid(draw, cam, scale)
    size = _text_size(cam.height) * scale
    _tags(draw, cam, tags, scale, size)
    _legend(draw, legend, title, subtitle, w, band * scale, size)
    small = image.resize((cam.width, cam.height), Image.Resampling.BOX)
    return np.asarray(small, dtype=float) / 255.0


def stamp_time(frame: np.ndarray, text: str) -> np.ndarray:
    """The frame (H, W, 3) uint8 with ``text`` at the top right, on the title's line."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    size = _text_size(frame.shape[0])
    draw.text((frame.shape[1] - size // 2, size // 4), text, font=_font(size + size // 4),
              fill=_INK, anchor="ra")
    return np.asarray(image)
