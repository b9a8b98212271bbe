"""What the automatic gain rules read from the arm, checked once.

:class:`ArmFacts` gathers the joint-space inertia M (with armature) and the gravity
torque g at the home pose and at the step's goal, the effort limits, the step and the
controller period. :func:`arm_facts` builds it and rejects what no rule can work with,
naming the joint and how to give the value:

* an effort limit that is zero or missing (a URDF placeholder): give
  ``robot.effort_limits``;
* a joint that moves no inertia (M_jj = 0): give ``robot.armature``;
* a joint with no step (the rules scale with it);
* gravity beyond the effort limit at home or at the goal: no gain holds that step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gtctlc.errors import ConfigError

__all__ = ["ArmFacts", "arm_facts", "check_gravity_within_limits"]

#: M_jj below this [kg·m²] is "no inertia" (a massless chain, no rotor).
MIN_INERTIA = 1e-9
#: The largest effort limit a joint may have [N·m or N]: four orders of magnitude above
#: the strongest industrial arm's joints (about 1e5 N·m); larger limits are placeholders
#: (1e20, 1e30), and the rules' root finding loses its precision long before them.
MAX_EFFORT = 1e9


@dataclass(frozen=True)
class ArmFacts:
    """The arm as the rules see it (every vector one value per joint).

    Attributes:
        joint_names: The kept joints, in model order.
        home: The home pose [rad].
        goal: The step's goal, home + step [rad].
        inertia_home: M(home), armature included [kg·m²], (n, n).
        inertia_goal: M(goal) [kg·m²], (n, n).
        gravity_home: g(home) [N·m].
        gravity_goal: g(goal) [N·m].
        effort_limits: τ_max [N·m].
        control_dt: The controller period [s].
        gravity: g(q) [N·m] at any pose (the coupled static offsets need it).
    """

    joint_names: tuple[str, ...]
    home: np.ndarray
    goal: np.ndarray
    inertia_home: np.ndarray
    inertia_goal: np.ndarray
    gravity_home: np.ndarray
    gravity_goal: np.ndarray
    effort_limits: np.ndarray
    control_dt: float
    gravity: Callable[[np.ndarray], np.ndarray]

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_names)

    @property
    def step(self) -> np.ndarray:
        """|step_j| = |goal_j − home_j| [rad]."""
        return np.abs(self.goal - self.home)

    @property
    def inertia_diag(self) -> np.ndarray:
        """M_jj(home) [kg·m²]."""
        return np.diag(self.inertia_home).copy()

    @property
    def gravity_max(self) -> np.ndarray:
        """max(|g_j(home)|, |g_j(goal)|) [N·m]: CTC's peak demand holds g(home)."""
        return np.maximum(np.abs(self.gravity_home), np.abs(self.gravity_goal))

    @property
    def inverse_inertias(self) -> tuple[np.ndarray, np.ndarray]:
        """M⁻¹ at home and at the goal [1/(kg·m²)]: the fast-mode bound checks both."""
        return np.linalg.inv(self.inertia_home), np.linalg.inv(self.inertia_goal)

    @property
    def inverse_inertia_diag(self) -> np.ndarray:
        """max over home and goal of (M⁻¹)_jj [1/(kg·m²)]."""
        a, b = self.inverse_inertias
        return np.maximum(np.diag(a), np.diag(b))


def arm_facts(robot, home: np.ndarray, goal: np.ndarray, control_dt: float) -> ArmFacts:
    """The facts of ``robot`` for a step from ``home`` to ``goal``, checked.

    Args:
        robot: The nominal :class:`~gtctlc.robot.Robot`.
        home: The home pose [rad].
        goal: The step's goal [rad].
        control_dt: The controller period [s].

    Raises:
        ConfigError: an effort limit or inertia that is zero or missing, a joint with no
            step, or gravity beyond an effort limit (each naming the joint and the fix).
    """
    names = tuple(robot.joint_names)
    home, goal = np.asarray(home, dtype=float), np.asarray(goal, dtype=float)
    check_effort_limits(names, robot.effort_limits, "the automatic gains")
    m_home, m_goal = robot.mass_matrix(home), robot.mass_matrix(goal)
    _check_inertia(names, m_home, "home", home)
    _check_inertia(names, m_goal, "goal", goal)
    for j, name in enumerate(names):
        if goal[j] == home[j]:
            raise ConfigError(
                f"joint {name!r} has no step (reference.amplitude = 0 there): the automatic "
                "gains scale with each joint's step; give that joint a step, or give every "
                "controller's gains explicitly")
    facts = ArmFacts(names, home, goal, m_home, m_goal, robot.gravity(home),
                     robot.gravity(goal), robot.effort_limits, float(control_dt),
                     robot.gravity)
    check_gravity_within_limits(names, facts.gravity_home, facts.gravity_goal,
                                facts.effort_limits)
    return facts


def check_effort_limits(names, limits: np.ndarray, needed_by: str) -> None:
    """Every effort limit finite, > 0 and at most :data:`MAX_EFFORT`, else a ConfigError
    naming the joint and the fix."""
    for name, limit in zip(names, np.asarray(limits, dtype=float), strict=True):
        if not (np.isfinite(limit) and 0 < limit <= MAX_EFFORT):
            raise ConfigError(
                f"joint {name!r} has effort limit {limit:g} N·m (missing, or a placeholder: "
                f"expected > 0 and at most {MAX_EFFORT:g}), and {needed_by} cannot do "
                "without it: give "
                "robot.effort_limits = [...] in the config, one value per joint [N·m], as "
                "double_pendulum.toml does")


def _check_inertia(names, inertia: np.ndarray, where: str, q: np.ndarray) -> None:
    for j, name in enumerate(names):
        if not inertia[j, j] > MIN_INERTIA:
            raise ConfigError(
                f"joint {name!r} moves no inertia at the {where} pose (M_jj = "
                f"{inertia[j, j]:.3g} kg·m² at q = {np.round(q, 4).tolist()}): give its rotor "
                "inertia as robot.armature = [...] in the config (one value per joint, "
                "kg·m²), or check the URDF's link masses")


def check_gravity_within_limits(names, gravity_home: np.ndarray, gravity_goal: np.ndarray,
                                limits: np.ndarray) -> None:
    """Gravity alone within every effort limit at home and at the goal [N·m].

    Raises:
        ConfigError: naming the joint, the pose, the torque it needs and the limit.
    """
    for j, name in enumerate(names):
        for where, g in (("home pose", gravity_home[j]), ("goal", gravity_goal[j])):
            if abs(g) > limits[j]:
                raise ConfigError(
                    f"joint {name!r}: holding the arm at the step's {where} needs "
                    f"{abs(g):.4g} N·m against gravity, beyond its effort limit "
                    f"{limits[j]:.4g} N·m: no gain can track this step; choose another home "
                    "pose or a smaller step (reference.amplitude), or raise "
                    "robot.effort_limits if the URDF's are wrong")
