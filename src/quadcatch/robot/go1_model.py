"""The simulated Go1 as a :class:`mujoco.MjSpec`, generated from
:mod:`quadcatch.robot.go1_constants`.

Nothing here retypes a Go1 number: bodies, lumped inertials (full tensors, ``fullinertia``),
joints, ranges, damping, armature, friction loss and torque limits all come from the constants
module, which cites the menagerie [M] and the Unitree URDF [U]. What this module adds is the
*simulation* side, each item an explicit, documented choice:

* primitive collision geometry — the menagerie's trunk, hip, thigh and calf primitives [M], the
  0.023 m rubber-like foot spheres [M], and one capsule per calf at the knee (``<leg>_knee_geom``)
  that carries the robot's weight when it kneels on its rear knees (the seed paper's Fig. 1 pose;
  its size is an assumption in :data:`KNEE_CAPSULE_RADIUS_M`);
* every contact setting of the robot and the floor in one place, :class:`ContactConfig` (the
  thrown object's contacts are explicit pairs owned by :mod:`quadcatch.sim.contact`);
* 12 ``motor`` actuators (torque in, gear 1) whose ``ctrlrange`` and ``forcerange`` are the
  joint-side torque limits 23.7 / 23.7 / 35.55 N m [U];
* sites (``imu``, one per foot, ``camera_mount``), IMU sensors, a floor plane, solver options
  (elliptic cones, implicitfast, dt from the caller).

:func:`validate_model` refuses a compiled model that lacks any joint, actuator, site or sensor the
rest of quadcatch relies on, listing what is missing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Final

import mujoco
import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.errors import ModelError
from quadcatch.robot import go1_constants as c

# --------------------------------------------------------------------------------------------
# Names of the simulation-only parts (the Go1 names live in go1_constants)
# --------------------------------------------------------------------------------------------
FLOOR_GEOM: Final[str] = "floor"
CAMERA_MOUNT_SITE: Final[str] = "camera_mount"
IMU_QUAT_SENSOR: Final[str] = "imu_quat"
IMU_GYRO_SENSOR: Final[str] = "imu_gyro"
IMU_ACC_SENSOR: Final[str] = "imu_acc"
ROBOT_GEOM_GROUP: Final[int] = 1  # visible by default; there are no visual meshes
SITE_GROUP: Final[int] = 4  # hidden by default (keeps sites out of rendered images)

# Knee capsule on each calf: a capsule along the calf axis from the knee joint down to
# KNEE_CAPSULE_LENGTH_M, radius KNEE_CAPSULE_RADIUS_M. ASSUMPTION: sized like the Go1's knee
# housing (≈ 4 cm across); the menagerie has no such geom because its robot never kneels.
KNEE_CAPSULE_RADIUS_M: Final[float] = 0.02
KNEE_CAPSULE_LENGTH_M: Final[float] = 0.03

# Camera mount: on the front of the head [M "head" site at (0.3, 0, 0)], frame = trunk frame
# (x out of the face, y left, z up). In the kneeling pose trunk +x points nearly straight up; the
# camera model (sim/render.py) adds the mounting tilt the seed paper calls θ.
CAMERA_MOUNT_POS_M: Final[tuple[float, float, float]] = (0.29, 0.0, 0.02)


@dataclass(frozen=True)
class ContactConfig:
    """Every contact parameter of the robot and the floor, in one place (the thrown object's
    contacts are explicit pairs with their own, physically sourced parameters:
    :mod:`quadcatch.sim.contact`).

    MuJoCo mixes the parameters of two touching geoms by *priority*: the geom with the higher
    priority supplies condim, friction, solref and solimp; at equal priority condim and friction
    are the maxima of the two. The priorities below make each pair use the intended side:

    ========================= ============ ==================================================
    pair                      wins         resulting contact
    ========================= ============ ==================================================
    foot ↔ floor              foot (1 > 0) condim 6, friction (0.8, 0.02, 0.01), soft solimp [M]
    knee ↔ floor              knee (1 > 0) condim 3, friction ``knee_friction``
    robot ↔ robot (self)      equal (0)    condim 1 (frictionless), as the menagerie [M]
    ========================= ============ ==================================================

    Attributes:
        floor_friction: floor (sliding, torsional, rolling) friction [M/MJ default].
        robot_friction: sliding friction of the trunk/hip/thigh/calf primitives [M].
        robot_condim: condim of those primitives (1 = frictionless self-contact) [M].
        foot_friction: foot sphere friction [M].
        foot_condim: foot condim [M].
        foot_solimp: foot solimp, softened "to mimic rubber" [M].
        foot_solref: foot solref [MJ default].
        foot_priority: foot priority [M].
        knee_friction: knee capsule (sliding, torsional, rolling) friction. ASSUMPTION: the Go1's
            knee shell is hard plastic/rubber; 0.8 like the foot.
        knee_condim: knee condim (3: sliding friction, which keeps the kneel from slipping).
        knee_priority: knee priority.
        margin_m: contact margin of robot geoms [M].
        self_collision: which robot geoms collide with each other: "feet" (default: the feet
            with each other and with every link — the front feet can meet, or hit the chest or
            a leg — but two links never; saves ≈ 25 % of a physics step), "all" (every pair of
            non-adjacent bodies, the menagerie's behaviour), or "none".
    """

    floor_friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    robot_friction: float = c.ROBOT_GEOM_FRICTION
    robot_condim: int = 1
    foot_friction: tuple[float, float, float] = c.FOOT_FRICTION
    foot_condim: int = 6
    foot_solimp: tuple[float, float, float] = c.FOOT_SOLIMP
    foot_solref: tuple[float, float] = (0.02, 1.0)
    foot_priority: int = 1
    knee_friction: tuple[float, float, float] = (0.8, 0.005, 0.0001)
    knee_condim: int = 3
    knee_priority: int = 1
    margin_m: float = 0.001
    self_collision: str = "feet"

    def __post_init__(self) -> None:
        for name in ("robot_condim", "foot_condim", "knee_condim"):
            v = getattr(self, name)
            require(v in (1, 3, 4, 6), f"ContactConfig.{name} must be 1, 3, 4 or 6, got {v!r}")
        for name in ("floor_friction", "foot_friction", "knee_friction"):
            v = getattr(self, name)
            require(len(v) == 3, f"ContactConfig.{name} needs 3 values, got {v!r}")
            for x in v:
                require_non_negative(f"ContactConfig.{name}", x)
        require_non_negative("ContactConfig.robot_friction", self.robot_friction)
        require_positive("ContactConfig.foot_solref[0]", self.foot_solref[0])
        require_non_negative("ContactConfig.margin_m", self.margin_m)
        require(
            self.self_collision in ("feet", "all", "none"),
            f"ContactConfig.self_collision must be 'feet', 'all' or 'none', "
            f"got {self.self_collision!r}",
        )


@dataclass(frozen=True)
class Go1ModelConfig:
    """Options of the generated model.

    Attributes:
        timestep_s: physics step [s] (the caller's sim dt).
        contact: every contact parameter, :class:`ContactConfig`.
        integrator: MuJoCo integrator name ("implicitfast", "euler", "rk4", "implicit").
        cone: friction cone ("elliptic" as the menagerie [M], or "pyramidal").
        impratio: friction-to-normal impedance ratio; the menagerie uses 100 "to reduce
            slippage" [M]; with elliptic cones 10 is plenty and better conditioned (assumption,
            measured: kneel holds with either).
        iterations: solver iterations.
        ls_iterations: line-search iterations.
        noslip_iterations: iterations of MuJoCo's no-slip post-solver (0 = off), which removes
            the creep that soft friction constraints allow under a sustained tangential load
            (catch episodes turn it on: a pinched box must not turn in the feet while its
            torsional friction holds, ``benchmarks/bench_contact.py``).
        noslip_primal: run the no-slip remedy inside the Newton solver (MuJoCo's
            ``primalnoslip`` flag, 4.2: the method of multipliers on the friction rows, each of
            ``noslip_iterations`` passes a warm-started re-solve) instead of as PGS sweeps after
            it; False = MuJoCo's default, the post-processing pass.
        mass_scale: multiplies every body mass and inertia (robustness studies; 1 = nominal).
        joint_armature_kgm2: (hip, thigh, calf) armature replacing the menagerie's 0.01 kg m²
            (sensitivity studies; None = the constants' values).
        joint_damping_nms_rad: (hip, thigh, calf) viscous joint damping replacing the
            menagerie's 1 / 2 / 2 N m s/rad (None = the constants' values).
        floor_size_m: half-size of the floor plane (visual only; a plane is infinite).
    """

    timestep_s: float = 0.001
    contact: ContactConfig = field(default_factory=ContactConfig)
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0
    iterations: int = 50
    ls_iterations: int = 20
    noslip_iterations: int = 0
    noslip_primal: bool = False
    mass_scale: float = 1.0
    joint_armature_kgm2: tuple[float, float, float] | None = None
    joint_damping_nms_rad: tuple[float, float, float] | None = None
    floor_size_m: float = 5.0

    def __post_init__(self) -> None:
        require_positive("Go1ModelConfig.timestep_s", self.timestep_s)
        require(
            self.integrator in _INTEGRATORS,
            f"Go1ModelConfig.integrator must be one of {sorted(_INTEGRATORS)}, "
            f"got {self.integrator!r}",
        )
        require(
            self.cone in _CONES,
            f"Go1ModelConfig.cone must be one of {sorted(_CONES)}, got {self.cone!r}",
        )
        require_positive("Go1ModelConfig.impratio", self.impratio)
        require(
            self.iterations >= 1, f"Go1ModelConfig.iterations must be ≥ 1, got {self.iterations}"
        )
        require(
            self.noslip_iterations >= 0,
            f"Go1ModelConfig.noslip_iterations must be ≥ 0, got {self.noslip_iterations}",
        )
        require(
            self.ls_iterations >= 1,
            f"Go1ModelConfig.ls_iterations must be ≥ 1, got {self.ls_iterations}",
        )
        require_positive("Go1ModelConfig.mass_scale (a negative or zero mass)", self.mass_scale)
        for name in ("joint_armature_kgm2", "joint_damping_nms_rad"):
            v = getattr(self, name)
            require(
                v is None
                or (len(v) == 3 and all(math.isfinite(float(x)) and 0.0 <= x <= 10.0 for x in v)),
                f"Go1ModelConfig.{name} must be (hip, thigh, calf), each in [0, 10], got {v!r}",
            )
        require_positive("Go1ModelConfig.floor_size_m", self.floor_size_m)


_INTEGRATORS: Final[dict[str, int]] = {
    "euler": int(mujoco.mjtIntegrator.mjINT_EULER),
    "rk4": int(mujoco.mjtIntegrator.mjINT_RK4),
    "implicit": int(mujoco.mjtIntegrator.mjINT_IMPLICIT),
    "implicitfast": int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST),
}
_CONES: Final[dict[str, int]] = {
    "pyramidal": int(mujoco.mjtCone.mjCONE_PYRAMIDAL),
    "elliptic": int(mujoco.mjtCone.mjCONE_ELLIPTIC),
}


def apply_solver(option: mujoco.MjOption, cfg: Go1ModelConfig) -> None:
    """Set ``cfg``'s integrator and solver options (cone, impratio, iterations, line search,
    the no-slip pass and its kind) on a spec's ``option`` — the robot's model and every
    contact-bench rig share them; the timestep and gravity are the caller's."""
    option.integrator = _INTEGRATORS[cfg.integrator]
    option.cone = _CONES[cfg.cone]
    option.impratio = cfg.impratio
    option.iterations = cfg.iterations
    option.ls_iterations = cfg.ls_iterations
    option.noslip_iterations = cfg.noslip_iterations
    if cfg.noslip_primal:
        option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_PRIMALNOSLIP)


