"""What one episode records tick by tick (:class:`EpisodeTrace`) and what it reports
(:class:`EpisodeResult`): the success rule anchored on the true arrival, the failure's reason,
the target's errors and the power."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quadcatch import jsonio
from quadcatch.catching.controller import CatchController
from quadcatch.catching.pipeline import CatchPipeline
from quadcatch.robot.interface import RobotState
from quadcatch.sim.episode_config import (
    DROPPED_MIN_HELD_TICKS,
    HELD_FRACTION_MIN,
    OUT_OF_REACH_CLIP_M,
    TIMING_TOLERANCE_S,
    EpisodeConfig,
)
from quadcatch.sim.power import summarize_power
from quadcatch.sim.thrower import ThrowPlan
from quadcatch.sim.world import World


@dataclass(frozen=True)
class EpisodeResult:
    """What happened in one episode (see the module docstring for success and reasons).

    Every time is on the episode clock [s]; every position in C [m].
    """

    seed: int
    success: bool
    reason: str | None
    method: str
    predictor: str
    object_name: str
    aim: str
    perception: str
    t_thresh_s: float
    mean_power_w: float | None
    mean_power_mech_w: float | None
    mean_power_elec_w: float | None
    power_elec_range_w: tuple[float, float] | None
    power_window_coverage: float
    target_err_at_close_m: float | None
    target_path_dist_m: float | None
    target_time_err_s: float | None
    clip_distance_m: float | None
    t_close_s: float | None
    t_catch_s: float | None
    t_arrival_s: float | None
    arrival_point_C_m: list[float] | None
    target_at_close_C_m: list[float] | None
    first_capture_t_s: float | None
    first_target_t_s: float | None
    first_held_t_s: float | None
    catch_position_C_m: list[float] | None
    final_position_C_m: list[float]
    held_fraction: float | None
    n_frames: int
    n_used: int
    release_t_s: float
    throw: dict[str, Any]
    timings: dict[str, float]
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able (no NaN: missing values are ``None``)."""
        out: dict[str, Any] = {}
        for k, v in self.__dict__.items():
            out[k] = finite_json(v)
        return out


def behaviour(result: Mapping[str, Any]) -> dict[str, Any]:
    """A result's dict (:meth:`EpisodeResult.to_dict`, a campaign record's ``result``) without
    what measures the machine — the wall-clock ``timings`` — or names the tick path that ran —
    ``extra["tick_path"]``, the same bits either way: what must not change between two trees or
    two paths on the same seed."""
    out = {k: v for k, v in result.items() if k != "timings"}
    extra = out.get("extra")
    if isinstance(extra, dict) and "tick_path" in extra:
        out["extra"] = {k: v for k, v in extra.items() if k != "tick_path"}
    return out


def finite_json(v: Any) -> Any:
    return jsonio.plain(v, nonfinite_to_none=True)


def _closest_on_path(ts: np.ndarray, ps: np.ndarray, p: np.ndarray) -> tuple[float, float]:
    """(time, distance) of the path sample closest to ``p``."""
    d = np.linalg.norm(ps - p, axis=1)
    i = int(np.argmin(d))
    return float(ts[i]), float(d[i])


def standup_failed(
    cfg: EpisodeConfig, seed: int, standup: dict[str, Any], wall_s: float
) -> EpisodeResult:
    return EpisodeResult(
        seed=int(seed), success=False, reason="standup_failed", method=cfg.method,
        predictor=cfg.predictor, object_name=cfg.object_name, aim=cfg.aim,
        perception=cfg.perception, t_thresh_s=cfg.t_thresh_value_s, mean_power_w=None,
        mean_power_mech_w=None, mean_power_elec_w=None, power_elec_range_w=None,
        power_window_coverage=0.0, target_err_at_close_m=None, target_path_dist_m=None,
        target_time_err_s=None, clip_distance_m=None, t_close_s=None, t_catch_s=None,
        t_arrival_s=None, arrival_point_C_m=None, target_at_close_C_m=None,
        first_capture_t_s=None, first_target_t_s=None, first_held_t_s=None,
        catch_position_C_m=None, final_position_C_m=[math.nan] * 3, held_fraction=None,
        n_frames=0, n_used=0, release_t_s=math.nan, throw={},
        timings={"wall_s": wall_s}, extra={"standup": standup},
    )  # fmt: skip


@dataclass
class TruePath:
    """The object's contact-free true path after release and where it crosses the catch plane."""

    ts: np.ndarray
    ps: np.ndarray
    t_arrival_s: float
    arrival_point: np.ndarray | None


