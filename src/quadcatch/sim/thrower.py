"""The thrower: aims from the robot's workspace, a drag-aware release velocity, the hand phase.

A throw (CONTRACT "Throws") is planned in the catch frame C and then played in the world:

1. **Aim** — :func:`aim_point` turns a preset into a point in C from the robot's
   :class:`~quadcatch.robot.workspace.Workspace` (never typed in): ``center`` = the nominal centre
   between the front feet; ``low`` = :data:`~quadcatch.conventions.LOW_AIM_BELOW_SHOULDER_M`
   below the shoulder on the catch plane ``x = x_offset``; ``left`` / ``right`` / ``up`` =
   :data:`~quadcatch.conventions.AIM_INSET_M` inside the closed-feet workspace on the catch plane
   (``workspace.bounds``: the reachable y and z intervals through the catch-plane point at the
   nominal centre's height); or an explicit ``"x,y,z"``.
2. **Draws** (:func:`plan_throw`, one :class:`numpy.random.Generator`, fixed order): flight time
   ``T ~ U(T0 − w, T0 + w)``; release height above the ground ``~ U(h_lo, h_hi)``; the target =
   aim + N(0, σ_aim²) per axis; release jitter N(0, σ_t²) on the nominal release time and
   N(0, σ_p²) per axis on the release point; spin rate N(0, σ_ω²) about a uniformly random axis;
   a uniformly random orientation of the object in the hand.
3. **Release velocity** — the velocity that takes the object from the actual release point to the
   target in exactly ``T`` *with air drag and the drawn spin*: Newton's method (chord variant,
   finite-difference Jacobian) on a free-flight simulation of the same object in MuJoCo with the
   world's timestep, integrator and gravity (:class:`FlightModel`), started from the no-drag
   ballistic guess ``v0 = (p_target − p0 − ½ g T²) / T`` (Eq. (8)–(10) of the seed paper solved
   for v0). With scatter off the simulated object is on the aim point at ``release_t + T`` to
   numerical precision; the jitter moves the release, never the arrival statistics, so arrivals
   scatter by σ_aim around the aim (drag with spin changes them by ≲ 1 mm, see the docs).
4. **Hand phase** (:class:`Thrower`) — for ``hand_phase_s`` before release a kinematic hand (the
   scene's mocap bodies) carries the object along a circular arc of radius ``arm_radius_m``
   (an underarm swing about the shoulder) whose tangent at release is the release velocity, with
   speed ``|v0| (τ / T_h)^k``; it gives the throw-start detector a slow, non-ballistic motion to
   reject. At ``release_t`` the object's free joint receives the planned position, orientation,
   velocity and spin; the hand follows through and stops.

``arrival_point`` is where the object's true (simulated) path crosses the catch plane
``x = conventions.X_OFFSET_M`` after release.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Final, Protocol

import mujoco
import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import (
    AIM_INSET_M,
    AIM_PRESETS,
    AIM_SCATTER_SIGMA_M,
    FLIGHT_TIME_HALF_WIDTH_S,
    FLIGHT_TIME_S,
    GRAVITY_M_S2,
    HAND_PHASE_S,
    LOW_AIM_BELOW_SHOULDER_M,
    RELEASE_DISTANCE_M,
    RELEASE_HEIGHT_RANGE_M,
    RELEASE_JITTER_POS_SIGMA_M,
    RELEASE_JITTER_T_SIGMA_S,
    SIM_DT_S,
    SPIN_SIGMA_REV_S,
    X_OFFSET_M,
)
from quadcatch.errors import ConfigError, ModelError
from quadcatch.sim.objects import OBJECT_BODY, OBJECT_JOINT, ObjectConfig, object_only_spec

_NEWTON_TOL_M: Final[float] = 1e-9
_NEWTON_MAX_ITER: Final[int] = 30
_FD_STEP_M_S: Final[float] = 1e-4

# Names of the thrower's kinematic bodies (added by quadcatch.sim.scene.add_scene)
HAND_BODY: Final[str] = "thrower_hand"
ARM_BODY: Final[str] = "thrower_arm"
PERSON_BODY: Final[str] = "thrower_person"
ARM_LENGTH_M: Final[float] = 0.6  # shoulder → object centre; a long human arm (ASSUMPTION)


class BoundsLike(Protocol):
    """What the aims need from :class:`quadcatch.robot.workspace.WorkspaceBounds`."""

    @property
    def catch_point_C(self) -> np.ndarray: ...

    @property
    def y_range_m(self) -> tuple[float, float]: ...

    @property
    def z_range_m(self) -> tuple[float, float]: ...


class WorkspaceLike(Protocol):
    """What the aims need from :class:`quadcatch.robot.workspace.Workspace`."""

    @property
    def nominal_center_C(self) -> np.ndarray: ...

    @property
    def shoulder_C(self) -> np.ndarray: ...

    @property
    def bounds(self) -> BoundsLike: ...


# --------------------------------------------------------------------------------------------
# Configuration and plan
# --------------------------------------------------------------------------------------------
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
        spin_sigma_rev_s: σ of the spin rate about a uniformly random axis [rev/s].
        random_orientation: the object sits in the hand in a uniformly random orientation
            (False: aligned with C).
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
    spin_sigma_rev_s: float = SPIN_SIGMA_REV_S
    random_orientation: bool = True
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
            "spin_sigma_rev_s",
            "follow_through_s",
        ):
            require_non_negative(f"ThrowConfig.{name}", getattr(self, name))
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
        """The same throw with every random scatter off (no aim scatter, jitter, spin, random
        orientation, fixed flight time and release height = the range's midpoint)."""
        lo, hi = self.release_height_range_m
        mid = 0.5 * (lo + hi)
        return dataclasses.replace(
            self,
            flight_time_half_width_s=0.0,
            aim_scatter_sigma_m=0.0,
            release_jitter_t_sigma_s=0.0,
            release_jitter_pos_sigma_m=0.0,
            spin_sigma_rev_s=0.0,
            random_orientation=False,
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
    predicted_arrival_C: np.ndarray | None
    predicted_arrival_t_s: float | None
    newton_iterations: int
    residual_m: float

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in self.__dict__.items():
            out[k] = v.tolist() if isinstance(v, np.ndarray) else v
        return out


# --------------------------------------------------------------------------------------------
# Aims
# --------------------------------------------------------------------------------------------
def aim_point(
    workspace: WorkspaceLike, aim: str | Sequence[float] | np.ndarray
) -> tuple[str, np.ndarray]:
    """Resolve an aim into ``(name, p_C)`` (see the module docstring for each preset).

    Args:
        workspace: the robot's workspace in C.
        aim: a preset of :data:`~quadcatch.conventions.AIM_PRESETS`, ``"x,y,z"``, or a 3-vector.

    Raises:
        ConfigError: an unknown preset or a malformed ``"x,y,z"``.
    """
    if not isinstance(aim, str):
        p = np.asarray(aim, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ConfigError(f"an explicit aim must be 3 finite numbers in C, got {aim!r}")
        return "explicit", p
    if "," in aim:
        parts = aim.split(",")
        try:
            p = np.array([float(s) for s in parts])
        except ValueError:
            p = np.zeros(0)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ConfigError(f"an explicit aim must be 'x,y,z' (metres in C), got {aim!r}")
        return "explicit", p
    if aim not in AIM_PRESETS:
        raise ConfigError(
            f"unknown aim preset {aim!r}; choose one of {', '.join(AIM_PRESETS)} "
            "or give 'x,y,z' in C"
        )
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


# --------------------------------------------------------------------------------------------
# Free flight
# --------------------------------------------------------------------------------------------
@dataclass
class FlightModel:
    """The object in free flight on the world's dynamics, for shooting and prediction.

    The catch frame C differs from the world frame by a translation and a yaw at most (both
    have z against gravity), under which free flight with MuJoCo's fluid model is invariant, so
    the flight is simulated directly in C.

    Attributes:
        object_cfg: the object (name, drag, contact).
        timestep_s: the world's physics timestep [s].
        integrator: the world's MuJoCo integrator (``mjtIntegrator`` value).
        gravity_m_s2: the world's gravity vector [m/s²].
        ground_z_C_m: height of the floor in C [m] (for the release height above ground).
        release_grid_s: releases happen on multiples of this (the world's control period) [s].
    """

    object_cfg: ObjectConfig
    ground_z_C_m: float
    timestep_s: float = SIM_DT_S
    integrator: int = int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
    gravity_m_s2: tuple[float, float, float] = (0.0, 0.0, -GRAVITY_M_S2)
    release_grid_s: float = SIM_DT_S
    _model: mujoco.MjModel | None = field(default=None, init=False, repr=False)
    _data: mujoco.MjData | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        require_positive("FlightModel.timestep_s", self.timestep_s)
        require_positive("FlightModel.release_grid_s", self.release_grid_s)
        ratio = self.release_grid_s / self.timestep_s
        require(
            abs(ratio - round(ratio)) < 1e-9,
            f"FlightModel.release_grid_s ({self.release_grid_s}) must be a multiple of the "
            f"timestep ({self.timestep_s})",
        )

    @classmethod
    def from_world(cls, world: Any, object_cfg: ObjectConfig) -> FlightModel:
        """Mirror a :class:`quadcatch.sim.world.World`'s dynamics (timestep, integrator, gravity,
        control period) and its floor height in C."""
        m = world.model
        T_world_C = np.asarray(world.T_world_C, dtype=float)
        # floor = world plane z = 0; its height in C is −(C's origin height), C being z-up
        ground_z_C = -float(T_world_C[2, 3])
        control_dt = float(getattr(getattr(world, "cfg", None), "control_dt_s", m.opt.timestep))
        return cls(
            object_cfg=object_cfg,
            ground_z_C_m=ground_z_C,
            timestep_s=float(m.opt.timestep),
            integrator=int(m.opt.integrator),
            gravity_m_s2=tuple(float(g) for g in m.opt.gravity),  # type: ignore[arg-type]
            release_grid_s=control_dt,
        )

    def _sim(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        if self._model is None or self._data is None:
            spec = object_only_spec(
                self.object_cfg,
                timestep_s=self.timestep_s,
                integrator=self.integrator,
                gravity_m_s2=self.gravity_m_s2,
            )
            self._model = spec.compile()
            self._data = mujoco.MjData(self._model)
        return self._model, self._data

    def simulate(
        self, p0: np.ndarray, v0: np.ndarray, quat0: np.ndarray, spin_C: np.ndarray, n_steps: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities at steps 0..n_steps of a free flight from the given state.

        Returns:
            ``(p (n+1, 3), v (n+1, 3))`` in C, step k at ``k · timestep_s`` after release.
        """
        m, d = self._sim()
        mujoco.mj_resetData(m, d)
        set_free_state(d, 0, 0, p0, quat0, v0, spin_C)
        ps = np.empty((n_steps + 1, 3))
        vs = np.empty((n_steps + 1, 3))
        ps[0], vs[0] = p0, v0
        for k in range(1, n_steps + 1):
            mujoco.mj_step(m, d)
            ps[k] = d.qpos[:3]
            vs[k] = d.qvel[:3]
        return ps, vs

    def position_at(
        self, p0: np.ndarray, v0: np.ndarray, quat0: np.ndarray, spin_C: np.ndarray, t_s: float
    ) -> np.ndarray:
        """Position ``t_s`` after release, linearly interpolated between physics steps (as
        :func:`plane_crossing` interpolates the world's recorded path)."""
        m, d = self._sim()
        h = self.timestep_s
        n = math.floor(t_s / h + 1e-12)
        mujoco.mj_resetData(m, d)
        set_free_state(d, 0, 0, p0, quat0, v0, spin_C)
        if n > 0:
            mujoco.mj_step(m, d, nstep=n)
        a = np.array(d.qpos[:3])
        mujoco.mj_step(m, d)
        b = np.array(d.qpos[:3])
        f = t_s / h - n
        return np.asarray((1 - f) * a + f * b)

    def solve_velocity(
        self,
        p0: np.ndarray,
        target: np.ndarray,
        flight_time_s: float,
        quat0: np.ndarray,
        spin_C: np.ndarray,
    ) -> tuple[np.ndarray, int, float]:
        """The release velocity that puts the object on ``target`` after ``flight_time_s``.

        Chord-Newton on the simulated flight: Jacobian by forward differences at the no-drag
        ballistic guess, then ``v ← v − J⁻¹ r`` until |r| < 1e-9 m.

        Returns:
            ``(v0, iterations, |residual| [m])``.

        Raises:
            ConfigError: a non-positive flight time.
            ModelError: no convergence (e.g. an absurd target).
        """
        require_positive("flight_time_s", flight_time_s)
        g = np.asarray(self.gravity_m_s2, dtype=float)
        T = float(flight_time_s)
        v = (np.asarray(target) - np.asarray(p0) - 0.5 * g * T * T) / T

        def residual(vel: np.ndarray) -> np.ndarray:
            return self.position_at(p0, vel, quat0, spin_C, T) - target

        r = residual(v)
        J = np.empty((3, 3))
        for i in range(3):
            dv = np.zeros(3)
            dv[i] = _FD_STEP_M_S
            J[:, i] = (residual(v + dv) - r) / _FD_STEP_M_S
        J_inv = np.linalg.inv(J)
        it = 0
        while float(np.linalg.norm(r)) > _NEWTON_TOL_M and it < _NEWTON_MAX_ITER:
            v = v - J_inv @ r
            r = residual(v)
            it += 1
        err = float(np.linalg.norm(r))
        if err > 1e-6:
            raise ModelError(
                f"the release-velocity solve did not converge (residual {err:.3g} m after {it} "
                f"iterations) for target {np.round(target, 3).tolist()} from "
                f"{np.round(p0, 3).tolist()} in {T} s"
            )
        return v, it, err


def set_free_state(
    d: mujoco.MjData,
    qadr: int,
    vadr: int,
    p: np.ndarray,
    quat: np.ndarray,
    v: np.ndarray,
    omega_outer: np.ndarray,
) -> None:
    """Set a free joint's state; ``omega_outer`` is the angular velocity in the parent (world or
    C) frame, converted to the body frame MuJoCo stores in ``qvel[3:6]``."""
    d.qpos[qadr : qadr + 3] = p
    d.qpos[qadr + 3 : qadr + 7] = quat
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=float))
    d.qvel[vadr : vadr + 3] = v
    d.qvel[vadr + 3 : vadr + 6] = R.reshape(3, 3).T @ np.asarray(omega_outer, dtype=float)


def plane_crossing(
    t: np.ndarray, p: np.ndarray, x_plane_m: float
) -> tuple[float, np.ndarray] | None:
    """The first time the path ``p(t)`` (N, 3) crosses ``x = x_plane_m`` moving towards −x,
    linearly interpolated between samples; ``None`` if it does not."""
    x = p[:, 0]
    idx = np.nonzero((x[:-1] > x_plane_m) & (x[1:] <= x_plane_m))[0]
    if idx.size == 0:
        return None
    k = int(idx[0])
    a = (x[k] - x_plane_m) / (x[k] - x[k + 1])
    return float(t[k] + a * (t[k + 1] - t[k])), (1 - a) * p[k] + a * p[k + 1]


def _random_unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.standard_normal(3)
    n = float(np.linalg.norm(v))
    return v / n if n > 1e-12 else np.array([1.0, 0.0, 0.0])


def _random_quat(rng: np.random.Generator) -> np.ndarray:
    q = rng.standard_normal(4)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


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
    spin_axis = _random_unit(rng)
    spin_rate = 2 * math.pi * cfg.spin_sigma_rev_s * float(rng.standard_normal())
    quat = _random_quat(rng) if cfg.random_orientation else np.array([1.0, 0.0, 0.0, 0.0])

    grid = flight.release_grid_s
    release_t = round((cfg.release_time_s + dt_jit) / grid) * grid
    release_t = max(release_t, math.ceil(cfg.hand_phase_s / grid) * grid)
    p0 = np.array([cfg.release_distance_m, cfg.release_lateral_m, flight.ground_z_C_m + h]) + dp_jit
    spin = spin_rate * spin_axis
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
        predicted_arrival_C=None if cross is None else cross[1],
        predicted_arrival_t_s=None if cross is None else cross[0],
        newton_iterations=iters,
        residual_m=err,
    )


# --------------------------------------------------------------------------------------------
# The hand phase and release, in the world
# --------------------------------------------------------------------------------------------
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


def _look_quat(z_axis: np.ndarray, x_hint: np.ndarray) -> np.ndarray:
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
            data.mocap_quat[i] = _look_quat(-tangent_W, arm_dir)
        if ARM_BODY in self._mocap:
            i = self._mocap[ARM_BODY]
            data.mocap_pos[i] = shoulder
            data.mocap_quat[i] = _look_quat(arm_dir, tangent_W)
        if PERSON_BODY in self._mocap:
            i = self._mocap[PERSON_BODY]
            data.mocap_pos[i] = shoulder
            back = self.R_WC @ np.array([1.0, 0.0, 0.0])
            data.mocap_quat[i] = _look_quat(np.array([0.0, 0.0, 1.0]), back)

    def reset(self, world: Any) -> None:
        """Put the object into the hand at the start of the arc (call after ``world.reset``)."""
        self.released = False
        self._visual_regime = 2
        self._t.clear()
        self._p.clear()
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
        """Record the object's free-flight path (after release)."""
        if self.released:
            self._t.append(float(world.t_s))
            self._p.append(self.object_C(world.data))

    # --- results ------------------------------------------------------------------------------
    @property
    def path_C(self) -> tuple[np.ndarray, np.ndarray]:
        """``(t (N,), p_C (N, 3))`` of the object since release, one sample per step."""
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


def path_position_at(t: np.ndarray, p: np.ndarray, t_s: float) -> np.ndarray:
    """The recorded path's position at ``t_s`` (linear between samples)."""
    return np.array([np.interp(t_s, t, p[:, i]) for i in range(3)])


__all__ = [
    "ARM_BODY",
    "HAND_BODY",
    "PERSON_BODY",
    "FlightModel",
    "HandArc",
    "ThrowConfig",
    "ThrowPlan",
    "Thrower",
    "aim_point",
    "plan_throw",
]
