"""Packing Meshcat's ``set_animation`` command at NumPy speed.

The command is the one :class:`meshcat.animation.Animation` and
``Visualizer.set_animation`` make (:func:`meshcat_animation` builds it that way, the
reference path), packed by :func:`pack_set_animation` with NumPy because Meshcat's
pure-Python msgpack costs ~0.1 s per 10 s animation. Key values are float32 (well below
1 µm on a 1 m arm); a test checks both paths send the same command.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["Keys", "meshcat_animation", "pack", "pack_set_animation"]


def meshcat_animation(tracks: list[tuple[Any, np.ndarray]], fps: float) -> Any:
    """The reference path: a meshcat Animation filled with ``at_frame(...).set_transform``.

    Args:
        tracks: (meshcat node, poses (F, 7)) per moving node, as
            :func:`gtctlc.viz.trajectory.placements` gives them.
        fps: Frame rate [frames/s].
    """
    import pinocchio as pin
    from meshcat.animation import Animation

    anim = Animation(default_framerate=fps)
    for node, poses in tracks:
        for k, pose in enumerate(poses):
            with anim.at_frame(node, k) as frame:
                frame.set_transform(pin.XYZQUATToSE3(pose).homogeneous)
    return anim


def pack(obj: Any, out: list[bytes]) -> None:
    """Append the msgpack encoding of a small JSON-like value (and key arrays) to out."""
    import struct

    if isinstance(obj, Keys):
        out.append(obj.encode())
    elif obj is None:
        out.append(b"\xc0")
    elif obj is True or obj is False:
        out.append(b"\xc3" if obj else b"\xc2")
    elif isinstance(obj, int):
        if 0 <= obj < 128:
            out.append(struct.pack(">B", obj))
        elif 0 <= obj < 1 << 32:
            out.append(struct.pack(">BI", 0xCE, obj))
        else:
            out.append(struct.pack(">Bq", 0xD3, obj))
    elif isinstance(obj, float):
        out.append(struct.pack(">Bd", 0xCB, obj))
    elif isinstance(obj, str):
        raw = obj.encode("utf-8")
        n = len(raw)
        out.append(struct.pack(">B", 0xA0 | n) if n < 32 else struct.pack(">BI", 0xDB, n))
        out.append(raw)
    elif isinstance(obj, list | tuple):
        n = len(obj)
        out.append(struct.pack(">B", 0x90 | n) if n < 16 else struct.pack(">BI", 0xDD, n))
        for item in obj:
            pack(item, out)
    elif isinstance(obj, dict):
        n = len(obj)
        out.append(struct.pack(">B", 0x80 | n) if n < 16 else struct.pack(">BI", 0xDF, n))
        for key, value in obj.items():
            pack(key, out)
            pack(value, out)
    else:
        raise TypeError(f"cannot pack {type(obj).__name__}")


class Keys:
    """Keyframes ``[{"time": k, "value": values[k]}, ...]`` packed at NumPy speed."""

    __slots__ = ("values",)

    def __init__(self, values: np.ndarray) -> None:
        self.values = np.asarray(values, dtype=np.float64)

    def encode(self) -> bytes:
        """msgpack bytes: array of maps with uint32 ``time`` (frame) and float32 values."""
        import struct

        n, d = self.values.shape
        fields: list[tuple[str, str]] = [
            ("map", "u1"), ("tkey", "S5"), ("tcode", "u1"), ("time", ">u4"),
            ("vkey", "S6"), ("vhdr", "u1"),
        ]
        for i in range(d):
            fields += [(f"c{i}", "u1"), (f"v{i}", ">f4")]
        rec = np.empty(n, dtype=np.dtype(fields))
        rec["map"] = 0x82
        rec["tkey"] = b"\xa4time"
        rec["tcode"] = 0xCE
        rec["time"] = np.arange(n, dtype=np.uint32)
        rec["vkey"] = b"\xa5value"
        rec["vhdr"] = 0x90 | d
        for i in range(d):
            rec[f"c{i}"] = 0xCA
            rec[f"v{i}"] = self.values[:, i]
        header = struct.pack(">B", 0x90 | n) if n < 16 else struct.pack(">BI", 0xDD, n)
        return header + rec.tobytes()


def pack_set_animation(tracks: list[tuple[Any, np.ndarray]], fps: float, play: bool,
                        repetitions: float) -> bytes:
    """msgpack of the ``SetAnimation(Animation(...)).lower()`` dict Meshcat would send.

    Args:
        tracks: (meshcat node, poses (F, 7)) per moving node, as
            :func:`gtctlc.viz.trajectory.placements` gives them.
        fps: Frame rate [frames/s].
        play: Start playing on load.
        repetitions: Number of plays (``math.inf``: forever).
    """
    animations = [
        {
            "path": node.path.lower(),
            "clip": {
                "fps": fps,
                "name": "default",
                "tracks": [
                    {"name": ".position", "type": "vector3", "keys": Keys(poses[:, :3])},
                    {"name": ".quaternion", "type": "quaternion", "keys": Keys(poses[:, 3:])},
                ],
            },
        }
        for node, poses in tracks
    ]
    command = {
        "type": "set_animation",
        "animations": animations,
        "options": {"play": bool(play), "repetitions": repetitions},
        "path": "",
    }
    out: list[bytes] = []
    pack(command, out)
    return b"".join(out)
