"""The stand-up trajectory optimisation: direct transcription with time-based contact phases,
solved by IPOPT through CasADi (seed paper Sec. III-A, Eq. (1)).

.. math::

    \\min_{x_k, u_k} J(x_N) + h \\sum_k w(x_k, u_k)
    \\quad\\text{s.t.}\\quad d(x_k, u_k, x_{k+1}) = 0,\\ \\phi(x_k, u_k) = 0,
    \\ \\psi(x_k, u_k) \\le 0 .

* Grid: ``h`` = :data:`~quadcatch.conventions.STANDUP_GRID_DT_S` (10 ms), nodes ``k = 0..N``.
* ``d`` — the planar full-body dynamics of :class:`~quadcatch.standup.planar_model.PlanarModel`
  with semi-implicit Euler, ``M(q_k)(v_{k+1} − v_k) = h (Sτ_k + S_fτ_f(v_k) − C v_k − g +
  Σ J_cᵀ f_k)``, ``q_{k+1} = q_k + h v_{k+1}``; a contact in stance holds its (rolling)
  contact coordinates at their initial value, which is the position-level form of
  ``J_c q̈ + J̇_c q̇ = 0``.
* Contact phases by time: all four feet for ``t_all_feet_s``, then the rear feet only; the rear
  knees come down at the end: the final node has them on the ground and is a *static
  equilibrium* on rear feet and rear knees (``g(q_N) = Sτ_N + J_footᵀ f_foot + J_kneeᵀ f_knee``
  with ``v_N = 0``), so holding ``(q_N, τ_N)`` keeps the robot there.
* ``φ`` — initial configuration = the standing keyframe at rest; final joint angles = the
  kneeling keyframe (``go1_constants.KNEEL_*``, read at run time).
* ``ψ`` — joint angle, velocity and torque limits (Go1 values, doubled torques for a lumped
  pair), friction cones ``|f_x| ≤ μ f_z``, minimum normal forces, the front feet above the
  ground after lift-off, the rear knees never below it.
* ``J`` — end upright at the keyframe's height and pitch; ``w`` — energy, the squared torques
  (relative to their limits), plus a small torque-rate term that keeps ``τ_d`` smooth enough to
  track.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import STANDUP_GRID_DT_S
from quadcatch.errors import ConfigError, ModelError
from quadcatch.standup.planar_model import (
    IRC,
    IRT,
    ITH,
    IX,
    IZ,
    JOINT_COORDS,
    NQ,
    NU,
    PlanarModel,
    PlanarParams,
)

PHASE_ALL_FEET = 0
PHASE_REAR_FEET = 1
PHASE_KNEEL = 2


@dataclass(frozen=True)
class StandupOptConfig:
    """Settings of the stand-up transcription (seed paper Sec. III-A).

    Attributes:
        dt_s: grid step h [s]; the paper's 10 ms.
        t_all_feet_s: duration of the four-feet phase [s].
        t_rear_feet_s: duration of the rear-feet phase, ending with the knees touching [s].
        t_knees_s: duration of the last phase, rear feet and rear knees on the ground, ending at
            rest in static equilibrium [s].
        knee_touchdown_speed_m_s: the largest speed of the knee contact point at touchdown [m/s].
        com_behind_m: from ``com_behind_after_s`` after the front feet lift off, the whole-body
            COM stays at least this far behind the rear feet [m], so that a tracking error
            tips the robot back onto its knees (the safe side) rather than forward.
        com_behind_after_s: see ``com_behind_m`` [s].
        torque_fraction: the plan may use this fraction of the Go1 torque limits, leaving the
            rest to the tracking feedback.
        foot_sink_m: how deep the soft feet sink into the floor [m]; None = measure it in the
            simulation model (:func:`quadcatch.sim.standup_run.measure_foot_sink`).
        friction_mu: friction-cone coefficient μ (≤ the smallest floor friction expected).
        min_normal_force_n: minimum normal force of each active lumped contact [N].
        front_clearance_m: the front feet's minimum height after lift-off, reached linearly over
            the first 0.1 s of the rear-feet phase [m].
        w_height: final-cost weight on (z_N − z_kneel)² [1/m²].
        w_pitch: final-cost weight on (θ_N − θ_kneel)² [1/rad²].
        w_energy: weight of Σ h (τ/τ_max)².
        w_torque_rate: weight of Σ h ((τ_{k+1} − τ_k)/τ_max / h)² · 1e-4.
        w_velocity: weight of Σ h |q̇_joints|² (a small regulariser).
        hessian: IPOPT's ``hessian_approximation``: "limited-memory" (L-BFGS; measured: 141
            iterations, 6 s CPU for the default problem) or "exact" (CasADi's exact Hessian;
            378 iterations, 18 s CPU).
        max_iter: IPOPT iteration cap.
        tol: IPOPT tolerance.
        print_level: IPOPT verbosity (0 silent … 5).
    """

    dt_s: float = STANDUP_GRID_DT_S
    t_all_feet_s: float = 0.40
    t_rear_feet_s: float = 0.40
    t_knees_s: float = 0.20
    knee_touchdown_speed_m_s: float = 0.3
    foot_sink_m: float | None = None
    com_behind_m: float = 0.05
    torque_fraction: float = 0.8
    com_behind_after_s: float = 0.15
    friction_mu: float = 0.5
    min_normal_force_n: float = 5.0
    front_clearance_m: float = 0.03
    w_height: float = 1.0e4
    w_pitch: float = 1.0e3
    w_energy: float = 1.0
    w_torque_rate: float = 1.0
    w_velocity: float = 1.0e-3
    hessian: str = "limited-memory"
    max_iter: int = 1500
    tol: float = 1.0e-6
    print_level: int = 0

    def __post_init__(self) -> None:
        for name in (
            "dt_s",
            "t_all_feet_s",
            "t_rear_feet_s",
            "t_knees_s",
            "friction_mu",
            "tol",
            "knee_touchdown_speed_m_s",
        ):
            require_positive(f"StandupOptConfig.{name}", getattr(self, name))
        for name in (
            "min_normal_force_n",
            "front_clearance_m",
            "com_behind_m",
            "com_behind_after_s",
            "w_height",
            "w_pitch",
            "w_energy",
            "w_torque_rate",
            "w_velocity",
        ):
            require_non_negative(f"StandupOptConfig.{name}", getattr(self, name))
        require(
            0.0 < self.torque_fraction <= 1.0,
            f"StandupOptConfig.torque_fraction must be in (0, 1], got {self.torque_fraction}",
        )
        require(
            self.hessian in ("limited-memory", "exact"),
            f"StandupOptConfig.hessian must be 'limited-memory' or 'exact', got {self.hessian!r}",
        )
        require(self.max_iter >= 1, f"StandupOptConfig.max_iter must be ≥ 1, got {self.max_iter}")
        for name in ("t_all_feet_s", "t_rear_feet_s", "t_knees_s"):
            n = getattr(self, name) / self.dt_s
            require(
                abs(n - round(n)) < 1e-9 and round(n) >= 2,
                f"StandupOptConfig.{name} = {getattr(self, name)} must be a whole number (≥ 2) of "
                f"grid steps dt_s = {self.dt_s}",
            )

    @property
    def n_all_feet(self) -> int:
        return round(self.t_all_feet_s / self.dt_s)

    @property
    def n_rear_feet(self) -> int:
        return round(self.t_rear_feet_s / self.dt_s)

    @property
    def n_knees(self) -> int:
        return round(self.t_knees_s / self.dt_s)

    @property
    def n_intervals(self) -> int:
        return self.n_all_feet + self.n_rear_feet + self.n_knees


@dataclass(frozen=True)
class SolverReport:
    """What IPOPT said: ``status`` (IPOPT's return status), ``success``, ``iterations``,
    ``solve_time_s`` (wall, including building), ``max_constraint_violation`` (evaluated on the
    returned point), ``objective``."""

    status: str
    success: bool
    iterations: int
    solve_time_s: float
    max_constraint_violation: float
    objective: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "success": self.success,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "max_constraint_violation": self.max_constraint_violation,
            "objective": self.objective,
        }


@dataclass(frozen=True)
class PlanarTrajectory:
    """The optimised stand-up on the grid (planar, lumped legs). Arrays over nodes k = 0..N.

    Attributes:
        t_s: (N+1,) node times [s].
        q: (N+1, 7) planar coordinates; v: (N+1, 7) their rates.
        tau_nm: (N+1, 4) lumped joint torques (F thigh, F calf, R thigh, R calf) [N m]; row k
            acts over [t_k, t_{k+1}); the last row is the static-equilibrium torque of the
            kneeling pose.
        f_front_n, f_rear_n, f_knee_n: (N+1, 2) ground forces (x, z) on the lumped front feet,
            rear feet and rear knees [N]; zero where not in contact.
        phase: (N+1,) the contact set acting over [t_k, t_{k+1}): PHASE_ALL_FEET,
            PHASE_REAR_FEET, PHASE_KNEEL (rear feet + rear knees; the last node's is the static
            equilibrium).
        report: the :class:`SolverReport`.
        config: the :class:`StandupOptConfig` used.
    """

    t_s: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau_nm: np.ndarray
    f_front_n: np.ndarray
    f_rear_n: np.ndarray
    f_knee_n: np.ndarray
    phase: np.ndarray
    report: SolverReport
    config: StandupOptConfig = field(default_factory=StandupOptConfig)


def initial_guess(model: PlanarModel, cfg: StandupOptConfig) -> dict[str, np.ndarray]:
    """A cold start: configurations blended (smoothstep) from standing to kneeling, rates by
    finite differences, forces sharing the weight, torques zero."""
    n = cfg.n_intervals
    q0 = model.home_pose()
    qN = model.kneel_pose(model.contact_point("rear_foot", q0)[0])
    s = np.linspace(0.0, 1.0, n + 1)
    s = 3 * s**2 - 2 * s**3
    q = q0[None, :] + s[:, None] * (qN - q0)[None, :]
    v = np.zeros_like(q)
    v[1:] = np.diff(q, axis=0) / cfg.dt_s
    w = model.total_mass_kg * model.params.gravity_m_s2
    f_front = np.zeros((n + 1, 2))
    f_rear = np.zeros((n + 1, 2))
    f_front[: cfg.n_all_feet, 1] = w / 2
    f_rear[:, 1] = w / 2
    f_rear[cfg.n_all_feet :, 1] = w
    n2 = cfg.n_all_feet + cfg.n_rear_feet
    f_rear[n2:, 1] = w / 2
    f_knee = np.zeros((n + 1, 2))
    f_knee[n2:, 1] = w / 2
    return {
        "q": q,
        "v": v,
        "tau": np.zeros((n + 1, NU)),
        "f_front": f_front,
        "f_rear": f_rear,
        "f_knee": f_knee,
    }


def _guess(
    model: PlanarModel, cfg: StandupOptConfig, warm_start: PlanarTrajectory | None
) -> dict[str, np.ndarray]:
    """The initial guess: a previous solution, or :func:`initial_guess`'s interpolation."""
    if warm_start is None:
        return initial_guess(model, cfg)
    return {
        "q": warm_start.q,
        "v": warm_start.v,
        "tau": warm_start.tau_nm,
        "f_front": warm_start.f_front_n,
        "f_rear": warm_start.f_rear_n,
        "f_knee": warm_start.f_knee_n,
    }


def _ipopt_options(cfg: StandupOptConfig, warm_start: PlanarTrajectory | None) -> dict[str, Any]:
    """IPOPT's options (adaptive μ, MUMPS; a warm start begins at a small barrier)."""
    opts: dict[str, Any] = {
        "max_iter": cfg.max_iter,
        "tol": cfg.tol,
        "print_level": cfg.print_level,
        "mu_strategy": "adaptive",
        "linear_solver": "mumps",
        "sb": "yes",
        "hessian_approximation": cfg.hessian,
    }
    if warm_start is not None:
        opts.update({"warm_start_init_point": "yes", "mu_init": 1e-4})
    return opts


def _solver_report(opti: Any, sol: Any, success: bool, t_start: float) -> SolverReport:
    """IPOPT's status, iterations and objective, and the largest constraint violation."""
    stats = opti.stats()
    g = np.asarray(sol.value(opti.g)).ravel()
    lbg = np.asarray(sol.value(opti.lbg)).ravel()
    ubg = np.asarray(sol.value(opti.ubg)).ravel()
    viol = float(np.max(np.concatenate([[0.0], lbg - g, g - ubg])))
    return SolverReport(
        status=str(stats.get("return_status", "unknown")),
        success=bool(success and stats.get("success", False)),
        iterations=int(stats.get("iter_count", -1)),
        solve_time_s=time.perf_counter() - t_start,
        max_constraint_violation=viol,
        objective=float(sol.value(opti.f)),
    )


def solve_standup(
    cfg: StandupOptConfig | None = None,
    model: PlanarModel | None = None,
    warm_start: PlanarTrajectory | None = None,
) -> PlanarTrajectory:
    """Solve the stand-up transcription (see the module docstring).

    Args:
        cfg: settings; defaults to :class:`StandupOptConfig`.
        model: the planar model; defaults to one built from go1_constants.
        warm_start: a previous solution on the same grid, used as the initial guess.

    Returns:
        The :class:`PlanarTrajectory`; check ``report.success``.

    Raises:
        ModelError: the warm start has another grid than ``cfg``.
        ConfigError: no ``model`` and ``cfg.foot_sink_m`` is None (the sink is measured in the
            simulator: :func:`quadcatch.sim.standup_run.solve_standup_measured` does both).
    """
    cfg = cfg if cfg is not None else StandupOptConfig()
    t_start = time.perf_counter()
    cfg, model = _config_and_model(cfg, model)
    _check_warm_start(cfg, warm_start)
    tr = _Transcription(cfg, model)
    tr.add_intervals()
    tr.add_bounds()
    tr.add_terminal()
    tr.set_initial(_guess(model, cfg, warm_start))
    tr.opti.solver(
        "ipopt",
        {"expand": True, "print_time": cfg.print_level > 0},
        _ipopt_options(cfg, warm_start),
    )
    try:
        sol: Any = tr.opti.solve()
        success = True
    except RuntimeError:
        sol = tr.opti.debug
        success = False
    return tr.trajectory(sol, _solver_report(tr.opti, sol, success, t_start))


def _config_and_model(
    cfg: StandupOptConfig, model: PlanarModel | None
) -> tuple[StandupOptConfig, PlanarModel]:
    """The model (from the constants and ``cfg.foot_sink_m`` when not given) and the config
    carrying the model's foot sink."""
    if model is None:
        if cfg.foot_sink_m is None:
            raise ConfigError(
                "StandupOptConfig.foot_sink_m is None: set it [m], or solve with "
                "quadcatch.sim.standup_run.solve_standup_measured(cfg), which measures the feet's "
                "sink in the simulation model first"
            )
        return cfg, PlanarModel(PlanarParams.from_constants(foot_sink_m=cfg.foot_sink_m))
    return dataclasses.replace(cfg, foot_sink_m=model.params.foot_sink_m), model


def _check_warm_start(cfg: StandupOptConfig, warm_start: PlanarTrajectory | None) -> None:
    """A warm start must be on ``cfg``'s grid (intervals and four-feet nodes)."""
    n, n1 = cfg.n_intervals, cfg.n_all_feet
    if warm_start is not None and (
        warm_start.q.shape != (n + 1, NQ) or int(np.sum(warm_start.phase == 0)) != n1
    ):
        raise ModelError(
            f"warm start has {warm_start.q.shape[0] - 1} intervals / "
            f"{int(np.sum(warm_start.phase == 0))} four-feet nodes; the config asks for "
            f"{n} / {n1}. Use a solution made with the same t_all_feet_s, t_rear_feet_s, dt_s"
        )


class _Transcription:
    """The stand-up's direct transcription in a CasADi ``Opti``: per node the generalised
    coordinates ``Q``, velocities ``V`` and torques ``TAU``; the contact forces of the front
    feet (intervals ``0..n1−1``), the rear feet (every interval and the terminal equilibrium)
    and the rear knees (from node ``n2`` on). Semi-implicit Euler dynamics
    ``M(q_k)(v_{k+1} − v_k) = h (S τ_k + τ_f(v_k) − b(q_k, v_k) + Σ Jᵀ f)``, friction cones,
    the contacts' positions, and the cost (torque effort, joint speed, torque rate; terminal
    height and pitch)."""

    def __init__(self, cfg: StandupOptConfig, model: PlanarModel) -> None:
        self.cfg, self.model = cfg, model
        n, n1, self.h = cfg.n_intervals, cfg.n_all_feet, cfg.dt_s
        self.n, self.n1 = n, n1
        self.n2 = n1 + cfg.n_rear_feet  # node at which the knees touch down
        self.q0 = model.home_pose()
        rear_x0 = float(model.contact_point("rear_foot", self.q0)[0])
        self.q_kneel = model.kneel_pose(rear_x0)
        self.q_key = model.kneel_keyframe(rear_x0)
        self.p_front0 = model.contact_point("front_foot", self.q0)
        self.p_rear0 = model.contact_point("rear_foot", self.q0)
        self.tau_max = model.torque_limits() * cfg.torque_fraction
        self.joints = list(JOINT_COORDS)
        opti = self.opti = ca.Opti()
        self.Q = opti.variable(NQ, n + 1)
        self.V = opti.variable(NQ, n + 1)
        self.TAU = opti.variable(NU, n + 1)
        self.FF = opti.variable(2, n1)  # front feet, intervals 0..n1-1
        self.FR = opti.variable(2, n + 1)  # rear feet, intervals 0..n-1 and the terminal one
        self.FK = opti.variable(2, n + 1 - self.n2)  # rear knees, n2..n-1 and the terminal one
        self.S = ca.DM(model.S)
        self.cost: Any = 0

    def cone(self, f: Any) -> None:
        """``f`` (tangential, normal) inside the friction cone, the normal force ≥ the minimum."""
        self.opti.subject_to(f[1] >= self.cfg.min_normal_force_n)
        mu = self.cfg.friction_mu
        self.opti.subject_to(self.opti.bounded(-mu * f[1], f[0], mu * f[1]))

    def add_intervals(self) -> None:
        """The start at rest in the home pose, then per interval the dynamics, the contacts'
        cones and positions for its phase, the CoM behind the rear feet, and the running cost."""
        cfg, model, opti, h = self.cfg, self.model, self.opti, self.h
        Q, V, TAU, FF, FR, FK = self.Q, self.V, self.TAU, self.FF, self.FR, self.FK
        n, n1, n2 = self.n, self.n1, self.n2
        Jf, Jr, Jk = (model.contact_jac[c] for c in ("front_foot", "rear_foot", "rear_knee"))
        pf, pr, pk = (model.contact_pos[c] for c in ("front_foot", "rear_foot", "rear_knee"))
        opti.subject_to(Q[:, 0] == self.q0)
        opti.subject_to(V[:, 0] == 0)
        knee_x = pk(Q[:, n2])[0]
        for k in range(n):
            qk, vk = Q[:, k], V[:, k]
            gen = self.S @ TAU[:, k] + model.tau_f(vk) - model.bias(qk, vk) + Jr(qk).T @ FR[:, k]
            self.cone(FR[:, k])
            if k < n1:
                gen += Jf(qk).T @ FF[:, k]
                self.cone(FF[:, k])
            if k >= n2:
                gen += Jk(qk).T @ FK[:, k - n2]
                self.cone(FK[:, k - n2])
            opti.subject_to(model.M(qk) @ (V[:, k + 1] - vk) == h * gen)
            opti.subject_to(Q[:, k + 1] == qk + h * V[:, k + 1])
            qn = Q[:, k + 1]
            opti.subject_to(pr(qn) == self.p_rear0)
            if k + 1 <= n1:
                opti.subject_to(pf(qn) == self.p_front0)
            else:
                ramp = min(1.0, (k + 1 - n1) * h / 0.1)
                opti.subject_to(pf(qn)[1] >= self.p_front0[1] + ramp * cfg.front_clearance_m)
            if k + 1 >= n1 + round(cfg.com_behind_after_s / h):
                opti.subject_to(model.com(qn)[0] - pr(qn)[0] <= -cfg.com_behind_m)
            if k + 1 < n2:
                opti.subject_to(pk(qn)[1] >= 0.0)
            elif k + 1 == n2:
                opti.subject_to(pk(qn)[1] == 0.0)
                vz = (Jk(qn) @ V[:, k + 1])[1]
                opti.subject_to(vz >= -cfg.knee_touchdown_speed_m_s)
            else:
                opti.subject_to(pk(qn)[1] == 0.0)
                opti.subject_to(pk(qn)[0] == knee_x)
            self._running_cost(k)

    def _running_cost(self, k: int) -> None:
        """Interval ``k``'s cost: torque effort, joint speed and (but the last) torque rate."""
        cfg, h, TAU, tau_max = self.cfg, self.h, self.TAU, self.tau_max
        tn = TAU[:, k] / tau_max
        self.cost += h * cfg.w_energy * ca.sumsqr(tn)
        self.cost += h * cfg.w_velocity * ca.sumsqr(self.V[:, k][self.joints])
        if k + 1 < self.n:
            dtn = (TAU[:, k + 1] - TAU[:, k]) / tau_max / h
            self.cost += h * cfg.w_torque_rate * 1e-4 * ca.sumsqr(dtn)

    def add_bounds(self) -> None:
        """Joint ranges, joint speed and torque limits at every node."""
        q_lo, q_hi = self.model.joint_ranges()
        v_max = self.model.velocity_limits()
        opti, joints = self.opti, self.joints
        for k in range(self.n + 1):
            opti.subject_to(opti.bounded(q_lo, self.Q[joints, k], q_hi))
            opti.subject_to(opti.bounded(-v_max, self.V[joints, k], v_max))
            opti.subject_to(opti.bounded(-self.tau_max, self.TAU[:, k], self.tau_max))

    def add_terminal(self) -> None:
        """Kneeling joints, at rest, static equilibrium on rear feet and knees; the terminal
        height and pitch cost; then the objective is set."""
        cfg, model, opti, n = self.cfg, self.model, self.opti, self.n
        Q, TAU, FR, FK = self.Q, self.TAU, self.FR, self.FK
        Jr, Jk = model.contact_jac["rear_foot"], model.contact_jac["rear_knee"]
        qN = Q[:, n]
        opti.subject_to(Q[self.joints, n] == self.q_kneel[self.joints])
        opti.subject_to(self.V[:, n] == 0)
        self.cone(FR[:, n])
        self.cone(FK[:, -1])
        opti.subject_to(
            model.g(qN) == self.S @ TAU[:, n] + Jr(qN).T @ FR[:, n] + Jk(qN).T @ FK[:, -1]
        )
        q_key = self.q_key
        self.cost += (
            cfg.w_height * (qN[IZ] - q_key[IZ]) ** 2 + cfg.w_pitch * (qN[ITH] - q_key[ITH]) ** 2
        )
        self.cost += self.h * cfg.w_energy * ca.sumsqr(TAU[:, n] / self.tau_max)
        opti.minimize(self.cost)

    def set_initial(self, guess: dict[str, np.ndarray]) -> None:
        """The initial guess (:func:`initial_guess` or a warm start's values)."""
        opti, n1, n2 = self.opti, self.n1, self.n2
        opti.set_initial(self.Q, guess["q"].T)
        opti.set_initial(self.V, guess["v"].T)
        opti.set_initial(self.TAU, guess["tau"].T)
        opti.set_initial(self.FF, guess["f_front"][:n1].T)
        opti.set_initial(self.FR, guess["f_rear"].T)
        opti.set_initial(self.FK, guess["f_knee"][n2:].T)

    def trajectory(self, sol: Any, report: SolverReport) -> PlanarTrajectory:
        """The solution's values as a :class:`PlanarTrajectory` on the node grid."""
        n, n1, n2 = self.n, self.n1, self.n2
        f_front = np.zeros((n + 1, 2))
        f_front[:n1] = np.asarray(sol.value(self.FF)).T
        f_knee = np.zeros((n + 1, 2))
        f_knee[n2:] = np.asarray(sol.value(self.FK)).T
        phase = np.full(n + 1, PHASE_REAR_FEET)
        phase[:n1] = PHASE_ALL_FEET
        phase[n2:] = PHASE_KNEEL
        return PlanarTrajectory(
            t_s=np.arange(n + 1) * self.h,
            q=np.asarray(sol.value(self.Q)).T,
            v=np.asarray(sol.value(self.V)).T,
            tau_nm=np.asarray(sol.value(self.TAU)).T,
            f_front_n=f_front,
            f_rear_n=np.asarray(sol.value(self.FR)).T,
            f_knee_n=f_knee,
            phase=phase,
            report=report,
            config=self.cfg,
        )


def final_errors(traj: PlanarTrajectory, model: PlanarModel | None = None) -> dict[str, float]:
    """Final height and pitch of the plan against the kneeling keyframe (for the metadata)."""
    if model is None:
        model = PlanarModel(PlanarParams.from_constants(foot_sink_m=traj.config.foot_sink_m or 0.0))
    qk = model.kneel_keyframe(float(model.contact_point("rear_foot", traj.q[0])[0]))
    return {
        "final_height_err_m": float(traj.q[-1, IZ] - qk[IZ]),
        "final_pitch_err_rad": float(traj.q[-1, ITH] - qk[ITH]),
        "final_x_m": float(traj.q[-1, IX]),
        "rear_thigh_final_rad": float(traj.q[-1, IRT]),
        "rear_calf_final_rad": float(traj.q[-1, IRC]),
    }
