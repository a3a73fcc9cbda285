"""The sagittal-plane (planar) rigid-body model of the Go1 used to plan the stand-up.

Seed paper Sec. III-A: the state is ``x = [p_x; p_z; θ; q]`` — trunk position in the sagittal
plane, trunk pitch, and the leg joints — and the full-body dynamics with contact read

.. math::

    M(q)\\,\\ddot q + C(q,\\dot q)\\dot q + g(q) = S\\tau + S_f\\tau_f + J_c(q)^\\top f_c .

Here the 7 generalised coordinates are ``(p_x, p_z, θ, q_Ft, q_Fc, q_Rt, q_Rc)``: trunk origin
x and z in the world [m], the trunk's rotation θ about the world +y axis [rad] (MuJoCo's sign:
θ < 0 is nose-up, the kneeling pose has θ ≈ −85°), then the front and rear thigh and knee angles
of a *lumped leg pair* — the left and right leg of the front (rear) moving as one, as they do in
a symmetric stand-up. Every number comes from :mod:`quadcatch.robot.go1_constants`:

* the planar trunk is the trunk plus the four abduction (hip) bodies, rigidly attached because
  the abduction joints are held at zero; its mass, COM and pitch inertia ``I_yy`` are the exact
  composite (parallel-axis theorem in the x–z plane);
* a lumped thigh (calf) is two thighs (calves): mass × 2, the same x–z COM, ``I_yy`` × 2;
  the products of inertia of the left and right bodies cancel in the mirrored motion and only
  ``I_yy`` enters the planar kinetic energy;
* joint armature, damping and frictionloss are doubled (two joints per lumped joint), and so are
  the torque limits of a lumped joint.

The torque input ``τ`` (4,) is per *lumped* joint; a real motor gets half of it.

Contacts are rolling spheres: the foot sphere (radius :data:`~go1_constants.FOOT_RADIUS_M`) and
a knee sphere at a point of the calf. The holonomic contact coordinates of a sphere of radius
``r`` centred at ``c`` on a body with absolute angle ``φ`` are ``(c_x − r φ, c_z − r)`` — the
position of the material point touching the ground, integrated along rolling — so their Jacobian
is the velocity Jacobian of that point and ``J_cᵀ f`` is the generalised force of a ground force
``f = (f_x, f_z)`` acting there.

The dynamics are CasADi expressions (derived with the Lagrangian: ``M`` from the body
Jacobians, ``C q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q``, ``g = ∂V/∂q``). :func:`planar_mujoco_spec` builds
the same system as a planar-constrained MuJoCo model from the same numbers, against which the
tests check ``M`` and ``C q̇ + g`` to 1e-6 relative.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, Final

import casadi as ca
import numpy as np

from quadcatch.conventions import GRAVITY_M_S2
from quadcatch.errors import ModelError
from quadcatch.robot import go1_constants as g1
from quadcatch.robot.go1_model import KNEE_CAPSULE_LENGTH_M, KNEE_CAPSULE_RADIUS_M

if TYPE_CHECKING:  # pragma: no cover
    import mujoco

# Generalised coordinate indices.
IX: Final[int] = 0
IZ: Final[int] = 1
ITH: Final[int] = 2
IFT: Final[int] = 3
IFC: Final[int] = 4
IRT: Final[int] = 5
IRC: Final[int] = 6
NQ: Final[int] = 7
NU: Final[int] = 4
COORD_NAMES: Final[tuple[str, ...]] = ("x", "z", "pitch", "F_thigh", "F_calf", "R_thigh", "R_calf")
JOINT_COORDS: Final[tuple[int, ...]] = (IFT, IFC, IRT, IRC)
CONTACTS: Final[tuple[str, ...]] = ("front_foot", "rear_foot", "rear_knee")


def _rot(phi: Any) -> Any:
    """2-D rotation about +y acting on (x, z): ``x' = c x + s z``, ``z' = −s x + c z``."""
    c, s = ca.cos(phi), ca.sin(phi)
    return ca.vertcat(ca.horzcat(c, s), ca.horzcat(-s, c))


def _yaw_free_pitch(quat_wxyz: tuple[float, float, float, float]) -> float:
    """Rotation angle about +y of a quaternion that is a pure pitch [rad]."""
    w, x, y, z = quat_wxyz
    if abs(x) > 1e-6 or abs(z) > 1e-6:
        raise ModelError(f"keyframe quaternion {quat_wxyz} is not a pure rotation about y")
    return float(2.0 * np.arctan2(y, w))


def _composite_trunk() -> tuple[float, tuple[float, float], float]:
    """Trunk + four hip bodies (abduction at 0): mass [kg], x–z COM [m], I_yy about it [kg m²]."""
    parts: list[tuple[float, np.ndarray, float]] = []
    ti = g1.TRUNK_INERTIAL
    parts.append((ti.mass_kg, np.array([ti.com_m[0], ti.com_m[2]]), ti.inertia[1]))
    for leg in g1.LEGS:
        hi = g1.hip_inertial(leg)
        p = g1.hip_position_in_trunk(leg) + np.array(hi.com_m)
        parts.append((hi.mass_kg, np.array([p[0], p[2]]), hi.inertia[1]))
    m = sum(p[0] for p in parts)
    c = np.sum([p[0] * p[1] for p in parts], axis=0) / m
    iyy = sum(p[2] + p[0] * float(np.sum((p[1] - c) ** 2)) for p in parts)
    return float(m), (float(c[0]), float(c[1])), float(iyy)


@dataclass(frozen=True)
class PlanarParams:
    """The numbers of the planar model, all derived from :mod:`go1_constants`
    (use :meth:`from_constants`). Lengths [m], masses [kg], inertias [kg m²]; "pair" values are
    already doubled for the lumped left+right leg.

    Attributes:
        trunk_mass_kg, trunk_com_xz_m, trunk_iyy: composite trunk (trunk + 4 hips).
        hip_x_m: |x| of the thigh joints in the trunk frame (front +, rear −).
        thigh_mass_kg, thigh_com_xz_m, thigh_iyy: a lumped thigh pair.
        calf_mass_kg, calf_com_xz_m, calf_iyy: a lumped calf pair (foot included).
        thigh_length_m, calf_length_m, foot_radius_m: leg geometry.
        knee_point_calf_xz_m, knee_radius_m: centre (calf frame) and radius of the knee sphere.
        armature, damping_nms_rad, frictionloss_nm: per lumped joint, (thigh, calf).
        torque_limit_nm, velocity_limit_rad_s: per lumped joint (thigh, calf); velocity is not
            doubled.
        thigh_range_rad, calf_range_rad: joint ranges.
        gravity_m_s2: gravity along −z.
        foot_sink_m: how deep the (soft, rubber-like) foot spheres sink into the ground under
            load [m]: the foot's ground point is ``foot_radius_m − foot_sink_m`` below its centre
            (0 = rigid; the rolling radius stays ``foot_radius_m``).
    """

    trunk_mass_kg: float
    trunk_com_xz_m: tuple[float, float]
    trunk_iyy: float
    hip_x_m: float
    thigh_mass_kg: float
    thigh_com_xz_m: tuple[float, float]
    thigh_iyy: float
    calf_mass_kg: float
    calf_com_xz_m: tuple[float, float]
    calf_iyy: float
    thigh_length_m: float
    calf_length_m: float
    foot_radius_m: float
    knee_point_calf_xz_m: tuple[float, float]
    knee_radius_m: float
    armature: tuple[float, float]
    damping_nms_rad: tuple[float, float]
    frictionloss_nm: tuple[float, float]
    torque_limit_nm: tuple[float, float]
    velocity_limit_rad_s: tuple[float, float]
    thigh_range_rad: tuple[float, float]
    calf_range_rad: tuple[float, float]
    gravity_m_s2: float = GRAVITY_M_S2
    foot_sink_m: float = 0.0

    @classmethod
    def from_constants(cls, *, foot_sink_m: float = 0.0) -> PlanarParams:
        """Build every number from :mod:`go1_constants` (read at call time).

        The knee sphere: the lower end (in the kneeling keyframe) of the MJCF's knee capsule,
        with the capsule's radius (:func:`_knee_sphere`).
        """
        m_t, c_t, i_t = _composite_trunk()
        th = g1.thigh_inertial("FR")
        cf = g1.calf_inertial("FR")
        jr = g1.JOINT_RANGE_RAD
        knee_point, knee_r = _knee_sphere()
        return cls(
            trunk_mass_kg=m_t,
            trunk_com_xz_m=c_t,
            trunk_iyy=i_t,
            hip_x_m=g1.HIP_X_M,
            thigh_mass_kg=2.0 * th.mass_kg,
            thigh_com_xz_m=(th.com_m[0], th.com_m[2]),
            thigh_iyy=2.0 * th.inertia[1],
            calf_mass_kg=2.0 * cf.mass_kg,
            calf_com_xz_m=(cf.com_m[0], cf.com_m[2]),
            calf_iyy=2.0 * cf.inertia[1],
            thigh_length_m=g1.THIGH_LENGTH_M,
            calf_length_m=g1.CALF_LENGTH_M,
            foot_radius_m=g1.FOOT_RADIUS_M,
            knee_point_calf_xz_m=knee_point,
            knee_radius_m=knee_r,
            armature=(2.0 * g1.JOINT_ARMATURE_KGM2["thigh"], 2.0 * g1.JOINT_ARMATURE_KGM2["calf"]),
            damping_nms_rad=(
                2.0 * g1.JOINT_DAMPING_NMS_RAD["thigh"],
                2.0 * g1.JOINT_DAMPING_NMS_RAD["calf"],
            ),
            frictionloss_nm=(
                2.0 * g1.JOINT_FRICTIONLOSS_NM["thigh"],
                2.0 * g1.JOINT_FRICTIONLOSS_NM["calf"],
            ),
            torque_limit_nm=(2.0 * g1.TORQUE_LIMIT_NM["thigh"], 2.0 * g1.TORQUE_LIMIT_NM["calf"]),
            velocity_limit_rad_s=(
                g1.VELOCITY_LIMIT_RAD_S["thigh"],
                g1.VELOCITY_LIMIT_RAD_S["calf"],
            ),
            thigh_range_rad=jr["thigh"],
            calf_range_rad=jr["calf"],
            foot_sink_m=float(foot_sink_m),
        )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def constants_fingerprint() -> dict[str, Any]:
    """Every go1_constants number the stand-up artifact depends on (planar parameters and both
    keyframes), as a JSON-able dict."""
    return {
        "planar": PlanarParams.from_constants().to_dict(),
        "home_trunk_pos_m": list(g1.HOME_TRUNK_POS_M),
        "home_leg_q_rad": list(g1.HOME_LEG_Q_RAD),
        "kneel_trunk_pos_m": list(g1.KNEEL_TRUNK_POS_M),
        "kneel_trunk_quat": list(g1.KNEEL_TRUNK_QUAT),
        "kneel_leg_q_rad": {k: list(v) for k, v in g1.KNEEL_LEG_Q_RAD.items()},
        "foot_solimp": list(g1.FOOT_SOLIMP),
        "foot_friction": list(g1.FOOT_FRICTION),
    }


def constants_hash() -> str:
    """SHA-256 (hex, first 16) of :func:`constants_fingerprint` — the artifact's model stamp."""
    text = json.dumps(constants_fingerprint(), sort_keys=True, default=lambda o: repr(o))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _kneel_planar_pose() -> np.ndarray:
    """The kneeling keyframe as planar coordinates (x = keyframe x)."""
    q = np.zeros(NQ)
    q[IX] = g1.KNEEL_TRUNK_POS_M[0]
    q[IZ] = g1.KNEEL_TRUNK_POS_M[2]
    q[ITH] = _yaw_free_pitch(g1.KNEEL_TRUNK_QUAT)
    fr, rr = g1.KNEEL_LEG_Q_RAD["FR"], g1.KNEEL_LEG_Q_RAD["RR"]
    q[IFT], q[IFC], q[IRT], q[IRC] = fr[1], fr[2], rr[1], rr[2]
    return q


