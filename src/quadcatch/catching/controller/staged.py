"""The staged close: when the closing rule fires the feet go only to the object's faces (or
glide onto them) and wait; the squeeze starts at the first touch the legs' own state shows, or
at a fallback after the predicted arrival. Closing early then costs nothing."""

from __future__ import annotations

import numpy as np

from quadcatch.catching.controller.gaps import GapSchedule
from quadcatch.catching.controller.layout import LATERAL_SIGN
from quadcatch.catching.controller.target import FeetState, TargetState
from quadcatch.catching.controller_config import CatchControllerConfig
from quadcatch.robot.go1_constants import FRONT_LEGS


class StagedClose:
    """Touch detection and the squeeze's start for the staged close (``stage_clearance_m``).

    Args:
        cfg: ``stage_clearance_m`` (not ``None``), ``contact_detect_m``,
            ``contact_detect_jump_m_s2``, ``squeeze_fallback_s``, ``squeeze_after_touch_s``,
            ``contact_window_s``, ``stage_kd_lateral_n_s_m``.
        gaps: the gap schedule (the glide's rate, the gap once squeezing).
        kd_closed: the closed damping (scalar or per axis) the waiting feet's lateral damping
            replaces one axis of [N s/m].
    """

    def __init__(
        self, cfg: CatchControllerConfig, gaps: GapSchedule, kd_closed: float | np.ndarray
    ) -> None:
        if cfg.stage_clearance_m is None:
            raise ValueError("StagedClose needs cfg.stage_clearance_m (None means no stage)")
        self.cfg = cfg
        self.gaps = gaps
        #: the waiting feet's damping [N s/m] (``None``: the closed damping)
        self.kd_waiting: np.ndarray | None = None
        if cfg.stage_kd_lateral_n_s_m is not None:
            self.kd_waiting = np.broadcast_to(np.asarray(kd_closed, float), (3,)).copy()
            self.kd_waiting[1] = float(cfg.stage_kd_lateral_n_s_m)
        self.reset()

    def reset(self) -> None:
        """Forget the episode's touches."""
        self._armed = [False, False]  # per foot (FR, FL): has been within contact_detect_m
        self._gliding = [False, False]  # per foot: has moved inward at the glide speed
        self._lateral_prev: tuple[float, list[float], list[float] | None] | None = None
        #: when the waiting feet were first touched [s] (``None``: not yet)
        self.t_touch_s: float | None = None

    def waits(self, target: TargetState) -> bool:
        """Whether a close now waits at the faces: it needs a measured width."""
        return target.half_width is not None

    def squeeze_on_touch(
        self, target: TargetState, t_s: float, center_C: np.ndarray, gap_m: float, feet: FeetState
    ) -> float:
        """One tick while the feet wait: note the first touch (:meth:`contact_detected`), start
        the squeeze ``squeeze_after_touch_s`` after it or at the predicted arrival +
        ``squeeze_fallback_s``; returns the half-gap to command now [m] (arguments as
        :meth:`contact_detected`'s)."""
        cfg = self.cfg
        t_catch = target.t_catch
        late = t_catch is not None and t_s >= t_catch + cfg.squeeze_fallback_s
        window = cfg.contact_window_s
        early = window is not None and t_catch is not None and t_s < t_catch - window
        after = cfg.squeeze_after_touch_s
        if (
            after is not None
            and self.t_touch_s is None
            and self.contact_detected(target, t_s, center_C, gap_m, feet)
            and not early
        ):
            self.t_touch_s = t_s
        touched = after is not None and self.t_touch_s is not None and t_s >= self.t_touch_s + after
        if not (late or touched):
            return gap_m
        target.waiting = False
        target.t_squeeze = t_s
        return self.gaps.gap_m(target, t_s)

    def contact_detected(
        self, target: TargetState, t_s: float, center_C: np.ndarray, gap_m: float, feet: FeetState
    ) -> bool:
        """Whether a waiting foot has been touched, from the legs' own state (call once a tick):
        its lateral acceleration in C jumping outward by more than ``contact_detect_jump_m_s2``
        between two ticks (an impact; the PD's own acceleration changes smoothly), its lateral
        position more than ``contact_detect_m`` outward of its target ``c_y ± gap`` after it
        had come within that of it (a slow push), or a gliding foot slowing to under half the
        glide speed.

        Args:
            target: the episode's target (the glide's timing).
            t_s: the tick's time [s].
            center_C: the feet's centre [m, C]; gap_m: their target half-gap [m].
            feet: the front feet's positions and velocities in the trunk frame, the trunk's pose.
        """
        cfg = self.cfg
        P, V, R_C_trunk, p_C_trunk = feet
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
        glide = self.gaps.glide_rate_m_s(target, t_s)
        for i, leg in enumerate(FRONT_LEGS):
            sign = LATERAL_SIGN[leg]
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
