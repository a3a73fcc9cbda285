"""``quadcatch/Catch-v0``: one throw at the kneeling Go1, stepped at the control rate.

Each episode is one :class:`~quadcatch.sim.episode.Episode` — the campaign's own episode, with
its world, thrower, camera, perception, pipeline, safety layer and stop rule — with the front
feet driven by the agent (:meth:`~quadcatch.catching.controller.CatchController.
drive_externally`) instead of the controller's catch point ± gap and closing rule. The
estimator and the selector keep running, so the observation carries the prediction's catch
point, and the target still freezes at the agent's close: the episode is judged by the very
same :func:`~quadcatch.sim.episode_result.build_result`.

A step is one 1 kHz control tick by default (``frame_skip`` ticks with the action held; the
close is latched on the first). Why ticks: the controller itself decides the close on every
tick because the catch's window is a few milliseconds wide (docs/catching.md), and only at
the tick rate is the shipped controller, wrapped as :class:`ScriptedPolicy`, reproduced
exactly — the test that the environment and the campaign are one code path.

Observation (float64, :data:`OBS_NAMES`, clipped into finite physical bounds) and action
(:data:`ACTION_NAMES`: float32 in [−1, 1] where normalised — the residual mode's default — or
float64 in physical units): the tables in docs/envs.md. A NaN or ±inf entry of an action is refused
(:class:`~quadcatch.errors.InvalidAction`, its index named); finite values outside the space are
clipped. Nothing in the observation comes from the simulator's truth: the measurement is the
perception's, the target the selector's, the feet are forward kinematics of the measured joints
on the controller's own trunk-pose estimate (IMU + rear-foot odometry).

``gymnasium.make("quadcatch/Catch-v0")`` makes it through :func:`make_catch_env`, with a
:class:`~gymnasium.wrappers.TimeLimit` of :attr:`CatchEnv.max_episode_steps` — the episode's
``max_time_s`` in steps of ``frame_skip`` ticks — which coincides with the episode's own hard end
(it never cuts an episode short).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from quadcatch.catching.controller import CatchController
from quadcatch.catching.controller_config import CatchControllerConfig
from quadcatch.config import require
from quadcatch.conventions import CONTROL_DT_S
from quadcatch.envs._common import (
    check_shaping,
    checked_action,
    episode_config,
    result_info,
    terminal_reward,
    throw_seed,
)
from quadcatch.estimation.trunk_pose import TrunkPoseEstimator
from quadcatch.robot import kinematics
from quadcatch.robot.go1_constants import FRONT_LEGS
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.robot.workspace import WorkspaceLike
from quadcatch.sim.episode import Episode, EpisodeConfig
from quadcatch.sim.episode_result import EpisodeResult

#: The observation's entries, in order (docs/envs.md has units and meaning).
OBS_NAMES: tuple[str, ...] = (
    "t_s",
    "measurement_valid",
    "measurement_x_C_m", "measurement_y_C_m", "measurement_z_C_m",
    "measurement_age_s",
    "throw_started",
    "target_valid",
    "target_x_C_m", "target_y_C_m", "target_z_C_m",
    "t_catch_s",
    "t_remain_s",
    "target_vx_C_m_s", "target_vy_C_m_s", "target_vz_C_m_s",
    "clip_distance_m",
    "half_width_m",
    "FR_x_C_m", "FR_y_C_m", "FR_z_C_m",
    "FL_x_C_m", "FL_y_C_m", "FL_z_C_m",
    "FR_vx_C_m_s", "FR_vy_C_m_s", "FR_vz_C_m_s",
    "FL_vx_C_m_s", "FL_vy_C_m_s", "FL_vz_C_m_s",
    "closed",
)  # fmt: skip
_I = {name: i for i, name in enumerate(OBS_NAMES)}

#: The action's entries (``action_mode="absolute"``: targets in C [m], ``close`` > 0 closes the
#: feet; ``"residual"``: offsets from the shipped controller's feet, ``close`` shifts its closing
#: threshold — in [−1, 1] units of :data:`RESIDUAL_SCALE_M` and :data:`RESIDUAL_CLOSE_S` when
#: normalised, in metres and seconds when not). Closing is latched.
ACTION_NAMES: tuple[str, ...] = (
    "FR_x_C", "FR_y_C", "FR_z_C", "FL_x_C", "FL_y_C", "FL_z_C", "close",
)  # fmt: skip

#: The box the absolute feet targets are clipped into [m, C]: the closed-feet workspace's
#: bounding box (x 0.09–0.39, y ±0.195, z −0.375–0.315) grown by the widest opening and offsets.
FEET_LOW_C_M = np.array([0.05, -0.40, -0.45])
FEET_HIGH_C_M = np.array([0.45, 0.40, 0.40])
#: A residual action of ±1 moves a foot target this far from the shipped controller's [m].
RESIDUAL_SCALE_M = 0.10
#: A residual ``close`` of ±1 fires the shipped closing rule this much earlier / later [s]: the
#: feet close at the first tick t at which the rule holds at ``t + RESIDUAL_CLOSE_S · close``
#: (:meth:`~quadcatch.catching.controller.CatchController.closing_rule`; for the threshold rule
#: ``t_remain < t_thresh + RESIDUAL_CLOSE_S · close``).
RESIDUAL_CLOSE_S = 0.02
ACTION_MODES: tuple[str, ...] = ("absolute", "residual")
_NO_FEET = np.zeros((2, 3))

#: The observation's bounds, entry by entry (clipped into them; docs/envs.md): times on the
#: episode clock within an episode's longest 60 s, positions within 20 m of C (the predictor
#: refuses points beyond), velocities within 50 m/s (a throw is ≈ 5 m/s), flags 0/1.
OBS_TIME_S, OBS_RANGE_M, OBS_SPEED_M_S = 60.0, 20.0, 50.0


def _bounds() -> tuple[np.ndarray, np.ndarray]:
    low, high = np.empty(len(OBS_NAMES)), np.empty(len(OBS_NAMES))
    for i, name in enumerate(OBS_NAMES):
        if name in ("measurement_valid", "throw_started", "target_valid", "closed"):
            low[i], high[i] = 0.0, 1.0
        elif name in ("t_s", "measurement_age_s", "t_catch_s"):
            low[i], high[i] = 0.0, OBS_TIME_S
        elif name == "t_remain_s":
            low[i], high[i] = -OBS_TIME_S, OBS_TIME_S
        elif name == "clip_distance_m":
            low[i], high[i] = 0.0, 2 * OBS_RANGE_M
        elif name == "half_width_m":
            low[i], high[i] = 0.0, OBS_RANGE_M
        elif name.endswith("_m_s"):
            low[i], high[i] = -OBS_SPEED_M_S, OBS_SPEED_M_S
        else:  # positions in C
            low[i], high[i] = -OBS_RANGE_M, OBS_RANGE_M
    return low, high


OBS_LOW, OBS_HIGH = _bounds()


class CatchEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """One seeded throw per episode, stepped at the control rate (module docstring).

    Args:
        config: the episode's settings (an :class:`EpisodeConfig` or a mapping of its fields;
            default: the campaign's defaults — object B, GMM, oracle perception, the ``catch``
            controller's gains).
        frame_skip: control ticks per step (the action is held; the close latched on the
            first tick); 1 = every tick.
        action_mode: ``absolute`` (feet targets in C, the close command) or ``residual``
            (offsets from the feet the shipped controller would command for the current target,
            and a shift of its closing threshold; re-applied at every tick of a step).
        normalize_actions: every entry in [−1, 1] (the feet's box, the offsets' and the
            shift's ranges mapped onto it) instead of physical units; ``None`` = the mode's
            default: normalised for ``residual``, physical (metres in C) for ``absolute``.
        shaping: weight of the held fraction in the terminal reward (0 = the success alone).
        render_mode: only ``None`` (use ``quadcatch catch --video`` for videos).
        **fields: :class:`EpisodeConfig` fields on top of ``config`` (``object_name="D"``...).
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - gymnasium's own type

    def __init__(
        self,
        config: EpisodeConfig | Mapping[str, Any] | None = None,
        *,
        frame_skip: int = 1,
        action_mode: str = "absolute",
        normalize_actions: bool | None = None,
        shaping: float = 0.0,
        render_mode: str | None = None,
        **fields: Any,
    ) -> None:
        require(
            isinstance(frame_skip, int) and frame_skip >= 1,
            f"frame_skip must be an integer ≥ 1, got {frame_skip!r}",
        )
        require(
            action_mode in ACTION_MODES,
            f"action_mode must be one of {', '.join(ACTION_MODES)}, got {action_mode!r}",
        )
        require(render_mode is None, f"render_mode must be None, got {render_mode!r}")
        require(
            normalize_actions is None or isinstance(normalize_actions, bool),
            f"normalize_actions must be true, false or None, got {normalize_actions!r}",
        )
        self.episode_config = episode_config(config, **fields)
        self.frame_skip = frame_skip
        self.action_mode = action_mode
        self.normalize_actions = (
            action_mode == "residual" if normalize_actions is None else normalize_actions
        )
        self.shaping = check_shaping(shaping)
        self.render_mode = render_mode
        self.observation_space = spaces.Box(low=OBS_LOW, high=OBS_HIGH, dtype=np.float64)
        # the physical range of each entry: the feet's box and the close's sign (absolute), or
        # the offsets [m] and the threshold's shift [s] (residual)
        if action_mode == "absolute":
            low = np.concatenate([FEET_LOW_C_M, FEET_LOW_C_M, [-1.0]])
            high = np.concatenate([FEET_HIGH_C_M, FEET_HIGH_C_M, [1.0]])
        else:
            high = np.array([RESIDUAL_SCALE_M] * 6 + [RESIDUAL_CLOSE_S])
            low = -high
        self._physical = spaces.Box(low=low, high=high, dtype=np.float64)
        # a normalised a ∈ [−1, 1] is mid + half · a in physical units; for the residual's
        # symmetric range mid is exactly 0 and half exactly high (±1 is the range's end)
        self._action_mid = 0.5 * (self._physical.low + self._physical.high)
        self._action_half = 0.5 * (self._physical.high - self._physical.low)
        # normalised: float32, as Stable-Baselines3 recommends (±1 needs no float64; a policy's
        # output is float32); physical: float64, so that a scripted policy's targets are exact
        self._box = (
            spaces.Box(low=-1.0, high=1.0, shape=(7,), dtype=np.float32)
            if self.normalize_actions
            else self._physical
        )
        self.action_space = self._box
        self._episode: Episode | None = None
        self._pose: TrunkPoseEstimator | None = None
        self.result: EpisodeResult | None = None
        self.throw_seed: int | None = None

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a throw: ``seed`` is the throw's seed (the one ``run_episode`` and a campaign
        take; without one, drawn from the generator of the last seeded reset)."""
        super().reset(seed=seed)
        self._abandon()
        self.throw_seed = throw_seed(seed, self.np_random)
        ep = self._episode = Episode(self.episode_config, self.throw_seed)
        self.result = None
        info: dict[str, Any] = {"throw_seed": self.throw_seed}
        if ep.done:  # a stand-up that failed: the episode is over before the throw
            return np.zeros(len(OBS_NAMES)), info
        self._pose = TrunkPoseEstimator(
            kinematics, ep.pipeline.controller.cfg.trunk_position_from_rear_feet
        )
        self._pose.reset(ep.state, ep.T_C_trunk0)
        ep.begin_tick()
        return self._observe(), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        ep = self._episode
        if ep is None:
            raise RuntimeError("CatchEnv.step before reset")
        if self.result is not None:
            raise RuntimeError("CatchEnv.step after the episode ended; call reset")
        if not ep.done:
            a = self._physical_action(action)
            ctl = ep.pipeline.controller
            for _ in range(self.frame_skip):
                ctl.drive_externally(*self._decode(a))
                if ep.end_tick():
                    break
                ep.begin_tick()
        if ep.done:
            self.result = result = ep.finish()
            obs = self._observe() if self._pose is not None else np.zeros(len(OBS_NAMES))
            return obs, terminal_reward(result, self.shaping), True, False, result_info(result)
        return self._observe(), 0.0, False, False, {}

    def close(self) -> None:
        self._abandon()

    # ------------------------------------------------------------------ for policies
    @property
    def max_episode_steps(self) -> int:
        """Steps until the episode's hard end, ``max_time_s`` (its ticks 0 … max_time_s / 1 ms,
        ``frame_skip`` a step): the :class:`~gymnasium.wrappers.TimeLimit` of
        ``gymnasium.make``. The episode's own stop rule ends it there at the latest."""
        ticks = round(self.episode_config.max_time_s / CONTROL_DT_S) + 1
        return math.ceil(ticks / self.frame_skip)

    @property
    def workspace(self) -> WorkspaceLike:
        """The front feet's workspace in C of the current episode (the rig's)."""
        if self._episode is None:
            raise RuntimeError("CatchEnv.workspace before reset")
        return self._episode.world.workspace

    @property
    def controller_config(self) -> CatchControllerConfig:
        """The controller's gains and closing settings (the preset's, with overrides)."""
        return self.episode_config.controller_cfg()

    # ------------------------------------------------------------------ internals
    def _abandon(self) -> None:
        ep = self._episode
        if ep is not None and self.result is None and not ep.done:
            ep.camera.close()
        self._episode = None

    def _physical_action(self, action: Any) -> np.ndarray:
        """The action in physical units (metres, seconds), clipped into its range; NaN and
        ±inf refused with the entry named."""
        a = checked_action(action, self._box, ACTION_NAMES)
        if not self.normalize_actions:
            return a
        return self._action_mid + self._action_half * a

    def _decode(self, a: np.ndarray) -> tuple[np.ndarray, bool]:
        """The feet targets (2, 3) in C and the close of a physical action at this tick."""
        if self.action_mode == "absolute":
            return a[:6].reshape(2, 3), bool(a[6] > 0.0)
        assert self._episode is not None
        ctl = self._episode.pipeline.controller
        t = self._episode.t_s
        # the shipped closing rule (the threshold's or the predicted contact's), fired a[6] early
        close = ctl.closing_rule(t + float(a[6]))
        # the shipped controller's own feet at this tick (its open feet glide to the target; a
        # second call of advance at the same tick in step() changes nothing)
        ctl.drive_externally(_NO_FEET, bool(close))
        base = CatchController.feet_around(*ctl.advance(t))
        return base + a[:6].reshape(2, 3), bool(close)

    def _observe(self) -> np.ndarray:
        ep, pose = self._episode, self._pose
        assert ep is not None and pose is not None
        return np.clip(observation(ep, pose), OBS_LOW, OBS_HIGH)


