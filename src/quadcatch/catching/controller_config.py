"""The catching controller's settings (:class:`CatchControllerConfig`, the paper's law by
default, seed paper Sec. III-D2) and their checks; the law itself is
:mod:`quadcatch.catching.controller`, the named configurations
:mod:`quadcatch.catching.presets`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from quadcatch.config import coerce_kwargs, require, require_non_negative, require_positive
from quadcatch.conventions import (
    KD_CARTESIAN_N_S_M,
    KD_JOINT_N_M_S_RAD,
    KP_CARTESIAN_N_M,
    Y_CLOSED_M,
    Y_OPENED_M,
)
from quadcatch.robot.go1_constants import FOOT_RADIUS_M

#: The closing threshold of the paper's controller (step close, paper gains), found by
#: ``quadcatch tune t-thresh`` on objects A–C in simulation, the seed paper's procedure (Sec.
#: III-D2/IV); the sweep and its command: docs/catching.md, "t_thresh: found the paper's way".
T_THRESH_PAPER_CONTROLLER_S: float = 0.10


@dataclass(frozen=True)
class CatchControllerConfig:
    """Gains and geometry of the catching PD (defaults: seed paper Sec. III-D2).

    Attributes:
        kp_n_m: Cartesian stiffness K_p (scalar × I₃) [N/m].
        kd_n_s_m: Cartesian damping K_d (scalar × I₃) [N s/m].
        kd_joint_nm_s_rad: joint damping K_d,joint (scalar × I₃) [N m s/rad].
        y_opened_m: lateral half-gap of the open feet around the catch point [m].
        y_closed_m: lateral half-gap once closed [m].
        t_thresh_s: close when the time remaining to the catch drops below this [s].
        clip_to_workspace: clip the catch point to the reachable (closed-feet) workspace.
        torque_scale: fraction of the Go1's torque limits the front legs may use (≤ 1).
        trunk_position_from_rear_feet: estimate the trunk position from the rear-foot odometry;
            ``False`` keeps the trunk position of the reset (orientation still from the IMU).
        match_fall_s: with the object's predicted velocity known, the feet's centre falls with
            it over this long before the predicted catch: from rest at ``h = ½ |v_z| T`` above
            the catch point, accelerating uniformly to the object's vertical velocity v_z at
            the catch time, so that feet and box meet with no vertical speed between them and
            the pinch's height stops hanging on the timing (0 = off) [s].
        match_fall_after_s: after the predicted catch the centre goes on falling from v_z and
            decelerates uniformly to rest in this long (the feet give way downwards; 0: stop at
            the catch point) [s].
        delay_compensation_s: close this much earlier than the closing rule says — the robot's
            identified command latency minus the one the rule was tuned with
            (:func:`quadcatch.robot.delay_id.delay_compensation_s`, ``quadcatch calibrate
            delay``; negative: later) [s].
        squeeze_depth_m: with a measured width, the closed feet aim this far inside the
            object's faces — half-gap ``half_width + foot radius − depth`` (at least
            ``y_closed``) instead of ``y_closed`` — so the lateral squeeze is the closed lateral
            stiffness × depth whatever the width, and feet that close early wait as a channel
            just narrower than the object instead of shut [m] (``None``: ``y_closed``).
        stage_clearance_m: the staged close (with a measured width; ``None``: off). When the
            closing rule fires the feet go only to the object's faces — half-gap
            ``half_width + foot radius + clearance`` (negative: that far inside) — and wait
            there; the squeeze to the closed gap starts at the first contact the legs' own state
            shows (:meth:`CatchController.contact_detected`) or ``squeeze_fallback_s`` after
            the predicted arrival, whichever is first. Closing early then costs nothing: the
            feet wait beside the object's path instead of shut across it [m].
        contact_detect_m: a waiting foot that has been within this of its target and is then
            pushed this far outward of it has been touched [m].
        contact_detect_jump_m_s2: a waiting foot whose lateral acceleration jumps outward
            (away from the catch point) by more than this from one tick to the next has been
            touched [m/s²] (the PD's own acceleration changes smoothly; an impact does not).
        squeeze_fallback_s: the staged close squeezes at the predicted arrival + this when no
            contact was seen [s].
        squeeze_after_touch_s: the staged close squeezes this long after the first touch (the
            touch is the object's leading part reaching the waiting feet; its centre follows)
            [s] (``None``: touches are not watched for; the squeeze starts at the fallback).
        stage_glide_m_s: the staged close's feet do not wait still: their half-gap closes on
            the faces at this lateral speed, ``contact + clearance + glide · (t_catch − t)``,
            so that they meet the object gently (a foot closing at 2–3 m/s rebounds off a
            lively box) whenever it comes, and a timing error of Δt is a gap error of only
            glide · Δt [m/s] (``None``: the feet wait at the stage gap).
        stage_glide_end_s: the glide reaches the stage gap this long before the predicted
            arrival and stops there (negative: after it) [s].
        contact_window_s: touches the staged close detects earlier than this before the
            predicted arrival are ignored (the feet settling onto their glide; the object's
            leading part reaches them at most ≈ half its length / speed early) [s] (``None``:
            every touch counts).
        stage_kd_lateral_n_s_m: the lateral (trunk y) damping while the staged feet wait or
            glide, in place of the closed one (``None``: the closed damping) [N s/m].
        approach_deadline_s: with ``approach_speed_m_s``, the open feet's centre glides faster
            when it must: at ``max(approach_speed, d / (t_catch − deadline − t))`` for a
            distance d still to go, at most ``approach_speed_max_m_s`` — it reaches a far catch
            point (a high throw) ``deadline`` before the predicted arrival, and a near one at
            the slow speed as before [s] (``None``: the fixed speed).
        approach_speed_max_m_s: the deadline glide's speed cap [m/s].
        hold_squeeze_n: once the object is held, the squeeze relaxes to a holding force: from
            ``hold_relax_after_s`` after the predicted arrival the feet's lateral (trunk y)
            force is bounded by a bound falling linearly over ``hold_relax_ramp_s`` from
            ``squeeze_force_cap_n`` to this — enough friction to carry the object
            (2 μ F ≫ m g), a fraction of the torque-limited squeeze that stopped it, whose
            winding losses (∝ τ²) dominate the electrical power [N] (``None``: the stopping
            squeeze is held to the end).
        hold_relax_after_s: when the relaxation starts, after the predicted arrival [s].
        hold_relax_ramp_s: how long the bound takes to fall to ``hold_squeeze_n`` [s].
        squeeze_force_cap_n: the bound the relaxation starts from: the lateral force the
            hip-abduction torque limit allows at the closed feet (23.7 N m over ≈ 0.22 m) [N].
        compiled: the per-tick law (trunk pose, the feet's kinematics, the PD with the parts'
            shaping, gravity compensation, clamp) by the compiled kernels
            (:mod:`quadcatch.catching.controller.compiled_law`, numba) — the default since
            issue 33; ``False``: the numpy reference (the same torques to ≈ 1e-13 N m, not the
            same bits).
    """

    kp_n_m: float = KP_CARTESIAN_N_M
    kd_n_s_m: float = KD_CARTESIAN_N_S_M
    kd_joint_nm_s_rad: float = KD_JOINT_N_M_S_RAD
    y_opened_m: float = Y_OPENED_M
    y_closed_m: float = Y_CLOSED_M
    t_thresh_s: float = T_THRESH_PAPER_CONTROLLER_S
    clip_to_workspace: bool = True
    torque_scale: float = 1.0
    trunk_position_from_rear_feet: bool = True
    kp_closed_n_m: tuple[float, float, float] | None = None
    kd_closed_n_s_m: tuple[float, float, float] | None = None
    closed_offset_C_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    close_duration_s: float = 0.0
    follow_s: float = 0.0
    follow_distance_max_m: float = 0.0
    hold_offset_C_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    hold_move_s: float = 0.2
    open_margin_m: float | None = None
    contact_lead_s: float | None = None
    close_dead_time_s: float = 0.010
    close_speed_m_s: float = 2.5
    foot_radius_m: float = FOOT_RADIUS_M
    closed_center_follow: float = 0.0
    approach_speed_m_s: float | None = None
    gravity_compensation: bool = False
    match_fall_s: float = 0.0
    match_fall_after_s: float = 0.0
    delay_compensation_s: float = 0.0
    squeeze_depth_m: float | None = None
    stage_clearance_m: float | None = None
    contact_detect_m: float = 0.003
    contact_detect_jump_m_s2: float = 60.0
    squeeze_fallback_s: float = 0.01
    squeeze_after_touch_s: float | None = 0.0
    stage_glide_m_s: float | None = None
    stage_kd_lateral_n_s_m: float | None = None
    contact_window_s: float | None = None
    stage_glide_end_s: float = 0.0
    approach_deadline_s: float | None = None
    approach_speed_max_m_s: float = 3.0
    hold_squeeze_n: float | None = None
    hold_relax_after_s: float = 0.03
    hold_relax_ramp_s: float = 0.02
    squeeze_force_cap_n: float = 110.0
    compiled: bool = True

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> CatchControllerConfig:
        """The config from a mapping of its fields (lists become tuples); unknown keys and wrong
        types raise :class:`~quadcatch.errors.ConfigError` naming them."""
        return cls(**coerce_kwargs(cls, data))

    def __post_init__(self) -> None:
        self._check_the_papers_law()
        self._check_the_close()
        self._check_the_squeeze_and_hold()

    def _check_the_papers_law(self) -> None:
        """The paper's gains, gaps, threshold, and the closed gains and offsets."""
        require_positive("kp_n_m", self.kp_n_m)
        require_non_negative("kd_n_s_m", self.kd_n_s_m)
        require_non_negative("kd_joint_nm_s_rad", self.kd_joint_nm_s_rad)
        require_non_negative("y_closed_m", self.y_closed_m)
        require(
            self.y_opened_m > self.y_closed_m,
            f"y_opened_m ({self.y_opened_m}) must exceed y_closed_m ({self.y_closed_m})",
        )
        require_positive("t_thresh_s", self.t_thresh_s)
        require(
            0 < self.torque_scale <= 1.0, f"torque_scale must be in (0, 1], got {self.torque_scale}"
        )
        for name, gains, low in (
            ("kp_closed_n_m", self.kp_closed_n_m, 1e-9),
            ("kd_closed_n_s_m", self.kd_closed_n_s_m, 0.0),
        ):
            if gains is None:
                continue
            g = tuple(gains)
            require(
                len(g) == 3 and all(math.isfinite(float(v)) and float(v) >= low for v in g),
                f"{name} must be 3 finite {'positive' if low else 'non-negative'} gains "
                f"(x, y, z of the trunk frame), got {gains!r}",
            )
        off = tuple(self.closed_offset_C_m)
        require(
            len(off) == 3 and all(math.isfinite(float(v)) and abs(float(v)) <= 0.1 for v in off),
            "closed_offset_C_m must be 3 finite numbers within ±0.1 m, got "
            f"{self.closed_offset_C_m!r}",
        )
        hold = tuple(self.hold_offset_C_m)
        require(
            len(hold) == 3 and all(math.isfinite(float(v)) and abs(float(v)) <= 0.15 for v in hold),
            "hold_offset_C_m must be 3 finite numbers within ±0.15 m, got "
            f"{self.hold_offset_C_m!r}",
        )
        require_positive("hold_move_s", self.hold_move_s)

    def _check_the_close(self) -> None:
        """The closing profile, the follow, the measured width's rule, the approach."""
        require_non_negative("close_duration_s", self.close_duration_s)
        require_non_negative("follow_s", self.follow_s)
        require_non_negative("follow_distance_max_m", self.follow_distance_max_m)
        if self.open_margin_m is not None:
            _require_in("open_margin_m", self.open_margin_m, 0.15, "m")
        if self.contact_lead_s is not None:
            _require_within("contact_lead_s", self.contact_lead_s, 0.1, "s")
        require_non_negative("close_dead_time_s", self.close_dead_time_s)
        require_positive("close_speed_m_s", self.close_speed_m_s)
        require_positive("foot_radius_m", self.foot_radius_m)
        if self.approach_speed_m_s is not None:
            require_positive("approach_speed_m_s", self.approach_speed_m_s)
        require(
            0.0 <= self.closed_center_follow <= 1.0,
            f"closed_center_follow must be in [0, 1], got {self.closed_center_follow!r}",
        )
        _require_within("delay_compensation_s", self.delay_compensation_s, 0.1, "s")

    def _check_the_squeeze_and_hold(self) -> None:
        """The squeeze, the staged close, the contact detection, the fall matching, the
        deadline glide and the relaxed hold."""
        if self.squeeze_depth_m is not None:
            require(
                math.isfinite(self.squeeze_depth_m) and 0.0 < self.squeeze_depth_m <= 0.1,
                f"squeeze_depth_m must be in (0, 0.1] m, got {self.squeeze_depth_m!r}",
            )
        if self.stage_clearance_m is not None:
            _require_within("stage_clearance_m", self.stage_clearance_m, 0.05, "m")
        require_positive("contact_detect_m", self.contact_detect_m)
        require_positive("contact_detect_jump_m_s2", self.contact_detect_jump_m_s2)
        _require_within("squeeze_fallback_s", self.squeeze_fallback_s, 0.1, "s")
        if self.squeeze_after_touch_s is not None:
            _require_in("squeeze_after_touch_s", self.squeeze_after_touch_s, 0.05, "s")
        if self.stage_glide_m_s is not None:
            require_positive("stage_glide_m_s", self.stage_glide_m_s)
        _require_within("stage_glide_end_s", self.stage_glide_end_s, 0.1, "s")
        if self.contact_window_s is not None:
            _require_in("contact_window_s", self.contact_window_s, 0.1, "s")
        if self.stage_kd_lateral_n_s_m is not None:
            require_non_negative("stage_kd_lateral_n_s_m", self.stage_kd_lateral_n_s_m)
        for name in ("match_fall_s", "match_fall_after_s"):
            _require_in(name, getattr(self, name), 0.2, "s")
        if self.approach_deadline_s is not None:
            _require_within("approach_deadline_s", self.approach_deadline_s, 0.2, "s")
        require_positive("approach_speed_max_m_s", self.approach_speed_max_m_s)
        if self.hold_squeeze_n is not None:
            require_positive("hold_squeeze_n", self.hold_squeeze_n)
        _require_in("hold_relax_after_s", self.hold_relax_after_s, 1.0, "s")
        require_positive("hold_relax_ramp_s", self.hold_relax_ramp_s)
        require_positive("squeeze_force_cap_n", self.squeeze_force_cap_n)


def _require_within(name: str, value: float, bound: float, unit: str) -> None:
    require(
        math.isfinite(value) and abs(value) <= bound,
        f"{name} must be within ±{bound} {unit}, got {value!r}",
    )


def _require_in(name: str, value: float, high: float, unit: str) -> None:
    require(
        math.isfinite(value) and 0.0 <= value <= high,
        f"{name} must be in [0, {high}] {unit}, got {value!r}",
    )
