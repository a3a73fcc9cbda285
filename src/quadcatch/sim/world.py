"""The simulated world: the Go1 of :mod:`quadcatch.robot.go1_model` plus whatever extras add to its
spec, stepped at a physics dt inside a 1 kHz control loop, behind the :class:`Robot` protocol.

* :class:`WorldConfig` — physics dt and control dt (their ratio must be an integer), the
  actuator model, the model options, the kneel-hold gains, sensor noise, the seed.
* :class:`World` — builds ``spec = build_go1_spec() + extras`` (each extra a
  ``Callable[[mujoco.MjSpec], None]``, e.g. engineer C's objects, scene, camera, thrower hand),
  compiles and validates it; :meth:`World.reset` puts the robot in a keyframe; one
  :meth:`World.step_control` is one control tick (``n_substeps`` physics steps, each through the
  :class:`~quadcatch.sim.actuator.ActuatorModel`).
* :class:`SimRobot` — the :class:`~quadcatch.robot.interface.Robot` the controllers talk to:
  measured state only (encoders, motor torques, IMU sensors); :meth:`SimRobot.truth` is the
  simulator-only ground truth (trunk world pose and velocity, contacts), kept apart.

The kneeling hold (:meth:`World.kneel_hold_command`): joint PD toward the kneeling keyframe with
K_p = ``hold_kp_nm_rad`` (≥ 50 N m/rad: below that the trunk on its knees, an inverted pendulum,
falls forward, as the early feasibility study found) plus constant feed-forward torques
measured once from a stiff settle (:func:`measure_kneel_feedforward`). Deterministic: same
config + seed ⇒ the same run bit for bit (MuJoCo is deterministic on one thread; the only
randomness is ``World.rng``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import mujoco
import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import CONTROL_DT_S, SIM_DT_S
from quadcatch.errors import ConfigError
from quadcatch.geometry import quat_to_matrix
from quadcatch.robot import go1_constants as c
from quadcatch.robot.go1_model import (
    IMU_ACC_SENSOR,
    IMU_GYRO_SENSOR,
    IMU_QUAT_SENSOR,
    Go1ModelConfig,
    build_go1_spec,
    validate_model,
)
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.robot.workspace import CatchFrame, Workspace
from quadcatch.sim.actuator import ActuatorConfig, ActuatorModel
from quadcatch.sim.compiled_tick import TICK_PATHS, resolve_tick_path, run_substeps, warm_up

Extra = Callable[[mujoco.MjSpec], None]
KEYFRAMES = ("kneel", "home")


@dataclass(frozen=True)
class WorldConfig:
    """Simulation settings.

    Attributes:
        sim_dt_s: physics step [s].
        control_dt_s: control period [s] (1 kHz, paper Sec. III-A); an integer multiple of
            ``sim_dt_s``.
        actuator: command delay, torque lag, derating (:class:`ActuatorConfig`).
        model: model options (contacts, solver); its ``timestep_s`` is replaced by ``sim_dt_s``.
        hold_kp_nm_rad: kneel-hold joint stiffness [N m/rad], ≥ 50 (SIM-NOTES).
        hold_kd_nms_rad: kneel-hold joint damping [N m s/rad].
        encoder_noise_rad: σ of Gaussian noise on measured joint angles [rad] (0 = exact).
        gyro_noise_rad_s: σ of Gaussian noise on the measured angular velocity [rad/s].
        seed: default seed of :meth:`World.reset`.
        kneel_trunk_pos_m: trunk position of the kneeling keyframe [m] (go1_constants).
        kneel_trunk_quat_wxyz: trunk orientation of the kneeling keyframe (go1_constants).
        reset_at_hold_equilibrium: a "kneel" reset puts the joints where the hold settles
            (:class:`KneelFeedforward`) rather than exactly at the keyframe angles.
        tick_path: ``"compiled"`` (a control tick's physics steps and actuator model in one
            compiled call, :mod:`quadcatch.sim.compiled_tick`; the reference where numba is
            missing) or ``"reference"`` (the Python loop); the same bits.
    """

    sim_dt_s: float = SIM_DT_S
    control_dt_s: float = CONTROL_DT_S
    actuator: ActuatorConfig = field(default_factory=ActuatorConfig)
    model: Go1ModelConfig = field(default_factory=Go1ModelConfig)
    hold_kp_nm_rad: float = 60.0
    hold_kd_nms_rad: float = 2.0
    encoder_noise_rad: float = 0.0
    gyro_noise_rad_s: float = 0.0
    seed: int = 0
    kneel_trunk_pos_m: tuple[float, float, float] = c.KNEEL_TRUNK_POS_M
    kneel_trunk_quat_wxyz: tuple[float, float, float, float] = c.KNEEL_TRUNK_QUAT
    reset_at_hold_equilibrium: bool = True
    tick_path: str = "compiled"

    def __post_init__(self) -> None:
        require_positive("WorldConfig.sim_dt_s", self.sim_dt_s)
        require_positive("WorldConfig.control_dt_s", self.control_dt_s)
        require(
            self.tick_path in TICK_PATHS,
            f"WorldConfig.tick_path must be one of {', '.join(TICK_PATHS)}, got {self.tick_path!r}",
        )
        self.n_substeps  # noqa: B018 - validates the ratio
        require(
            self.hold_kp_nm_rad >= 50.0,
            f"WorldConfig.hold_kp_nm_rad must be ≥ 50 N m/rad (softer gains let the kneeling "
            f"trunk fall forward), got {self.hold_kp_nm_rad}",
        )
        require_non_negative("WorldConfig.hold_kd_nms_rad", self.hold_kd_nms_rad)
        require_non_negative("WorldConfig.encoder_noise_rad", self.encoder_noise_rad)
        require_non_negative("WorldConfig.gyro_noise_rad_s", self.gyro_noise_rad_s)
        require(
            len(self.kneel_trunk_pos_m) == 3 and len(self.kneel_trunk_quat_wxyz) == 4,
            "WorldConfig.kneel_trunk_pos_m needs 3 values and kneel_trunk_quat_wxyz 4",
        )
        require(
            float(np.linalg.norm(self.kneel_trunk_quat_wxyz)) > 0.5,
            f"WorldConfig.kneel_trunk_quat_wxyz must be a unit quaternion, got "
            f"{self.kneel_trunk_quat_wxyz}",
        )

    @property
    def n_substeps(self) -> int:
        """Physics steps per control tick (control_dt / sim_dt, checked to be an integer)."""
        ratio = self.control_dt_s / self.sim_dt_s
        n = round(ratio)
        if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
            raise ConfigError(
                f"control_dt_s / sim_dt_s must be a positive integer, got "
                f"{self.control_dt_s} / {self.sim_dt_s} = {ratio:.6g}; choose sim_dt_s = "
                f"control_dt_s / k for an integer k"
            )
        return n

    def model_config(self) -> Go1ModelConfig:
        return dataclasses.replace(self.model, timestep_s=self.sim_dt_s)


@dataclass(frozen=True)
class Contact:
    """One active contact (simulator truth)."""

    geom1: str
    geom2: str
    body1: str
    body2: str
    pos_world_m: np.ndarray
    normal_force_n: float
    dim: int


@dataclass(frozen=True)
class SimTruth:
    """What only the simulator knows.

    Attributes:
        t_s: time [s].
        T_world_trunk: trunk pose in the world, 4×4.
        trunk_quat_wxyz: trunk orientation (w, x, y, z).
        trunk_vel_world_m_s: trunk-origin linear velocity in the world [m/s].
        trunk_angvel_world_rad_s: trunk angular velocity in the world [rad/s].
        contacts: active contacts (empty unless requested).
    """

    t_s: float
    T_world_trunk: np.ndarray
    trunk_quat_wxyz: np.ndarray
    trunk_vel_world_m_s: np.ndarray
    trunk_angvel_world_rad_s: np.ndarray
    contacts: tuple[Contact, ...] = ()


@dataclass(frozen=True)
class KneelFeedforward:
    """The kneel hold's feed-forward and the equilibrium the hold settles to.

    Attributes:
        tau_ff_nm: feed-forward torques: mean PD torque of the stiff settle [N m].
        stiff_q_rad: joint angles at the end of the stiff settle [rad].
        q_hold_rad: joint angles the (soft) hold settles to, ideal actuators [rad]; a reset
            starts here, so that a hold starts at rest (the PD target stays the keyframe's
            :func:`go1_constants.kneel_q`).
        hold_trunk_pos_m: trunk position the hold settles to [m].
        hold_trunk_quat_wxyz: trunk orientation the hold settles to.
    """

    tau_ff_nm: np.ndarray
    stiff_q_rad: np.ndarray
    q_hold_rad: np.ndarray
    hold_trunk_pos_m: np.ndarray
    hold_trunk_quat_wxyz: np.ndarray


def _joint_addresses(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    qadr, vadr = [], []
    for name in c.JOINT_NAMES:
        j = model.joint(name)
        qadr.append(int(j.qposadr[0]))
        vadr.append(int(j.dofadr[0]))
    return np.array(qadr), np.array(vadr)


def _as_slice(idx: np.ndarray) -> slice | np.ndarray:
    if np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


KneelPose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


def _place_robot(
    data: mujoco.MjData,
    keyframe: str,
    qsl: slice | np.ndarray,
    root_q: int,
    kneel_trunk: KneelPose = (c.KNEEL_TRUNK_POS_M, c.KNEEL_TRUNK_QUAT),
) -> None:
    pos: tuple[float, ...]
    quat: tuple[float, ...]
    if keyframe == "kneel":
        (pos, quat), q = kneel_trunk, c.kneel_q()
    elif keyframe == "home":
        pos, quat, q = c.HOME_TRUNK_POS_M, c.HOME_TRUNK_QUAT, c.home_q()
    else:
        raise ConfigError(f"unknown keyframe {keyframe!r}; valid: {', '.join(KEYFRAMES)}")
    data.qpos[root_q : root_q + 3] = pos
    data.qpos[root_q + 3 : root_q + 7] = np.asarray(quat) / np.linalg.norm(quat)
    data.qpos[qsl] = q
    data.qvel[:] = 0.0


@lru_cache(maxsize=8)
def measure_kneel_feedforward(
    model_cfg: Go1ModelConfig,
    kneel_trunk: KneelPose = (c.KNEEL_TRUNK_POS_M, c.KNEEL_TRUNK_QUAT),
    hold_gains: tuple[float, float] = (60.0, 2.0),
    settle_s: float = 2.0,
    kp_nm_rad: float = 400.0,
    kd_nms_rad: float = 8.0,
) -> KneelFeedforward:
    """Feed-forward torques that hold the kneeling keyframe, measured from a stiff settle.

    The robot-only model starts in the kneeling keyframe (trunk pose ``kneel_trunk``, joints
    :func:`go1_constants.kneel_q`) under stiff joint PD (ideal actuators, ``kp_nm_rad``), settles
    for ``settle_s``, and the mean PD torque over the last 0.5 s is the gravity/contact load each
    joint carries there. With that as ``tau_ff`` a much softer PD holds the same pose
    (SIM-NOTES: K_p 50 + this feed-forward held 10 s; pure PD sags 5–7°). The hold itself
    (``hold_gains`` = (K_p, K_d), ideal actuators) then runs ``settle_s`` more, and where it
    settles is recorded (:class:`KneelFeedforward`).
    """
    model = build_go1_spec(model_cfg).compile()
    data = mujoco.MjData(model)
    qadr, vadr = _joint_addresses(model)
    qsl, vsl = _as_slice(qadr), _as_slice(vadr)
    _place_robot(data, "kneel", qsl, 0, kneel_trunk)
    mujoco.mj_forward(model, data)
    q_des = c.kneel_q()
    n = round(settle_s / model.opt.timestep)
    n_avg = round(0.5 / model.opt.timestep)
    acc = np.zeros(c.N_JOINTS)
    lim = c.TORQUE_LIMITS_NM
    for i in range(n):
        tau = kp_nm_rad * (q_des - data.qpos[qsl]) - kd_nms_rad * data.qvel[vsl]
        np.clip(tau, -lim, lim, out=tau)
        data.ctrl[:] = tau
        mujoco.mj_step(model, data)
        if i >= n - n_avg:
            acc += tau
    ff = acc / n_avg
    stiff_q = data.qpos[qsl].copy()
    kp, kd = hold_gains
    for _ in range(n):
        tau = kp * (q_des - data.qpos[qsl]) - kd * data.qvel[vsl] + ff
        np.clip(tau, -lim, lim, out=tau)
        data.ctrl[:] = tau
        mujoco.mj_step(model, data)
    return KneelFeedforward(
        ff, stiff_q, data.qpos[qsl].copy(), data.qpos[0:3].copy(), data.qpos[3:7].copy()
    )


class SimRobot:
    """The simulated Go1 behind the :class:`~quadcatch.robot.interface.Robot` protocol."""

    def __init__(self, world: World):
        self._world = world

    @property
    def control_dt_s(self) -> float:
        return self._world.cfg.control_dt_s

    def state(self) -> RobotState:
        return self._world.measured_state()

    def command(self, cmd: JointCommand) -> None:
        self._world.actuator.send(cmd)

    def step(self) -> RobotState:
        self._world.step_control()
        return self._world.measured_state()

    def truth(self, contacts: bool = True) -> SimTruth:
        """Simulator-only ground truth (trunk world pose/velocity, and contacts if asked)."""
        return self._world.truth(contacts)


class World:
    """MuJoCo model + data of the Go1 and its extras, stepped at 1 kHz (see module docstring).

    Args:
        cfg: the settings (:class:`WorldConfig`).
        extras: callables that add to the spec before it is compiled (objects, scene, cameras).
    """

    def __init__(self, cfg: WorldConfig | None = None, extras: Sequence[Extra] = ()):
        self.cfg = cfg or WorldConfig()
        self.n_substeps = self.cfg.n_substeps
        self.spec = build_go1_spec(self.cfg.model_config())
        for extra in extras:
            extra(self.spec)
        self.model = self.spec.compile()
        validate_model(self.model)
        self.data = mujoco.MjData(self.model)
        m = self.model
        qadr, vadr = _joint_addresses(m)
        self._qsl = _as_slice(qadr)
        self._vsl = _as_slice(vadr)
        root = m.joint(c.ROOT_JOINT)
        self._root_q = int(root.qposadr[0])
        self._root_v = int(root.dofadr[0])
        self._trunk_id = int(m.body(c.TRUNK_BODY).id)
        act_ids = [int(m.actuator(n).id) for n in c.ACTUATOR_NAMES]
        self._ctrl_sl = _as_slice(np.array(act_ids))

        def sensor_slice(name: str) -> slice:
            s = m.sensor(name)
            return slice(int(s.adr[0]), int(s.adr[0]) + int(s.dim[0]))

        self._s_quat = sensor_slice(IMU_QUAT_SENSOR)
        self._s_gyro = sensor_slice(IMU_GYRO_SENSOR)
        self._s_acc = sensor_slice(IMU_ACC_SENSOR)
        self._bind_views()
        self.actuator = ActuatorModel(self.cfg.actuator, self.cfg.sim_dt_s)
        #: the tick path this world runs (``cfg.tick_path``, or the reference where the compiled
        #: one is not available: :mod:`quadcatch.sim.compiled_tick`)
        self.tick_path = resolve_tick_path(self.cfg.tick_path)
        self._limits = (self.actuator.limit_nm, -self.actuator.limit_nm)
        q, v, ctrl = self._q_view, self._v_view, self._ctrl_view
        if self.tick_path == "compiled" and q is not None and v is not None and ctrl is not None:
            # compiled (or loaded from numba's cache) now, not in the first control tick
            act = self.actuator
            warm_up(m, self.data, (q, v, ctrl), self._limits, act.lag_state(), act.alpha)
        self._kneel_trunk: KneelPose = (
            self.cfg.kneel_trunk_pos_m,
            self.cfg.kneel_trunk_quat_wxyz,
        )
        self.feedforward = measure_kneel_feedforward(
            self.cfg.model_config(),
            self._kneel_trunk,
            (self.cfg.hold_kp_nm_rad, self.cfg.hold_kd_nms_rad),
        )
        self._hold = JointCommand.pd(
            c.kneel_q(),
            self.cfg.hold_kp_nm_rad,
            self.cfg.hold_kd_nms_rad,
            tau_ff_nm=self.feedforward.tau_ff_nm,
        )
        self.robot = SimRobot(self)
        self.rng = np.random.default_rng(self.cfg.seed)
        self.catch_frame = CatchFrame.from_trunk_pose(
            np.array(self._kneel_trunk[0]), np.array(self._kneel_trunk[1])
        )
        self.T_world_C = self.catch_frame.T_world_C
        self.workspace = Workspace(self.catch_frame)
        self.reset(self.cfg.seed)

    def _bind_views(self) -> None:
        """Views of the joint, actuator and IMU entries of ``data``, made once: the 1 kHz loop
        reads and writes through them instead of slicing MuJoCo's arrays every physics step
        (the buffers live as long as ``data``; ``mj_resetData`` keeps them). An index set that
        is not contiguous cannot be a view: those stay ``None`` and are sliced each time."""
        d = self.data

        def view(arr: np.ndarray, sl: slice | np.ndarray) -> np.ndarray | None:
            return arr[sl] if isinstance(sl, slice) else None

        self._q_view = view(d.qpos, self._qsl)
        self._v_view = view(d.qvel, self._vsl)
        self._ctrl_view = view(d.ctrl, self._ctrl_sl)
        sd = d.sensordata
        self._quat_view, self._gyro_view, self._acc_view = (
            sd[self._s_quat],
            sd[self._s_gyro],
            sd[self._s_acc],
        )

    # -- time and reset ------------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        """Simulation time on the episode clock [s]."""
        return float(self.data.time)

    def reset(self, seed: int | None = None, keyframe: str = "kneel") -> RobotState:
        """Reset physics, put the robot in ``keyframe`` ("kneel" or "home") at rest, re-seed
        :attr:`rng`, recompute C from the trunk pose, and prime the actuators with the matching
        hold command (so there is no zero-torque gap while the first command is in flight).

        For "kneel" the trunk takes the keyframe pose and, with
        ``cfg.reset_at_hold_equilibrium`` (default), the joints the angles the hold settles to
        (within ≈ 0.03 rad of the keyframe's, which stay the PD target), so a hold starts at
        rest instead of with a short sag."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        _place_robot(d, keyframe, self._qsl, self._root_q, self._kneel_trunk)
        if keyframe == "kneel" and self.cfg.reset_at_hold_equilibrium:
            d.qpos[self._qsl] = self.feedforward.q_hold_rad
        mujoco.mj_forward(m, d)
        self.rng = np.random.default_rng(self.cfg.seed if seed is None else seed)
        self.keyframe = keyframe
        if keyframe == "kneel":
            self.set_catch_frame_here()
            initial = self._hold
        else:
            initial = JointCommand.pd(c.home_q(), self.cfg.hold_kp_nm_rad, self.cfg.hold_kd_nms_rad)
        self.actuator.reset(initial, d.qpos[self._qsl], d.qvel[self._vsl])
        self._state_cache: RobotState | None = None
        return self.measured_state()

    def set_catch_frame_here(self) -> None:
        """Define C from the trunk's current, kneeling pose (C: "set when an episode starts"):
        on every reset to the kneel, and after the stand-up, which ends ≈ 0.3 m behind the
        keyframe's trunk — so the throw is aimed, and the catch planned, where the robot is."""
        T = self.truth(contacts=False)
        self.catch_frame = CatchFrame.from_trunk_pose(T.T_world_trunk[:3, 3], T.trunk_quat_wxyz)
        self.T_world_C = self.catch_frame.T_world_C

    # -- stepping ------------------------------------------------------------------------------
    def step_control(self) -> None:
        """One control tick: ``n_substeps`` physics steps through the actuator model."""
        m, d = self.model, self.data
        torque = self.actuator.torque
        step = mujoco.mj_step
        q, v, ctrl = self._q_view, self._v_view, self._ctrl_view
        if q is None or v is None or ctrl is None:  # joints or actuators not contiguous
            qpos, qvel, ctrl_all = d.qpos, d.qvel, d.ctrl
            qsl, vsl, csl = self._qsl, self._vsl, self._ctrl_sl
            for _ in range(self.n_substeps):
                ctrl_all[csl] = torque(qpos[qsl], qvel[vsl])
                step(m, d)
        elif self.tick_path == "compiled":
            act = self.actuator
            n = self.n_substeps
            tau = act.lag_state()
            run_substeps(m, d, n, (q, v, ctrl), act.schedule(n), self._limits, tau, act.alpha)
            act.lag_state_changed()
        else:
            torque_floats = self.actuator.torque_floats
            for _ in range(self.n_substeps):
                ctrl[:] = torque_floats(q, v)
                step(m, d)
        self._state_cache = None

    def kneel_hold_command(self, state: RobotState | None = None) -> JointCommand:
        """The kneeling hold: joint PD toward the keyframe + the measured feed-forward torques.

        Constant (it does not depend on ``state``; the motors close the loop), so the same
        object is returned every tick.
        """
        return self._hold

    # -- measurement and truth -----------------------------------------------------------------
    def measured_state(self) -> RobotState:
        """What a real Go1 would report now: encoders and motor torques of the current state;
        the IMU (MuJoCo framequat / gyro / accelerometer sensors at the ``imu`` site), which
        MuJoCo evaluates at the start of each physics step, i.e. one physics step (1 ms) old —
        like a real IMU's sample latency. Optional Gaussian encoder / gyro noise from
        :attr:`rng`."""
        if self._state_cache is not None:
            return self._state_cache
        d = self.data
        qv, vv = self._q_view, self._v_view
        q = d.qpos[self._qsl].copy() if qv is None else qv.copy()
        gyro = self._gyro_view.copy()
        if self.cfg.encoder_noise_rad > 0:
            q += self.rng.normal(0.0, self.cfg.encoder_noise_rad, q.shape)
        if self.cfg.gyro_noise_rad_s > 0:
            gyro += self.rng.normal(0.0, self.cfg.gyro_noise_rad_s, 3)
        st = RobotState(
            t_s=float(d.time),
            q_rad=q,
            dq_rad_s=d.qvel[self._vsl].copy() if vv is None else vv.copy(),
            tau_nm=self.actuator.applied_nm.copy(),
            imu_quat_wxyz=self._quat_view.copy(),
            imu_gyro_rad_s=gyro,
            imu_acc_m_s2=self._acc_view.copy(),
        )
        self._state_cache = st
        return st

    def truth(self, contacts: bool = True) -> SimTruth:
        """Simulator-only ground truth; ``contacts=False`` skips the (slower) contact list."""
        d = self.data
        rq = self._root_q
        quat = d.qpos[rq + 3 : rq + 7].copy()
        T = np.eye(4)
        T[:3, :3] = quat_to_matrix(quat)
        T[:3, 3] = d.qpos[rq : rq + 3]
        rv = self._root_v
        vel = d.qvel[rv : rv + 3].copy()
        angvel = T[:3, :3] @ d.qvel[rv + 3 : rv + 6]  # free-joint angular velocity is local
        return SimTruth(float(d.time), T, quat, vel, angvel, self.contacts() if contacts else ())

    def contacts(self) -> tuple[Contact, ...]:
        """All active contacts with their normal force [N]."""
        m, d = self.model, self.data
        out = []
        f6 = np.zeros(6)
        for i in range(d.ncon):
            con = d.contact[i]
            mujoco.mj_contactForce(m, d, i, f6)
            g1, g2 = int(con.geom1), int(con.geom2)
            out.append(
                Contact(
                    m.geom(g1).name,
                    m.geom(g2).name,
                    m.body(int(m.geom_bodyid[g1])).name,
                    m.body(int(m.geom_bodyid[g2])).name,
                    con.pos.copy(),
                    float(f6[0]),
                    int(con.dim),
                )
            )
        return tuple(out)

    def trunk_pitch_rad(self) -> float:
        """Trunk pitch from the truth quaternion [rad]: angle of trunk x above the horizontal."""
        rq = self._root_q
        R = quat_to_matrix(self.data.qpos[rq + 3 : rq + 7])
        return float(np.arctan2(R[2, 0], np.hypot(R[0, 0], R[1, 0])))
