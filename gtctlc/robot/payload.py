"""A payload as a plant variation: a point mass at the tool, known to the controller or not.

A robot picks up a load of ``mass`` [kg] whose centre of mass sits at ``offset`` [m] in
the tool frame (a point mass: no rotational inertia of its own about its centre). The
plant always carries it. Whether the controller's model does is the question a
researcher asks of it:

* **unknown** (the default): the model-based laws (CTC, SMC, …) keep the nominal model
  and meet the load as a model error;
* **known**: the load is added to the model those laws are handed (as after a payload
  identification); the model-free laws have no model to add it to, so for them both
  cases are the same.

The load is composed into the inertia of the body that carries the frame
(:func:`gtctlc.robot.perturb.attach_payload`: Pinocchio's ``Inertia`` addition, the point
mass moved by the frame's placement and the offset).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from gtctlc.checks import number
from gtctlc.errors import RobotError

if TYPE_CHECKING:
    from gtctlc.robot.model import Robot

__all__ = ["PayloadVariation", "tool_frame"]


def tool_frame(robot: Robot, frame: str | None = None) -> str:
    """The frame a payload is attached to: ``frame`` when given, else the arm's last
    frame (the tip of the kinematic chain the URDF lists last, e.g. a tool flange).

    Raises:
        RobotError: ``frame`` is not a frame of the arm (with a did-you-mean).
    """
    if frame:
        robot.frame_id(frame)  # raises, naming the frames
        return frame
    return robot.frame_names[-1]


@dataclass(frozen=True)
class PayloadVariation:
    """A point mass at a frame of the arm, in the plant and (if known) in the model.

    Attributes:
        mass: Payload mass [kg], ≥ 0 (0: the nominal arm).
        frame: The frame carrying it (None: :func:`tool_frame`'s default, the last frame).
        offset: Its centre of mass in that frame [m].
        known: The controller's model carries it too (model-based laws only).
    """

    mass: float
    frame: str | None = None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    known: bool = False

    def __post_init__(self) -> None:
        number(self.mass, "payload mass", error=RobotError, sign="nonnegative", unit="kg")
        if len(self.offset) != 3:
            raise RobotError(f"payload offset = {self.offset!r}: expected 3 numbers [m]")
        for v in self.offset:
            number(v, "payload offset", error=RobotError, unit="m")

    def _with(self, robot: Robot, name: str) -> Robot:
        from gtctlc.robot.perturb import Payload

        if self.mass == 0:
            return robot
        ox, oy, oz = (float(v) for v in self.offset)
        return robot.perturbed(payload=Payload(float(self.mass), tool_frame(robot, self.frame),
                                               (ox, oy, oz), radius=0.0),
                               name=f"{robot.name}-{name}")

    def plant(self, robot: Robot) -> Robot:
        """The arm carrying the payload (``robot`` itself for a zero mass)."""
        return self._with(robot, f"payload{self.mass:g}kg")

    def model(self, robot: Robot) -> Robot:
        """The model the model-based laws are handed: the arm with the payload if it is
        known, else ``robot`` (the nominal model) itself."""
        return self._with(robot, f"model-payload{self.mass:g}kg") if self.known else robot
