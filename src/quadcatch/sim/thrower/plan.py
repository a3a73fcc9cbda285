"""A throw's plan: the CONTRACT's throw distributions (:class:`ThrowConfig`), the aim presets,
and the release state that reaches the aim at the drawn flight time (:func:`plan_throw`)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import (
    AIM_INSET_M,
    AIM_SCATTER_SIGMA_M,
    FLIGHT_TIME_HALF_WIDTH_S,
    FLIGHT_TIME_S,
    HAND_PHASE_S,
    LOW_AIM_BELOW_SHOULDER_M,
    RELEASE_DISTANCE_M,
    RELEASE_HEIGHT_RANGE_M,
    RELEASE_JITTER_POS_SIGMA_M,
    RELEASE_JITTER_T_SIGMA_S,
    THROW_STYLES,
    X_OFFSET_M,
    ThrowStyle,
)
from quadcatch.errors import ConfigError
from quadcatch.robot.aim import check_aim, check_aim_near
from quadcatch.robot.workspace import WorkspaceLike
from quadcatch.sim.objects import ObjectConfig
from quadcatch.sim.thrower.flight import FlightModel, plane_crossing
from quadcatch.sim.thrower.style import (
    check_throw_style,
    draw_release_attitude,
    style_to_dict,
)

#: shoulder → object centre of the thrower's arm; a long human arm (ASSUMPTION)
ARM_LENGTH_M: float = 0.6


@dataclass(frozen=True)
class ThrowConfig:
    """One throw's distributions (CONTRACT "Throws" defaults, from :mod:`quadcatch.conventions`).

    Attributes:
        object: ``"A"``–``"D"``.
        drag: air drag on the object (MuJoCo's inertia-box fluid model, air).
        release_distance_m: release point along C's x [m].
        release_lateral_m: release point along C's y [m].
        release_height_range_m: release height above the ground, uniform in (lo, hi) [m].
        flight_time_s: mean flight time from release to the aim point [s].
        flight_time_half_width_s: the flight time is uniform in ``flight_time_s ± this`` [s].
        aim_scatter_sigma_m: σ of the target around the aim point, per axis [m].
        release_jitter_t_sigma_s: σ of the release time around ``release_time_s`` [s].
        release_jitter_pos_sigma_m: σ of the release point, per axis [m].
        style: orientation and spin at release (:class:`~quadcatch.conventions.ThrowStyle`;
            :func:`~quadcatch.sim.thrower.style.resolve_throw_style` builds one with overrides).
        release_time_s: nominal release time on the episode clock (before jitter) [s].
        hand_phase_s: the hand carries the object for this long before release [s].
        arm_radius_m: radius of the hand's arc (shoulder → object centre) [m].
        hand_speed_exponent: the hand's speed is ``|v0| (τ / hand_phase_s)^k`` [-].
        follow_through_s: after release the hand decelerates to rest in this time [s].
    """

    object: str = "B"
    drag: bool = True
    release_distance_m: float = RELEASE_DISTANCE_M
    release_lateral_m: float = 0.0
    release_height_range_m: tuple[float, float] = RELEASE_HEIGHT_RANGE_M
    flight_time_s: float = FLIGHT_TIME_S
    flight_time_half_width_s: float = FLIGHT_TIME_HALF_WIDTH_S
    aim_scatter_sigma_m: float = AIM_SCATTER_SIGMA_M
    release_jitter_t_sigma_s: float = RELEASE_JITTER_T_SIGMA_S
    release_jitter_pos_sigma_m: float = RELEASE_JITTER_POS_SIGMA_M
    style: ThrowStyle = THROW_STYLES["lab"]
    release_time_s: float = 0.8
    hand_phase_s: float = HAND_PHASE_S
    arm_radius_m: float = ARM_LENGTH_M
    hand_speed_exponent: float = 3.0
    follow_through_s: float = 0.15

    def __post_init__(self) -> None:
        ObjectConfig(name=self.object)  # unknown object → ConfigError naming the valid ones
        require_positive("ThrowConfig.release_distance_m", self.release_distance_m)
        lo, hi = self.release_height_range_m
        require(
            0 < lo <= hi,
            f"ThrowConfig.release_height_range_m must be (lo, hi) with 0 < lo ≤ hi, got {(lo, hi)}",
        )
        require_positive(
            "ThrowConfig.flight_time_s (a throw needs a positive flight time)", self.flight_time_s
        )
        require_non_negative("ThrowConfig.flight_time_half_width_s", self.flight_time_half_width_s)
        require(
            self.flight_time_half_width_s < self.flight_time_s,
            "ThrowConfig.flight_time_half_width_s must be smaller than flight_time_s so that every "
            f"drawn flight time is positive, got ±{self.flight_time_half_width_s} around "
            f"{self.flight_time_s}",
        )
        for name in (
            "aim_scatter_sigma_m",
            "release_jitter_t_sigma_s",
            "release_jitter_pos_sigma_m",
            "follow_through_s",
        ):
            require_non_negative(f"ThrowConfig.{name}", getattr(self, name))
        require(
            isinstance(self.style, ThrowStyle),
            f"ThrowConfig.style must be a ThrowStyle, got {self.style!r}",
        )
        check_throw_style(self.style)
        require_positive("ThrowConfig.hand_phase_s", self.hand_phase_s)
        require_positive("ThrowConfig.arm_radius_m", self.arm_radius_m)
        require_non_negative("ThrowConfig.hand_speed_exponent", self.hand_speed_exponent)
        require(
            self.release_time_s - self.hand_phase_s - 4 * self.release_jitter_t_sigma_s >= 0,
            "ThrowConfig.release_time_s must leave room for the hand phase (and 4σ of release "
            f"jitter) after t = 0: got release_time_s={self.release_time_s}, "
            f"hand_phase_s={self.hand_phase_s}",
        )

    def exact(self) -> ThrowConfig:
        """The same throw with every random scatter off (no aim scatter, jitter, spin; aligned
        orientation; fixed flight time and release height = the range's midpoint)."""
        lo, hi = self.release_height_range_m
        mid = 0.5 * (lo + hi)
        return dataclasses.replace(
            self,
            flight_time_half_width_s=0.0,
            aim_scatter_sigma_m=0.0,
            release_jitter_t_sigma_s=0.0,
            release_jitter_pos_sigma_m=0.0,
            style=dataclasses.replace(
                self.style,
                random_orientation=False,
                orientation_sigma_deg=0.0,
                spin_axis_random=False,
                backspin_rev_s=0.0,
                spin_sigma_rev_s=(0.0, 0.0, 0.0),
            ),
            release_height_range_m=(mid, mid),
        )


@dataclass(frozen=True)
class ThrowPlan:
    """Everything about one throw, in C and on the episode clock.

    Attributes:
        object: object name.
        aim_name: the preset, or ``"explicit"``.
        aim_C: the aim point [m].
        target_C: aim + scatter: where the object is at ``release_t_s + flight_time_s`` [m].
        flight_time_s: drawn flight time [s].
        release_t_s: release time (on the physics step grid) [s].
        hand_start_t_s: start of the hand phase [s].
        release_pos_C: object centre at release [m].
        release_vel_C: object velocity at release [m/s].
        release_quat_C: object orientation at release, C ← object, (w, x, y, z).
        spin_C_rad_s: angular velocity at release, in C [rad/s].
        style: the throw style the orientation and spin were drawn from (its fields).
        predicted_arrival_C: where the flight model's path crosses ``x = x_offset`` (None if
            it does not) [m].
        predicted_arrival_t_s: when it does [s].
        newton_iterations: free-flight simulations the velocity solve needed after the Jacobian.
        residual_m: |simulated position at ``release_t + T`` − target| after the solve [m].
    """

    object: str
    aim_name: str
    aim_C: np.ndarray
    target_C: np.ndarray
    flight_time_s: float
    release_t_s: float
    hand_start_t_s: float
    release_pos_C: np.ndarray
    release_vel_C: np.ndarray
    release_quat_C: np.ndarray
    spin_C_rad_s: np.ndarray
    style: dict[str, Any]
    predicted_arrival_C: np.ndarray | None
    predicted_arrival_t_s: float | None
    newton_iterations: int
    residual_m: float

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in self.__dict__.items():
            out[k] = v.tolist() if isinstance(v, np.ndarray) else v
        return out


def aim_point(
    workspace: WorkspaceLike, aim: str | Sequence[float] | np.ndarray
) -> tuple[str, np.ndarray]:
    """Resolve an aim into ``(name, p_C)`` (see the module docstring for each preset).

    Args:
        workspace: the robot's workspace in C.
        aim: a preset of :data:`~quadcatch.conventions.AIM_PRESETS`, ``"x,y,z"``, or a 3-vector.

    Raises:
        ConfigError: an unknown preset, a malformed ``"x,y,z"``, or a point further than
            :data:`~quadcatch.conventions.AIM_DISTANCE_MAX_M` from C's origin.
    """
    if not isinstance(aim, str):
        p = np.asarray(aim, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ConfigError(f"an explicit aim must be 3 finite numbers in C, got {aim!r}")
        check_aim_near(p)
        return "explicit", p
    explicit = check_aim(aim)  # a preset, or x,y,z near the robot
    if explicit is not None:
        return "explicit", np.array(explicit)
    center = np.asarray(workspace.nominal_center_C, dtype=float)
    if aim == "center":
        return aim, center.copy()
    b = workspace.bounds
    p = np.asarray(b.catch_point_C, dtype=float).copy()  # (x_offset, centre y, centre z)
    if aim == "low":
        p[2] = float(np.asarray(workspace.shoulder_C, dtype=float)[2]) - LOW_AIM_BELOW_SHOULDER_M
    elif aim == "left":
        p[1] = b.y_range_m[1] - AIM_INSET_M
    elif aim == "right":
        p[1] = b.y_range_m[0] + AIM_INSET_M
    else:  # up
        p[2] = b.z_range_m[1] - AIM_INSET_M
    return aim, p


def plan_throw(
    cfg: ThrowConfig,
    rng: np.random.Generator,
    workspace: WorkspaceLike,
    aim: str | Sequence[float] | np.ndarray = "center",
    *,
    flight: FlightModel,
) -> ThrowPlan:
    """Draw one throw and solve its release velocity (module docstring, steps 1–3).

    Args:
        cfg: the distributions.
        rng: the only source of randomness (draws in a fixed order: same seed, same throw).
        workspace: the robot's workspace (for the aim presets).
        aim: preset name, ``"x,y,z"`` or a 3-vector in C.
        flight: the world's free-flight dynamics (:meth:`FlightModel.from_world`); its object
            must be ``cfg.object``.

    Raises:
        ConfigError: unknown aim/object, non-positive flight time.
    """
    if flight.object_cfg.name != cfg.object or flight.object_cfg.drag != cfg.drag:
        raise ConfigError(
            f"the flight model simulates object {flight.object_cfg.name!r} (drag "
            f"{flight.object_cfg.drag}) but the throw is of {cfg.object!r} (drag {cfg.drag})"
        )
    aim_name, aim_C = aim_point(workspace, aim)
    w = cfg.flight_time_half_width_s
    T = (
        float(rng.uniform(cfg.flight_time_s - w, cfg.flight_time_s + w))
        if w > 0
        else cfg.flight_time_s
    )
    require_positive("flight time", T)
    lo, hi = cfg.release_height_range_m
    h = float(rng.uniform(lo, hi)) if hi > lo else lo
    target = aim_C + cfg.aim_scatter_sigma_m * rng.standard_normal(3)
    dt_jit = cfg.release_jitter_t_sigma_s * float(rng.standard_normal())
    dp_jit = cfg.release_jitter_pos_sigma_m * rng.standard_normal(3)
    quat, spin = draw_release_attitude(cfg.style, flight.object_cfg.spec.size_m, rng)

    grid = flight.release_grid_s
    release_t = round((cfg.release_time_s + dt_jit) / grid) * grid
    release_t = max(release_t, math.ceil(cfg.hand_phase_s / grid) * grid)
    p0 = np.array([cfg.release_distance_m, cfg.release_lateral_m, flight.ground_z_C_m + h]) + dp_jit
    v0, iters, err = flight.solve_velocity(p0, target, T, quat, spin)

    # where the flight model crosses the catch plane (a prediction of arrival_point)
    n = math.ceil(1.5 * T / flight.timestep_s) + 2
    ps, _ = flight.simulate(p0, v0, quat, spin, n)
    ts = release_t + flight.timestep_s * np.arange(n + 1)
    cross = plane_crossing(ts, ps, X_OFFSET_M)
    return ThrowPlan(
        object=cfg.object,
        aim_name=aim_name,
        aim_C=aim_C,
        target_C=target,
        flight_time_s=T,
        release_t_s=float(release_t),
        hand_start_t_s=float(release_t - cfg.hand_phase_s),
        release_pos_C=p0,
        release_vel_C=v0,
        release_quat_C=quat,
        spin_C_rad_s=spin,
        style=style_to_dict(cfg.style),
        predicted_arrival_C=None if cross is None else cross[1],
        predicted_arrival_t_s=None if cross is None else cross[0],
        newton_iterations=iters,
        residual_m=err,
    )
