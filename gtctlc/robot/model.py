"""Robot: a URDF arm in Pinocchio, with its exact dynamics.

A :class:`Robot` wraps a ``pinocchio.Model`` (optionally reduced to chosen joints, the
others locked) and gives the quantities the controllers and the simulator need:

* ``mass_matrix(q)``: M(q) from CRBA, symmetric [kg·m²] (revolute joints),
* ``nonlinear_effects(q, v)``: N(q, q̇) = C(q, q̇)q̇ + g(q) from RNEA [N·m],
* ``gravity(q)``: g(q) [N·m],
* ``forward_dynamics(q, v, tau)``: q̈ from ABA [rad/s²], friction subtracted when set,
* joint names and limits; ``perturbed(...)``: a copy with scaled link masses/inertias
  and/or a payload at a named frame (:mod:`gtctlc.robot.perturb`).

Only arms with ``nq == nv`` (revolute and prismatic joints) are supported; loading (URDF
checks, example-robot-data, reduction) is :mod:`gtctlc.robot.loading`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from gtctlc.checks import Sign, joint_vector
from gtctlc.errors import RobotError, did_you_mean
from gtctlc.robot.loading import (
    MAX_MESH_MB,
    VisualGeometry,
    check_simulable,
    example_robot_urdfs,
    load_urdf,
    shipped_urdf,
)
from gtctlc.robot.perturb import Payload, attach_payload, scale_inertias

__all__ = ["COULOMB_SMOOTHING", "PUMA560_ARMATURE", "PUMA560_NONPHYSICAL_INERTIAS", "Robot"]

#: Friction smoothing velocity for the Coulomb term tanh(v / v_eps) [rad/s].
COULOMB_SMOOTHING = 1e-2

#: Reflected motor inertia Jm·G² of the PUMA 560's joints 1-3 [kg·m²] (Corke's Puma560:
#: Jm = 2.0e-4 kg·m², G = −62.6111, 107.815, −53.7063).
PUMA560_ARMATURE = tuple(2.0e-4 * g**2 for g in (-62.6111, 107.815, -53.7063))

#: The shipped PUMA's links whose consensus inertia breaks the triangle inequality.
PUMA560_NONPHYSICAL_INERTIAS = ("link1", "link3")


class Robot:
    """A serial arm: a Pinocchio model with exact dynamics and limits.

    Build one with :meth:`from_urdf`, :meth:`from_example_robot_data` or
    :meth:`puma560`. The dynamics methods reuse one ``pinocchio.Data``; a Robot is
    therefore not safe to share between threads (processes are fine).

    Attributes:
        model: The Pinocchio model (reduced to the kept joints).
        visual_model: Its visual ``GeometryModel`` (for Meshcat), or None; read from the
            URDF's meshes on first use (only animations need it).
        name: A short name for tables and file names.
        urdf_path: The URDF it was built from, or None.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str,
        visual_model: pin.GeometryModel | VisualGeometry | None = None,
        urdf_path: Path | None = None,
        viscous_friction: ArrayLike | None = None,
        coulomb_friction: ArrayLike | None = None,
    ) -> None:
        check_simulable(model, name)
        self.model = model
        self.data = model.createData()
        self._visuals = (visual_model if isinstance(visual_model, VisualGeometry)
                         else VisualGeometry(visual_model))
        self.name = name
        self.urdf_path = urdf_path
        n = model.nv
        self.viscous_friction = (np.zeros(n) if viscous_friction is None
                                 else self.check_vector(viscous_friction, "viscous_friction"))
        self.coulomb_friction = (np.zeros(n) if coulomb_friction is None
                                 else self.check_vector(coulomb_friction, "coulomb_friction"))
        self._has_friction = bool(np.any(self.viscous_friction) or np.any(self.coulomb_friction))

    # ------------------------------------------------------------------ builders
    @classmethod
    def from_urdf(
        cls,
        urdf: str | Path,
        *,
        joints: Sequence[str] | None = None,
        locked: Mapping[str, float] | None = None,
        armature: float | Sequence[float] | None = None,
        viscous_friction: float | Sequence[float] | None = None,
        coulomb_friction: float | Sequence[float] | None = None,
        name: str | None = None,
        load_visuals: bool = True,
        known_nonphysical_inertias: Sequence[str] = (),
        allow_external_meshes: bool = False,
        max_mesh_mb: float = MAX_MESH_MB,
    ) -> Robot:
        """Load a URDF, optionally keeping only some joints.

        Args:
            urdf: Path of the URDF file.
            joints: Names of the joints to keep, in model order; None keeps all. The
                others are locked with ``pinocchio.buildReducedModel``.
            locked: Positions of locked joints [rad or m], by name; unnamed locked joints
                stay at the neutral configuration (0).
            armature: Reflected rotor inertia per kept joint [kg·m²] (e.g. Jm·G²), added to
                the diagonal of M by CRBA, RNEA and ABA; scalar broadcast.
            viscous_friction: Viscous friction B per kept joint [N·m·s/rad].
            coulomb_friction: Coulomb friction Tc per kept joint [N·m], smoothed as
                Tc·tanh(v / 0.01 rad/s).
            name: Short name; defaults to the URDF file stem.
            load_visuals: Give the robot its visual geometry (only animations need it;
                its meshes are read on first use of :attr:`visual_model`).
            known_nonphysical_inertias: Links whose inertia is known to break the
                triangle inequality and kept on purpose: no warning for them.
            allow_external_meshes: Load mesh files outside the URDF's folder or package.
            max_mesh_mb: The visual meshes' total size at most [MB] (checked when read).

        Raises:
            RobotError: a bad URDF (see :func:`~gtctlc.robot.loading.load_urdf`), an
                unknown joint name, a bad vector length.
        """
        model, _, path = load_urdf(urdf, joints=joints, locked=locked, load_visuals=False,
                                   known_nonphysical_inertias=known_nonphysical_inertias,
                                   allow_external_meshes=allow_external_meshes)
        visual = VisualGeometry.of_urdf(path, joints, locked, allow_external_meshes=(
            allow_external_meshes), max_mesh_mb=max_mesh_mb) if load_visuals else None
        robot = cls(model, name=name or path.stem, visual_model=visual, urdf_path=path,
                    viscous_friction=viscous_friction, coulomb_friction=coulomb_friction)
        if armature is not None:
            robot.model.armature[:] = robot.check_vector(armature, "armature")
        return robot

    @classmethod
    def from_example_robot_data(cls, robot: str, **kwargs) -> Robot:
        """Load a robot shipped by example-robot-data by name (see :func:`example_robot_urdfs`).

        Args:
            robot: Name, e.g. ``"ur5"``, ``"panda"``, ``"double_pendulum"``.
            **kwargs: As for :meth:`from_urdf`.
        """
        urdfs = example_robot_urdfs()
        if robot not in urdfs:
            raise RobotError(
                f"example-robot-data has no robot named {robot!r}{did_you_mean(robot, urdfs)}"
            )
        kwargs.setdefault("name", robot)
        return cls.from_urdf(urdfs[robot], **kwargs)

    @classmethod
    def puma560(cls, *, armature: bool = True, **kwargs) -> Robot:
        """The paper's arm: the PUMA 560's first three joints (shipped URDF).

        Its non-physical consensus inertias (:data:`PUMA560_NONPHYSICAL_INERTIAS`) are
        acknowledged: they do not warn.

        Args:
            armature: Add the reflected motor inertias Jm·G² = (0.784, 2.325, 0.577)
                kg·m² (Corke's Puma560 model) to the joint diagonal.
            **kwargs: As for :meth:`from_urdf`.
        """
        if armature:
            kwargs.setdefault("armature", PUMA560_ARMATURE)
        kwargs.setdefault("known_nonphysical_inertias", PUMA560_NONPHYSICAL_INERTIAS)
        kwargs.setdefault("name", "puma560_3dof")
        return cls.from_urdf(shipped_urdf("puma560_3dof.urdf"), **kwargs)

    # ------------------------------------------------------------------ facts
    @property
    def nv(self) -> int:
        """Number of joints (degrees of freedom)."""
        return int(self.model.nv)

    @property
    def joint_names(self) -> list[str]:
        """Names of the actuated joints, in model order."""
        return [self.model.names[j] for j in range(1, self.model.njoints)]

    @property
    def frame_names(self) -> list[str]:
        """Names of all Pinocchio frames (links, joints, fixed frames)."""
        return [f.name for f in self.model.frames]

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower joint position limits [rad or m]."""
        return np.array(self.model.lowerPositionLimit, dtype=float)

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper joint position limits [rad or m]."""
        return np.array(self.model.upperPositionLimit, dtype=float)

    @property
    def velocity_limits(self) -> np.ndarray:
        """Joint speed limits [rad/s or m/s] (0 or inf where the URDF gives none)."""
        return np.array(self.model.velocityLimit, dtype=float)

    @property
    def effort_limits(self) -> np.ndarray:
        """Joint torque limits [N·m or N] (from the URDF, or an override)."""
        return np.array(self.model.effortLimit, dtype=float)

    @property
    def armature(self) -> np.ndarray:
        """Reflected rotor inertia on each joint [kg·m²]."""
        return np.array(self.model.armature, dtype=float)

    def set_limits(
        self,
        *,
        effort: float | Sequence[float] | None = None,
        lower: float | Sequence[float] | None = None,
        upper: float | Sequence[float] | None = None,
        velocity: float | Sequence[float] | None = None,
    ) -> None:
        """Override limits of the model (a config's effort/limit overrides)."""
        if effort is not None:
            self.model.effortLimit[:] = self.check_vector(effort, "effort limit [N·m]",
                                                          sign="positive")
        if lower is not None:
            self.model.lowerPositionLimit[:] = self.check_vector(lower, "lower limit")
        if upper is not None:
            self.model.upperPositionLimit[:] = self.check_vector(upper, "upper limit")
        if velocity is not None:
            self.model.velocityLimit[:] = self.check_vector(velocity, "velocity limit")
        if np.any(self.lower_limits > self.upper_limits):
            raise RobotError(
                f"lower limits {self.lower_limits.tolist()} exceed upper limits "
                f"{self.upper_limits.tolist()}"
            )

    def check_vector(self, value, what: str, *, sign: Sign | None = None) -> np.ndarray:
        """Validate a per-joint vector (scalar broadcast), returning a new float array.

        Args:
            value: A scalar or one number per joint.
            what: Its label in messages (with its unit).
            sign: ``"positive"``, ``"nonnegative"`` or None (any finite value).

        Raises:
            RobotError: naming the joints, the value and what was expected.
        """
        return joint_vector(value, self.nv, what, error=RobotError, names=self.joint_names,
                            sign=sign)

    def neutral(self) -> np.ndarray:
        """The zero configuration q = 0 of the kept joints [rad]."""
        return np.array(pin.neutral(self.model), dtype=float)

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia M(q) [kg·m²] at q (n,) [rad] from CRBA, a new (n, n) array,
        symmetric (releases before pin 3 filled only the upper triangle: both are made)."""
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def nonlinear_effects(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """N(q, q̇) = C(q, q̇)q̇ + g(q) from RNEA [N·m]; friction is not included."""
        return np.array(pin.nonLinearEffects(self.model, self.data, q, v))

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque g(q) [N·m]."""
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, q))

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """τ = M(q)q̈ + N(q, q̇) from RNEA [N·m] (no friction)."""
        return np.array(pin.rnea(self.model, self.data, q, v, a))

    def friction_torque(self, v: np.ndarray) -> np.ndarray:
        """Friction torque B q̇ + Tc tanh(q̇ / v_eps) opposing motion [N·m]."""
        return self.viscous_friction * v + self.coulomb_friction * np.tanh(
            v / COULOMB_SMOOTHING
        )

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations q̈ = M⁻¹(τ − N − friction) from ABA [rad/s²].

        Args:
            q: Joint positions (n,) [rad].
            v: Joint velocities (n,) [rad/s].
            tau: Applied joint torques (n,) [N·m].
        """
        if self._has_friction:
            tau = tau - self.friction_torque(v)
        return np.array(pin.aba(self.model, self.data, q, v, tau))

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic energy ½ q̇ᵀ M(q) q̇ [J] (rotor inertia included)."""
        return float(0.5 * v @ self.mass_matrix(q) @ v)

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy [J] (zero at the base origin height)."""
        return float(pin.computePotentialEnergy(self.model, self.data, q))

    def frame_placement(self, q: np.ndarray, frame: str) -> pin.SE3:
        """World placement of a named frame at configuration q."""
        fid = self.frame_id(frame)
        pin.framesForwardKinematics(self.model, self.data, q)
        return pin.SE3(self.data.oMf[fid])

    def frame_id(self, frame: str) -> int:
        """Pinocchio's id of a named frame; RobotError listing the frames if unknown."""
        if not self.model.existFrame(frame):
            raise RobotError(
                f"unknown frame {frame!r} on {self.name}{did_you_mean(frame, self.frame_names)}"
            )
        return int(self.model.getFrameId(frame))

    # ------------------------------------------------------------------ copies
    def copy(self) -> Robot:
        """An independent copy (own model and data)."""
        return Robot(
            pin.Model(self.model),
            name=self.name,
            visual_model=self._visuals,
            urdf_path=self.urdf_path,
            viscous_friction=self.viscous_friction.copy(),
            coulomb_friction=self.coulomb_friction.copy(),
        )

    def perturbed(
        self,
        *,
        mass_scale: float | Sequence[float] = 1.0,
        inertia_scale: float | Sequence[float] | None = None,
        payload: Payload | None = None,
        viscous_friction: float | Sequence[float] | None = None,
        coulomb_friction: float | Sequence[float] | None = None,
        name: str | None = None,
    ) -> Robot:
        """A copy with different link masses/inertias and/or a payload: a model-error plant.

        Args:
            mass_scale: Factor on each link's mass, scalar or one per joint body (the body
                moved by joint i, including anything fixed to it).
            inertia_scale: Factor on each link's rotational inertia about its COM; defaults
                to ``mass_scale`` (a uniformly denser link).
            payload: A point-like mass attached to a named frame.
            viscous_friction: Replace the viscous friction [N·m·s/rad].
            coulomb_friction: Replace the Coulomb friction [N·m].
            name: Name of the copy; defaults to ``<name>-perturbed``.

        Returns:
            A new Robot; this one is left unchanged.
        """
        ms = self.check_vector(mass_scale, "mass_scale", sign="positive")
        iscale = ms if inertia_scale is None else self.check_vector(
            inertia_scale, "inertia_scale", sign="positive")
        model = pin.Model(self.model)
        scale_inertias(model, ms, iscale)
        if payload is not None:
            attach_payload(model, self.frame_id(payload.frame), payload)
        return Robot(
            model,
            name=name or f"{self.name}-perturbed",
            visual_model=self._visuals,
            urdf_path=self.urdf_path,
            viscous_friction=(self.viscous_friction if viscous_friction is None
                              else viscous_friction),
            coulomb_friction=(self.coulomb_friction if coulomb_friction is None
                              else coulomb_friction),
        )

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, joints={self.joint_names})"

    @property
    def visuals_read(self) -> bool:
        """Whether the visual geometry is in memory (no mesh left to read)."""
        return self._visuals.loaded

    @property
    def visual_model(self) -> pin.GeometryModel | None:
        """The visual ``GeometryModel`` (for Meshcat), or None; a URDF's meshes are read
        on the first use (RobotError if one cannot be)."""
        return self._visuals.get()

    # pin.Model pickles; the visual geometry as its recipe, or as itself if it was given
    def __getstate__(self):
        return {key: getattr(self, attr) for key, attr in _PICKLED.items()}

    def __setstate__(self, state):
        self.__init__(state["model"], **{key: state[key] for key in list(_PICKLED)[1:]})


#: What a pickled Robot carries (the constructor's keyword: the attribute), the model first.
_PICKLED = {"model": "model", "name": "name", "visual_model": "_visuals",
            "urdf_path": "urdf_path", "viscous_friction": "viscous_friction",
            "coulomb_friction": "coulomb_friction"}