class EpisodeTrace:
    """What the run loop records, tick by tick, for the result: the joints' torques and speeds
    (power), whether the object is held, and the first times of the events the outcome and its
    reason are judged from."""

    def __init__(self, n_max: int) -> None:
        self.t = np.empty(n_max)
        self.tau = np.empty((n_max, 12))
        self.dq = np.empty((n_max, 12))
        self.held = np.zeros(n_max, dtype=bool)
        self.n = 0
        self.first_capture: float | None = None
        self.first_front_contact: float | None = None
        self.max_penetration = 0.0
        self.robot_contact_before_close = False
        self.floor_contact = False
        self.t_floor: float | None = None
        self.run = 0
        self.max_run = 0
        self.first_held: float | None = None
        self.catch_pos: np.ndarray | None = None
        self.ctl_s = self.cmd_s = self.step_s = 0.0

    def record(
        self,
        t: float,
        state: RobotState,
        touching: tuple[bool, bool, bool, bool, float],
        released: bool,
        closed: bool,
        object_C: Callable[[], np.ndarray],
    ) -> None:
        """One tick: ``touching`` = (left foot, right foot, floor, body, deepest penetration)."""
        n = self.n
        self.t[n] = t
        self.tau[n] = state.tau_nm
        self.dq[n] = state.dq_rad_s
        left, right, floor, body, depth = touching
        if released:
            self.max_penetration = max(self.max_penetration, depth)
            if floor and not self.floor_contact:
                self.floor_contact, self.t_floor = True, t
            if (left or right) and self.first_front_contact is None:
                self.first_front_contact = t
            if (left or right or body) and not closed:
                self.robot_contact_before_close = True
        held = left and right and not floor
        self.held[n] = held
        if held:
            self.run += 1
            self.max_run = max(self.max_run, self.run)
            if self.first_held is None and closed:
                self.first_held = t
                self.catch_pos = object_C().copy()
        else:
            self.run = 0
        self.n = n + 1


def build_result(
    cfg: EpisodeConfig,
    seed: int,
    plan: ThrowPlan,
    pipeline: CatchPipeline,
    world: World,
    path: TruePath,
    trace: EpisodeTrace,
    final_pos: np.ndarray,
    wall_s: float,
) -> EpisodeResult:
    """The :class:`EpisodeResult` of a finished run: success by the rule anchored on the true
    arrival (:func:`hold_verdict`), the failure's reason, the target's errors, the power."""
    ctl = pipeline.controller
    n_ticks = trace.n
    t, tau, dq = trace.t[:n_ticks], trace.tau[:n_ticks], trace.dq[:n_ticks]
    t_arrival, arrival_point = path.t_arrival_s, path.arrival_point
    first_capture, first_held, catch_pos = trace.first_capture, trace.first_held, trace.catch_pos
    closed = ctl.closed and ctl.t_close_s is not None
    t_close = ctl.t_close_s if closed else None
    target = ctl.center_C_m if closed else None
    v = _Verdict.judge(cfg, ctl, trace, path, target)
    reason: str | None = None
    if not v.success:
        reason = _reason(
            closed, ctl, world, path.ts, path.ps, target, trace.first_front_contact,
            trace.robot_contact_before_close, trace.max_run,
        )  # fmt: skip
    power = None
    try:
        power = summarize_power(t, tau, dq, t_arrival, dt_s=world.cfg.control_dt_s)
    except ValueError:
        power = None
    n_used = sum(1 for o in pipeline.outcomes if o.used)
    return EpisodeResult(
        seed=int(seed),
        success=v.success,
        reason=reason,
        method=cfg.method,
        predictor=cfg.predictor,
        object_name=cfg.object_name,
        aim=cfg.aim,
        perception=cfg.perception,
        t_thresh_s=cfg.t_thresh_value_s,
        mean_power_w=None if power is None else power.mean_power_mech_w,
        mean_power_mech_w=None if power is None else power.mean_power_mech_w,
        mean_power_elec_w=None if power is None else power.mean_power_elec_w,
        power_elec_range_w=None if power is None else power.elec_range_w,
        power_window_coverage=0.0 if power is None else power.coverage,
        target_err_at_close_m=v.err,
        target_path_dist_m=v.path_dist,
        target_time_err_s=v.time_err,
        clip_distance_m=ctl.clip_distance_m if closed else None,
        t_close_s=t_close,
        t_catch_s=ctl.t_catch_s if closed else None,
        t_arrival_s=t_arrival,
        arrival_point_C_m=None if arrival_point is None else arrival_point.tolist(),
        target_at_close_C_m=None if target is None else target.tolist(),
        first_capture_t_s=first_capture,
        first_target_t_s=pipeline.first_target_t_s,
        first_held_t_s=first_held,
        catch_position_C_m=None if catch_pos is None else catch_pos.tolist(),
        final_position_C_m=final_pos.tolist(),
        held_fraction=v.held_fraction,
        n_frames=len(pipeline.outcomes),
        n_used=n_used,
        release_t_s=plan.release_t_s,
        throw=_throw_record(plan),
        timings=_timings(trace, world, wall_s),
    )