_CAP = mujoco.mjtGeom.mjGEOM_CAPSULE
_CYL = mujoco.mjtGeom.mjGEOM_CYLINDER
_BOX = mujoco.mjtGeom.mjGEOM_BOX
_SPH = mujoco.mjtGeom.mjGEOM_SPHERE

# Collision primitives of the menagerie [M] (see PARAMETERS.md §7); positions in body frames.
_ROT_X_TO_Y = (np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0)  # cylinder axis z → −y (same line)
_ROT_Z_TO_X = (np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0)  # cylinder axis z → x


def _inertial(body: mujoco.MjsBody, inertial: c.Inertial, scale: float) -> None:
    ixx, iyy, izz, ixy, ixz, iyz = inertial.inertia
    body.explicitinertial = True
    body.mass = inertial.mass_kg * scale
    body.ipos = list(inertial.com_m)
    body.fullinertia = [scale * v for v in (ixx, iyy, izz, ixy, ixz, iyz)]


def _collision_bits(cc: ContactConfig, foot: bool) -> tuple[int, int]:
    """(contype, conaffinity) of a robot geom for ``cc.self_collision``.

    Bit 1 is the world's: the floor and objects use (1, 1), so every robot geom touches them.
    Links carry (2, 1): two links never collide. Feet carry (3, 3) under "feet" (they touch
    links and each other), (1, 1) under "all" with links (1, 1) too, and (2, 1) under "none".
    """
    if cc.self_collision == "all":
        return 1, 1
    if cc.self_collision == "feet" and foot:
        return 3, 3
    return 2, 1


