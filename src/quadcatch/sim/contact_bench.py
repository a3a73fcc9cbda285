"""The contact bench: the robot–object contact of :mod:`quadcatch.sim.contact` measured in small
MuJoCo worlds and compared with the spring–damper its physical parameters imply.

Three experiments per object (A–D) and per set of materials (the corners of
:class:`~quadcatch.sim.contact.ContactRanges`), each in a world with the episode's solver options
(:class:`~quadcatch.robot.go1_model.Go1ModelConfig`) and a physics step of your choice:

* :func:`drop` — the box, largest face down, falls from ``height_m`` onto a Go1 foot sphere fixed
  in the world: penetration, peak force, contact time and restitution of the first impact;
* :func:`strike` — a foot sphere of mass ``foot_mass_kg`` moving at ``speed_m_s`` (4–5 m/s: a
  closing foot meeting a box flying at it) hits the free box face-on in zero gravity; the box must
  leave in front of the foot (no tunnelling);
* :func:`pinch` — two feet squeeze the box with ``force_n`` (the controller's squeeze force) under
  gravity, then a vertical ±2 g shake at 5 Hz for one second (the feet's frame accelerating: by
  the equivalence principle, gravity varying between −g and +3 g in the feet's frame); the box
  must not slip more than ``slip_limit_m``; the static penetration is compared with MuJoCo's
  static relation (1 − d) F / K and the physical F / K.

Expected values come from the unilateral spring–damper
(:func:`quadcatch.sim.contact.predict_impact`; with gravity for the drop, integrated by
:func:`_spring_damper_drop`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
from collections.abc import Iterator
from dataclasses import asdict, dataclass
from typing import Any

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from quadcatch.conventions import (
    CATCH_IMPRATIO,
    CATCH_INTEGRATOR,
    CATCH_NOSLIP_ITERATIONS,
    CATCH_NOSLIP_PRIMAL,
    GRAVITY_M_S2,
    OBJECTS,
)
from quadcatch.robot.go1_constants import FOOT_RADIUS_M
from quadcatch.robot.go1_model import Go1ModelConfig, apply_solver
from quadcatch.sim.contact import (
    CONDIM,
    DEFAULT_FRICTION_RESPONSE,
    ContactMaterial,
    predict_impact,
    static_penetration_m,
)
from quadcatch.sim.contact_pairs import pair_friction, pair_solimp, solref_for, solreffriction_for

#: A contact force below this counts as none [N] (the solver leaves ~1e-9 N on parting bodies).
FORCE_EPS_N = 1e-3
#: The bench's tolerances: |measured / expected − 1| on contact time, penetration and peak force,
#: and |measured − expected| on restitution.
RATIO_TOLERANCE = 0.2
RESTITUTION_TOLERANCE = 0.03


@dataclass(frozen=True)
class ImpactMeasurement:
    """An impact, measured in MuJoCo and expected from the spring–damper."""

    object_name: str
    experiment: str
    speed_m_s: float
    contact_time_s: float
    restitution: float
    max_penetration_m: float
    peak_force_n: float
    expected_contact_time_s: float
    expected_restitution: float
    expected_max_penetration_m: float
    expected_peak_force_n: float
    tunnelled: bool
    rests: bool = False
    expected_rests: bool = False

    def ratios(self) -> dict[str, float]:
        """measured / expected of each quantity (not the contact time of a box that comes to
        rest on the foot, nor a restitution of zero)."""
        keys = ["max_penetration_m", "peak_force_n"]
        if not (self.rests or self.expected_rests):
            keys = ["contact_time_s", "restitution", *keys]
        return {k: getattr(self, k) / getattr(self, f"expected_{k}") for k in keys}

    def restitution_error(self) -> float:
        """measured − expected restitution (absolute: a ratio means nothing near e = 0)."""
        return self.restitution - self.expected_restitution

    def worst_ratio_error(self) -> float:
        """max |measured / expected − 1| over contact time, penetration and peak force."""
        return max(abs(r - 1.0) for q, r in self.ratios().items() if q != "restitution")

    def agrees(self) -> bool:
        """Within the bench's tolerances: ±20 % on contact time, penetration and peak force,
        ±0.03 absolute on restitution, and no tunnelling."""
        return (
            not self.tunnelled
            and self.rests == self.expected_rests
            and self.worst_ratio_error() <= RATIO_TOLERANCE
            and abs(self.restitution_error()) <= RESTITUTION_TOLERANCE
        )

    def to_dict(self) -> dict[str, object]:
        return {
            **asdict(self),
            "ratios": self.ratios(),
            "restitution_error": self.restitution_error(),
            "agrees": self.agrees(),
        }


@dataclass(frozen=True)
class PinchMeasurement:
    """A static pinch and a 2 g shake."""

    object_name: str
    force_n: float
    penetration_m: float
    expected_penetration_mujoco_m: float
    expected_penetration_physical_m: float
    slip_gravity_m: float
    slip_shake_m: float
    rotation_shake_deg: float
    held: bool

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


#: the solver every rig is built with: the catch episode's (EpisodeConfig.world_config's model at
#: its defaults); :func:`solver` swaps it for a comparison
_SOLVER: list[Go1ModelConfig] = [
    Go1ModelConfig(
        integrator=CATCH_INTEGRATOR,
        noslip_iterations=CATCH_NOSLIP_ITERATIONS,
        noslip_primal=CATCH_NOSLIP_PRIMAL,
        impratio=CATCH_IMPRATIO,
    )
]


@contextlib.contextmanager
def solver(**changes: Any) -> Iterator[Go1ModelConfig]:
    """Build the rigs with the episodes' solver changed by ``changes`` (fields of
    :class:`~quadcatch.robot.go1_model.Go1ModelConfig`, e.g. ``noslip_iterations=0,
    impratio=1000.0``) inside the ``with`` block — the bench's answer to whether a cheaper
    solver setting changes the contact."""
    cfg = dataclasses.replace(_SOLVER[0], **changes)
    _SOLVER.insert(0, cfg)
    try:
        yield cfg
    finally:
        _SOLVER.remove(cfg)


def _options(spec: mujoco.MjSpec, timestep_s: float, gravity: bool) -> None:
    mc = _SOLVER[0]
    spec.option.timestep = timestep_s
    apply_solver(spec.option, mc)
    spec.option.gravity = [0.0, 0.0, -GRAVITY_M_S2 if gravity else 0.0]


def _box(spec: mujoco.MjSpec, name: str, pos: list[float], quat: list[float]) -> None:
    obj = OBJECTS[name]
    body = spec.worldbody.add_body(name="box", pos=pos, quat=quat)
    body.add_freejoint(name="box_free")
    body.add_geom(
        name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.5 * s for s in obj.size_m],
        mass=obj.mass_kg, contype=0, conaffinity=0,
    )  # fmt: skip


def _foot(parent: mujoco.MjsBody, name: str, pos: list[float] | None = None) -> None:
    parent.add_geom(
        name=name, type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[FOOT_RADIUS_M, 0, 0],
        pos=pos or [0.0, 0.0, 0.0], contype=0, conaffinity=0,
    )  # fmt: skip


def _pair(
    spec: mujoco.MjSpec,
    foot: str,
    material: ContactMaterial,
    mass: float,
    friction_response: str = DEFAULT_FRICTION_RESPONSE,
    friction_time_scale: float = 1.0,
) -> None:
    dt = float(spec.option.timestep)
    spec.add_pair(
        geomname1="box", geomname2=foot, condim=CONDIM, friction=pair_friction(material),
        solref=list(solref_for(material, mass, dt)), solimp=pair_solimp(),
        solreffriction=list(
            solreffriction_for(material, mass, dt, friction_response, friction_time_scale)
        ),
        margin=0.0, gap=0.0,
    )  # fmt: skip


def _contact_state(m: mujoco.MjModel, d: mujoco.MjData, box: int, foot: int) -> tuple[float, float]:
    """(penetration ≥ 0, normal force ≥ 0) of the box–foot contact now (0, 0 if none)."""
    f6 = np.zeros(6)
    for i in range(d.ncon):
        g = d.contact.geom[i]
        if {int(g[0]), int(g[1])} == {box, foot}:
            mujoco.mj_contactForce(m, d, i, f6)
            return max(0.0, -float(d.contact.dist[i])), float(f6[0])
    return 0.0, 0.0


def _impact(
    m: mujoco.MjModel,
    d: mujoco.MjData,
    axis: int,
    foot_dof: int | None,
    t_max_s: float,
    *,
    may_rest: bool = False,
) -> tuple[float, float, float, float, float, float]:
    """Step until the first box–foot contact ends. Returns (contact time, approach speed,
    separation speed, max penetration, peak force, box velocity minus foot velocity at the end).
    With ``may_rest`` a contact still on after ``t_max_s`` is a box at rest on the foot: contact
    time ∞ and separation speed 0."""
    box, foot = int(m.geom("box").id), int(m.geom("foot").id)
    j = m.joint("box_free")
    v_adr = int(j.dofadr[0]) + axis

    def rel() -> float:
        vf = float(d.qvel[foot_dof]) if foot_dof is not None else 0.0
        return float(d.qvel[v_adr]) - vf

    t_on = t_off = None
    v_in = v_out = 0.0
    pen = force = 0.0
    n = math.ceil(t_max_s / m.opt.timestep)
    for _ in range(n):
        v_before = rel()
        mujoco.mj_step(m, d)
        p, f = _contact_state(m, d, box, foot)
        if t_on is None and f > FORCE_EPS_N:
            t_on, v_in = float(d.time) - m.opt.timestep, v_before
        if t_on is not None:
            pen, force = max(pen, p), max(force, f)
            if f <= FORCE_EPS_N and t_off is None:
                # the force reached zero: the contact is over (the box may still overlap the
                # foot geometrically while it leaves)
                t_off, v_out = float(d.time) - m.opt.timestep, rel()
        if t_off is not None and p <= 0.0:
            break
    if t_on is not None and t_off is None and may_rest:
        return math.inf, abs(v_in), 0.0, pen, force, rel()
    if t_on is None or t_off is None:
        raise RuntimeError("the bench impact did not complete; lengthen t_max_s")
    return t_off - t_on, abs(v_in), abs(v_out), pen, force, rel()


def _spring_damper_drop(material: ContactMaterial, mass: float, v0: float) -> tuple[float, ...]:
    """Unilateral spring–damper impact at v0 with gravity pressing the box on: (contact time,
    restitution, max penetration, peak force)."""
    k = material.stiffness_n_m
    c = 2.0 * material.damping_ratio * math.sqrt(k * mass)
    g = GRAVITY_M_S2

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], (-max(0.0, k * y[0] + c * y[1])) / mass + g]

    def off(_t: float, y: np.ndarray) -> float:
        return k * y[0] + c * y[1]

    off.terminal, off.direction = True, -1  # type: ignore[attr-defined]
    t_end = 20.0 * math.pi * math.sqrt(mass / k)
    sol = solve_ivp(rhs, (0.0, t_end), [0.0, v0], events=off, rtol=1e-10, atol=1e-13,
                    max_step=t_end / 4000)  # fmt: skip
    x, v = sol.y
    f = np.maximum(0.0, k * x + c * v)
    if sol.t_events[0].size == 0:  # gravity keeps an overdamped box on the foot: it rests
        return math.inf, 0.0, float(x.max()), float(f.max())
    t_c = float(sol.t_events[0][0])
    v_end = float(sol.y_events[0][0][1])
    return t_c, -v_end / v0, float(x.max()), float(f.max())


def drop(
    object_name: str, material: ContactMaterial, timestep_s: float, height_m: float = 0.3
) -> ImpactMeasurement:
    """The box falls from ``height_m`` (its lowest face above the foot's top) onto a fixed foot."""
    obj = OBJECTS[object_name]
    spec = mujoco.MjSpec()
    _options(spec, timestep_s, gravity=True)
    order = np.argsort(obj.size_m)  # smallest extent vertical: largest face down
    half_z = 0.5 * obj.size_m[int(order[0])]
    quat = {0: [math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0], 1: [
        math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0], 2: [1.0, 0.0, 0.0, 0.0]}[
        int(order[0])]  # fmt: skip
    # start 1 mm above the touch point with the speed of the fall from height_m
    _box(spec, object_name, [0.0, 0.0, FOOT_RADIUS_M + half_z + 0.001], quat)
    _foot(spec.worldbody, "foot")
    _pair(spec, "foot", material, obj.mass_kg)
    m = spec.compile()
    d = mujoco.MjData(m)
    v0 = math.sqrt(2.0 * GRAVITY_M_S2 * height_m)
    d.qvel[2] = -v0
    t_c, v_in, v_out, pen, force, _ = _impact(m, d, 2, None, 0.2, may_rest=True)
    e_t, e_e, e_x, e_f = _spring_damper_drop(material, obj.mass_kg, v_in)
    rests, e_rests = math.isinf(t_c), math.isinf(e_t)
    return ImpactMeasurement(
        object_name, "drop", v_in, 0.0 if rests else t_c, v_out / v_in, pen, force,
        0.0 if e_rests else e_t, e_e, e_x, e_f, False, rests=rests, expected_rests=e_rests,
    )  # fmt: skip


def strike(
    object_name: str,
    material: ContactMaterial,
    timestep_s: float,
    speed_m_s: float = 4.5,
    foot_mass_kg: float = 50.0,
) -> ImpactMeasurement:
    """A foot of ``foot_mass_kg`` at ``speed_m_s`` hits the free box face-on (zero gravity)."""
    obj = OBJECTS[object_name]
    spec = mujoco.MjSpec()
    _options(spec, timestep_s, gravity=False)
    half_y = 0.5 * obj.size_m[1]
    _box(spec, object_name, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
    carrier = spec.worldbody.add_body(
        name="striker", pos=[0.0, -(half_y + FOOT_RADIUS_M + 0.002), 0.0]
    )
    carrier.add_joint(name="striker_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
    _foot(carrier, "foot")
    carrier.mass = foot_mass_kg
    carrier.inertia = [1e-3, 1e-3, 1e-3]
    carrier.explicitinertial = True
    _pair(spec, "foot", material, obj.mass_kg)
    m = spec.compile()
    d = mujoco.MjData(m)
    foot_dof = int(m.joint("striker_y").dofadr[0])
    d.qvel[foot_dof] = speed_m_s
    t_c, v_in, v_out, pen, force, rel_end = _impact(m, d, 1, foot_dof, 0.2)
    m_eff = obj.mass_kg * foot_mass_kg / (obj.mass_kg + foot_mass_kg)
    pred = predict_impact(material, m_eff, v_in)
    return ImpactMeasurement(
        object_name, "strike", v_in, t_c, v_out / v_in, pen, force, pred.contact_time_s,
        pred.restitution, pred.max_penetration_m, pred.peak_force_n, tunnelled=rel_end <= 0.0,
    )  # fmt: skip


def foot_effective_mass_kg(axis: int = 1, leg: str = "FL") -> float:
    """A front foot's effective mass along C's ``axis`` in the kneeling pose [kg]:
    1 / (u · J M⁻¹ Jᵀ · u) from MuJoCo's own inertia (free trunk, no control), the mass a box
    meets when the foot closes on it (``axis`` 1 = lateral)."""
    from quadcatch.robot.go1_constants import foot_site
    from quadcatch.sim.episode import EpisodeConfig, get_world

    world = get_world(EpisodeConfig(object_name="D", contact="nominal"))
    world.reset(0)
    m, d = world.model, world.data
    mujoco.mj_forward(m, d)
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jp, jr, int(m.site(foot_site(leg)).id))
    minv_jt = np.zeros((3, m.nv))
    mujoco.mj_solveM(m, d, minv_jt, jp.copy())
    u = world.T_world_C[:3, axis]
    return float(1.0 / (u @ (jp @ minv_jt.T) @ u))


def squeeze_force_n(object_name: str, controller: str = "squeeze") -> float:
    """The lateral force with which the controller preset's closed feet squeeze the box across
    its width: lateral stiffness × (half width + foot radius − y_closed) [N]."""
    from quadcatch.catching.presets import controller_config

    cfg = controller_config(controller)
    k_y = cfg.kp_n_m if cfg.kp_closed_n_m is None else float(cfg.kp_closed_n_m[1])
    half = 0.5 * OBJECTS[object_name].size_m[1]
    return k_y * (half + FOOT_RADIUS_M - cfg.y_closed_m)


def _pinch_rig(
    object_name: str,
    material: ContactMaterial,
    timestep_s: float,
    gravity: bool,
    offset_m: float,
    friction_response: str = DEFAULT_FRICTION_RESPONSE,
    friction_time_scale: float = 1.0,
) -> mujoco.MjModel:
    """The pinch rig, compiled: the box (long axis along x, width along y — the pinch axis —,
    height along z; ``offset_m`` along x) between a fixed foot and one on a heavy, damped
    carriage (``pusher_y``) that presses, but does not oscillate."""
    obj = OBJECTS[object_name]
    spec = mujoco.MjSpec()
    _options(spec, timestep_s, gravity=gravity)
    half_y = 0.5 * obj.size_m[1]
    _box(spec, object_name, [offset_m, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
    _foot(spec.worldbody, "foot", [0.0, half_y + FOOT_RADIUS_M, 0.0])
    pusher = spec.worldbody.add_body(name="pusher", pos=[0.0, -(half_y + FOOT_RADIUS_M), 0.0])
    pj = pusher.add_joint(name="pusher_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
    pj.damping = [500.0, 0.0, 0.0]
    _foot(pusher, "foot_2")
    pusher.mass = 50.0
    pusher.inertia = [1e-3, 1e-3, 1e-3]
    pusher.explicitinertial = True
    for f in ("foot", "foot_2"):
        _pair(spec, f, material, obj.mass_kg, friction_response, friction_time_scale)
    return spec.compile()


def pinch(
    object_name: str,
    material: ContactMaterial,
    timestep_s: float,
    force_n: float,
    offset_m: float = 0.0,
    shake_g: float = 2.0,
    shake_hz: float = 5.0,
    slip_limit_m: float = 0.005,
) -> PinchMeasurement:
    """Two feet squeeze the box across its width with ``force_n``: gravity, then a ±``shake_g``
    vertical shake. ``offset_m`` moves the pinch line off the box's centre (along its length),
    so that gravity twists it about the pinch axis (torsional friction must hold it)."""
    m = _pinch_rig(object_name, material, timestep_s, True, offset_m)
    d = mujoco.MjData(m)
    pdof = int(m.joint("pusher_y").dofadr[0])
    box_body = int(m.body("box").id)
    box_g, foot_g = int(m.geom("box").id), int(m.geom("foot").id)
    dt = m.opt.timestep

    def run(seconds: float, shake: bool) -> None:
        for _ in range(round(seconds / dt)):
            g = GRAVITY_M_S2
            if shake:
                g *= 1.0 + shake_g * math.sin(2.0 * math.pi * shake_hz * d.time)
            m.opt.gravity[2] = -g
            d.qfrc_applied[pdof] = force_n
            mujoco.mj_step(m, d)

    m.opt.gravity[2] = 0.0
    run(0.3, shake=False)  # squeeze in zero gravity
    z0 = float(d.xpos[box_body, 2])
    m.opt.gravity[2] = -GRAVITY_M_S2
    run(0.7, shake=False)
    pen, _ = _contact_state(m, d, box_g, foot_g)
    z1 = float(d.xpos[box_body, 2])
    q1 = d.xquat[box_body].copy()
    run(1.0, shake=True)
    m.opt.gravity[2] = -GRAVITY_M_S2
    run(0.2, shake=False)
    z2 = float(d.xpos[box_body, 2])
    q2 = d.xquat[box_body]
    rot = 2.0 * math.degrees(math.acos(min(1.0, abs(float(np.dot(q1, q2))))))
    exp_mj, exp_phys = static_penetration_m(material, force_n)
    slip_g, slip_s = abs(z1 - z0), abs(z2 - z1)
    held = max(slip_g, slip_s) <= slip_limit_m and _contact_state(m, d, box_g, foot_g)[1] > 0
    return PinchMeasurement(
        object_name, force_n, pen, exp_mj, exp_phys, slip_g, slip_s, rot, bool(held)
    )


@dataclass(frozen=True)
class SlideMeasurement:
    """A box launched along its length between two feet that press it with ``force_n`` each (no
    gravity): its mean deceleration over the first ``window_s`` of sliding, against Coulomb's
    2 μ F / m with the applied F (``ratio``) and with the feet's mean normal force N as MuJoCo
    realised it (``ratio_actual``: 2 μ N / m)."""

    object_name: str
    friction_response: str
    force_n: float
    speed_m_s: float
    decel_m_s2: float
    coulomb_m_s2: float
    normal_n: float

    @property
    def ratio(self) -> float:
        """Realised deceleration over Coulomb's with the applied force."""
        return self.decel_m_s2 / self.coulomb_m_s2

    @property
    def ratio_actual(self) -> float:
        """Realised deceleration over Coulomb's with the realised normal force."""
        return self.ratio * self.force_n / self.normal_n if self.normal_n > 0 else math.inf

    def to_dict(self) -> dict[str, object]:
        return {**asdict(self), "ratio": self.ratio, "ratio_actual": self.ratio_actual}


def slide(
    object_name: str,
    material: ContactMaterial,
    timestep_s: float,
    force_n: float,
    speed_m_s: float = 4.0,
    window_s: float = 0.002,
    friction_response: str = DEFAULT_FRICTION_RESPONSE,
    friction_time_scale: float = 1.0,
) -> SlideMeasurement:
    """The pinch of :func:`pinch` without gravity: once squeezed (0.3 s), the box is set sliding
    along its length at ``speed_m_s`` between the two feet (the one fixed, the other on a heavy
    damped carriage pressing with ``force_n``) and its speed is read ``window_s`` later — short
    enough that it still slides (Coulomb: Δv = 2 μ F window / m < speed). Coulomb's law with the
    material's μ decelerates it at 2 μ F / m whatever the restitution; what MuJoCo realises
    depends on the friction rows' time constant
    (:func:`~quadcatch.sim.contact_pairs.solreffriction_for`).
    """
    obj = OBJECTS[object_name]
    m = _pinch_rig(
        object_name, material, timestep_s, False, 0.0, friction_response, friction_time_scale
    )
    d = mujoco.MjData(m)
    pdof = int(m.joint("pusher_y").dofadr[0])
    vx = int(m.joint("box_free").dofadr[0])
    box_g = int(m.geom("box").id)
    dt = m.opt.timestep
    for _ in range(round(0.3 / dt)):  # squeeze
        d.qfrc_applied[pdof] = force_n
        mujoco.mj_step(m, d)
    d.qvel[vx] = -speed_m_s
    f6, normals = np.zeros(6), []
    for _ in range(round(window_s / dt)):
        d.qfrc_applied[pdof] = force_n
        mujoco.mj_step(m, d)
        n = 0.0
        for i in range(d.ncon):
            if box_g in (d.contact[i].geom1, d.contact[i].geom2):
                mujoco.mj_contactForce(m, d, i, f6)
                n += float(f6[0])
        normals.append(0.5 * n)
    v1 = max(0.0, -float(d.qvel[vx]))
    coulomb = 2.0 * material.friction * force_n / obj.mass_kg
    return SlideMeasurement(
        object_name, friction_response, force_n, speed_m_s, (speed_m_s - v1) / window_s,
        coulomb, float(np.mean(normals)),
    )  # fmt: skip
