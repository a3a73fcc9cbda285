"""The lateral half-gap of the front feet around the catch point: open, staged (waiting at the
object's faces, optionally gliding onto them) and closed (a step or a smoothstep), from the
object's measured width when the configuration uses it."""

from __future__ import annotations

from quadcatch.catching.controller.target import TargetState
from quadcatch.catching.controller_config import CatchControllerConfig


class GapSchedule:
    """The feet's half-gap [m] as a function of the episode's :class:`TargetState` and time.

    Args:
        cfg: ``y_opened_m``, ``y_closed_m``, ``open_margin_m``, ``squeeze_depth_m``,
            ``foot_radius_m``, ``close_duration_s`` and the staged close's
            ``stage_clearance_m``, ``stage_glide_m_s``, ``stage_glide_end_s``.
    """

    def __init__(self, cfg: CatchControllerConfig) -> None:
        self.cfg = cfg

    def open_gap_m(self, target: TargetState) -> float:
        """The open feet's half-gap [m]: ``y_opened``; with ``open_margin_m`` and a measured
        half-width, ``half_width + foot radius + margin`` (at most ``y_opened``) — the feet wait
        a margin outside the object's faces, so the close only travels that far."""
        cfg = self.cfg
        if cfg.open_margin_m is None or target.half_width is None:
            return cfg.y_opened_m
        want = target.half_width + cfg.foot_radius_m + cfg.open_margin_m
        return min(cfg.y_opened_m, max(want, cfg.y_closed_m + 1e-3))

    def contact_gap_m(self, target: TargetState) -> float | None:
        """The half-gap at which the feet touch the object's faces [m] (``None``: unknown)."""
        if target.half_width is None:
            return None
        return target.half_width + self.cfg.foot_radius_m

    def closed_gap_m(self, target: TargetState) -> float:
        """The closed feet's half-gap [m]: ``y_closed``; with ``squeeze_depth_m`` and a measured
        width, ``half_width + foot radius − squeeze_depth`` (at least ``y_closed``)."""
        cfg = self.cfg
        contact = self.contact_gap_m(target) if cfg.squeeze_depth_m is not None else None
        if contact is None or cfg.squeeze_depth_m is None:
            return cfg.y_closed_m
        return max(cfg.y_closed_m, contact - cfg.squeeze_depth_m)

    def stage_gap_m(self, target: TargetState, t_s: float | None = None) -> float:
        """The staged close's waiting half-gap [m]: ``half_width + foot radius + clearance``,
        with ``stage_glide_m_s`` plus ``glide · (t_catch − glide_end − t)`` (closing on the
        faces), between the closed gap and the open one."""
        contact = self.contact_gap_m(target)
        clearance = self.cfg.stage_clearance_m
        if contact is None or clearance is None:
            return self.closed_gap_m(target)
        want = contact + clearance
        glide = self.cfg.stage_glide_m_s
        if glide is not None and t_s is not None and target.t_catch is not None:
            want += glide * max(0.0, target.t_catch - self.cfg.stage_glide_end_s - t_s)
        return min(self.open_gap_m(target), max(self.closed_gap_m(target), want))

    def glide_rate_m_s(self, target: TargetState, t_s: float) -> float:
        """|d(stage gap)/dt| [m/s] while the staged gap glides (0 when clamped or off)."""
        glide = self.cfg.stage_glide_m_s
        if glide is None:
            return 0.0
        g = self.stage_gap_m(target, t_s)
        if g >= self.open_gap_m(target) or g <= self.closed_gap_m(target):
            return 0.0
        if target.t_catch is not None and t_s >= target.t_catch - self.cfg.stage_glide_end_s:
            return 0.0
        return glide

    def gap_m(self, target: TargetState, t_s: float) -> float:
        """The desired feet's half-gap at ``t_s`` [m]: :meth:`open_gap_m` while open, the
        stage gap while the staged close waits, then :meth:`closed_gap_m` (a step, the paper's
        rule) or, with ``close_duration_s = T > 0``, a smoothstep from the gap at the close,
        ``y₀ + (y_c − y₀)(3s² − 2s³)``, ``s = (t − t_close)/T``."""
        if not target.closed:
            return self.open_gap_m(target)
        if target.waiting:
            return self.stage_gap_m(target, t_s)
        y_c = self.closed_gap_m(target)
        dur = self.cfg.close_duration_s
        if dur <= 0.0 or target.t_close is None:
            return y_c
        y0 = target.gap_at_close
        s = min(max((t_s - target.t_close) / dur, 0.0), 1.0)
        return y0 + (y_c - y0) * s * s * (3.0 - 2.0 * s)