def _robot_geom(body: mujoco.MjsBody, cc: ContactConfig, name: str, **kw: object) -> mujoco.MjsGeom:
    geom = body.add_geom(name=name, **kw)
    geom.contype, geom.conaffinity = _collision_bits(cc, foot=False)
    geom.condim = cc.robot_condim
    geom.friction = [cc.robot_friction, 0.005, 0.0001]
    geom.margin = cc.margin_m
    geom.group = ROBOT_GEOM_GROUP
    geom.rgba = [0.55, 0.56, 0.6, 1.0]
    return geom


def _add_trunk_geoms(trunk: mujoco.MjsBody, cc: ContactConfig) -> None:
    _robot_geom(trunk, cc, "trunk_box", type=_BOX, size=[0.125, 0.04, 0.057])
    for side, y in (("left", 0.04), ("right", -0.04)):
        _robot_geom(
            trunk, cc, f"trunk_cylinder_{side}", type=_CYL, size=[0.058, 0.125, 0],
            pos=[0, y, 0], quat=list(_ROT_Z_TO_X),
        )  # fmt: skip
    _robot_geom(trunk, cc, "head_box", type=_BOX, size=[0.005, 0.06, 0.05], pos=[0.25, 0, 0])
    for side, y in (("left", 0.06), ("right", -0.06)):
        _robot_geom(
            trunk, cc, f"head_post_{side}", type=_CAP, size=[0.009, 0.035, 0], pos=[0.25, y, -0.01]
        )
    _robot_geom(
        trunk, cc, "head_chin", type=_CAP, size=[0.01, 0.06, 0], pos=[0.25, 0, -0.05],
        quat=list(_ROT_X_TO_Y),
    )  # fmt: skip
    _robot_geom(
        trunk, cc, "head_brow", type=_CAP, size=[0.021, 0.052, 0], pos=[0.255, 0, 0.0355],
        quat=list(_ROT_X_TO_Y),
    )  # fmt: skip


