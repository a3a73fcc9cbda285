"""The thrower's hand: the short arc that carries the object before the release, and
:class:`Thrower`, which drives the object through it in the world and lets it go."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Final

import mujoco
import numpy as np

from quadcatch.conventions import (
    X_OFFSET_M,
)
from quadcatch.errors import ModelError
from quadcatch.sim.objects import OBJECT_BODY, OBJECT_JOINT
from quadcatch.sim.thrower.flight import plane_crossing, set_free_state
from quadcatch.sim.thrower.plan import ThrowConfig, ThrowPlan

# Names of the thrower's kinematic bodies (added by quadcatch.sim.scene.add_scene)
HAND_BODY: Final[str] = "thrower_hand"


ARM_BODY: Final[str] = "thrower_arm"


PERSON_BODY: Final[str] = "thrower_person"


@dataclass(frozen=True)
class HandPose:
    """The hand's state in C at one time: object-centre position, velocity, the shoulder."""

    p_C: np.ndarray
    v_C: np.ndarray
    shoulder_C: np.ndarray
    tangent_C: np.ndarray


class HandArc:
    """The hand's circular arc: tangent to the release velocity at the release point.

    The arc lies in the vertical plane that contains the release velocity, with its centre (the
    shoulder) a distance ``R`` from the release point on the upper side of the velocity: an
    underarm swing. Arc length travelled in the hand phase is ``|v0| T_h / (k + 1)``.
    """

    def __init__(self, plan: ThrowPlan, cfg: ThrowConfig):
        v = np.asarray(plan.release_vel_C, dtype=float)
        self.speed = float(np.linalg.norm(v))
        self.t_hat = v / self.speed if self.speed > 1e-9 else np.array([-1.0, 0.0, 0.0])
        up = np.array([0.0, 0.0, 1.0])
        n = up - float(up @ self.t_hat) * self.t_hat
        if np.linalg.norm(n) < 1e-6:  # a vertical throw: any horizontal normal
            n = np.array([1.0, 0.0, 0.0]) - self.t_hat[0] * self.t_hat
        self.n_hat = n / np.linalg.norm(n)
        self.R = cfg.arm_radius_m
        self.center = np.asarray(plan.release_pos_C) + self.R * self.n_hat
        self.T_h = cfg.hand_phase_s
        self.k = cfg.hand_speed_exponent
        self.T_f = cfg.follow_through_s
        self.t_start = plan.hand_start_t_s
        self.t_release = plan.release_t_s
        self.length = self.speed * self.T_h / (self.k + 1.0)

    def _at_arc(self, s: float, u: float) -> HandPose:
        """Signed arc length ``s`` from the release point (s < 0 before), speed ``u``."""
        phi = -s / self.R
        c, sn = math.cos(phi), math.sin(phi)
        p = self.center - self.R * (c * self.n_hat + sn * self.t_hat)
        tangent = c * self.t_hat - sn * self.n_hat
        return HandPose(p, u * tangent, self.center.copy(), tangent)

    def pose(self, t_s: float) -> HandPose:
        """The hand at time ``t_s`` (at rest before the hand phase and after the follow-through)."""
        if t_s <= self.t_start:
            return self._at_arc(-self.length, 0.0)
        if t_s < self.t_release:
            a = (t_s - self.t_start) / self.T_h
            travelled = self.length * a ** (self.k + 1.0)
            return self._at_arc(travelled - self.length, self.speed * a**self.k)
        tau = t_s - self.t_release
        if self.T_f <= 0 or tau >= self.T_f:
            return self._at_arc(0.5 * self.speed * self.T_f, 0.0)
        # linear deceleration to rest over T_f
        s = self.speed * (tau - 0.5 * tau * tau / self.T_f)
        return self._at_arc(s, self.speed * (1.0 - tau / self.T_f))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def look_quat(z_axis: np.ndarray, x_hint: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of the frame whose z is ``z_axis`` and x is ``x_hint`` ⟂ z."""
    z = z_axis / math.sqrt(float(z_axis @ z_axis))
    x = x_hint - float(x_hint @ z) * z
    nx = math.sqrt(float(x @ x))
    if nx < 1e-9:
        x = np.array([1.0, 0.0, 0.0]) - z[0] * z
        if math.sqrt(float(x @ x)) < 1e-9:
            x = np.array([0.0, 1.0, 0.0]) - z[1] * z
        nx = math.sqrt(float(x @ x))
    x = x / nx
    y = _cross(z, x)
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.array([x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]]))
    return q


class Thrower:
    """Plays a :class:`ThrowPlan` in a world: hand phase, release, path recording.

    Call :meth:`before_step` before every physics/control step (it reads ``world.t_s``) and
    :meth:`after_step` after it; between the hand phase's start and ``release_t_s`` the object
    rides in the hand (its free joint is set kinematically each step), at ``release_t_s`` it gets
    the planned state and flies freely.

    Args:
        world: a :class:`quadcatch.sim.world.World` built with :func:`add_object` (and,
            for the visible hand and arm, :func:`quadcatch.sim.scene.add_scene`); anything with
            ``model``, ``data``, ``t_s`` and ``T_world_C``.
        plan: the throw.
        cfg: the throw's configuration (hand arc radius, speed profile, follow-through).
    """

    def __init__(self, world: Any, plan: ThrowPlan, cfg: ThrowConfig):
        m = world.model
        self.plan = plan
        self.cfg = cfg
        self.arc = HandArc(plan, cfg)
        T = np.asarray(world.T_world_C, dtype=float)
        self.R_WC = T[:3, :3].copy()
        self.p_WC = T[:3, 3].copy()
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, OBJECT_JOINT)
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        if jid < 0 or bid < 0:
            raise ModelError(
                f"the world has no thrown object ({OBJECT_BODY!r} with joint {OBJECT_JOINT!r}); "
                "build it with the extra quadcatch.sim.objects.add_object"
            )
        self.object_body = bid
        self.qadr = int(m.jnt_qposadr[jid])
        self.vadr = int(m.jnt_dofadr[jid])
        self.dt = float(m.opt.timestep)
        self._mocap = {}
        for name in (HAND_BODY, ARM_BODY, PERSON_BODY):
            b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
            if b >= 0 and m.body_mocapid[b] >= 0:
                self._mocap[name] = int(m.body_mocapid[b])
        q_rel = np.asarray(plan.release_quat_C, dtype=float)
        q_WC = np.empty(4)
        mujoco.mju_mat2Quat(q_WC, self.R_WC.ravel())
        self.quat_W = np.empty(4)
        mujoco.mju_mulQuat(self.quat_W, q_WC, q_rel)
        self.released = False
        self._t_rest = plan.release_t_s + cfg.follow_through_s
        self._visual_regime = 2  # none yet
        self._t: list[float] = []
        self._p: list[np.ndarray] = []
        self._raw_W: list[np.ndarray] = []  # recorded world positions not yet turned into C

    # --- frames ----------------------------------------------------------------------------
    def _to_W(self, p_C: np.ndarray) -> np.ndarray:
        return np.asarray(self.R_WC @ p_C + self.p_WC)

    def object_C(self, data: mujoco.MjData) -> np.ndarray:
        """The object's centre in C from the data's ``qpos`` (the state at ``data.time``)."""
        p_W = np.asarray(data.qpos[self.qadr : self.qadr + 3])
        return np.asarray(self.R_WC.T @ (p_W - self.p_WC))

    # --- the loop -----------------------------------------------------------------------------
    def _place_visuals(self, data: mujoco.MjData, hp: HandPose, t_s: float | None = None) -> None:
        if not self._mocap:
            return
        if t_s is not None:  # the hand rests before its phase and after the follow-through
            regime = -1 if t_s <= self.arc.t_start else (1 if t_s >= self._t_rest else 0)
            if regime != 0 and regime == self._visual_regime:
                return
            self._visual_regime = regime
        p_hand = self._to_W(hp.p_C)
        shoulder = self._to_W(hp.shoulder_C)
        arm_dir = p_hand - shoulder
        tangent_W = self.R_WC @ hp.tangent_C
        if HAND_BODY in self._mocap:
            i = self._mocap[HAND_BODY]
            data.mocap_pos[i] = p_hand
            data.mocap_quat[i] = look_quat(-tangent_W, arm_dir)
        if ARM_BODY in self._mocap:
            i = self._mocap[ARM_BODY]
            data.mocap_pos[i] = shoulder
            data.mocap_quat[i] = look_quat(arm_dir, tangent_W)
        if PERSON_BODY in self._mocap:
            i = self._mocap[PERSON_BODY]
            data.mocap_pos[i] = shoulder
            back = self.R_WC @ np.array([1.0, 0.0, 0.0])
            data.mocap_quat[i] = look_quat(np.array([0.0, 0.0, 1.0]), back)

    def reset(self, world: Any) -> None:
        """Put the object into the hand at the start of the arc (call after ``world.reset``)."""
        self.released = False
        self._visual_regime = 2
        self._t.clear()
        self._p.clear()
        self._raw_W.clear()
        hp = self.arc.pose(self.arc.t_start)
        set_free_state(
            world.data,
            self.qadr,
            self.vadr,
            self._to_W(hp.p_C),
            self.quat_W,
            np.zeros(3),
            np.zeros(3),
        )
        self._place_visuals(world.data, hp)
        mujoco.mj_kinematics(world.model, world.data)

    def before_step(self, world: Any) -> None:
        """Drive the hand (and the object, until release) for the step starting at ``world.t_s``."""
        if self.released and not self._mocap:
            return  # nothing to drive: the object flies free and no hand is drawn
        t = float(world.t_s)
        d = world.data
        hp = self.arc.pose(t)
        self._place_visuals(d, hp, t)
        if self.released:
            return
        if t >= self.plan.release_t_s - 0.5 * self.dt:
            set_free_state(
                d,
                self.qadr,
                self.vadr,
                self._to_W(self.plan.release_pos_C),
                self.quat_W,
                self.R_WC @ self.plan.release_vel_C,
                self.R_WC @ self.plan.spin_C_rad_s,
            )
            self.released = True
            self._t.append(t)
            self._p.append(np.asarray(self.plan.release_pos_C, dtype=float).copy())
            return
        set_free_state(
            d,
            self.qadr,
            self.vadr,
            self._to_W(hp.p_C),
            self.quat_W,
            self.R_WC @ hp.v_C,
            np.zeros(3),
        )

    def after_step(self, world: Any) -> None:
        """Record the object's free-flight path (after release): the world position now, turned
        into C only when :attr:`path_C` is read (off the 1 kHz loop; the same numbers)."""
        if self.released:
            d = world.data
            self._t.append(float(d.time))
            self._raw_W.append(d.qpos[self.qadr : self.qadr + 3].copy())

    # --- results ------------------------------------------------------------------------------
    @property
    def path_C(self) -> tuple[np.ndarray, np.ndarray]:
        """``(t (N,), p_C (N, 3))`` of the object since release, one sample per step."""
        if self._raw_W:
            R_CW = self.R_WC.T
            self._p.extend(np.asarray(R_CW @ (p_W - self.p_WC)) for p_W in self._raw_W)
            self._raw_W.clear()
        if not self._t:
            return np.zeros(0), np.zeros((0, 3))
        return np.asarray(self._t), np.asarray(self._p)

    @property
    def arrival_point(self) -> np.ndarray | None:
        """Where the true path crossed ``x = x_offset`` (None: not (yet) crossed)."""
        c = self.arrival()
        return None if c is None else c[1]

    def arrival(self) -> tuple[float, np.ndarray] | None:
        """``(t_s, p_C)`` of the crossing of the catch plane, or ``None``."""
        t, p = self.path_C
        if len(t) < 2:
            return None
        return plane_crossing(t, p, X_OFFSET_M)
