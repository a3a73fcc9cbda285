"""The object's free flight in the world's own dynamics (drag included): :class:`FlightModel`,
which the planner solves against and the episode takes the true path from."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Final

import mujoco
import numpy as np
from mujoco import rollout

from quadcatch.config import require, require_positive
from quadcatch.conventions import (
    GRAVITY_M_S2,
    SIM_DT_S,
)
from quadcatch.errors import ModelError
from quadcatch.sim.objects import ObjectConfig, object_only_spec

_NEWTON_TOL_M: Final[float] = 1e-9


_NEWTON_MAX_ITER: Final[int] = 30


_FD_STEP_M_S: Final[float] = 1e-4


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
        if n_steps > 0:
            # the steps in MuJoCo's C rollout (the same mj_step, without a Python call per step)
            spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
            state0 = np.empty(mujoco.mj_stateSize(m, spec))
            mujoco.mj_getState(m, d, state0, spec)
            traj, _ = rollout.rollout(m, d, state0[None], nstep=n_steps)
            # the full physics state: time, qpos (nq), qvel (nv), ...
            ps[1:] = traj[0, :, 1:4]
            vs[1:] = traj[0, :, 1 + m.nq : 4 + m.nq]
        return ps, vs

    def simulate_attitude(
        self, p0: np.ndarray, v0: np.ndarray, quat0: np.ndarray, spin_C: np.ndarray, n_steps: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, orientations (w, x, y, z; C ← object) and angular velocities in C [rad/s]
        at steps 0..n_steps of a free flight (the same flight as :meth:`simulate`)."""
        m, d = self._sim()
        mujoco.mj_resetData(m, d)
        set_free_state(d, 0, 0, p0, quat0, v0, spin_C)
        ps, qs, ws = (
            np.empty((n_steps + 1, 3)),
            np.empty((n_steps + 1, 4)),
            np.empty((n_steps + 1, 3)),
        )
        R = np.empty(9)
        for k in range(n_steps + 1):
            if k:
                mujoco.mj_step(m, d)
            ps[k], qs[k] = d.qpos[:3], d.qpos[3:7]
            mujoco.mju_quat2Mat(R, qs[k])
            ws[k] = R.reshape(3, 3) @ d.qvel[3:6]  # body frame → C
        return ps, qs, ws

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


def path_position_at(t: np.ndarray, p: np.ndarray, t_s: float) -> np.ndarray:
    """The recorded path's position at ``t_s`` (linear between samples)."""
    return np.array([np.interp(t_s, t, p[:, i]) for i in range(3)])
