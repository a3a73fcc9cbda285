"""The catch controller's core: the trunk pose, the Cartesian PD of the two front feet, the
torque clamp, the joint limits and the rear legs' hold; its parts (:mod:`.parts`) say where the
feet go and when they close."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from quadcatch.catching.controller.compiled_law import CompiledLaw
from quadcatch.catching.controller.joints import JointLimitGuard, RearHold
from quadcatch.catching.controller.layout import (
    FRONT_SLICES,
    GRAVITY_C,
    LATERAL_ROWS,
    LATERAL_SIGN,
    ModuleKinematics,
    fast_joint_command,
    numpy_gravity,
    position_and_jacobian,
)
from quadcatch.catching.controller.parts import ControllerParts, closed_gains
from quadcatch.catching.controller.readouts import ControllerReadouts
from quadcatch.catching.controller.target import ControllerStatus, FeetState, TargetState
from quadcatch.catching.controller_config import CatchControllerConfig
from quadcatch.estimation.trunk_pose import LegKinematics, TrunkPoseEstimator
from quadcatch.robot.go1_constants import FRONT_LEGS, N_JOINTS, TORQUE_LIMITS_NM
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.robot.workspace import WorkspaceLike


class CatchController(ControllerReadouts):
    """Cartesian PD of the front feet around the catch point, with the closing rule.

    Args:
        cfg: gains, gaps and the closing threshold.
        workspace: the front feet's workspace in C (``nominal_center_C`` for the waiting pose,
            ``nearest_reachable`` for clipping).
        hold_command: the rear legs' kneeling hold, ``state → JointCommand``; only its rear-leg
            entries are used.
        kinematics: leg kinematics in the trunk frame; the project's analytic kinematics by
            default.
        parts: the gap, closing, centre, stage and hold behaviours; by default those ``cfg``
            switches on (:meth:`ControllerParts.from_config`).
    """

    def __init__(
        self,
        cfg: CatchControllerConfig,
        workspace: WorkspaceLike,
        hold_command: Callable[[RobotState], JointCommand],
        kinematics: LegKinematics | None = None,
        parts: ControllerParts | None = None,
    ) -> None:
        self.cfg = cfg
        self.workspace = workspace
        self.parts = ControllerParts.from_config(cfg) if parts is None else parts
        self._kin: LegKinematics = kinematics if kinematics is not None else ModuleKinematics()
        self._fpj = position_and_jacobian(self._kin)
        # both front legs in one allocation when the kinematics can (the project's own)
        self._feet_pj = getattr(self._kin, "feet_position_and_jacobian", None)
        self._pose = TrunkPoseEstimator(self._kin, cfg.trunk_position_from_rear_feet)
        self._tau_max = TORQUE_LIMITS_NM * cfg.torque_scale
        self._neg_tau_max = -self._tau_max
        self._kp = float(cfg.kp_n_m)
        self._kd = float(cfg.kd_n_s_m)
        self._kdj = float(cfg.kd_joint_nm_s_rad)
        self._kp_closed, self._kd_closed = closed_gains(cfg)
        self._closed_offset = np.asarray(cfg.closed_offset_C_m, dtype=float)
        self._rear = RearHold(hold_command)
        self._guard = JointLimitGuard()
        self._law: CompiledLaw | None = None
        # the compiled law computes the project's own kinematics: with another one (a user's
        # model of their robot) the numpy path runs it
        if cfg.compiled and isinstance(self._kin, ModuleKinematics):
            self._law = CompiledLaw(
                self._kdj, self._tau_max, self._guard.front_band, cfg.gravity_compensation
            )
        self.reset_targets()

    # ------------------------------------------------------------------ state
    def reset_targets(self) -> None:
        """Forget the episode's target and close (the trunk-pose anchor stays)."""
        center = np.asarray(self.workspace.nominal_center_C, dtype=float).copy()
        self.target = TargetState(center_C=center, gap_at_close=self.cfg.y_opened_m)
        #: the feet's directions from the centre, rows FR, FL (C's ∓y)
        self.lateral_rows = LATERAL_ROWS
        self._external_feet: np.ndarray | None = None
        self._external_close = False
        self._vz_des = 0.0
        if self.parts.approach is not None:
            self.parts.approach.reset(center)
        if self.parts.staged is not None:
            self.parts.staged.reset()

    def reset(self, state: RobotState, T_C_trunk0: np.ndarray) -> None:
        """Start an episode: forget targets, anchor the trunk-pose estimate (see
        :class:`TrunkPoseEstimator`)."""
        self.reset_targets()
        self._guard.reset()
        self._pose.reset(state, T_C_trunk0)

    def drive_externally(self, feet_C_m: np.ndarray, close: bool) -> None:
        """Take the front feet's targets from outside (a learning agent, :mod:`quadcatch.envs`)
        until the next reset: ``feet_C_m`` (2, 3), the FR and FL feet in C [m], replace the catch
        point ± the gap, and the feet close at the first tick with ``close`` true (irreversibly,
        the closed gains from then on) instead of by the closing rule; targets, their freeze and
        the clipping bookkeeping go on, the torque law, limits and rear hold are unchanged."""
        feet = np.array(feet_C_m, dtype=float)
        if feet.shape != (2, 3) or not np.all(np.isfinite(feet)):
            raise ValueError(f"feet_C_m must be a finite (2, 3) array, got {feet_C_m!r}")
        self._external_feet = feet
        self._external_close = bool(close)

    @property
    def compiled(self) -> bool:
        """Whether the compiled law runs (``cfg.compiled`` with the project's own kinematics)."""
        return self._law is not None

    @staticmethod
    def feet_around(center_C_m: np.ndarray, gap_m: float) -> np.ndarray:
        """The two desired feet (2, 3) in C, rows FR, FL, ``gap_m`` either side of the centre
        along C's y — exactly what :meth:`step` commands from (center, gap)."""
        result: np.ndarray = center_C_m + gap_m * LATERAL_ROWS
        return result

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
            velocity_C_m_s: the object's predicted velocity there [m/s, C] (the give-way and
                the matched fall use it).
            half_width_m: the object's measured lateral half-extent [m] (perception's, never the
                object's configured size); the width-aware gaps and the time-to-contact close
                use it. ``None`` keeps the previous estimate.

        Returns:
            True when the target was taken.
        """
        clip = self.workspace.nearest_reachable if self.cfg.clip_to_workspace else None
        return self.target.take(position_C_m, t_catch_s, velocity_C_m_s, half_width_m, clip)

    def should_close(self, t_s: float) -> bool:
        """Whether the feet close at this tick: the closing rule, or the external driver's
        ``close`` (:meth:`drive_externally`); never again once closed."""
        if self._external_feet is not None:
            return self._external_close and not self.target.closed
        if self.target.closed:
            return False
        return self.closing_rule(t_s)

    def feet_desired_C(self, t_s: float | None = None) -> dict[str, np.ndarray]:
        """Desired foot positions in C for the current mode [m] (at ``t_s``; the closing time
        when not given)."""
        return self._feet_and_center(t_s)[0]

    def _feet_and_center(self, t_s: float | None) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """:meth:`feet_desired_C` and the centre they are placed around (not a copy)."""
        t_close = self.target.t_close
        t = (t_close if t_close is not None else 0.0) if t_s is None else t_s
        gap = self.gap_m(t)
        c = self.center_desired_C(t)
        if self.parts.fall is not None:
            c = c + np.array([0.0, 0.0, self.parts.fall.offset(self.target, t)[0]])
        feet = {leg: c + np.array([0.0, LATERAL_SIGN[leg] * gap, 0.0]) for leg in FRONT_LEGS}
        return feet, c

    def t_remain_s(self, t_s: float) -> float | None:
        t_catch = self.target.t_catch
        return None if t_catch is None else t_catch - t_s

    # ------------------------------------------------------------------ the tick
    def advance(self, t_s: float) -> tuple[np.ndarray, float]:
        """The target half of a tick at ``t_s``: the closing check (the feet close and the
        target freezes when :meth:`should_close`), then the desired centre [m, C] and lateral
        half-gap [m] of the feet. :meth:`step` calls it once per tick; a copy of the controller
        fed the same targets and times gives the same feet (the scripted policy of
        :mod:`quadcatch.envs` does)."""
        tg, parts = self.target, self.parts
        if self.should_close(t_s):
            tg.gap_at_close = parts.gaps.open_gap_m(tg)
            tg.closed = True
            tg.t_close = t_s
            tg.center_closed_C = tg.center_C + self._closed_offset
            tg.waiting = (
                parts.staged is not None and parts.staged.waits(tg) and self._external_feet is None
            )
            if not tg.waiting:
                tg.t_squeeze = t_s
        if tg.closed:
            gap = parts.gaps.gap_m(tg, t_s)
            center = parts.closed_centre.centre(tg, t_s)
        else:
            gap = parts.gaps.open_gap_m(tg)
            center = tg.center_C if parts.approach is None else parts.approach.centre(tg, t_s)
        if parts.fall is not None:
            dz, self._vz_des = parts.fall.offset(tg, t_s)
            if dz != 0.0:
                center = center + np.array([0.0, 0.0, dz])
        return center, gap

    def step(self, state: RobotState) -> JointCommand:
        """One 1 kHz tick: the closing check, then the torques for all 12 joints, per front leg
        ``τ = Jᵀ [K_p (p_d − p) − K_d J q̇] − K_d,joint q̇`` in the trunk frame, clamped to the
        torque limits and kept inside the joint limits."""
        if self._law is not None:
            return self._step_compiled(state)
        t = float(state.t_s)
        center, gap = self.advance(t)
        R_C_trunk, p_C_trunk = self._pose.pose(state)
        q = np.asarray(state.q_rad, dtype=float)
        dq = np.asarray(state.dq_rad_s, dtype=float)
        ql = q.tolist()
        P, J = self._front_feet(q, ql)  # (2, 3) foot positions, (2, 3, 3) Jacobians (FR, FL)
        dq6 = dq[:6]
        V = (J @ dq6.reshape(2, 3, 1)).reshape(2, 3)  # the feet's velocities, trunk frame
        force = self._feet_force(t, center, gap, FeetState(P, V, R_C_trunk, p_C_trunk))
        # both legs in batched products (the same matrix–vector products as leg by leg)
        tau = np.empty(N_JOINTS)
        np.subtract((force.reshape(2, 1, 3) @ J).reshape(6), self._kdj * dq6, out=tau[:6])
        if self.cfg.gravity_compensation:
            g_trunk = R_C_trunk.T @ GRAVITY_C
            tau[:6] += numpy_gravity(q, ql, g_trunk)
        rear = self._rear
        rear.update(state)
        tau[6:] = rear.tau
        np.minimum(tau, self._tau_max, out=tau)
        np.maximum(tau, self._neg_tau_max, out=tau)
        q_des = rear.q_des.copy()
        q_des[:6] = q[:6]
        self._guard.respect(q, dq, q_des, tau, rear, ql)
        return fast_joint_command(q_des, rear.dq_des, rear.kp, rear.kd, tau)

    def _step_compiled(self, state: RobotState) -> JointCommand:
        """:meth:`step` by the compiled law (:mod:`.compiled_law`): the same law, the parts
        asked in the same order, the arithmetic in two numba calls."""
        t = float(state.t_s)
        center, gap = self.advance(t)
        law = self._law
        assert law is not None
        law.measure(state, *self._pose.anchors())
        feet = FeetState(law.P, law.V, law.R, law.p)
        gap, kp, kd, glide_rate, bound = self._shaping(t, center, gap, feet)
        feet_C = self._external_feet
        follow = 0.0
        if feet_C is None:
            feet_C = center + gap * self.lateral_rows
            if self.target.closed:
                follow = self.cfg.closed_center_follow
        rear = self._rear
        rear.update(state)
        tau, outside = law.torques(
            state, feet_C, follow, law.gain3(kp), law.gain3(kd), glide_rate, self._vz_des,
            bound, rear.tau,
        )  # fmt: skip
        q = state.q_rad
        q_des = rear.q_des.copy()
        q_des[:6] = q[:6]
        self._guard.respect(q, state.dq_rad_s, q_des, tau, rear, front_outside=outside)
        return fast_joint_command(q_des, rear.dq_des, rear.kp, rear.kd, tau)

    def _shaping(
        self, t_s: float, center: np.ndarray, gap: float, feet: FeetState
    ) -> tuple[float, float | np.ndarray, float | np.ndarray, float, float | None]:
        """What the parts make of the tick's PD: ``(gap [m], K_p [N/m], K_d [N s/m], the glide's
        lateral rate [m/s], the hold's lateral bound [N] or None)`` — the staged close's gap and
        damping (its touch detection reads the measured ``feet``), the glide, the relaxed hold."""
        tg, parts = self.target, self.parts
        kp, kd = (self._kp_closed, self._kd_closed) if tg.closed else (self._kp, self._kd)
        glide_rate = 0.0
        staged = parts.staged
        if tg.waiting and staged is not None:  # squeeze at the first touch (or the fallback)
            gap = staged.squeeze_on_touch(tg, t_s, center, gap, feet)
            if tg.waiting and staged.kd_waiting is not None:
                kd = staged.kd_waiting
            glide_rate = parts.gaps.glide_rate_m_s(tg, t_s) if tg.waiting else 0.0
        bound = None if parts.hold_relax is None else parts.hold_relax.bound_n(tg, t_s)
        return gap, kp, kd, glide_rate, bound

    def _feet_force(
        self, t_s: float, center: np.ndarray, gap: float, feet: FeetState
    ) -> np.ndarray:
        """The Cartesian PD forces (2, 3) of the front feet in the trunk frame [N],
        ``K_p (p_d − p) − K_d v`` with ``p_d = R_C_trunkᵀ (p_d,C − p_C_trunk)``, and the
        parts' shaping (:meth:`_shaping`): the staged close's gap and damping, the self-centring
        pinch, the glide's and the fall's velocity references, the hold's lateral bound."""
        tg = self.target
        gap, kp, kd, glide_rate, bound = self._shaping(t_s, center, gap, feet)
        P, V, R_C_trunk, p_C_trunk = feet
        beta = self.cfg.closed_center_follow
        if tg.closed and beta > 0.0:
            # self-centring pinch: the pair's lateral centre follows the feet's own midpoint, so
            # the first foot to touch the box is not fought by the common mode (the squeeze, the
            # difference of the two, is unchanged)
            mid_C = R_C_trunk @ (0.5 * (P[0] + P[1])) + p_C_trunk
            center = center.copy()
            center[1] += beta * (float(mid_C[1]) - float(center[1]))
        feet_C = self._external_feet
        if feet_C is None:
            feet_C = center + gap * self.lateral_rows
        P_des = (feet_C - p_C_trunk) @ R_C_trunk
        force: np.ndarray = kp * (P_des - P) - kd * V
        if glide_rate != 0.0:
            # the gliding feet's lateral velocity as the damping's reference (no lag behind
            # the moving gap, which the touch detector would read as a push)
            force = force + kd * (glide_rate * (-LATERAL_ROWS @ R_C_trunk))
        if bound is not None:
            np.clip(force[:, 1], -bound, bound, out=force[:, 1])
        if self._vz_des != 0.0:
            # the falling centre's velocity as the damping's reference, K_d (v_d − v)
            force = force + kd * (self._vz_des * R_C_trunk[2])
        return force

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

    def status(self, t_s: float) -> ControllerStatus:
        """The controller's state at ``t_s`` for logs."""
        feet, center = self._feet_and_center(t_s)
        if self.parts.fall is None:  # the controller's own array: a new one, + 0.0 as always
            center = center + 0.0  # (a −0.0 recorded as 0.0, bit for bit the earlier status)
        return ControllerStatus(t_s, self.target.closed, self.t_remain_s(t_s), center, feet)

    def front_torques(self, state: RobotState) -> np.ndarray:
        """The front legs' PD torques (6,) now, unclamped, only the hold's bound (for analysis)."""
        R_C_trunk, p_C_trunk = self._pose.pose(state)
        out = []
        closed = self.target.closed
        kp, kd = (self._kp_closed, self._kd_closed) if closed else (self._kp, self._kd)
        bound = self.hold_force_bound_n(float(state.t_s))
        for leg, p_des_C in self.feet_desired_C(float(state.t_s)).items():
            sl = FRONT_SLICES[leg]
            ql, dql = state.q_rad[sl], state.dq_rad_s[sl]
            J = self._kin.foot_jacobian(leg, ql)
            p = self._kin.foot_position(leg, ql)
            p_des = R_C_trunk.T @ (p_des_C - p_C_trunk)
            force = kp * (p_des - p) - kd * (J @ dql)
            if bound is not None:
                force[1] = min(max(float(force[1]), -bound), bound)
            out.append(J.T @ force - self._kdj * dql)
        return np.concatenate(out)