@dataclass(frozen=True)
class _Verdict:
    """Success by the hold rule and the target's errors against the true path (``None`` when
    the feet never closed)."""

    success: bool = False
    held_fraction: float | None = None
    err: float | None = None
    path_dist: float | None = None
    time_err: float | None = None

    @classmethod
    def judge(
        cls,
        cfg: EpisodeConfig,
        ctl: CatchController,
        trace: EpisodeTrace,
        path: TruePath,
        target: np.ndarray | None,
    ) -> _Verdict:
        """The verdict of a run whose feet closed around ``target`` [m, C] (else the default)."""
        if target is None or ctl.t_close_s is None:
            return cls()
        n_ticks = trace.n
        t, held = trace.t[:n_ticks], trace.held[:n_ticks]
        floor = trace.floor_contact and trace.t_floor is not None
        success, held_fraction = hold_verdict(
            t, held, path.t_arrival_s, cfg.hold_s, floor, trace.t_floor
        )
        ts_true, ps_true = path.ts, path.ps
        t_catch = ctl.t_catch_s
        err = None
        if t_catch is not None:
            p_true = np.array([np.interp(t_catch, ts_true, ps_true[:, i]) for i in range(3)])
            err = float(np.linalg.norm(p_true - target))
        t_near, path_dist = _closest_on_path(ts_true, ps_true, target)
        time_err = None if t_catch is None else float(t_catch - t_near)
        return cls(success, held_fraction, err, path_dist, time_err)


def _throw_record(plan: ThrowPlan) -> dict[str, Any]:
    """The throw as the result records it (C frame)."""
    return {
        "aim_C": plan.aim_C.tolist(),
        "target_C": plan.target_C.tolist(),
        "flight_time_s": plan.flight_time_s,
        "release_pos_C": plan.release_pos_C.tolist(),
        "release_vel_C": plan.release_vel_C.tolist(),
        "spin_C_rad_s": plan.spin_C_rad_s.tolist(),
        "release_quat_C": plan.release_quat_C.tolist(),
        "style": plan.style,
    }


def _timings(trace: EpisodeTrace, world: World, wall_s: float) -> dict[str, float]:
    """Wall and simulated time, ticks, and the per-tick split (pipeline, command, physics) [µs]."""
    n_ticks = trace.n
    t = trace.t[:n_ticks]
    return {
        "wall_s": wall_s,
        "sim_s": float(t[-1] + world.cfg.control_dt_s) if len(t) else 0.0,
        "ticks": float(n_ticks),
        "pipeline_us_per_tick": 1e6 * trace.ctl_s / max(n_ticks, 1),
        "command_us_per_tick": 1e6 * trace.cmd_s / max(n_ticks, 1),
        "physics_us_per_tick": 1e6 * trace.step_s / max(n_ticks, 1),
    }


def hold_verdict(
    t: np.ndarray,
    held: np.ndarray,
    t_arrival_s: float,
    hold_s: float,
    floor_contact: bool,
    t_floor_s: float | None,
) -> tuple[bool, float]:
    """(held long enough, held fraction) by the success rule, anchored on the true arrival
    (module docstring): no floor contact until ``t_arrival + hold_s``, held at that tick and in
    ≥ :data:`HELD_FRACTION_MIN` of the ticks from ``t_arrival + 0.5 s`` to it. Whatever the
    controller did — when it closed — does not move the window. ``t``: tick times [s];
    ``held``: whether the object was held at each tick."""
    t_hold = t_arrival_s + hold_s
    w = (t >= t_arrival_s + 0.5 - 1e-9) & (t <= t_hold + 1e-9)
    held_fraction = float(np.mean(held[w])) if np.any(w) else 0.0
    long_enough = bool(t.size and t[-1] >= t_hold - 2e-3)
    floor_in_window = floor_contact and t_floor_s is not None and t_floor_s <= t_hold
    # held at the end of the hold window (what happens after t_arrival + hold_s does not count)
    in_win = np.nonzero(t <= t_hold + 1e-9)[0]
    held_at_end = bool(held[in_win[-1]]) if in_win.size else False
    ok = long_enough and not floor_in_window and held_fraction >= HELD_FRACTION_MIN and held_at_end
    return bool(ok), held_fraction


def _reason(
    closed: bool,
    ctl: CatchController,
    world: World,
    ts_true: np.ndarray,
    ps_true: np.ndarray,
    target: np.ndarray | None,
    first_front_contact: float | None,
    robot_contact_before_close: bool,
    max_run: int,
) -> str:
    if not closed or target is None:
        return "never_closed"
    inside = world.workspace.reachable_many(ps_true[::5], True)
    if ctl.clip_distance_m > OUT_OF_REACH_CLIP_M or not bool(np.any(inside)):
        return "out_of_reach"
    if max_run >= DROPPED_MIN_HELD_TICKS:
        return "dropped"
    t_near, _ = _closest_on_path(ts_true, ps_true, target)
    if ctl.t_close_s is not None and ctl.t_close_s > t_near:
        return "closed_too_late"
    if robot_contact_before_close:
        return "knocked_away"
    if first_front_contact is not None and first_front_contact < t_near - TIMING_TOLERANCE_S:
        return "closed_too_early"
    if first_front_contact is None or first_front_contact > t_near + TIMING_TOLERANCE_S:
        return "closed_too_late"
    return "knocked_away"