def _rear_heights(q: np.ndarray, knee_point: tuple[float, float]) -> tuple[float, float, float]:
    """Heights of the rear foot sphere's centre and of a calf point, and the calf angle."""
    th = q[ITH]
    hip = np.array([q[IX], q[IZ]]) + _np_rot(th) @ np.array([-g1.HIP_X_M, 0.0])
    knee = hip + _np_rot(th + q[IRT]) @ np.array([0.0, -g1.THIGH_LENGTH_M])
    phi_c = th + q[IRT] + q[IRC]
    foot = knee + _np_rot(phi_c) @ np.array([0.0, -g1.CALF_LENGTH_M])
    point = knee + _np_rot(phi_c) @ np.array(knee_point)
    return float(foot[1]), float(point[1]), float(phi_c)


def _knee_sphere() -> tuple[tuple[float, float], float]:
    """The knee contact as a sphere: the end of the MJCF's knee capsule
    (:data:`~quadcatch.robot.go1_model.KNEE_CAPSULE_RADIUS_M`, ``…_LENGTH_M``, along the calf from
    the knee joint) that is the lower one when, with the kneeling joint angles, the rear foot and
    that end both touch the ground; with the capsule's radius."""
    r_f, r_k = g1.FOOT_RADIUS_M, float(KNEE_CAPSULE_RADIUS_M)
    ends = [(0.0, 0.0), (0.0, -float(KNEE_CAPSULE_LENGTH_M))]
    for i, end in enumerate(ends):
        q = _kneel_planar_pose()
        for _ in range(60):
            f, k, _ = _rear_heights(q, end)
            res = np.array([f - r_f, k - r_k])
            J = np.zeros((2, 2))
            for j, idx in enumerate((IZ, ITH)):
                dq = q.copy()
                dq[idx] += 1e-7
                f2, k2, _ = _rear_heights(dq, end)
                J[:, j] = (np.array([f2 - r_f, k2 - r_k]) - res) / 1e-7
            q[[IZ, ITH]] -= np.linalg.solve(J, res)
        other = _rear_heights(q, ends[1 - i])[1]
        if _rear_heights(q, end)[1] <= other + 1e-12:
            return end, r_k
    raise ModelError("could not place the knee capsule on the ground in the kneeling pose")