def _add_leg(trunk: mujoco.MjsBody, leg: str, cfg: Go1ModelConfig) -> None:
    cc = cfg.contact
    f, s = c.leg_signs(leg)
    hip = trunk.add_body(name=c.body_name(leg, "hip"), pos=list(c.hip_position_in_trunk(leg)))
    _inertial(hip, c.hip_inertial(leg), cfg.mass_scale)
    _joint(hip, leg, "hip", (1, 0, 0), cfg)
    rot = list(_ROT_X_TO_Y)
    _robot_geom(hip, cc, f"{leg}_hip_geom_0", type=_CYL, size=[0.046, 0.02, 0],
                pos=[0, s * 0.045, 0], quat=rot)  # fmt: skip
    _robot_geom(hip, cc, f"{leg}_hip_geom_1", type=_CYL, size=[0.031, 0.02, 0],
                pos=[0, s * 0.065, 0], quat=rot)  # fmt: skip
    if f < 0:
        _robot_geom(hip, cc, f"{leg}_hip_geom_2", type=_CYL, size=[0.046, 0.02, 0], quat=rot)

    thigh = hip.add_body(name=c.body_name(leg, "thigh"), pos=list(c.thigh_offset_in_hip(leg)))
    _inertial(thigh, c.thigh_inertial(leg), cfg.mass_scale)
    _joint(thigh, leg, "thigh", (0, 1, 0), cfg)
    for i, (a, b) in enumerate((((-0.02, 0, 0), (-0.02, 0, -0.16)), ((0, 0, 0), (-0.02, 0, -0.10)),
                                ((-0.02, 0, -0.16), (0, 0, -0.20)))):  # fmt: skip
        _robot_geom(thigh, cc, f"{leg}_thigh_geom_{i}", type=_CAP, size=[0.015, 0, 0],
                    fromto=[*a, *b])  # fmt: skip

    calf = thigh.add_body(name=c.body_name(leg, "calf"), pos=[0, 0, -c.THIGH_LENGTH_M])
    _inertial(calf, c.calf_inertial(leg), cfg.mass_scale)
    _joint(calf, leg, "calf", (0, 1, 0), cfg)
    for i, (a, b) in enumerate((((0, 0, 0), (0.02, 0, -0.13)), ((0.02, 0, -0.13), (0, 0, -0.20)))):
        _robot_geom(calf, cc, f"{leg}_calf_geom_{i}", type=_CAP, size=[0.01, 0, 0],
                    fromto=[*a, *b])  # fmt: skip
    knee = _robot_geom(
        calf, cc, c.knee_geom(leg), type=_CAP, size=[KNEE_CAPSULE_RADIUS_M, 0, 0],
        fromto=[0, 0, 0, 0, 0, -KNEE_CAPSULE_LENGTH_M],
    )  # fmt: skip
    knee.condim = cc.knee_condim
    knee.priority = cc.knee_priority
    knee.friction = list(cc.knee_friction)
    knee.rgba = [0.4, 0.4, 0.44, 1.0]
    foot = calf.add_geom(
        name=c.foot_geom(leg), type=_SPH, size=[c.FOOT_RADIUS_M, 0, 0], pos=[0, 0, -c.CALF_LENGTH_M]
    )
    foot.contype, foot.conaffinity = _collision_bits(cc, foot=True)
    foot.condim = cc.foot_condim
    foot.priority = cc.foot_priority
    foot.friction = list(cc.foot_friction)
    foot.solimp = [*cc.foot_solimp, 0.5, 2.0]
    foot.solref = list(cc.foot_solref)
    foot.margin = cc.margin_m
    foot.group = ROBOT_GEOM_GROUP
    foot.rgba = [0.1, 0.1, 0.1, 1.0]
    calf.add_site(
        name=c.foot_site(leg), pos=[0, 0, -c.CALF_LENGTH_M], size=[0.005, 0, 0], group=SITE_GROUP
    )


