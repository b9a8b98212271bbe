"""A run folder's animations: one page per scenario comparing its controllers.

``animations/<scenario>.html`` shows every controller's arm side by side (the colours of
the figures), on one timeline, each with the translucent reference pose; with
``[output] per_run_animations`` also ``animations/<scenario>-<controller>.html``, one arm
each. The pages share ``animations/assets/`` (Meshcat's viewer, the player, the meshes:
each stored once, see :mod:`gtctlc.viz.assets`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from gtctlc.config.scenario_registry import known
from gtctlc.errors import ArgumentError

if TYPE_CHECKING:
    from gtctlc.robot import Robot
    from gtctlc.sim.trace import Trace
    from gtctlc.study.suite_result import SuiteResult
    from gtctlc.viz import Arm

__all__ = ["animatable", "comparison_arms", "notebook_animation",
           "scenario_arms", "scenario_title", "write_animations"]


def scenario_title(name: str) -> str:
    """What a scenario shows, in a few words (its registry row's title; "" for a name the
    registry does not know): animation subtitles, figure titles."""
    row = known(name)
    return row.title if row is not None else ""


def comparison_arms(traces: Sequence[Trace], order: Sequence[str],
                    diverged: dict[str, float]) -> tuple[list[Arm], Arm]:
    """An Arm per trace of one scenario (the figures' colours; a diverged run says when)
    and the reference (as an Arm: its label, t and q_d).

    Args:
        traces: The scenario's traces, in legend order.
        order: Every controller of the run, in its order (what fixes the colours).
        diverged: When each diverged controller stopped [s].
    """
    from gtctlc.plots import controller_color
    from gtctlc.viz import REFERENCE_LABEL, Arm

    arms = []
    for tr in traces:
        stop = diverged.get(tr.controller)
        arms.append(Arm(tr.controller, tr.t, tr.q,
                        color=controller_color(tr.controller, list(order).index(tr.controller)),
                        note="" if stop is None else f"diverged at {stop:.3g} s"))
    longest = max(traces, key=lambda tr: tr.t.size)  # q_d is the same for every run
    return arms, Arm(REFERENCE_LABEL, longest.t, longest.q_d)


def animatable(robot: Robot, *, warn: bool = True, quiet: bool = True,
               videos: bool = False) -> bool:
    """Whether the arm has visual geometry to animate; its meshes are read now, so that a
    mesh that cannot be read (or is over ``robot.max_mesh_mb``) is an error before any
    run, with a line on stderr before and after unless ``quiet``. An arm without any (a
    URDF with no ``<visual>``) is False, with one :class:`~gtctlc.errors.GtctlcWarning`
    unless ``warn`` is False: its run folder then has figures and tables, no animations
    (and no videos: ``videos`` says that they were asked for too).

    Raises:
        RobotError: a mesh that cannot be read (or leads outside the URDF's folder).
    """
    import sys
    import time
    import warnings

    from gtctlc.errors import GtctlcWarning
    from gtctlc.robot.loading import mesh_size

    count = 0
    if not quiet and not robot.visuals_read and robot.urdf_path is not None:
        count, size, _ = mesh_size(robot.urdf_path)
        if count:
            print(f"[meshes] reading {count} mesh files ({size / 1e6:.1f} MB) of "
                  f"{robot.name} for the {'animations and videos' if videos else 'animations'}",
                  file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    visual = robot.visual_model
    if count:
        print(f"[meshes] read in {time.perf_counter() - t0:.2f} s", file=sys.stderr,
              flush=True)
    if visual is not None and visual.ngeoms > 0:
        return True
    if warn:
        skipped = "the animations and videos are" if videos else "the animations are"
        warnings.warn(GtctlcWarning(f"{robot.name} has no visual geometry (no <visual> in "
                                    f"its URDF): {skipped} skipped"), stacklevel=2)
    return False


def scenario_arms(result: SuiteResult, scenario: str,
                  controllers: Sequence[str] | None = None) -> tuple[Robot, list[Arm], Arm]:
    """The plant of a scenario, an Arm per run (the figures' colours; a diverged run
    says when) and the reference (as an Arm: its label, t and q_d).

    Args:
        result: The suite.
        scenario: Which scenario.
        controllers: Which runs (default: all, in the suite's order).
    """
    names = list(controllers) if controllers is not None else result.controllers()
    if not names:
        raise ArgumentError("no controller to animate; expected some of: "
                            + ", ".join(result.controllers()))
    traces = [result.trace(scenario, name) for name in names]
    diverged = {f.controller: f.time for f in result.failures if f.scenario == scenario}
    arms, ref = comparison_arms(traces, result.controllers(), diverged)
    return result.plants.get(scenario, result.experiment.robot), arms, ref


def notebook_animation(result: SuiteResult, scenario: str,
                       controller: str | Sequence[str] | None, path, fps: float,
                       height: int):
    """:meth:`SuiteResult.animate <gtctlc.study.suite_result.SuiteResult.animate>`: a
    standalone page (viewer, player and meshes inlined) comparing a scenario's runs, as
    an ``IPython.display.HTML`` iframe; saved at ``path`` too if given, else nothing is
    left behind."""
    import tempfile

    from gtctlc.viz import export_comparison, html_iframe

    names = [controller] if isinstance(controller, str) else controller
    robot, arms, ref = scenario_arms(result, scenario, names)
    title = f"{robot.name}: {scenario}" if len(arms) > 1 else f"{robot.name}: " \
        f"{scenario}/{arms[0].label}"
    with tempfile.TemporaryDirectory(prefix="gtctlc-anim-") as tmp:
        page = export_comparison(
            robot.model, robot.visual_model, arms,
            Path(path) if path is not None else Path(tmp) / f"{scenario}.html",
            reference=(ref.t, ref.q), title=title,
            subtitle=scenario_title(scenario), standalone=True, fps=fps)
        return html_iframe(page, height=height)


def write_animations(result: SuiteResult, folder: Path, *, fps: float,
                     per_run: bool = False,
                     on_page: Callable[[Path], None] | None = None) -> list[Path]:
    """Write the comparison page of every scenario (and, if asked, one page per run).

    Args:
        result: The suite.
        folder: The run folder's ``animations/``.
        fps: Frames per second [frames/s].
        per_run: Also one page per (scenario, controller).
        on_page: Called with each page as it is written.

    Returns:
        The pages written.
    """
    from gtctlc.viz import AssetStore, export_comparison

    store = AssetStore(folder)
    pages: list[Path] = []

    def wrote(page: Path) -> None:
        pages.append(page)
        if on_page is not None:
            on_page(page)

    for scenario in result.scenarios():
        robot, arms, ref = scenario_arms(result, scenario)
        subtitle = scenario_title(scenario)
        wrote(export_comparison(
            robot.model, robot.visual_model, arms, folder / f"{scenario}.html",
            reference=(ref.t, ref.q), title=f"{robot.name}: {scenario}", subtitle=subtitle,
            fps=fps, store=store))
        for arm in arms if per_run else ():
            tr = result.trace(scenario, arm.label)
            wrote(export_comparison(
                robot.model, robot.visual_model, [arm], folder / f"{scenario}-{arm.label}.html",
                reference=(tr.t, tr.q_d), title=f"{robot.name}: {tr.label}", subtitle=subtitle,
                fps=fps, store=store))
    return pages