def _np_rot(phi: float) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, s], [-s, c]])


class PlanarModel:
    """CasADi expressions and functions of the 7-DOF planar Go1 (seed paper Sec. III-A).

    Functions (all ``casadi.Function``, numeric or symbolic arguments):
        ``M(q)`` (7×7); ``bias(q, v)`` = C(q, v) v + g(q); ``Cv(q, v)``; ``g(q)``;
        ``tau_f(v)`` joint friction (damping + smoothed frictionloss) as generalised forces;
        ``contact_pos[name](q)`` (2,) and ``contact_jac[name](q)`` (2×7) for
        :data:`CONTACTS`; ``points(q)`` (2×8) trunk origin, hips, knees, feet for plotting;
        ``com(q)`` (2,) whole-body COM.

    Attributes:
        params: the :class:`PlanarParams`.
        S: (7×4) actuation map, τ (lumped thigh/calf torques) → generalised forces.
    """

    def __init__(
        self, params: PlanarParams | None = None, *, friction_smoothing_rad_s: float = 0.1
    ):
        self.params = params if params is not None else PlanarParams.from_constants()
        p = self.params
        q = ca.SX.sym("q", NQ)
        v = ca.SX.sym("v", NQ)
        self._q, self._v = q, v
        base = ca.vertcat(q[IX], q[IZ])
        th = q[ITH]

        # Body COMs, absolute angles, masses, inertias.
        bodies: list[tuple[Any, Any, float, float]] = []  # (com_xz, angle, mass, iyy)
        bodies.append((base + _rot(th) @ ca.DM(p.trunk_com_xz_m), th, p.trunk_mass_kg, p.trunk_iyy))
        self._pts: dict[str, Any] = {"trunk": base}
        sphere: dict[str, tuple[Any, Any, float, float]] = {}
        for pre, sign, it, ic in (("F", 1.0, IFT, IFC), ("R", -1.0, IRT, IRC)):
            hip = base + _rot(th) @ ca.DM([sign * p.hip_x_m, 0.0])
            phi_t = th + q[it]
            phi_c = phi_t + q[ic]
            knee = hip + _rot(phi_t) @ ca.DM([0.0, -p.thigh_length_m])
            foot = knee + _rot(phi_c) @ ca.DM([0.0, -p.calf_length_m])
            bodies.append(
                (hip + _rot(phi_t) @ ca.DM(p.thigh_com_xz_m), phi_t, p.thigh_mass_kg, p.thigh_iyy)
            )
            bodies.append(
                (knee + _rot(phi_c) @ ca.DM(p.calf_com_xz_m), phi_c, p.calf_mass_kg, p.calf_iyy)
            )
            self._pts[f"{pre}_hip"], self._pts[f"{pre}_knee"], self._pts[f"{pre}_foot"] = (
                hip,
                knee,
                foot,
            )
            name = "front_foot" if pre == "F" else "rear_foot"
            sphere[name] = (foot, phi_c, p.foot_radius_m, p.foot_radius_m - p.foot_sink_m)
            if pre == "R":
                kc = knee + _rot(phi_c) @ ca.DM(p.knee_point_calf_xz_m)
                sphere["rear_knee"] = (kc, phi_c, p.knee_radius_m, p.knee_radius_m)

        # Lagrangian dynamics.
        M = ca.SX.zeros(NQ, NQ)
        V = 0
        m_tot = 0.0
        com = ca.SX.zeros(2)
        for c, ang, m, iyy in bodies:
            Jv = ca.jacobian(c, q)
            Jw = ca.jacobian(ang, q)
            M += m * (Jv.T @ Jv) + iyy * (Jw.T @ Jw)
            V += m * p.gravity_m_s2 * c[1]
            m_tot += m
            com += m * c
        arm = ca.DM.zeros(NQ)
        arm[IFT], arm[IFC], arm[IRT], arm[IRC] = (
            p.armature[0],
            p.armature[1],
            p.armature[0],
            p.armature[1],
        )
        M += ca.diag(arm)
        gvec = ca.gradient(V, q)
        Mv = M @ v
        Cv = ca.jacobian(Mv, q) @ v - 0.5 * ca.gradient(ca.dot(v, Mv), q)

        S = np.zeros((NQ, NU))
        for j, i in enumerate(JOINT_COORDS):
            S[i, j] = 1.0
        self.S = S
        damp = ca.DM.zeros(NQ)
        fl = ca.DM.zeros(NQ)
        for i, k in zip(JOINT_COORDS, (0, 1, 0, 1), strict=True):
            damp[i] = p.damping_nms_rad[k]
            fl[i] = p.frictionloss_nm[k]
        tau_f = -damp * v - fl * ca.tanh(v / friction_smoothing_rad_s)

        self.total_mass_kg = m_tot
        self.M = ca.Function("M", [q], [M], ["q"], ["M"])
        self.Cv = ca.Function("Cv", [q, v], [Cv], ["q", "v"], ["Cv"])
        self.g = ca.Function("g", [q], [gvec], ["q"], ["g"])
        self.bias = ca.Function("bias", [q, v], [Cv + gvec], ["q", "v"], ["bias"])
        self.tau_f = ca.Function("tau_f", [v], [tau_f], ["v"], ["tau_f"])
        self.com = ca.Function("com", [q], [com / m_tot], ["q"], ["com"])
        self.contact_pos: dict[str, ca.Function] = {}
        self.contact_jac: dict[str, ca.Function] = {}
        self.contact_centre: dict[str, ca.Function] = {}
        for name, (c, ang, r, r_z) in sphere.items():
            pos = ca.vertcat(c[0] - r * ang, c[1] - r_z)
            self.contact_pos[name] = ca.Function(f"p_{name}", [q], [pos], ["q"], ["p"])
            self.contact_jac[name] = ca.Function(
                f"J_{name}", [q], [ca.jacobian(pos, q)], ["q"], ["J"]
            )
            self.contact_centre[name] = ca.Function(f"c_{name}", [q], [c], ["q"], ["c"])
        order = ("trunk", "F_hip", "F_knee", "F_foot", "R_hip", "R_knee", "R_foot")
        self.points = ca.Function("points", [q], [ca.horzcat(*[self._pts[k] for k in order])])
        self.point_names = order

    # ---- numeric conveniences ----------------------------------------------------------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.M(q), dtype=float)

    def bias_forces(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.asarray(self.bias(q, v), dtype=float).ravel()

    def contact_point(self, name: str, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.contact_pos[_contact(name)](q), dtype=float).ravel()

    def contact_jacobian(self, name: str, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.contact_jac[_contact(name)](q), dtype=float)

    def torque_limits(self) -> np.ndarray:
        """Per lumped joint (F thigh, F calf, R thigh, R calf) [N m]."""
        t = self.params.torque_limit_nm
        return np.array([t[0], t[1], t[0], t[1]])

    def velocity_limits(self) -> np.ndarray:
        w = self.params.velocity_limit_rad_s
        return np.array([w[0], w[1], w[0], w[1]])

    def joint_ranges(self) -> tuple[np.ndarray, np.ndarray]:
        t, c = self.params.thigh_range_rad, self.params.calf_range_rad
        return np.array([t[0], c[0], t[0], c[0]]), np.array([t[1], c[1], t[1], c[1]])

    # ---- poses ---------------------------------------------------------------------------------
    def home_pose(self) -> np.ndarray:
        """The standing keyframe's joints, pitch 0, x 0, and the trunk height at which the four
        foot spheres touch the ground z = 0 without penetration."""
        q = np.zeros(NQ)
        _, t, c = g1.HOME_LEG_Q_RAD
        q[IFT], q[IFC], q[IRT], q[IRC] = t, c, t, c
        q[ITH] = _yaw_free_pitch(g1.HOME_TRUNK_QUAT)
        q[IZ] = 0.0
        q[IZ] = -float(
            min(self.contact_point("front_foot", q)[1], self.contact_point("rear_foot", q)[1])
        )
        return q

    def kneel_keyframe(self, rear_foot_contact_x_m: float | None = None) -> np.ndarray:
        """The kneeling keyframe (go1_constants.KNEEL_*, read now) in planar coordinates,
        optionally shifted in x so that the rear foot's rolling contact coordinate equals
        ``rear_foot_contact_x_m``. Its height and pitch are those of the soft-contact
        equilibrium the robot model measured."""
        q = _kneel_planar_pose()
        if rear_foot_contact_x_m is not None:
            q[IX] += rear_foot_contact_x_m - float(self.contact_point("rear_foot", q)[0])
        return q

    def kneel_pose(self, rear_foot_contact_x_m: float | None = None) -> np.ndarray:
        """The kneeling keyframe's joint angles with the trunk height and pitch at which the rear
        foot and rear knee spheres both just touch z = 0 (rigid contact; Newton's method from
        the keyframe), shifted in x as :meth:`kneel_keyframe`."""
        q = self.kneel_keyframe()
        for _ in range(50):
            r = np.array(
                [self.contact_point("rear_foot", q)[1], self.contact_point("rear_knee", q)[1]]
            )
            if np.max(np.abs(r)) < 1e-13:
                break
            J = np.vstack(
                [self.contact_jacobian("rear_foot", q)[1], self.contact_jacobian("rear_knee", q)[1]]
            )
            q[[IZ, ITH]] -= np.linalg.solve(J[:, [IZ, ITH]], r)
        else:  # pragma: no cover - the geometry always has a solution near the keyframe
            raise ModelError("no trunk height/pitch puts the rear feet and knees on the ground")
        if rear_foot_contact_x_m is not None:
            q[IX] += rear_foot_contact_x_m - float(self.contact_point("rear_foot", q)[0])
        return q


def _contact(name: str) -> str:
    if name not in CONTACTS:
        raise ModelError(f"unknown contact {name!r}; expected one of {CONTACTS}")
    return name


def planar_mujoco_spec(params: PlanarParams | None = None) -> mujoco.MjSpec:
    """The same planar system as a MuJoCo model (for checking the CasADi dynamics).

    A trunk with slide-x, slide-z and hinge-y joints (in that order, so ``qpos`` equals the planar
    ``q``), the composite trunk inertial, and two lumped legs with hinge-y thigh and knee joints,
    armature and damping as in :class:`PlanarParams`. Gravity ``(0, 0, −g)``; no contacts.
    Sites ``F_foot``/``R_foot``/``R_knee`` at the sphere centres.
    """
    import mujoco

    p = params if params is not None else PlanarParams.from_constants()
    spec = mujoco.MjSpec()
    spec.modelname = "go1_planar"
    spec.option.gravity = [0.0, 0.0, -p.gravity_m_s2]
    spec.option.timestep = 0.001
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT

    def inertial(body: Any, m: float, c: tuple[float, float], iyy: float) -> None:
        body.mass = m
        body.ipos = [c[0], 0.0, c[1]]
        body.inertia = [iyy, iyy, iyy]  # only I_yy enters planar motion; keeps the triangle rule

    trunk = spec.worldbody.add_body(name="trunk")
    inertial(trunk, p.trunk_mass_kg, p.trunk_com_xz_m, p.trunk_iyy)
    trunk.add_joint(name="x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    trunk.add_joint(name="z", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 0, 1])
    trunk.add_joint(name="pitch", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 1, 0])
    for pre, sign in (("F", 1.0), ("R", -1.0)):
        thigh = trunk.add_body(name=f"{pre}_thigh", pos=[sign * p.hip_x_m, 0.0, 0.0])
        inertial(thigh, p.thigh_mass_kg, p.thigh_com_xz_m, p.thigh_iyy)
        thigh.add_joint(
            name=f"{pre}_thigh_joint",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0, 1, 0],
            armature=p.armature[0],
            damping=p.damping_nms_rad[0],
        )
        calf = thigh.add_body(name=f"{pre}_calf", pos=[0.0, 0.0, -p.thigh_length_m])
        inertial(calf, p.calf_mass_kg, p.calf_com_xz_m, p.calf_iyy)
        calf.add_joint(
            name=f"{pre}_calf_joint",
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0, 1, 0],
            armature=p.armature[1],
            damping=p.damping_nms_rad[1],
        )
        calf.add_site(name=f"{pre}_foot", pos=[0.0, 0.0, -p.calf_length_m])
        if pre == "R":
            kx, kz = p.knee_point_calf_xz_m
            calf.add_site(name="R_knee", pos=[kx, 0.0, kz])
    return spec
