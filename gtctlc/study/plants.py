"""Monte Carlo plants: the perturbations a sweep (or a robust tuning) draws.

A :class:`PlantSpec` is one plant: link mass and inertia scales, a payload, extra
friction and a disturbance seed, applied to the nominal robot by
:func:`gtctlc.robot.scaled_plant`. A :class:`SweepSpec` is their distribution, per plant:

* mass scale per link body ~ U[1 − mass_spread, 1 + mass_spread] (default spread 0.2);
* inertia scale per link ~ U[1 − inertia_spread, 1 + inertia_spread], or equal to the
  mass scale when inertia_spread is None (a uniformly denser link; the default);
* payload mass ~ U[0, payload_max] kg (default 2 kg) at the config's
  ``scenarios.model_error.payload_frame`` and ``payload_offset`` (none if the config
  names no payload frame);
* extra viscous friction per joint ~ U[0, friction_max] N·m·s/rad, added to the
  config's (default 0: none);
* a disturbance seed: the plant's own realisation of the scenario-2 band-limited white
  noise (:func:`gtctlc.sim.disturbance.band_limited_white_noise`), whose power is set once
  from the nominal, undisturbed run of ``scenarios.disturbance.signal_controller``
  exactly as ``gtctlc run`` does. Off with ``disturbance=False`` (``--no-disturbance``);
  the default follows ``scenarios.disturbance.enabled``.

Plant i draws from ``numpy.random.default_rng(SeedSequence(seed).spawn(N)[i])`` with
``seed`` the config's (or the spec's), always in the same order and the same number of
draws (:func:`draw_plants`), so the same seed gives the same table on every backend, and
plant i is the same in a sweep of any size ≥ i + 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from gtctlc.checks import MAX_SEED, integer, is_finite_number, joint_vector, number
from gtctlc.errors import ConfigError

if TYPE_CHECKING:
    from gtctlc.config import Config
    from gtctlc.robot import Robot
    from gtctlc.study.experiment import Experiment

__all__ = ["PLANT_BYTES", "PlantSpec", "SweepSpec", "check_plant_count", "draw_plants"]

PerJoint = float | tuple[float, ...]


def _per_joint(value, what: str, *, positive: bool = False, allow_none: bool = False):
    """A scalar (kept a float) or one number per joint (a tuple), checked."""
    if value is None and allow_none:
        return None
    arr = joint_vector(value, None, what, error=ConfigError,
                       sign="positive" if positive else None)
    return float(arr) if arr.ndim == 0 else tuple(arr.tolist())


@dataclass(frozen=True)
class PlantSpec:
    """One Monte Carlo plant: the perturbation of the nominal robot and its noise seed.

    Attributes:
        mass_scale: Factor on each link body's mass, scalar or one per joint, > 0.
        inertia_scale: Factor on each link's rotational inertia; None = mass_scale.
        payload_mass: Point payload [kg], ≥ 0 (0: none).
        payload_frame: Frame carrying it; None = the config's
            ``scenarios.model_error.payload_frame``.
        extra_viscous_friction: Viscous friction added to the nominal's [N·m·s/rad],
            scalar or per joint. The distribution draws ≥ 0; a negative value makes an
            energy-injecting (unstable) plant, useful to test divergence handling.
        disturbance_seed: Seed of this plant's torque noise; None = no disturbance.
        label: Name in the tables (default ``plant<i>``).
    """

    mass_scale: PerJoint = 1.0
    inertia_scale: PerJoint | None = None
    payload_mass: float = 0.0
    payload_frame: str | None = None
    extra_viscous_friction: PerJoint = 0.0
    disturbance_seed: int | None = None
    label: str = ""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "mass_scale", _per_joint(self.mass_scale, "mass_scale", positive=True))
        set_(self, "inertia_scale", _per_joint(self.inertia_scale, "inertia_scale",
                                               positive=True, allow_none=True))
        set_(self, "extra_viscous_friction",
             _per_joint(self.extra_viscous_friction, "extra_viscous_friction"))
        set_(self, "payload_mass", number(self.payload_mass, "payload_mass", error=ConfigError,
                                          sign="nonnegative", unit="kg"))
        integer(self.disturbance_seed, "disturbance_seed", error=ConfigError,
                maximum=MAX_SEED, optional=True)

    def build(self, exp: Experiment) -> Robot:
        """The perturbed plant: a copy of the experiment's nominal robot.

        Raises:
            RobotError: a wrong-length vector, a payload with no frame here or in the
                config, or an unknown payload frame.
        """
        from gtctlc.robot import scaled_plant

        me = exp.config.scenarios.model_error
        return scaled_plant(exp.robot, name=f"{exp.robot.name}-{self.label or 'plant'}",
                            mass_scale=self.mass_scale, inertia_scale=self.inertia_scale,
                            payload_mass=self.payload_mass,
                            payload_frame=self.payload_frame or me.payload_frame,
                            payload_offset=me.payload_offset,
                            extra_viscous_friction=self.extra_viscous_friction)

    def per_joint(self, n: int) -> dict[str, list[float]]:
        """mass_scale, inertia_scale and extra_viscous_friction as n values each."""
        def vec(key: str, v) -> list[float]:
            return joint_vector(v, n, f"plant {self.label!r} {key}", error=ConfigError).tolist()

        inertia = self.mass_scale if self.inertia_scale is None else self.inertia_scale
        return {"mass_scale": vec("mass_scale", self.mass_scale),
                "inertia_scale": vec("inertia_scale", inertia),
                "extra_viscous_friction": vec("extra_viscous_friction",
                                              self.extra_viscous_friction)}


@dataclass(frozen=True)
class SweepSpec:
    """The Monte Carlo distribution of plants (see the module docstring).

    Attributes:
        n: Number of plants, ≥ 1.
        mass_spread: Mass scale ~ U[1 − s, 1 + s] per link, 0 ≤ s < 1.
        inertia_spread: Inertia scale ~ U[1 − s, 1 + s] per link, drawn independently;
            None = the inertia scales with the mass.
        payload_max: Payload mass ~ U[0, payload_max] [kg], ≥ 0, at the config's
            model_error payload_frame (ignored if the config names none).
        friction_max: Extra viscous friction ~ U[0, friction_max] [N·m·s/rad], ≥ 0.
        disturbance: Torque noise on every plant; None = the config's
            ``scenarios.disturbance.enabled``.
        seed: Seed of the draws; None = the config's ``seed``.
    """

    n: int = 20
    mass_spread: float = 0.2
    inertia_spread: float | None = None
    payload_max: float = 2.0
    friction_max: float = 0.0
    disturbance: bool | None = None
    seed: int | None = None

    def __post_init__(self) -> None:
        integer(self.n, "sweep n", error=ConfigError, minimum=1)
        for key in ("mass_spread", "inertia_spread"):
            v = getattr(self, key)
            if v is None and key == "inertia_spread":
                continue
            if not is_finite_number(v) or not 0 <= v < 1:
                raise ConfigError(f"sweep {key} = {v!r}: expected a number in [0, 1) "
                                  "(scales are drawn from U[1 - s, 1 + s] and must stay > 0)")
        for key, unit in (("payload_max", "kg"), ("friction_max", "N·m·s/rad")):
            number(getattr(self, key), f"sweep {key}", error=ConfigError, sign="nonnegative",
                   unit=unit)
        integer(self.seed, "sweep seed", error=ConfigError, maximum=MAX_SEED, optional=True)


#: Memory of one drawn plant while the plants are drawn and held: its PlantSpec and
#: SeedSequence (about 0.6 kB by ``sys.getsizeof``; 1 kB with headroom) [bytes].
PLANT_BYTES = 1024


def check_plant_count(n: int) -> None:
    """Refuse drawing more plants (a sweep's ``--n``, tune's ``--mc``) than
    :data:`~gtctlc.sim.settings.MEMORY_BOUND` holds at :data:`PLANT_BYTES` each.

    Raises:
        ConfigError: naming the count, the memory and the bound.
    """
    from gtctlc.sim.settings import MEMORY_BOUND, format_bytes

    if n * PLANT_BYTES > MEMORY_BOUND:
        raise ConfigError(
            f"{n} plants would need about {format_bytes(n * PLANT_BYTES)} to draw and hold "
            f"({PLANT_BYTES} B each), over the bound of {format_bytes(MEMORY_BOUND)} "
            "(gtctlc.sim.settings.MEMORY_BOUND); draw fewer")


def draw_plants(config: Config, spec: SweepSpec, n_joints: int) -> list[PlantSpec]:
    """The spec's N plants, drawn deterministically from the seed.

    Args:
        config: The config (its seed, payload frame and disturbance switch).
        spec: The distribution.
        n_joints: Joints of the robot.

    Returns:
        N PlantSpecs labelled ``plant0`` … ``plant<N-1>``.
    """
    import numpy as np

    check_plant_count(spec.n)
    seed = config.seed if spec.seed is None else spec.seed
    disturbance = (config.scenarios.disturbance.enabled if spec.disturbance is None
                   else spec.disturbance)
    payload_ok = bool(config.scenarios.model_error.payload_frame)
    plants = []
    for i, child in enumerate(np.random.SeedSequence(seed).spawn(spec.n)):
        rng = np.random.default_rng(child)
        # always the same draws in the same order, whatever the options
        ms = rng.uniform(1 - spec.mass_spread, 1 + spec.mass_spread, n_joints)
        inert = rng.uniform(1 - (spec.inertia_spread or 0.0), 1 + (spec.inertia_spread or 0.0),
                            n_joints)
        payload = float(rng.uniform(0.0, spec.payload_max))
        friction = rng.uniform(0.0, spec.friction_max, n_joints)
        dseed = int(rng.integers(0, 2**63 - 1))
        plants.append(PlantSpec(
            mass_scale=tuple(float(x) for x in ms),
            inertia_scale=None if spec.inertia_spread is None else tuple(float(x) for x in inert),
            payload_mass=payload if payload_ok else 0.0,
            extra_viscous_friction=tuple(float(x) for x in friction),
            disturbance_seed=dseed if disturbance else None,
            label=f"plant{i}",
        ))
    return plants
