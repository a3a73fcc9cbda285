"""Where the feet's centre goes: the open feet's glide towards each new catch point, the closed
centre (offset, give-way along the object's velocity, the move of the held object) and the
fall matched to the object's vertical speed. Each is off in the paper's configuration."""

from __future__ import annotations

import math

import numpy as np

from quadcatch.catching.controller.target import TargetState
from quadcatch.catching.controller_config import CatchControllerConfig


class ApproachGlide:
    """The open feet's centre set-point moving towards the catch point at most
    ``approach_speed_m_s`` (with ``approach_deadline_s``: faster when it must arrive
    ``deadline`` before the predicted catch, at most ``approach_speed_max_m_s``) — the feet
    glide to each new target instead of jumping at it with the stiff gains (power).

    Args:
        cfg: ``approach_speed_m_s`` (not ``None``), ``approach_deadline_s``,
            ``approach_speed_max_m_s``.
    """

    def __init__(self, cfg: CatchControllerConfig) -> None:
        if cfg.approach_speed_m_s is None:
            raise ValueError("ApproachGlide needs cfg.approach_speed_m_s (None means no glide)")
        self.cfg = cfg
        self.speed_m_s: float = cfg.approach_speed_m_s
        self.cmd_center_C = np.zeros(3)
        self._t_prev: float | None = None

    def reset(self, center_C: np.ndarray) -> None:
        """Start from ``center_C`` [m, C] (the waiting pose's centre)."""
        self.cmd_center_C = center_C.copy()
        self._t_prev = None

    def centre(self, target: TargetState, t_s: float) -> np.ndarray:
        """The set-point at ``t_s`` [m, C]: ``m + min(1, v dt/‖c − m‖)(c − m)`` for the
        catch point ``c``, the previous set-point ``m`` and the tick ``dt``."""
        dt = 0.0 if self._t_prev is None else max(0.0, t_s - self._t_prev)
        self._t_prev = t_s
        # in floats, the operations of ‖c − m‖ (np.linalg.norm: √(x·x)) and c + k (c − m)
        (c0, c1, c2), (m0, m1, m2) = target.center_C.tolist(), self.cmd_center_C.tolist()
        s0, s1, s2 = c0 - m0, c1 - m1, c2 - m2
        n = math.sqrt((s0 * s0 + s1 * s1) + s2 * s2)
        v = self.speed_m_s
        deadline = self.cfg.approach_deadline_s
        if deadline is not None and target.t_catch is not None:
            v = self.deadline_speed_m_s(target.t_catch - deadline - t_s, v, n)
        if n > v * dt and n > 0.0:
            k = v * dt / n
            s0, s1, s2 = s0 * k, s1 * k, s2 * k
        self.cmd_center_C = np.array([m0 + s0, m1 + s1, m2 + s2])
        return self.cmd_center_C

    def deadline_speed_m_s(self, left_s: float, v_min: float, d: float) -> float:
        """The deadline glide's speed: the distance ``d`` still to go [m] over the time
        ``left_s`` left before ``t_catch − deadline`` [s], between ``v_min`` and
        ``approach_speed_max_m_s`` (the cap once that time is gone)."""
        v_max = self.cfg.approach_speed_max_m_s
        if left_s <= 0.0:
            return max(v_min, v_max) if d > 0.0 else v_min
        return min(max(v_min, d / left_s), max(v_min, v_max))


class ClosedCentre:
    """The closed feet's centre: the catch point frozen at the close plus
    ``closed_offset_C_m``; with ``follow_s = T > 0`` and a predicted velocity ``v``, from the
    predicted arrival on a give-way ``v (τ − τ²/(2T))`` (decelerating to rest at ``τ = T``),
    at most ``follow_distance_max_m`` long; with ``hold_offset_C_m``, a smoothstep move of the
    held object over ``hold_move_s`` after the arrival.

    Args:
        cfg: the fields named above.
    """

    def __init__(self, cfg: CatchControllerConfig) -> None:
        self.cfg = cfg
        self._hold_offset = np.asarray(cfg.hold_offset_C_m, dtype=float)
        self._has_hold = bool(np.any(self._hold_offset != 0.0))

    def centre(self, target: TargetState, t_s: float) -> np.ndarray:
        """The point the feet are placed around at ``t_s`` [m, C] (the catch point while
        open)."""
        if not target.closed or target.center_closed_C is None:
            return target.center_C
        c = target.center_closed_C
        T = self.cfg.follow_s
        if T > 0.0 and target.velocity_C is not None and target.t_catch is not None:
            tau = min(max(t_s - target.t_catch, 0.0), T)
            if tau > 0.0:
                d = target.velocity_C * (tau - tau * tau / (2.0 * T))
                n = float(np.linalg.norm(d))
                dmax = self.cfg.follow_distance_max_m
                if n > dmax:
                    d = d * (dmax / n) if n > 0 else d
                c = c + d
        if self._has_hold and target.t_catch is not None:
            s = min(max((t_s - target.t_catch) / self.cfg.hold_move_s, 0.0), 1.0)
            if s > 0.0:
                c = c + self._hold_offset * (s * s * (3.0 - 2.0 * s))
        return c


class FallMatch:
    """The feet's centre falling with the object around the catch (``match_fall_s`` = T > 0):
    with τ = t − t_catch, v the predicted v_z at the catch and ``match_fall_after_s`` = T_a,

    * τ ≤ −T: h = −v T / 2 (at rest, above the catch point for a falling object);
    * −T < τ ≤ 0: h + v (τ + T)² / (2 T) — uniform acceleration from rest to v;
    * 0 < τ ≤ T_a: v (τ − τ² / (2 T_a)) — uniform deceleration to rest (T_a = 0: the centre
      stops at the catch point); afterwards the end value.

    Args:
        cfg: ``match_fall_s``, ``match_fall_after_s``.
    """

    def __init__(self, cfg: CatchControllerConfig) -> None:
        self.cfg = cfg

    def offset(self, target: TargetState, t_s: float) -> tuple[float, float]:
        """(vertical offset [m], its rate [m/s]) of the centre from the catch point at ``t_s``;
        (0, 0) when off, before a target, or without a predicted velocity."""
        T = self.cfg.match_fall_s
        if T <= 0.0 or target.t_catch is None or target.velocity_C is None:
            return 0.0, 0.0
        v = float(target.velocity_C[2])
        tau = t_s - target.t_catch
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
