"""The catching controller: Cartesian PD of the two front feet around the catch point, closing
when the object is about to arrive (seed paper Sec. III-D2).

Per front leg, at every 1 kHz tick (paper Eq. for the catching torque)::

    τ = J(q)ᵀ [K_p (p_d − p) − K_d v] − K_d,joint q̇

with ``p`` the foot position and ``v = J(q) q̇`` its velocity, both in the trunk frame (the
"leg frame" of the paper up to a constant translation, which the PD does not see), ``K_p = 400 I``,
``K_d = 8 I``, ``K_d,joint = I``. The desired feet are ``p_d = (x_c, y_c ± y_opened, z_c)`` around
the catch point ``(x_c, y_c, z_c)`` while open and ``(x_c, y_c ± y_closed, z_c)`` once closed;
the left foot takes ``+``, the right foot ``−`` (y is to the left in C).

The catch point lives in the world-fixed catch frame C; the trunk sways and pitches, so each tick
maps it into the trunk frame with the *current* trunk pose, estimated from measured state only (what
a real Go1 also has): the orientation from the IMU (referenced to C at reset), the position from
the rear feet, which stay on the ground — legged odometry through the rear-leg kinematics.

Closing: ``t_remain = t_catch − t`` is checked on **every** tick with the latest target (frames are
33 ms apart, the catch tolerates about ±15 ms), and once ``t_remain < t_thresh`` the feet close and
the target freezes. The paper found ``t_thresh = 0.15 s`` by experiment on its robot; ours comes
from the same kind of experiment on our simulated robot (``quadcatch tune t-thresh``, objects A–C)
and is :data:`quadcatch.catching.presets.T_THRESH_TUNED_S`; the paper's published value stays
selectable (:func:`quadcatch.catching.settings.parse_t_thresh` ``("published")``).

Torques are clamped to the Go1's limits; the rear legs keep the kneeling hold given by a callable
(the simulator's or the hardware's ``kneel_hold_command``).

Beyond the paper (all off by default in :class:`CatchControllerConfig`, which is the paper's law):
per-axis gains once closed (``kp_closed_n_m``, ``kd_closed_n_s_m``), a smoothstep closing
profile (``close_duration_s``), an offset of the closed catch point (``closed_offset_C_m``), a
give-way phase along the predicted velocity after the arrival (``follow_s``) and a move of the
held object (``hold_offset_C_m``). The named configurations (``paper``, ``squeeze`` and the
default ``catch``) and the threshold presets are in :mod:`quadcatch.catching.presets`; the
trunk-pose estimate the law uses is :mod:`quadcatch.estimation.trunk_pose`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from quadcatch.catching.controller_config import CatchControllerConfig
from quadcatch.conventions import (
    CONTROL_DT_S,
    GRAVITY_M_S2,
)
from quadcatch.estimation.trunk_pose import LegKinematics, TrunkPoseEstimator
from quadcatch.robot.go1_constants import (
    FRONT_LEGS,
    LEGS,
    N_JOINTS,
    REAR_LEGS,
    TORQUE_LIMITS_NM,
)
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.robot.kinematics import gravity_torques
from quadcatch.robot.safety import SafetyConfig, torque_bounds
from quadcatch.robot.workspace import WorkspaceLike


def _position_and_jacobian(
    kin: LegKinematics,
) -> Callable[[str, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The kinematics' one-pass FK + Jacobian when it has one (``foot_position_and_jacobian``),
    else the two calls."""
    fpj = getattr(kin, "foot_position_and_jacobian", None)
    if callable(fpj):
        result: Callable[[str, np.ndarray], tuple[np.ndarray, np.ndarray]] = fpj
        return result

    def both(leg: str, q_leg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return kin.foot_position(leg, q_leg), kin.foot_jacobian(leg, q_leg)

    return both


class _ModuleKinematics:
    """Adapter: the module-level functions of :mod:`quadcatch.robot.kinematics`."""

    def __init__(self) -> None:
        from quadcatch.robot import kinematics

        self._fp = kinematics.foot_position
        self._fj = kinematics.foot_jacobian
        self.foot_position_and_jacobian = kinematics.foot_position_and_jacobian
        self.foot_position_floats = kinematics.foot_position_floats
        self.feet_position_and_jacobian = kinematics.feet_position_and_jacobian

    def foot_position(self, leg: str, q_leg: np.ndarray) -> np.ndarray:
        return np.asarray(self._fp(leg, q_leg), dtype=float)

    def foot_jacobian(self, leg: str, q_leg: np.ndarray) -> np.ndarray:
        return np.asarray(self._fj(leg, q_leg), dtype=float)


_GRAVITY_C = np.array([0.0, 0.0, -GRAVITY_M_S2])
_FRONT_SLICES = {leg: slice(LEGS.index(leg) * 3, LEGS.index(leg) * 3 + 3) for leg in FRONT_LEGS}
_REAR_MASK = np.zeros(N_JOINTS, dtype=bool)
for _leg in REAR_LEGS:
    _REAR_MASK[LEGS.index(_leg) * 3 : LEGS.index(_leg) * 3 + 3] = True
_FRONT_MASK = ~_REAR_MASK
_LATERAL_SIGN = {"FL": 1.0, "FR": -1.0}  # y is to the left in C and in the trunk frame
_LATERAL_UNIT = {leg: np.array([0.0, sgn, 0.0]) for leg, sgn in _LATERAL_SIGN.items()}
_LATERAL_ROWS = np.array([_LATERAL_UNIT[leg] for leg in FRONT_LEGS])  # rows in FRONT_LEGS order
# joint layout the hot path relies on: front legs are joints 0–5, rear legs 6–11
if FRONT_LEGS != LEGS[:2] or REAR_LEGS != LEGS[2:]:  # pragma: no cover - go1_constants changed
    raise ImportError("the catch controller needs the joint order FR, FL, RR, RL")


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _joint_command(
    q_des: np.ndarray, dq_des: np.ndarray, kp: np.ndarray, kd: np.ndarray, tau: np.ndarray
) -> JointCommand:
    """A :class:`JointCommand` from arrays that are (12,) floats by construction: the shape and
    sign checks of ``JointCommand.__post_init__`` hold already (gains come from a validated hold
    command), so only finiteness is checked here, in one float sum (NaN and ±inf propagate
    through it; a sum that overflows goes the slow way, which validates properly) — the
    constructor's checks cost more than the whole control law on this hot path. The safety
    layer re-validates whatever it sends on."""
    if not math.isfinite(sum(tau.tolist()) + sum(q_des.tolist())):
        return JointCommand(q_des, dq_des, kp, kd, tau)  # raises, naming the bad field
    cmd = object.__new__(JointCommand)
    object.__setattr__(cmd, "q_des_rad", q_des)
    object.__setattr__(cmd, "dq_des_rad_s", dq_des)
    object.__setattr__(cmd, "kp_nm_rad", kp)
    object.__setattr__(cmd, "kd_nms_rad", kd)
    object.__setattr__(cmd, "tau_ff_nm", tau)
    return cmd


@dataclass(frozen=True)
class ControllerStatus:
    """What the controller did at its latest tick (for logs and the episode's bookkeeping)."""

    t_s: float
    closed: bool
    t_remain_s: float | None
    center_C_m: np.ndarray
    feet_des_C_m: dict[str, np.ndarray]


class CatchController:
    """Cartesian PD of the front feet around the catch point, with the closing rule.

    Args:
        cfg: gains, gaps and the closing threshold.
        workspace: the front feet's workspace in C (``nominal_center_C`` for the waiting pose,
            ``nearest_reachable`` for clipping).
        hold_command: the rear legs' kneeling hold, ``state → JointCommand``; only its rear-leg
            entries are used.
        kinematics: leg kinematics in the trunk frame; the project's analytic kinematics by
            default.
    """

    def __init__(
        self,
        cfg: CatchControllerConfig,
        workspace: WorkspaceLike,
        hold_command: Callable[[RobotState], JointCommand],
        kinematics: LegKinematics | None = None,
    ) -> None:
        self.cfg = cfg
        self.workspace = workspace
        self._hold = hold_command
        self._kin: LegKinematics = kinematics if kinematics is not None else _ModuleKinematics()
        self._fpj = _position_and_jacobian(self._kin)
        # both front legs in one allocation when the kinematics can (the project's own)
        self._feet_pj = getattr(self._kin, "feet_position_and_jacobian", None)
        self._pose = TrunkPoseEstimator(self._kin, cfg.trunk_position_from_rear_feet)
        self._match_fall = cfg.match_fall_s > 0.0
        self._relaxing = cfg.hold_squeeze_n is not None
        self._tau_max = TORQUE_LIMITS_NM * cfg.torque_scale
        self._neg_tau_max = -self._tau_max
        self._kp = float(cfg.kp_n_m)
        self._kd = float(cfg.kd_n_s_m)
        self._kdj = float(cfg.kd_joint_nm_s_rad)
        self._kp_closed: float | np.ndarray = (
            self._kp if cfg.kp_closed_n_m is None else np.asarray(cfg.kp_closed_n_m, dtype=float)
        )
        self._kd_closed: float | np.ndarray = (
            self._kd
            if cfg.kd_closed_n_s_m is None
            else np.asarray(cfg.kd_closed_n_s_m, dtype=float)
        )
        self._kd_stage: np.ndarray | None = None
        if cfg.stage_kd_lateral_n_s_m is not None:
            self._kd_stage = np.broadcast_to(np.asarray(self._kd_closed, float), (3,)).copy()
            self._kd_stage[1] = float(cfg.stage_kd_lateral_n_s_m)
        self._closed_offset = np.asarray(cfg.closed_offset_C_m, dtype=float)
        self._hold_offset = np.asarray(cfg.hold_offset_C_m, dtype=float)
        self._has_hold = bool(np.any(self._hold_offset != 0.0))
        self._hold_cached: JointCommand | None = None
        self._rear_tau = np.zeros(int(_REAR_MASK.sum()))
        self._rear_q_des = np.zeros(N_JOINTS)
        self._rear_dq_des = self._rear_kp = self._rear_kd = _frozen(np.zeros(N_JOINTS))
        # the joint limits the controller keeps to itself (the safety layer's defaults: it is
        # the last line, not the mechanism): soft position bounds on the torque-controlled front
        # legs, the target-rate limit on the position-controlled rear legs
        self._limits = SafetyConfig()
        self._q_lo = self._limits.soft_lower_rad
        self._q_hi = self._limits.soft_upper_rad
        self._rate_step = self._limits.target_rate_max_rad_s * CONTROL_DT_S
        self._prev_q_des: np.ndarray | None = None
        self._prev_active = np.zeros(N_JOINTS, dtype=bool)
        self._rate_settled: np.ndarray | None = None  # the rear target the rate limit let through
        self._q_mid6 = 0.5 * (self._q_hi[:6] + self._q_lo[:6])
        self._q_half6 = 0.5 * (self._q_hi[:6] - self._q_lo[:6])
        self._v_max6 = self._limits.velocity_max_rad_s[:6]
        # the same bounds as floats, for the per-tick check in plain Python
        self._limit_rows6 = list(
            zip(
                self._q_mid6.tolist(),
                self._q_half6.tolist(),
                self._v_max6.tolist(),
                strict=True,
            )
        )
        self.reset_targets()

    # ------------------------------------------------------------------ state
    def reset_targets(self) -> None:
        self._target_C: np.ndarray | None = None
        self._t_catch: float | None = None
        self._closed = False
        self._t_close: float | None = None
        self._center_C = np.asarray(self.workspace.nominal_center_C, dtype=float).copy()
        self._clip_dist = 0.0
        self._raw_target_C: np.ndarray | None = None
        self._velocity_C: np.ndarray | None = None
        self._center_closed_C: np.ndarray | None = None
        self._half_width: float | None = None
        self._lateral_rows = _LATERAL_ROWS  # the feet's directions from the centre (FR, FL)
        self._gap_at_close = self.cfg.y_opened_m
        self._cmd_center_C = self._center_C.copy()
        self._t_prev: float | None = None
        self._external_feet: np.ndarray | None = None
        self._external_close = False
        self._vz_des = 0.0
        self._waiting = False  # the staged close: feet at the faces, no squeeze yet
        self._armed = [False, False]  # per foot (FR, FL): has been within contact_detect_m
        self._gliding = [False, False]  # per foot: has moved inward at the glide speed
        self._lateral_prev: tuple[float, list[float], list[float] | None] | None = None
        self._t_squeeze: float | None = None
        self._t_touch: float | None = None

    def drive_externally(self, feet_C_m: np.ndarray, close: bool) -> None:
        """Take the front feet's targets from outside (a learning agent, :mod:`quadcatch.envs`)
        from now until the next reset: ``feet_C_m`` (2, 3) are the desired FR and FL feet in C
        [m] (rows in ``FRONT_LEGS`` order) in place of the catch point ± the gap, and the feet
        close at the first tick at which ``close`` is true instead of by the closing rule (the
        closed gains from then on; closing is irreversible). The targets, their freezing at
        the close and the clipping bookkeeping go on as before, so an episode's judgement reads
        the same fields. The torque law, the limits and the rear legs' hold are unchanged."""
        feet = np.array(feet_C_m, dtype=float)
        if feet.shape != (2, 3) or not np.all(np.isfinite(feet)):
            raise ValueError(f"feet_C_m must be a finite (2, 3) array, got {feet_C_m!r}")
        self._external_feet = feet
        self._external_close = bool(close)

    @staticmethod
    def feet_around(center_C_m: np.ndarray, gap_m: float) -> np.ndarray:
        """The two desired feet (2, 3) in C, rows FR, FL, ``gap_m`` either side of the centre
        along C's y — exactly what :meth:`step` commands from (center, gap)."""
        result: np.ndarray = center_C_m + gap_m * _LATERAL_ROWS
        return result

    def reset(self, state: RobotState, T_C_trunk0: np.ndarray) -> None:
        """Start an episode: forget targets, anchor the trunk-pose estimate (see
        :class:`TrunkPoseEstimator`)."""
        self.reset_targets()
        self._prev_q_des = None
        self._rate_settled = None
        self._pose.reset(state, T_C_trunk0)

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def t_close_s(self) -> float | None:
        """When the feet were told to close [s], or ``None``."""
        return self._t_close

    @property
    def t_catch_s(self) -> float | None:
        """The latest (or frozen) predicted catch time [s]."""
        return self._t_catch

    @property
    def center_C_m(self) -> np.ndarray:
        """The catch point the feet are placed around, after clipping [m, C]."""
        return self._center_C.copy()

    @property
    def raw_target_C_m(self) -> np.ndarray | None:
        """The latest target as the selector gave it, before clipping [m, C]."""
        return None if self._raw_target_C is None else self._raw_target_C.copy()

    @property
    def velocity_C_m_s(self) -> np.ndarray | None:
        """The object's latest predicted velocity at the catch time [m/s, C] (``None``: none)."""
        return None if self._velocity_C is None else self._velocity_C.copy()

    @property
    def clip_distance_m(self) -> float:
        """How far clipping moved the latest (or frozen) target [m]."""
        return self._clip_dist

    # ------------------------------------------------------------------ inputs
    def set_target(
        self,
        position_C_m: np.ndarray | None,
        t_catch_s: float | None,
        velocity_C_m_s: np.ndarray | None = None,
        half_width_m: float | None = None,
    ) -> bool:
        """A new catch target from the selector; ignored once closed (the target is frozen).

        Args:
            position_C_m: the catch point [m, C].
            t_catch_s: when the object is predicted there [s].
            velocity_C_m_s: the object's predicted velocity there [m/s, C]; only the
                ``follow_s`` phase uses it (the feet give way along it after the arrival).
            half_width_m: the object's measured lateral half-extent [m] (perception's, never the
                object's configured size); the width-aware opening and the time-to-contact
                close use it. ``None`` keeps the previous estimate.

        Returns:
            True when the target was taken.
        """
        if self._closed or position_C_m is None or t_catch_s is None:
            return False
        if half_width_m is not None and math.isfinite(half_width_m) and half_width_m > 0.0:
            self._half_width = float(half_width_m)
        p = np.asarray(position_C_m, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)) or not math.isfinite(t_catch_s):
            return False
        if velocity_C_m_s is not None:
            v = np.asarray(velocity_C_m_s, dtype=float)
            self._velocity_C = v.copy() if v.shape == (3,) and np.all(np.isfinite(v)) else None
        self._raw_target_C = p.copy()
        if self.cfg.clip_to_workspace:
            c = np.asarray(self.workspace.nearest_reachable(p, True), dtype=float)
        else:
            c = p.copy()
        self._clip_dist = float(np.linalg.norm(c - p))
        self._center_C = c
        self._target_C = c
        self._t_catch = float(t_catch_s)
        return True

    # ------------------------------------------------------------------ the tick
    @property
    def half_width_m(self) -> float | None:
        """The object's lateral half-extent the controller works with [m] (``None``: unknown)."""
        return self._half_width

    def open_gap_m(self) -> float:
        """The lateral half-gap of the open feet [m]: ``y_opened``; with ``open_margin_m`` and a
        measured half-width, ``half_width + foot radius + margin`` (at most ``y_opened``) — the
        feet wait a margin outside the object's faces, so the close only travels that far."""
        cfg = self.cfg
        if cfg.open_margin_m is None or self._half_width is None:
            return cfg.y_opened_m
        want = self._half_width + cfg.foot_radius_m + cfg.open_margin_m
        return min(cfg.y_opened_m, max(want, cfg.y_closed_m + 1e-3))

    def contact_gap_m(self) -> float | None:
        """The feet's half-gap at which they touch the object's faces [m] (``None``: unknown)."""
        if self._half_width is None:
            return None
        return self._half_width + self.cfg.foot_radius_m

    def time_to_contact_s(self) -> float | None:
        """Predicted time from a close command to the feet touching the object's faces, from the
        legs' identified closing response: ``close_dead_time_s`` + travel / ``close_speed_m_s``
        (``None`` without a measured width)."""
        contact = self.contact_gap_m()
        if contact is None:
            return None
        travel = max(0.0, self.open_gap_m() - contact)
        return self.cfg.close_dead_time_s + travel / self.cfg.close_speed_m_s

    def should_close(self, t_s: float) -> bool:
        """The closing rule: ``t_remain < t_thresh`` (the paper's); with ``contact_lead_s`` and a
        measured width, when the predicted contact time ``t + time_to_contact`` reaches
        ``t_catch + contact_lead_s`` — the same rule for every object width. Either fires
        ``delay_compensation_s`` earlier on a robot identified as slower than tuned."""
        if self._external_feet is not None:
            return self._external_close and not self._closed
        if self._closed:
            return False
        return self.closing_rule(t_s)

    def closing_rule(self, t_s: float) -> bool:
        """Whether the closing rule of :meth:`should_close` holds at ``t_s`` with the current
        target, whoever drives the feet (a learning agent shifts it by evaluating it at
        ``t_s + δ``: the rule fires δ earlier); ``False`` without a predicted catch time."""
        if self._t_catch is None:
            return False
        lead = self.cfg.contact_lead_s
        ttc = self.time_to_contact_s() if lead is not None else None
        comp = self.cfg.delay_compensation_s
        if lead is None or ttc is None:
            return self._t_catch - t_s < self.cfg.t_thresh_s + comp
        return t_s + ttc + comp >= self._t_catch + lead

    def closed_gap_m(self) -> float:
        """The closed feet's lateral half-gap [m]: ``y_closed``; with ``squeeze_depth_m`` and a
        measured width, ``half_width + foot radius − squeeze_depth`` (at least ``y_closed``)."""
        cfg = self.cfg
        contact = self.contact_gap_m() if cfg.squeeze_depth_m is not None else None
        if contact is None or cfg.squeeze_depth_m is None:
            return cfg.y_closed_m
        return max(cfg.y_closed_m, contact - cfg.squeeze_depth_m)

    def stage_gap_m(self, t_s: float | None = None) -> float:
        """The staged close's waiting half-gap [m]: ``half_width + foot radius + clearance``,
        with ``stage_glide_m_s`` plus ``glide · (t_catch − t)`` (closing on the faces), between
        the closed gap and the open one."""
        contact = self.contact_gap_m()
        clearance = self.cfg.stage_clearance_m
        if contact is None or clearance is None:
            return self.closed_gap_m()
        want = contact + clearance
        glide = self.cfg.stage_glide_m_s
        if glide is not None and t_s is not None and self._t_catch is not None:
            want += glide * max(0.0, self._t_catch - self.cfg.stage_glide_end_s - t_s)
        return min(self.open_gap_m(), max(self.closed_gap_m(), want))

    def _glide_rate(self, t_s: float) -> float:
        """d(stage gap)/dt magnitude [m/s] while the staged gap glides (0 when clamped)."""
        glide = self.cfg.stage_glide_m_s
        if glide is None:
            return 0.0
        g = self.stage_gap_m(t_s)
        if g >= self.open_gap_m() or g <= self.closed_gap_m():
            return 0.0
        if self._t_catch is not None and t_s >= self._t_catch - self.cfg.stage_glide_end_s:
            return 0.0
        return glide

    @property
    def t_touch_s(self) -> float | None:
        """When the staged close's waiting feet were first touched [s]; ``None`` before."""
        return self._t_touch

    @property
    def t_squeeze_s(self) -> float | None:
        """When the squeeze started [s]: the close itself, or with the staged close the first
        contact or the fallback; ``None`` before."""
        return self._t_squeeze

    def gap_m(self, t_s: float) -> float:
        """The lateral half-gap of the desired feet at ``t_s`` [m]: :meth:`open_gap_m` while open;
        once closed :meth:`closed_gap_m` (a step, the paper's rule) or, with
        ``close_duration_s > 0``, a smoothstep ``y_open + (y_c − y_open)·(3s² − 2s³)``,
        ``s = (t − t_close)/T``."""
        cfg = self.cfg
        if not self._closed:
            return self.open_gap_m()
        if self._waiting:
            return self.stage_gap_m(t_s)
        y_c = self.closed_gap_m()
        dur = cfg.close_duration_s
        if dur <= 0.0 or self._t_close is None:
            return y_c
        y0 = self._gap_at_close
        s = min(max((t_s - self._t_close) / dur, 0.0), 1.0)
        return y0 + (y_c - y0) * s * s * (3.0 - 2.0 * s)

    def center_desired_C(self, t_s: float) -> np.ndarray:
        """The point the feet are placed around at ``t_s`` [m, C]: the catch point while open;
        once closed the catch point plus ``closed_offset_C_m``, and, with ``follow_s > 0`` and a
        predicted velocity, from the predicted arrival on a displacement along the object's
        velocity ``v (τ − τ²/(2 T))`` (decelerating to rest at ``τ = T = follow_s``), at most
        ``follow_distance_max_m`` long — the feet give way with the box instead of stopping it
        dead."""
        if not self._closed or self._center_closed_C is None:
            return self._center_C
        c = self._center_closed_C
        T = self.cfg.follow_s
        if T > 0.0 and self._velocity_C is not None and self._t_catch is not None:
            tau = min(max(t_s - self._t_catch, 0.0), T)
            if tau > 0.0:
                d = self._velocity_C * (tau - tau * tau / (2.0 * T))
                n = float(np.linalg.norm(d))
                dmax = self.cfg.follow_distance_max_m
                if n > dmax:
                    d = d * (dmax / n) if n > 0 else d
                c = c + d
        if self._has_hold and self._t_catch is not None:
            s = min(max((t_s - self._t_catch) / self.cfg.hold_move_s, 0.0), 1.0)
            if s > 0.0:
                c = c + self._hold_offset * (s * s * (3.0 - 2.0 * s))
        return c

    def _approach(self, t_s: float) -> np.ndarray:
        """The open feet's centre at ``t_s``: the catch point, or with ``approach_speed_m_s`` a
        set-point that moves towards it at most that fast — the feet glide to each new target
        instead of jumping at it with the stiff gains (power), long before the close."""
        v = self.cfg.approach_speed_m_s
        if v is None:
            self._cmd_center_C = self._center_C
            return self._center_C
        dt = 0.0 if self._t_prev is None else max(0.0, t_s - self._t_prev)
        # in floats, the operations of ‖c − m‖ (np.linalg.norm: √(x·x)) and c + k (c − m)
        (c0, c1, c2), (m0, m1, m2) = self._center_C.tolist(), self._cmd_center_C.tolist()
        s0, s1, s2 = c0 - m0, c1 - m1, c2 - m2
        n = math.sqrt((s0 * s0 + s1 * s1) + s2 * s2)
        deadline = self.cfg.approach_deadline_s
        if deadline is not None and self._t_catch is not None:
            v = self._deadline_speed(t_s, deadline, v, n)
        if n > v * dt and n > 0.0:
            k = v * dt / n
            s0, s1, s2 = s0 * k, s1 * k, s2 * k
        self._cmd_center_C = np.array([m0 + s0, m1 + s1, m2 + s2])
        return self._cmd_center_C

    def _deadline_speed(self, t_s: float, deadline_s: float, v_min: float, d: float) -> float:
        """The deadline glide's speed at ``t_s`` (``approach_deadline_s``): the distance ``d``
        still to go to the catch point [m] over the time left before ``t_catch − deadline``,
        between ``v_min`` and ``approach_speed_max_m_s`` (the cap once that time is gone)."""
        assert self._t_catch is not None
        v_max = self.cfg.approach_speed_max_m_s
        left = self._t_catch - deadline_s - t_s
        if left <= 0.0:
            return max(v_min, v_max) if d > 0.0 else v_min
        return min(max(v_min, d / left), max(v_min, v_max))

    def hold_force_bound_n(self, t_s: float) -> float | None:
        """The bound on each foot's lateral force at ``t_s`` while the squeeze relaxes to the
        holding force (:attr:`CatchControllerConfig.hold_squeeze_n`) [N]; ``None`` while the
        squeeze is unbounded (before the relaxation, open, or the option off)."""
        f_hold = self.cfg.hold_squeeze_n
        if f_hold is None or not self._closed or self._waiting or self._t_catch is None:
            return None
        tau = t_s - self._t_catch - self.cfg.hold_relax_after_s
        if tau < 0.0:
            return None
        s = min(tau / self.cfg.hold_relax_ramp_s, 1.0)
        cap = self.cfg.squeeze_force_cap_n
        return cap + (f_hold - cap) * s

    def feet_desired_C(self, t_s: float | None = None) -> dict[str, np.ndarray]:
        """Desired foot positions in C for the current mode [m] (at ``t_s``; the closing time
        when not given)."""
        return self._feet_and_center(t_s)[0]

    def _feet_and_center(self, t_s: float | None) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """:meth:`feet_desired_C` and the centre they are placed around (not a copy)."""
        t = (self._t_close if self._t_close is not None else 0.0) if t_s is None else t_s
        gap = self.gap_m(t)
        c = self._with_fall(self.center_desired_C(t), t)
        feet = {leg: c + np.array([0.0, _LATERAL_SIGN[leg] * gap, 0.0]) for leg in FRONT_LEGS}
        return feet, c

    def _with_fall(self, center: np.ndarray, t_s: float) -> np.ndarray:
        """``center`` moved by :meth:`fall_offset`'s offset at ``t_s``; ``center`` itself when
        ``match_fall_s`` is off (the default: nothing computed, nothing allocated)."""
        if not self._match_fall:
            return center
        result: np.ndarray = center + np.array([0.0, 0.0, self.fall_offset(t_s)[0]])
        return result

    def t_remain_s(self, t_s: float) -> float | None:
        return None if self._t_catch is None else self._t_catch - t_s

    def advance(self, t_s: float) -> tuple[np.ndarray, float]:
        """The target half of a tick at ``t_s``: the closing check (the feet close and the
        target freezes when :meth:`should_close`), then the desired centre [m, C] and lateral
        half-gap [m] of the feet (the open feet's centre glides, with ``approach_speed_m_s``).
        :meth:`step` calls it once per tick; a copy of the controller fed the same targets and
        times gives the same feet (the scripted policy of :mod:`quadcatch.envs` does)."""
        if self.should_close(t_s):
            self._gap_at_close = self.open_gap_m()
            self._closed = True
            self._t_close = t_s
            self._center_closed_C = self._center_C + self._closed_offset
            self._waiting = (
                self.cfg.stage_clearance_m is not None
                and self._half_width is not None
                and self._external_feet is None
            )
            if not self._waiting:
                self._t_squeeze = t_s
        if self._closed:
            gap = self.gap_m(t_s)
            center = self.center_desired_C(t_s)
        else:
            gap = self.open_gap_m()
            center = self._approach(t_s)
        if self._match_fall:  # off by default: nothing added to the tick
            dz, self._vz_des = self.fall_offset(t_s)
            if dz != 0.0:
                center = center + np.array([0.0, 0.0, dz])
        self._t_prev = t_s
        return center, gap

    def fall_offset(self, t_s: float) -> tuple[float, float]:
        """(vertical offset [m], its rate [m/s]) of the feet's centre from the catch point at
        ``t_s`` with ``match_fall_s`` (:class:`CatchControllerConfig`): with τ = t − t_catch,
        v = the predicted v_z at the catch and T = ``match_fall_s``,

        * τ ≤ −T: h = −v T / 2 (at rest, above the catch point for a falling object);
        * −T < τ ≤ 0: h + v (τ + T)² / (2 T) — uniform acceleration from rest to v;
        * 0 < τ ≤ T_a: v (τ − τ² / (2 T_a)) — uniform deceleration to rest (``match_fall_after_s``
          = T_a; with T_a = 0 the centre stops at the catch point); afterwards the end value.

        (0, 0) when off, before a target, or without a predicted velocity."""
        T = self.cfg.match_fall_s
        if T <= 0.0 or self._t_catch is None or self._velocity_C is None:
            return 0.0, 0.0
        v = float(self._velocity_C[2])
        tau = t_s - self._t_catch
        if tau <= -T:
            return -0.5 * v * T, 0.0
        if tau <= 0.0:
            s = tau + T
            return -0.5 * v * T + v * s * s / (2.0 * T), v * s / T
        Ta = self.cfg.match_fall_after_s
        if Ta <= 0.0:
            return 0.0, 0.0
        tau = min(tau, Ta)
        return v * (tau - tau * tau / (2.0 * Ta)), v * (1.0 - tau / Ta)

    def step(self, state: RobotState) -> JointCommand:
        """One 1 kHz tick: the closing check, then the torques for all 12 joints."""
        t = float(state.t_s)
        center, gap = self.advance(t)
        R_C_trunk, p_C_trunk = self._pose.pose(state)
        q = np.asarray(state.q_rad, dtype=float)
        dq = np.asarray(state.dq_rad_s, dtype=float)
        kp, kd = (self._kp_closed, self._kd_closed) if self._closed else (self._kp, self._kd)
        ql = q.tolist()
        P, J = self._front_feet(q, ql)  # (2, 3) foot positions, (2, 3, 3) Jacobians (FR, FL)
        dq6 = dq[:6]
        v = J @ dq6.reshape(2, 3, 1)  # the feet's velocities in the trunk frame (2, 3, 1)
        glide_rate = 0.0
        if self._waiting:  # the staged close: squeeze at the first touch (or the fallback)
            gap = self._squeeze_on_touch(t, center, gap, P, v.reshape(2, 3), R_C_trunk, p_C_trunk)
            if self._waiting and self._kd_stage is not None:
                kd = self._kd_stage
            glide_rate = self._glide_rate(t) if self._waiting else 0.0
        beta = self.cfg.closed_center_follow
        if self._closed and beta > 0.0:
            # self-centring pinch: the pair's lateral centre follows the feet's own midpoint, so
            # the first foot to touch the box is not fought by the common mode (the squeeze, the
            # difference of the two, is unchanged)
            mid_C = R_C_trunk @ (0.5 * (P[0] + P[1])) + p_C_trunk
            center = center.copy()
            center[1] += beta * (float(mid_C[1]) - float(center[1]))
        # both desired feet (rows FR, FL) from C into the trunk frame: R_C_trunkᵀ (p_C − p)
        feet_C = self._external_feet
        if feet_C is None:
            feet_C = center + gap * self._lateral_rows
        P_des = (feet_C - p_C_trunk) @ R_C_trunk
        # per leg τ = Jᵀ [K_p (p_d − p) − K_d J q̇] − K_d,joint q̇, both legs in batched products
        # (the same matrix–vector products as leg by leg, bit for bit)
        force = kp * (P_des - P) - kd * v.reshape(2, 3)
        if glide_rate != 0.0:
            # the gliding feet's lateral velocity as the damping's reference (no lag behind
            # the moving gap, which the touch detector would read as a push)
            force = force + kd * (glide_rate * (-_LATERAL_ROWS @ R_C_trunk))
        bound = self.hold_force_bound_n(t) if self._relaxing else None
        if bound is not None:
            # the hold: the lateral squeeze relaxed to a holding force (winding losses ∝ τ²)
            np.clip(force[:, 1], -bound, bound, out=force[:, 1])
        if self._vz_des != 0.0:
            # the falling centre's velocity as the damping's reference: K_d (v_d − v), v_d in the
            # trunk frame (the feet track the fall instead of lagging K_d v / K_p behind it)
            force = force + kd * (self._vz_des * R_C_trunk[2])
        tau = np.empty(N_JOINTS)
        np.subtract((force.reshape(2, 1, 3) @ J).reshape(6), self._kdj * dq6, out=tau[:6])
        if self.cfg.gravity_compensation:
            g_trunk = R_C_trunk.T @ _GRAVITY_C
            tau[:6] += gravity_torques(FRONT_LEGS, (ql[0:3], ql[3:6]), g_trunk).reshape(6)
        self._rear_parts(self._hold(state))
        tau[6:] = self._rear_tau
        np.minimum(tau, self._tau_max, out=tau)
        np.maximum(tau, self._neg_tau_max, out=tau)
        q_des = self._rear_q_des.copy()
        q_des[:6] = q[:6]
        self._respect_limits(q, dq, q_des, tau, ql)
        return _joint_command(q_des, self._rear_dq_des, self._rear_kp, self._rear_kd, tau)

    def _squeeze_on_touch(
        self,
        t_s: float,
        center_C: np.ndarray,
        gap_m: float,
        P: np.ndarray,
        V: np.ndarray,
        R_C_trunk: np.ndarray,
        p_C_trunk: np.ndarray,
    ) -> float:
        """The staged close's tick while the feet wait at the faces: note the first touch
        (:meth:`contact_detected`), start the squeeze ``squeeze_after_touch_s`` after it or at
        the predicted arrival + ``squeeze_fallback_s``; returns the half-gap to command now."""
        cfg = self.cfg
        late = self._t_catch is not None and t_s >= self._t_catch + cfg.squeeze_fallback_s
        window = cfg.contact_window_s
        early = window is not None and self._t_catch is not None and t_s < self._t_catch - window
        after = cfg.squeeze_after_touch_s
        if (
            after is not None
            and self._t_touch is None
            and self.contact_detected(t_s, center_C, gap_m, P, V, R_C_trunk, p_C_trunk)
            and not early
        ):
            self._t_touch = t_s
        touched = after is not None and self._t_touch is not None and t_s >= self._t_touch + after
        if not (late or touched):
            return gap_m
        self._waiting = False
        self._t_squeeze = t_s
        return self.gap_m(t_s)

    def contact_detected(
        self,
        t_s: float,
        center_C: np.ndarray,
        gap_m: float,
        P: np.ndarray,
        V: np.ndarray,
        R_C_trunk: np.ndarray,
        p_C_trunk: np.ndarray,
    ) -> bool:
        """Whether a waiting foot has been touched, from the legs' own state (call once a tick):
        its lateral acceleration in C jumping outward by more than ``contact_detect_jump_m_s2``
        between two ticks (an impact; the PD's own acceleration changes smoothly), or its
        lateral position more than ``contact_detect_m`` outward of its target ``c_y ± gap``
        after it had come within that of it (a slow push).

        Args:
            t_s: the tick's time [s].
            center_C: the feet's centre [m, C]; gap_m: their target half-gap [m].
            P, V: the front feet's positions [m] and velocities [m/s] in the trunk frame (2, 3),
                rows FR, FL.
            R_C_trunk, p_C_trunk: the trunk's pose in C.
        """
        cfg = self.cfg
        y = (P @ R_C_trunk.T + p_C_trunk)[:, 1].tolist()
        vy = (V @ R_C_trunk.T)[:, 1].tolist()
        prev, self._lateral_prev = self._lateral_prev, None
        ay: list[float] | None = None
        if prev is not None and t_s > prev[0]:
            dt = t_s - prev[0]
            ay = [(v - v0) / dt for v, v0 in zip(vy, prev[1], strict=True)]
        self._lateral_prev = (t_s, vy, ay)
        c, thr = float(center_C[1]), cfg.contact_detect_m
        touched = False
        ay0 = None if prev is None else prev[2]
        glide = self._glide_rate(t_s)
        for i, leg in enumerate(FRONT_LEGS):
            sign = _LATERAL_SIGN[leg]
            out = sign * (y[i] - c) - gap_m  # > 0: outside its target
            if abs(out) <= thr:
                self._armed[i] = True
            jump = 0.0 if ay is None or ay0 is None else sign * (ay[i] - ay0[i])
            if (self._armed[i] and out > thr) or jump > cfg.contact_detect_jump_m_s2:
                touched = True
            if glide > 0.0:
                # a gliding foot moves inward at the glide speed; one that has and then slows
                # to under half of it has met the object
                inward = -sign * vy[i]
                if inward >= 0.75 * glide:
                    self._gliding[i] = True
                elif self._gliding[i] and inward < 0.5 * glide:
                    touched = True
        return touched

    def _front_feet(self, q: np.ndarray, ql: list[float]) -> tuple[np.ndarray, np.ndarray]:
        """The front feet's positions (2, 3) and Jacobians (2, 3, 3) in the trunk frame."""
        if self._feet_pj is not None:
            P, J = self._feet_pj(FRONT_LEGS, (ql[0:3], ql[3:6]))
            return np.asarray(P, dtype=float), np.asarray(J, dtype=float)
        pj = [self._fpj(leg, q[3 * i : 3 * i + 3]) for i, leg in enumerate(FRONT_LEGS)]
        return (
            np.array([np.asarray(p, dtype=float) for p, _ in pj]),
            np.array([np.asarray(j, dtype=float) for _, j in pj]),
        )

    def _respect_limits(
        self,
        q: np.ndarray,
        dq: np.ndarray,
        q_des: np.ndarray,
        tau: np.ndarray,
        ql: list[float] | None = None,
    ) -> None:
        """Keep the command inside the joint limits the safety layer enforces, in place, so that
        it never has to intervene: a front joint past its soft limit gets no torque pushing it
        further (the restoring bound of :func:`~quadcatch.robot.safety.torque_bounds`), and the
        rear targets move at most the target-rate limit per tick from the previous target (from
        the measured pose on the first tick). Inside the limits nothing changes."""
        qf = q[:6].tolist() if ql is None else ql[:6]
        for qj, dqj, (mid, half, vmax) in zip(qf, dq[:6].tolist(), self._limit_rows6, strict=True):
            if abs(qj - mid) > half or abs(dqj) > vmax:
                lo, hi = torque_bounds(self._limits, q, dq)
                np.clip(tau[:6], lo[:6], hi[:6], out=tau[:6])
                break
        if self._rate_settled is self._rear_q_des:
            return  # the rear targets reached their (unchanged) hold target: nothing to rate
        active = self._rear_kp > 0
        ref = np.clip(q, self._q_lo, self._q_hi)
        if self._prev_q_des is not None:
            ref = np.where(self._prev_active, self._prev_q_des, ref)
        rated = np.clip(q_des, ref - self._rate_step, ref + self._rate_step)
        if np.array_equal(rated[active], q_des[active]):
            self._rate_settled = self._rear_q_des
        q_des[:] = np.where(active, rated, q_des)
        self._prev_q_des = np.where(active, q_des, q)
        self._prev_active = active

    def _rear_parts(self, hold: JointCommand) -> None:
        """Cache the rear legs' part of the hold command (the same object every tick in the
        simulator; recomputed whenever another one comes)."""
        if hold is self._hold_cached:
            return
        self._hold_cached = hold
        z = np.zeros(N_JOINTS)
        self._rear_tau = np.asarray(hold.tau_ff_nm, dtype=float)[_REAR_MASK].copy()
        self._rear_q_des = np.where(_REAR_MASK, hold.q_des_rad, 0.0)
        self._rear_dq_des = _frozen(np.where(_REAR_MASK, hold.dq_des_rad_s, z))
        self._rear_kp = _frozen(np.where(_REAR_MASK, hold.kp_nm_rad, z))
        self._rear_kd = _frozen(np.where(_REAR_MASK, hold.kd_nms_rad, z))

    def status(self, t_s: float) -> ControllerStatus:
        feet, center = self._feet_and_center(t_s)
        if not self._match_fall:  # the controller's own array: a new one, + 0.0 as it always was
            center = center + 0.0  # (a −0.0 recorded as 0.0, bit for bit the earlier status)
        return ControllerStatus(t_s, self._closed, self.t_remain_s(t_s), center, feet)

    def front_torques(self, state: RobotState) -> np.ndarray:
        """The front legs' Cartesian-PD torques (6,) at this state, unclamped, without the
        closing check (for tests and analysis)."""
        R_C_trunk, p_C_trunk = self._pose.pose(state)
        out = []
        kp, kd = (self._kp_closed, self._kd_closed) if self._closed else (self._kp, self._kd)
        bound = self.hold_force_bound_n(float(state.t_s))
        for leg, p_des_C in self.feet_desired_C(float(state.t_s)).items():
            sl = _FRONT_SLICES[leg]
            ql, dql = state.q_rad[sl], state.dq_rad_s[sl]
            J = self._kin.foot_jacobian(leg, ql)
            p = self._kin.foot_position(leg, ql)
            p_des = R_C_trunk.T @ (p_des_C - p_C_trunk)
            force = kp * (p_des - p) - kd * (J @ dql)
            if bound is not None:
                force[1] = min(max(float(force[1]), -bound), bound)
            out.append(J.T @ force - self._kdj * dql)
        return np.concatenate(out)