_KINDS = ("hip", "thigh", "calf")


def _joint(
    body: mujoco.MjsBody, leg: str, kind: str, axis: tuple[int, int, int], cfg: Go1ModelConfig
) -> None:
    j = body.add_joint(name=c.joint_name(leg, kind), type=mujoco.mjtJoint.mjJNT_HINGE)
    j.axis = list(axis)
    j.range = list(c.JOINT_RANGE_RAD[kind])
    j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    k = _KINDS.index(kind)
    damping = (
        c.JOINT_DAMPING_NMS_RAD[kind]
        if cfg.joint_damping_nms_rad is None
        else float(cfg.joint_damping_nms_rad[k])
    )
    j.damping = [damping, 0.0, 0.0]  # linear damping (mujoco 4: polynomial)
    j.armature = (
        c.JOINT_ARMATURE_KGM2[kind]
        if cfg.joint_armature_kgm2 is None
        else float(cfg.joint_armature_kgm2[k])
    )
    j.frictionloss = c.JOINT_FRICTIONLOSS_NM[kind]


def build_go1_spec(cfg: Go1ModelConfig | None = None) -> mujoco.MjSpec:
    """Build the Go1 (floating trunk, 4 legs, motors, sites, IMU sensors) plus a floor.

    Args:
        cfg: model options; defaults to :class:`Go1ModelConfig`.

    Returns:
        An uncompiled :class:`mujoco.MjSpec`; callers may add objects, scenery and cameras before
        ``spec.compile()``.
    """
    cfg = cfg or Go1ModelConfig()
    cc = cfg.contact
    spec = mujoco.MjSpec()
    spec.modelname = "quadcatch_go1"
    spec.compiler.degree = False
    spec.option.timestep = cfg.timestep_s
    apply_solver(spec.option, cfg)
    spec.visual.quality.shadowsize = 1024
    spec.visual.global_.offwidth = 1280  # off-screen buffer for videos / onboard frames
    spec.visual.global_.offheight = 720
    spec.stat.center = [0.0, 0.0, 0.3]
    spec.stat.extent = 1.0

    floor = spec.worldbody.add_geom(
        name=FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[cfg.floor_size_m, cfg.floor_size_m, 0.05],
    )
    floor.friction = list(cc.floor_friction)
    floor.condim = 3
    floor.rgba = [0.55, 0.55, 0.5, 1.0]
    spec.worldbody.add_light(name="robot_light", pos=[0, 0, 3], dir=[0, 0, -1], castshadow=0)

    trunk = spec.worldbody.add_body(name=c.TRUNK_BODY, pos=list(c.KNEEL_TRUNK_POS_M))
    trunk.quat = list(c.KNEEL_TRUNK_QUAT)
    trunk.add_freejoint(name=c.ROOT_JOINT)
    _inertial(trunk, c.TRUNK_INERTIAL, cfg.mass_scale)
    _add_trunk_geoms(trunk, cc)
    trunk.add_site(name=c.IMU_SITE, pos=[0, 0, 0], size=[0.01, 0, 0], group=SITE_GROUP)
    trunk.add_site(
        name=CAMERA_MOUNT_SITE, pos=list(CAMERA_MOUNT_POS_M), size=[0.01, 0, 0], group=SITE_GROUP
    )
    for leg in c.LEGS:
        _add_leg(trunk, leg, cfg)

    for jname, aname in zip(c.JOINT_NAMES, c.ACTUATOR_NAMES, strict=True):
        kind = jname.split("_")[1]
        lim = c.TORQUE_LIMIT_NM[kind]
        act = spec.add_actuator(name=aname, target=jname, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.ctrlrange = [-lim, lim]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-lim, lim]
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE

    site = mujoco.mjtObj.mjOBJ_SITE
    spec.add_sensor(name=IMU_QUAT_SENSOR, type=mujoco.mjtSensor.mjSENS_FRAMEQUAT, objtype=site,
                    objname=c.IMU_SITE)  # fmt: skip
    spec.add_sensor(name=IMU_GYRO_SENSOR, type=mujoco.mjtSensor.mjSENS_GYRO, objtype=site,
                    objname=c.IMU_SITE)  # fmt: skip
    spec.add_sensor(name=IMU_ACC_SENSOR, type=mujoco.mjtSensor.mjSENS_ACCELEROMETER, objtype=site,
                    objname=c.IMU_SITE)  # fmt: skip
    return spec