def observation(ep: Episode, pose: TrunkPoseEstimator) -> np.ndarray:
    """What the robot knows at the episode's current tick (between ``begin_tick`` and
    ``end_tick``), as the vector :data:`OBS_NAMES`: the latest usable measurement, the
    controller's latest target (frozen at the close), the front feet from the measured joints."""
    obs = np.zeros(len(OBS_NAMES))
    t = ep.t_s
    obs[_I["t_s"]] = t
    pipe = ep.pipeline
    for out in reversed(pipe.outcomes):
        m = out.measurement
        if m.ok and m.p_C_m is not None:
            obs[_I["measurement_valid"]] = 1.0
            obs[_I["measurement_x_C_m"] : _I["measurement_z_C_m"] + 1] = m.p_C_m
            obs[_I["measurement_age_s"]] = max(0.0, t - float(m.t_capture_s))
            break
    obs[_I["throw_started"]] = float(bool(getattr(pipe.estimator, "started", False)))
    ctl = pipe.controller
    raw, t_catch = ctl.raw_target_C_m, ctl.t_catch_s
    if raw is not None and t_catch is not None:
        obs[_I["target_valid"]] = 1.0
        obs[_I["target_x_C_m"] : _I["target_z_C_m"] + 1] = raw
        obs[_I["t_catch_s"]] = t_catch
        obs[_I["t_remain_s"]] = t_catch - t
        pred = getattr(pipe.estimator, "predictor", None)
        velocity = getattr(pred, "velocity", None)
        if callable(velocity) and getattr(pred, "ready", False):
            obs[_I["target_vx_C_m_s"] : _I["target_vz_C_m_s"] + 1] = velocity(t_catch)
    else:
        obs[_I["target_x_C_m"] : _I["target_z_C_m"] + 1] = ctl.center_C_m
    obs[_I["clip_distance_m"]] = ctl.clip_distance_m
    obs[_I["half_width_m"]] = ctl.half_width_m or 0.0  # perception's measured width; 0: none
    state = ep.state
    R, p = pose.pose(state)
    q = np.asarray(state.q_rad, dtype=float)
    dq = np.asarray(state.dq_rad_s, dtype=float)
    for i, leg in enumerate(FRONT_LEGS):
        p_leg, J = kinematics.foot_position_and_jacobian(leg, q[3 * i : 3 * i + 3])
        a = _I[f"{leg}_x_C_m"]
        obs[a : a + 3] = R @ p_leg + p
        b = _I[f"{leg}_vx_C_m_s"]
        obs[b : b + 3] = R @ (J @ dq[3 * i : 3 * i + 3])
    obs[_I["closed"]] = float(ctl.closed)
    return obs


