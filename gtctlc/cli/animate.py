"""``gtctlc animate RUN_FOLDER --video``: a finished run folder's comparisons as MP4 and GIF."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from gtctlc.cli.options import add_quiet, csv_list, pos_int, positive_float

__all__ = ["register"]


def register(subparsers) -> None:
    """Add ``gtctlc animate`` to the sub-command parsers."""
    p = subparsers.add_parser(
        "animate", help="add each scenario's comparison as MP4 and GIF to a run folder",
        description="Read a run folder that 'gtctlc run' wrote (its config.toml and "
                    "traces/*.npz) and add videos/<scenario>.mp4 and .gif: the scene of "
                    "animations/<scenario>.html (every controller's arm side by side in "
                    "the figures' colours, each over the translucent reference, the "
                    "legend, the labels and the time), rendered offline with no browser "
                    "or display. The folder's manifest.json then lists them, so it stays a "
                    "gtctlc run folder (--force on 'gtctlc run' still accepts it); an "
                    "interrupted or failed command leaves it as it was. Needs the video "
                    "extra: pip install 'gtctlc[video]'. Exit status 0, or 2 for bad "
                    "input.")
    p.add_argument("run_folder", metavar="RUN_FOLDER", type=Path,
                   help="a folder that 'gtctlc run' wrote")
    p.add_argument("--video", action="store_true",
                   help="write the MP4 (and GIF) of each scenario (the HTML pages are "
                        "already in the folder)")
    p.add_argument("--scenarios", metavar="A,B", type=csv_list,
                   help="comma-separated scenarios (default: every one of the run)")
    p.add_argument("--fps", metavar="N", type=positive_float,
                   help="frames per second of the MP4 (default: the run's "
                        "output.animation_fps; the GIF keeps at most 15)")
    p.add_argument("--width", metavar="PX", type=pos_int,
                   help="MP4 width, even (default: output.video_width, 1280)")
    p.add_argument("--height", metavar="PX", type=pos_int,
                   help="MP4 height, even (default: output.video_height, 720)")
    p.add_argument("--gif", action=argparse.BooleanOptionalAction, default=None,
                   help="also write a GIF at half the size (default: output.video_gif, "
                        "yes)")
    p.add_argument("--force", action="store_true",
                   help="replace the videos the folder already has")
    add_quiet(p)
    p.set_defaults(handler=animate)


def animate(args: argparse.Namespace) -> int:
    """Add the videos, print where they are."""
    from dataclasses import replace

    from gtctlc.config import load_config
    from gtctlc.errors import ArgumentError
    from gtctlc.output.runfolder import run_folder_problem
    from gtctlc.output.videos import VideoOptions, add_videos
    from gtctlc.viz.frames import check_size

    if not args.video:
        raise ArgumentError("nothing to do: pass --video to write each scenario's MP4 and "
                            "GIF (the HTML animations are written by 'gtctlc run')")
    problem = run_folder_problem(args.run_folder)
    if problem is not None:
        from gtctlc.errors import RunFolderError

        raise RunFolderError(f"cannot add videos to {str(args.run_folder)!r}: {problem}")
    out = load_config(args.run_folder / "config.toml").output
    options = VideoOptions(out.animation_fps, out.video_width, out.video_height, out.video_gif)
    options = replace(options, **{k: v for k, v in (
        ("fps", args.fps), ("width", args.width), ("height", args.height),
        ("gif", args.gif)) if v is not None})
    check_size(options.width, options.height)
    t0 = time.perf_counter()
    files = add_videos(args.run_folder, scenarios=args.scenarios, options=options,
                       force=args.force, quiet=args.quiet)
    for path in files:
        print(f"{path} ({path.stat().st_size / 1e6:.2f} MB)")
    print(f"{len(files)} files added to {args.run_folder} in {time.perf_counter() - t0:.1f} s "
          "(listed in its manifest.json)")
    return 0
