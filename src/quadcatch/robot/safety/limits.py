"""The safety limits: the configuration, the torque bounds a state allows, and the filter every
command passes (gains, targets and their rates, velocities, torques; the watchdog), plus the
kneeling check that arms a live run."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.errors import ConfigError, SafetyError
from quadcatch.robot.go1_constants import (
    JOINT_LOWER_RAD,
    JOINT_NAMES,
    JOINT_UPPER_RAD,
    KNEEL_TRUNK_QUAT,
    N_JOINTS,
    TORQUE_LIMITS_NM,
    VELOCITY_LIMITS_RAD_S,
    kneel_q,
)
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.robot.safety.estop import EmergencyStop

#: Names of the limits a filter can apply, in the order reported.
LIMIT_NAMES: tuple[str, ...] = (
    "gain",
    "target_position",
    "target_rate",
    "target_velocity",
    "torque",
    "soft_position",
    "velocity",
    "pure_torque",
)


@dataclass(frozen=True)
class SafetyConfig:
    """Limits of the safety layer (defaults: the Go1's published limits, see go1_constants).

    Attributes:
        torque_limit_fraction: fraction of the per-joint torque limit (23.7 / 23.7 / 35.55 N m)
            that may be commanded; lower it for first trials on hardware.
        velocity_limit_fraction: fraction of the per-joint velocity limit (30.1 / 30.1 /
            20.06 rad/s) above which the torque may no longer accelerate the joint.
        soft_limit_margin_rad: the soft joint range is the hard range shrunk by this on each side.
        soft_limit_kp_nm_rad: stiffness pulling a joint back inside the soft range [N m/rad].
        velocity_limit_kd_nms_rad: damping on the excess over the velocity limit [N m s/rad].
        kp_max_nm_rad: largest joint stiffness a command may use [N m/rad].
        kd_max_nms_rad: largest joint damping a command may use [N m s/rad].
        target_rate_limit_rad_s: largest speed of ``q_des`` [rad/s]; ``None`` = the joint
            velocity limits scaled by ``velocity_limit_fraction``.
        kd_stop_nms_rad: joint damping of the damped stop [N m s/rad].
        stale_state_timeout_s: a state older than this (control clock) trips the watchdog.
        max_tick_gap_s: two commands further apart than this on the wall clock trip the
            watchdog (only with a wall clock, i.e. on hardware).
        require_arming: start disarmed (damped stop) until :meth:`SafetyLayer.arm`.
    """

    torque_limit_fraction: float = 1.0
    velocity_limit_fraction: float = 1.0
    soft_limit_margin_rad: float = 0.05
    soft_limit_kp_nm_rad: float = 20.0
    velocity_limit_kd_nms_rad: float = 1.0
    kp_max_nm_rad: float = 300.0
    kd_max_nms_rad: float = 30.0
    target_rate_limit_rad_s: float | None = None
    kd_stop_nms_rad: float = 2.0
    stale_state_timeout_s: float = 0.010
    max_tick_gap_s: float = 0.010
    require_arming: bool = False

    def __post_init__(self) -> None:
        require(
            0.0 < self.torque_limit_fraction <= 1.0,
            f"torque_limit_fraction must be in (0, 1], got {self.torque_limit_fraction!r}",
        )
        require(
            0.0 < self.velocity_limit_fraction <= 1.0,
            f"velocity_limit_fraction must be in (0, 1], got {self.velocity_limit_fraction!r}",
        )
        span = float(np.min(JOINT_UPPER_RAD - JOINT_LOWER_RAD))
        require(
            0.0 <= self.soft_limit_margin_rad < span / 2,
            f"soft_limit_margin_rad must be in [0, {span / 2:.3f}) (half the narrowest joint "
            f"range), got {self.soft_limit_margin_rad!r}",
        )
        require_non_negative("soft_limit_kp_nm_rad", self.soft_limit_kp_nm_rad)
        require_non_negative("velocity_limit_kd_nms_rad", self.velocity_limit_kd_nms_rad)
        require_non_negative("kp_max_nm_rad", self.kp_max_nm_rad)
        require_non_negative("kd_max_nms_rad", self.kd_max_nms_rad)
        if self.target_rate_limit_rad_s is not None:
            require_positive("target_rate_limit_rad_s", self.target_rate_limit_rad_s)
        require_non_negative("kd_stop_nms_rad", self.kd_stop_nms_rad)
        require(
            self.kd_stop_nms_rad <= self.kd_max_nms_rad,
            f"kd_stop_nms_rad ({self.kd_stop_nms_rad}) must not exceed kd_max_nms_rad "
            f"({self.kd_max_nms_rad})",
        )
        require_positive("stale_state_timeout_s", self.stale_state_timeout_s)
        require_positive("max_tick_gap_s", self.max_tick_gap_s)

    # -- derived per-joint limits -------------------------------------------------------------
    @property
    def torque_max_nm(self) -> np.ndarray:
        """Per-joint torque limit [N m], (12,)."""
        result: np.ndarray = TORQUE_LIMITS_NM * self.torque_limit_fraction
        return result

    @property
    def velocity_max_rad_s(self) -> np.ndarray:
        """Per-joint velocity limit [rad/s], (12,)."""
        result: np.ndarray = VELOCITY_LIMITS_RAD_S * self.velocity_limit_fraction
        return result

    @property
    def soft_lower_rad(self) -> np.ndarray:
        result: np.ndarray = JOINT_LOWER_RAD + self.soft_limit_margin_rad
        return result

    @property
    def soft_upper_rad(self) -> np.ndarray:
        result: np.ndarray = JOINT_UPPER_RAD - self.soft_limit_margin_rad
        return result

    @property
    def target_rate_max_rad_s(self) -> np.ndarray:
        """Per-joint limit on the speed of ``q_des`` [rad/s], (12,)."""
        if self.target_rate_limit_rad_s is None:
            return self.velocity_max_rad_s
        return np.full(N_JOINTS, float(self.target_rate_limit_rad_s))


def torque_bounds(
    cfg: SafetyConfig, q_rad: np.ndarray, dq_rad_s: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The interval ``[τ_lo, τ_hi]`` a joint torque must lie in at the state ``(q, dq)`` [N m].

    Torque limit ∩ soft-position bound ∩ velocity bound (see the module docstring); where the
    restoring bounds contradict each other, the interval is ``[0, 0]``.
    """
    tmax = cfg.torque_max_nm
    lo = -tmax.copy()
    hi = tmax.copy()
    q_hi, q_lo = cfg.soft_upper_rad, cfg.soft_lower_rad
    over = q_rad > q_hi
    under = q_rad < q_lo
    hi = np.where(over, np.minimum(hi, -cfg.soft_limit_kp_nm_rad * (q_rad - q_hi)), hi)
    lo = np.where(under, np.maximum(lo, cfg.soft_limit_kp_nm_rad * (q_lo - q_rad)), lo)
    vmax = cfg.velocity_max_rad_s
    fast_up = dq_rad_s > vmax
    fast_down = dq_rad_s < -vmax
    hi = np.where(fast_up, np.minimum(hi, -cfg.velocity_limit_kd_nms_rad * (dq_rad_s - vmax)), hi)
    lo = np.where(fast_down, np.maximum(lo, cfg.velocity_limit_kd_nms_rad * (-vmax - dq_rad_s)), lo)
    # Restoring bounds larger than the torque limit saturate at it.
    hi = np.maximum(hi, -tmax)
    lo = np.minimum(lo, tmax)
    empty = lo > hi
    lo = np.where(empty, 0.0, lo)
    hi = np.where(empty, 0.0, hi)
    return lo, hi


@dataclass(frozen=True)
class FilterResult:
    """What :meth:`SafetyLayer.filter` did to one command.

    Attributes:
        command: the command that leaves.
        torque_nm: its torque at the state it was filtered against [N m], (12,).
        limited: names (from :data:`LIMIT_NAMES`) of the limits that changed something.
        stopped: the command is the damped stop.
        stop_reason: why, when stopped.
    """

    command: JointCommand
    torque_nm: np.ndarray
    limited: tuple[str, ...]
    stopped: bool
    stop_reason: str | None


class SafetyLayer:
    """Filters joint commands against limits, watches the control loop, latches stops.

    Args:
        cfg: the limits.
        control_dt_s: control period [s] (for the target rate limit).
        estop: an :class:`EmergencyStop` shared with signal/key handlers; a private one if None.
        compiled: the fast path (a command inside every limit) by the compiled kernel
            (:mod:`quadcatch.robot.safety.pass_kernel`, numba; the same bits).
    """

    def __init__(
        self,
        cfg: SafetyConfig | None = None,
        *,
        control_dt_s: float,
        estop: EmergencyStop | None = None,
        compiled: bool = False,
    ) -> None:
        self.cfg = cfg if cfg is not None else SafetyConfig()
        require_positive("control_dt_s", control_dt_s)
        self.control_dt_s = float(control_dt_s)
        self.estop = estop if estop is not None else EmergencyStop()
        self._armed = not self.cfg.require_arming
        self._stop_reason: str | None = None
        # the previous tick's targets and which joints were under PD, as Python floats and
        # bools: the fast path reads them joint by joint (the compiled one: as arrays)
        self._prev_q_des: list[float] | np.ndarray | None = None
        self._prev_kp_active: list[bool] | np.ndarray = [False] * N_JOINTS
        self._last_tick_wall_s: float | None = None
        self.counts: dict[str, int] = dict.fromkeys(LIMIT_NAMES, 0)
        self.n_filtered = 0
        self.n_fast = 0
        c = self.cfg  # per-joint limits, computed once (the filter runs at 1 kHz)
        self._tmax = c.torque_max_nm
        self._vmax = c.velocity_max_rad_s
        self._q_lo = c.soft_lower_rad
        self._q_hi = c.soft_upper_rad
        self._step = c.target_rate_max_rad_s * self.control_dt_s
        self._kp_max = float(c.kp_max_nm_rad)
        self._kd_max = float(c.kd_max_nms_rad)
        self._limits = list(
            zip(
                self._q_lo.tolist(),
                self._q_hi.tolist(),
                self._vmax.tolist(),
                self._tmax.tolist(),
                self._step.tolist(),
                strict=True,
            )
        )
        #: whether the fast path runs compiled (:mod:`quadcatch.robot.safety.pass_kernel`)
        self.compiled = bool(compiled)
        self._pass_kernel: Callable[..., bool] | None = None
        if self.compiled:
            try:
                from quadcatch.robot.safety.pass_kernel import passes
            except ImportError:
                raise ConfigError(
                    "the compiled safety check needs numba (pip install numba); without it "
                    "use SafetyLayer(compiled=False) (the episode's tick_path = reference)"
                ) from None
            self._pass_kernel = passes
            self._limits_arr = np.array(self._limits)
            # compiled (or loaded from numba's cache) now, not in a tick: for writable command
            # arrays and for the catch controller's, whose hold gains are read-only
            z, ro = np.zeros(N_JOINTS), np.zeros(N_JOINTS)
            ro.setflags(write=False)
            for kp, kd, dqd in ((z, z, z), (ro, ro, ro)):
                passes(z, z, kp, kd, z, z, dqd, self._limits_arr, self._kp_max, self._kd_max, z,
                       np.zeros(N_JOINTS, bool), np.empty(N_JOINTS), np.empty(N_JOINTS),
                       np.empty(N_JOINTS, bool))  # fmt: skip

    # -- state --------------------------------------------------------------------------------
    @property
    def armed(self) -> bool:
        return self._armed

    @property
    def stop_reason(self) -> str | None:
        """Why the layer is in the damped stop (``None`` when commands pass)."""
        if self.estop.is_set():
            return f"emergency stop ({self.estop.reason})"
        if self._stop_reason is not None:
            return self._stop_reason
        if not self._armed:
            return "disarmed"
        return None

    @property
    def stopped(self) -> bool:
        return self.stop_reason is not None

    def arm(self) -> None:
        """Let commands through (after the caller checked the robot, e.g. :func:`check_kneeling`).

        Raises:
            SafetyError: while an emergency stop or a watchdog trip is latched.
        """
        if self.estop.is_set() or self._stop_reason is not None:
            raise SafetyError(f"cannot arm: {self.stop_reason}; call reset() first")
        self._armed = True

    def disarm(self) -> None:
        self._armed = False

    def trip(self, reason: str) -> None:
        """Latch the damped stop with ``reason`` (the first reason is kept)."""
        if self._stop_reason is None:
            self._stop_reason = reason

    def reset(self) -> None:
        """Clear a latched watchdog trip and the emergency stop (a deliberate operator action);
        the layer goes back to its initial armed/disarmed state."""
        self.estop.clear()
        self._stop_reason = None
        self._armed = not self.cfg.require_arming
        self._prev_q_des = None
        self._prev_kp_active = [False] * N_JOINTS
        self._last_tick_wall_s = None

    # -- watchdog -----------------------------------------------------------------------------
    def check_state(self, state: RobotState, now_s: float) -> None:
        """Trip on a non-finite or stale state (``now_s`` on the control clock)."""
        # One float sum of every reading: NaN and ±inf propagate through a sum of finite ones
        # (the readings as Python floats: four numpy reductions of 12 values cost more).
        total = (
            sum(state.q_rad.tolist())
            + sum(state.dq_rad_s.tolist())
            + sum(state.tau_nm.tolist())
            + sum(state.imu_quat_wxyz.tolist())
        )
        if not (math.isfinite(total) and math.isfinite(state.t_s)):
            for name in ("q_rad", "dq_rad_s", "tau_nm", "imu_quat_wxyz"):
                if not np.all(np.isfinite(getattr(state, name))):
                    self.trip(f"watchdog: non-finite {name} in the robot state")
                    return
            self.trip("watchdog: non-finite state time")
            return
        age = now_s - state.t_s
        if age > self.cfg.stale_state_timeout_s:
            self.trip(
                f"watchdog: stale state ({age * 1e3:.1f} ms old > "
                f"{self.cfg.stale_state_timeout_s * 1e3:.1f} ms)"
            )

    def check_tick(self, wall_s: float) -> None:
        """Trip when the control tick at ``wall_s`` comes late after the previous one."""
        if self._last_tick_wall_s is not None:
            gap = wall_s - self._last_tick_wall_s
            if gap > self.cfg.max_tick_gap_s:
                self.trip(
                    f"watchdog: late control tick ({gap * 1e3:.1f} ms since the previous > "
                    f"{self.cfg.max_tick_gap_s * 1e3:.1f} ms)"
                )
        self._last_tick_wall_s = wall_s

    # -- the filter ---------------------------------------------------------------------------
    def damped_stop(self) -> JointCommand:
        """The damped-stop command (Unitree damping mode)."""
        z = np.zeros(N_JOINTS)
        return JointCommand(z, z, z, np.full(N_JOINTS, self.cfg.kd_stop_nms_rad), z)

    def filter(self, cmd: JointCommand, state: RobotState) -> FilterResult:
        """The command that may leave, given the latest measured ``state``.

        A command already inside every limit leaves as it is (the common case, checked first);
        anything else goes through :meth:`_limit`.
        """
        self.n_filtered += 1
        q = state.q_rad
        dq = state.dq_rad_s
        if self.stop_reason is None:
            tau = (
                self._passes(cmd, q, dq)
                if self._pass_kernel is None
                else self._passes_compiled(cmd, q, dq)
            )
            if tau is not None:
                self.n_fast += 1
                return FilterResult(cmd, tau, (), False, None)
        return self._limit(cmd, np.asarray(q, dtype=float), np.asarray(dq, dtype=float))

    def _passes(self, cmd: JointCommand, q: np.ndarray, dq: np.ndarray) -> np.ndarray | None:
        """The torque at ``(q, dq)`` if ``cmd`` needs no change, else ``None``.

        The same conditions as :meth:`_limit` changing nothing, joint by joint in plain Python
        (twice as fast as a dozen numpy calls on 12-vectors — measured again for issue 23: a
        stacked (9, 12) numpy check is 1.5× slower than this loop; NaN fails every comparison).
        The previous targets stay Python lists between ticks (no array round trip).
        """
        kp_max, kd_max = self._kp_max, self._kd_max
        prev = self._prev_q_des
        q_l = q.tolist()
        prev_l = q_l if prev is None else prev
        prev_on = self._prev_kp_active
        taus = []
        new_prev = []
        active = []
        for qj, dqj, kp, kd, tff, qd, dqd, (lo, hi, vmax, tmax, step), pq, pon in zip(
            q_l,
            dq.tolist(),
            cmd.kp_nm_rad.tolist(),
            cmd.kd_nms_rad.tolist(),
            cmd.tau_ff_nm.tolist(),
            cmd.q_des_rad.tolist(),
            cmd.dq_des_rad_s.tolist(),
            self._limits,
            prev_l,
            prev_on,
            strict=True,
        ):
            if kp > kp_max or kd > kd_max or not (lo <= qj <= hi) or not (-vmax <= dqj <= vmax):
                return None
            if kp > 0:
                ref = pq if pon else qj
                if not (lo <= qd <= hi) or not (-step <= qd - ref <= step):
                    return None
                new_prev.append(qd)
                active.append(True)
            else:
                new_prev.append(qj)
                active.append(False)
            if kd > 0 and not (-vmax <= dqd <= vmax):
                return None
            tau = kp * (qd - qj) + kd * (dqd - dqj) + tff
            if not (-tmax <= tau <= tmax) or not (-tmax <= tff <= tmax):
                return None
            taus.append(tau)
        self._prev_q_des = new_prev
        self._prev_kp_active = active
        return np.array(taus)

    def _passes_compiled(
        self, cmd: JointCommand, q: np.ndarray, dq: np.ndarray
    ) -> np.ndarray | None:
        """:meth:`_passes` by the compiled kernel (the same bits); the previous targets are
        arrays between ticks."""
        assert self._pass_kernel is not None
        prev = self._prev_q_des
        tau, new_prev, new_on = np.empty(N_JOINTS), np.empty(N_JOINTS), np.empty(N_JOINTS, bool)
        ok = self._pass_kernel(
            q, dq, cmd.kp_nm_rad, cmd.kd_nms_rad, cmd.tau_ff_nm, cmd.q_des_rad, cmd.dq_des_rad_s,
            self._limits_arr, self._kp_max, self._kd_max, q if prev is None else prev,
            np.asarray(self._prev_kp_active, dtype=bool), tau, new_prev, new_on,
        )  # fmt: skip
        if not ok:
            return None
        self._prev_q_des = new_prev
        self._prev_kp_active = new_on
        return tau

    def _limit(self, cmd: JointCommand, q: np.ndarray, dq: np.ndarray) -> FilterResult:
        cfg = self.cfg
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            self.trip("watchdog: non-finite joint state")
            q = np.nan_to_num(q)
            dq = np.nan_to_num(dq)
        limited: set[str] = set()
        reason = self.stop_reason
        stopped = reason is not None
        if stopped:
            cmd = self.damped_stop()
        q_lo, q_hi, vmax, tmax = self._q_lo, self._q_hi, self._vmax, self._tmax

        kp = np.clip(cmd.kp_nm_rad, 0.0, self._kp_max)
        kd = np.clip(cmd.kd_nms_rad, 0.0, self._kd_max)
        if np.any(kp != cmd.kp_nm_rad) or np.any(kd != cmd.kd_nms_rad):
            limited.add("gain")

        q_des = np.clip(cmd.q_des_rad, q_lo, q_hi)
        if np.any(q_des != cmd.q_des_rad) and np.any(kp[q_des != cmd.q_des_rad] > 0):
            limited.add("target_position")
        active = kp > 0
        # Rate limit from the previous target where the previous tick was a PD command, else
        # from the measured position (a switch from torque to PD starts where the joint is).
        q_ref = np.clip(q, q_lo, q_hi)
        if self._prev_q_des is not None:
            q_ref = np.where(np.array(self._prev_kp_active), np.array(self._prev_q_des), q_ref)
        q_rated = np.clip(q_des, q_ref - self._step, q_ref + self._step)
        if np.any((q_rated != q_des) & active):
            limited.add("target_rate")
        q_des = np.where(active, q_rated, q_des)

        dq_des = np.clip(cmd.dq_des_rad_s, -vmax, vmax)
        if np.any((dq_des != cmd.dq_des_rad_s) & (kd > 0)):
            limited.add("target_velocity")

        tau_ff = np.asarray(cmd.tau_ff_nm, dtype=float)
        tau = kp * (q_des - q) + kd * (dq_des - dq) + tau_ff
        lo, hi = torque_bounds(cfg, q, dq)
        tau_safe = np.clip(tau, lo, hi)
        changed = tau_safe != tau
        if np.any(changed):
            if np.any(changed & ((tau > tmax) | (tau < -tmax))):
                limited.add("torque")
            if np.any(changed & ((q > q_hi) | (q < q_lo))):
                limited.add("soft_position")
            if np.any(changed & (np.abs(dq) > vmax)):
                limited.add("velocity")
        tau_ff = tau_ff + (tau_safe - tau)
        pure = np.abs(tau_ff) > tmax
        if np.any(pure):
            limited.add("pure_torque")
            kp = np.where(pure, 0.0, kp)
            kd = np.where(pure, 0.0, kd)
            tau_ff = np.where(pure, tau_safe, tau_ff)
        active = kp > 0
        prev_q_des = np.where(active, q_des, q)
        if self.compiled:  # the compiled fast path keeps them as arrays
            self._prev_q_des, self._prev_kp_active = prev_q_des, active
        else:
            self._prev_q_des, self._prev_kp_active = prev_q_des.tolist(), active.tolist()
        out = JointCommand(q_des, dq_des, kp, kd, tau_ff)
        for name in limited:
            self.counts[name] += 1
        return FilterResult(
            out,
            out.torque_at(q, dq),
            tuple(n for n in LIMIT_NAMES if n in limited),
            stopped,
            reason,
        )


def check_kneeling(
    state: RobotState,
    *,
    q_tol_rad: float = 0.15,
    pitch_tol_rad: float = 0.20,
    dq_tol_rad_s: float = 0.5,
) -> tuple[bool, str]:
    """Is the robot resting in the kneeling pose (the state catching starts from)?

    Checks the joints against the kneel keyframe of :mod:`~quadcatch.robot.go1_constants`, the
    trunk's nose-up elevation from the IMU against the keyframe's (≈ 85°), and that it is still.

    Returns:
        ``(ok, message)``: the message names the worst joint or the pitch error when not ok.
    """
    q_ref = kneel_q()
    err = np.abs(np.asarray(state.q_rad, dtype=float) - q_ref)
    if not np.all(np.isfinite(err)):
        return False, "joint positions are not finite"
    worst = int(np.argmax(err))
    if err[worst] > q_tol_rad:
        return False, (
            f"{JOINT_NAMES[worst]} is {err[worst]:.3f} rad from the kneeling pose "
            f"(tolerance {q_tol_rad} rad); put the robot in the kneeling pose first"
        )
    speed = float(np.max(np.abs(state.dq_rad_s)))
    if speed > dq_tol_rad_s:
        return False, f"joints are moving ({speed:.2f} rad/s > {dq_tol_rad_s}); wait until still"
    elev = trunk_elevation_rad(np.asarray(state.imu_quat_wxyz, dtype=float))
    elev_ref = trunk_elevation_rad(np.asarray(KNEEL_TRUNK_QUAT, dtype=float))
    if abs(elev - elev_ref) > pitch_tol_rad:
        return False, (
            f"trunk elevation {math.degrees(elev):.1f}° differs from the kneeling "
            f"{math.degrees(elev_ref):.1f}° by more than {math.degrees(pitch_tol_rad):.1f}°"
        )
    return True, "kneeling"


def trunk_elevation_rad(quat_wxyz: np.ndarray) -> float:
    """Angle of the trunk's x axis above the horizontal [rad] (nose up positive), from the IMU's
    world ← trunk quaternion; yaw-free, so it reads the same on the real IMU."""
    w, x, y, z = np.asarray(quat_wxyz, dtype=float) / max(float(np.linalg.norm(quat_wxyz)), 1e-12)
    r20 = 2.0 * (x * z - w * y)
    return math.asin(max(-1.0, min(1.0, r20)))