def _no_hold(state: RobotState) -> JointCommand:  # pragma: no cover - never called
    raise RuntimeError("the scripted policy's controller copy never commands joints")


class ScriptedPolicy:
    """The shipped controller's behaviour as a policy of :class:`CatchEnv` (absolute actions):
    a copy of :class:`CatchController` with the environment's settings, fed the observation's
    target and clock, gives the feet (:meth:`CatchController.advance`,
    :meth:`CatchController.feet_around`) and the close of its closing rule.

    At ``frame_skip=1`` it reproduces the campaign's episode bit for bit (the test of
    tests/envs), for every controller without ``closed_center_follow`` (the shipped presets)
    and without missed-cycle faults; with ``follow_s`` it passes the observation's predicted
    velocity, which may differ slightly from the one the controller was given.

    Call :meth:`reset` after each ``env.reset``; then ``policy(obs)`` gives the action.
    """

    def __init__(self, env: gymnasium.Env[Any, Any]) -> None:
        base = env.unwrapped
        if (
            not isinstance(base, CatchEnv)
            or base.action_mode != "absolute"
            or base.normalize_actions
        ):
            raise ValueError(
                "ScriptedPolicy drives a CatchEnv with action_mode='absolute' in physical units "
                "(normalize_actions=False, that mode's default)"
            )
        self._env = base
        self._cfg = base.controller_config
        self._ctl: CatchController | None = None

    def reset(self) -> None:
        """Start a new episode (after ``env.reset``)."""
        self._ctl = CatchController(self._cfg, self._env.workspace, _no_hold)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        ctl = self._ctl
        if ctl is None:
            raise RuntimeError("ScriptedPolicy: call reset() after env.reset()")
        t = float(obs[_I["t_s"]])
        if obs[_I["target_valid"]] > 0.5:
            velocity = None
            if self._cfg.follow_s > 0.0:
                velocity = obs[_I["target_vx_C_m_s"] : _I["target_vz_C_m_s"] + 1].copy()
            target = obs[_I["target_x_C_m"] : _I["target_z_C_m"] + 1].copy()
            hw = float(obs[_I["half_width_m"]])
            ctl.set_target(target, float(obs[_I["t_catch_s"]]), velocity, hw if hw > 0 else None)
        center, gap = ctl.advance(t)
        feet = CatchController.feet_around(center, gap)
        return np.concatenate([feet.reshape(6), [1.0 if ctl.closed else -1.0]])


def make_catch_env(**kwargs: Any) -> gymnasium.Env[np.ndarray, np.ndarray]:
    """``quadcatch/Catch-v0``'s entry point: a :class:`CatchEnv` of ``kwargs`` in a
    :class:`~gymnasium.wrappers.TimeLimit` of its :attr:`~CatchEnv.max_episode_steps` (which
    depends on ``frame_skip`` and ``max_time_s``, so a registry's fixed number cannot say it)."""
    from gymnasium.wrappers import TimeLimit

    env = CatchEnv(**kwargs)
    return TimeLimit(env, max_episode_steps=env.max_episode_steps)


def rollout(
    env: gymnasium.Env[Any, Any],
    policy: Callable[[np.ndarray], np.ndarray],
    seed: int,
) -> tuple[dict[str, Any], float, int]:
    """Run one episode of ``env`` from ``reset(seed=seed)`` with ``policy`` (its ``reset()`` is
    called first when it has one): (the terminal step's info, the return, the steps)."""
    obs, _ = env.reset(seed=seed)
    reset = getattr(policy, "reset", None)
    if callable(reset):
        reset()
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            return dict(info), total, steps