REQUIRED_NAMES: Final[dict[str, tuple[str, ...]]] = {
    "body": (c.TRUNK_BODY,),
    "joint": (c.ROOT_JOINT, *c.JOINT_NAMES),
    "actuator": c.ACTUATOR_NAMES,
    "site": (c.IMU_SITE, CAMERA_MOUNT_SITE, *c.FOOT_SITES),
    "geom": (
        FLOOR_GEOM,
        *(c.foot_geom(leg) for leg in c.LEGS),
        *(c.knee_geom(leg) for leg in c.LEGS),
    ),
    "sensor": (IMU_QUAT_SENSOR, IMU_GYRO_SENSOR, IMU_ACC_SENSOR),
}
_OBJ: Final[dict[str, mujoco.mjtObj]] = {
    "body": mujoco.mjtObj.mjOBJ_BODY,
    "joint": mujoco.mjtObj.mjOBJ_JOINT,
    "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "site": mujoco.mjtObj.mjOBJ_SITE,
    "geom": mujoco.mjtObj.mjOBJ_GEOM,
    "sensor": mujoco.mjtObj.mjOBJ_SENSOR,
}


def validate_model(model: mujoco.MjModel) -> None:
    """Refuse a model that lacks a part quadcatch needs, or whose actuators are mis-wired.

    Raises:
        ModelError: listing every missing ``kind:name`` (all of them, not only the first), or
            an actuator that does not drive its joint, or a torque limit that differs from
            :data:`go1_constants.TORQUE_LIMITS_NM`.
    """
    missing = [
        f"{kind}:{name}"
        for kind, names in REQUIRED_NAMES.items()
        for name in names
        if mujoco.mj_name2id(model, _OBJ[kind], name) < 0
    ]
    if missing:
        raise ModelError(
            f"the MuJoCo model lacks {len(missing)} required element(s): {', '.join(missing)}; "
            "build it with quadcatch.robot.go1_model.build_go1_spec() (extras may add to it but "
            "must not rename or delete robot parts)"
        )
    problems = []
    for i, (jname, aname) in enumerate(zip(c.JOINT_NAMES, c.ACTUATOR_NAMES, strict=True)):
        a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, aname)
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, jname)
        if model.actuator_trnid[a, 0] != j:
            problems.append(f"{aname} does not drive {jname}")
        lim = c.TORQUE_LIMITS_NM[i]
        if not np.allclose(model.actuator_forcerange[a], (-lim, lim)):
            problems.append(f"{aname} forcerange {model.actuator_forcerange[a]} ≠ ±{lim}")
    if problems:
        raise ModelError("the MuJoCo model's actuators are wrong: " + "; ".join(problems))


def compile_go1(cfg: Go1ModelConfig | None = None) -> mujoco.MjModel:
    """Build, compile and validate the robot-only model (robot + floor)."""
    model = build_go1_spec(cfg).compile()
    validate_model(model)
    return model
