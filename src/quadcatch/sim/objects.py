"""The thrown objects A–D as free-flying MuJoCo boxes with air drag.

Each object of :data:`quadcatch.conventions.OBJECTS` becomes one body (``object``) with a free
joint (``object_free``) and one uniform box geom (``object_geom``) of the CONTRACT's size, mass and
colour. The box takes part in no dynamic (contype/conaffinity) contact: every contact it can make
— with each robot geom and the floor — is an explicit ``<pair>`` whose parameters come from the
physical contact model of :mod:`quadcatch.sim.contact` (nominal materials at build time; an
episode sets each throw's own draw on the compiled model).

Air drag
--------
MuJoCo's fluid forces act once ``option.density`` / ``option.viscosity`` are positive.
:func:`add_object` sets them to air's values (``conventions.AIR_DENSITY_KG_M3`` = 1.2 kg/m³,
``conventions.AIR_VISCOSITY_PA_S`` = 1.8e-5 Pa s) and uses MuJoCo's **inertia-box model** (the
default when a geom has no ``fluidshape``): each body is replaced by the box with its inertia —
for a uniform box geom, exactly the object's box — and feels, in its own frame,

.. math::

    f_i = -\\tfrac{1}{2}\\,\\rho\\, A_i\\, |v_i|\\, v_i \\; - \\; 3 \\pi \\beta d\\, v_i,

with :math:`A_i` the area of the face normal to body axis *i* (a drag coefficient of 1 per
face, close to the 1.05–1.2 measured for cubes and flat plates) and :math:`d` the
equivalent-sphere diameter (the viscous term is ~1e-5 of the quadratic one here), plus the
corresponding angular damping. For a 180 g, 0.12 × 0.08 × 0.06 m box at 5 m/s this is 4.1 % (end
face leading), 6.1 % and 8.2 % (largest face leading) of its weight — the 4–8 % band of the
project's issue; :func:`drag_force_n` evaluates it with MuJoCo itself and ``tests/sim`` checks it.
The model has no lift (no Magnus force from spin, no Kutta lift at an angle of attack); the
ellipsoid model would add both but gives a box only a 0.39× smaller blunt drag.

The fluid option is global: with drag on, the robot's bodies feel air too (negligible at their
speeds). ``drag=False`` sets density and viscosity to zero — a vacuum for everything.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Final

import mujoco
import numpy as np

from quadcatch.config import require
from quadcatch.conventions import AIR_DENSITY_KG_M3, AIR_VISCOSITY_PA_S, OBJECTS, ObjectSpec
from quadcatch.errors import ConfigError
from quadcatch.robot.go1_constants import LEGS, foot_geom
from quadcatch.robot.go1_model import FLOOR_GEOM
from quadcatch.sim.contact import DEFAULT_RANGES, ContactSample
from quadcatch.sim.contact_pairs import add_object_pairs

OBJECT_BODY: Final[str] = "object"
OBJECT_JOINT: Final[str] = "object_free"
OBJECT_GEOM: Final[str] = "object_geom"
# Where the object waits before a thrower takes it into its hand: out of view, above ground.
PARKING_POS_M: Final[tuple[float, float, float]] = (0.0, 8.0, 1.0)


def object_spec(name: str) -> ObjectSpec:
    """The CONTRACT object ``name`` (A–D).

    Raises:
        ConfigError: for an unknown object, listing the valid names.
    """
    try:
        return OBJECTS[name]
    except KeyError:
        raise ConfigError(
            f"unknown object {name!r}; choose one of {', '.join(sorted(OBJECTS))} "
            "(conventions.OBJECTS)"
        ) from None


@dataclass(frozen=True)
class ObjectConfig:
    """Which object to add and how.

    Attributes:
        name: ``"A"``–``"D"`` (:data:`quadcatch.conventions.OBJECTS`).
        drag: air drag on (MuJoCo inertia-box fluid model with air's density and viscosity).
        rgba: colour override (RGBA in [0, 1]); ``None`` = the CONTRACT colour of the object.
        contact: the robot–object contact materials the pairs are built with
            (:mod:`quadcatch.sim.contact`; default: the middle of the stated ranges).
    """

    name: str = "B"
    drag: bool = True
    rgba: tuple[float, float, float, float] | None = None
    contact: ContactSample = field(default_factory=DEFAULT_RANGES.nominal)

    def __post_init__(self) -> None:
        object_spec(self.name)
        if self.rgba is not None:
            require(
                len(self.rgba) == 4 and all(0.0 <= float(v) <= 1.0 for v in self.rgba),
                f"ObjectConfig.rgba must be 4 numbers in [0, 1], got {self.rgba!r}",
            )

    @property
    def spec(self) -> ObjectSpec:
        return object_spec(self.name)


def set_air(spec: mujoco.MjSpec, drag: bool) -> None:
    """Air (density 1.2 kg/m³, viscosity 1.8e-5 Pa s) for the whole model, or a vacuum."""
    spec.option.density = AIR_DENSITY_KG_M3 if drag else 0.0
    spec.option.viscosity = AIR_VISCOSITY_PA_S if drag else 0.0


def add_object(spec: mujoco.MjSpec, cfg: ObjectConfig | str = "B") -> mujoco.MjsBody:
    """Add the free-flying object box to ``spec`` (and set the air option).

    Args:
        spec: the world's spec (e.g. from :func:`quadcatch.robot.go1_model.build_go1_spec`).
        cfg: an :class:`ObjectConfig`, or just the object's name.

    When ``spec`` holds the robot (its floor geom exists), one explicit pair per robot geom and
    the floor carries the object's contacts (:func:`quadcatch.sim.contact_pairs.add_object_pairs`):
    add the object after the robot's geoms.

    Returns:
        The new body (named :data:`OBJECT_BODY`), parked at :data:`PARKING_POS_M` until a
        thrower picks it up.

    Raises:
        ConfigError: unknown object name, or the spec already has an object body.
    """
    if isinstance(cfg, str):
        cfg = ObjectConfig(name=cfg)
    if spec.body(OBJECT_BODY) is not None:
        raise ConfigError(f"the spec already has a body {OBJECT_BODY!r}; add one object per world")
    obj = cfg.spec
    set_air(spec, cfg.drag)
    body = spec.worldbody.add_body(name=OBJECT_BODY, pos=list(PARKING_POS_M))
    body.add_freejoint(name=OBJECT_JOINT)
    half = [0.5 * s for s in obj.size_m]
    geom = body.add_geom(
        name=OBJECT_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        mass=obj.mass_kg,
        rgba=list(cfg.rgba if cfg.rgba is not None else obj.rgba),
    )
    geom.contype = 0
    geom.conaffinity = 0
    if spec.geom(FLOOR_GEOM) is not None:  # a world with the robot (not a free-flight model)
        feet = tuple(foot_geom(leg) for leg in LEGS)
        add_object_pairs(spec, OBJECT_GEOM, FLOOR_GEOM, feet, cfg.contact, obj.mass_kg)
    return body


def object_only_spec(
    cfg: ObjectConfig,
    *,
    timestep_s: float,
    integrator: int,
    gravity_m_s2: tuple[float, float, float],
) -> mujoco.MjSpec:
    """A spec with nothing but the object in free flight (no floor, no robot).

    Used by the thrower to shoot for the release velocity on exactly the world's free-flight
    dynamics (same object, air, timestep, integrator and gravity).
    """
    spec = mujoco.MjSpec()
    spec.modelname = f"quadcatch_object_{cfg.name}"
    spec.option.timestep = timestep_s
    spec.option.integrator = integrator
    spec.option.gravity = list(gravity_m_s2)
    add_object(spec, cfg)
    return spec


def drag_force_n(name: str, v_body_m_s: np.ndarray) -> np.ndarray:
    """MuJoCo's fluid force on object ``name`` moving at ``v_body_m_s`` (object frame) [N].

    Evaluated by MuJoCo itself (``qfrc_fluid`` of a lone object with air on, identity
    orientation), so it checks the model the simulation actually uses.
    """
    cfg = ObjectConfig(name=name, drag=True)
    m = object_only_spec(
        cfg,
        timestep_s=0.001,
        integrator=int(mujoco.mjtIntegrator.mjINT_EULER),
        gravity_m_s2=(0.0, 0.0, 0.0),
    ).compile()
    d = mujoco.MjData(m)
    d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
    d.qvel[:3] = np.asarray(v_body_m_s, dtype=float)
    mujoco.mj_forward(m, d)
    return np.array(d.qfrc_fluid[:3])
