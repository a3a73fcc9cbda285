"""One simulated throw with every command over the Go1's real SDK binding, UDP on loopback and
the simulated board — the live path of ``quadcatch run --robot go1``, tried without a robot.

What runs where (``quadcatch run --camera sim --robot go1 --go1-ip 127.0.0.1``):

* the **board thread** (:class:`~quadcatch.sim.go1_board.Go1Board`, 127.0.0.1 only, ``command``
  pace) owns the episode's world: for each command that comes over the wire it runs one tick of
  the world's side (:meth:`Episode.before_physics`: the thrower's hand, the simulated camera's
  capture; one control tick of physics with that command; :meth:`Episode.after_physics`: the
  thrower, the trace that judges the catch and measures the power, the stop rule) and answers
  with a ``LowState``;
* the **control loop** is the live one (:func:`~quadcatch.hardware.live.run_live`): the real
  :class:`~quadcatch.hardware.go1_lowlevel.Go1LowLevelRobot` (``PowerProtect`` on every send, the
  guard thread) behind the safety layer with arming (:func:`arm_when_kneeling`), the e-stop and
  the wall-clock watchdog, at 1 kHz on the host's monotonic clock.

Two clocks: the adapter, the safety layer and the guard run on the wall clock, as on the robot;
the pipeline sees each state at the world's time of its tick (:meth:`Go1Board.time_of_tick`),
the clock the simulated camera stamps its frames with. One tick of physics per command makes the
episode the same on a slow machine as on a fast one as long as each answer is back within the
control period; a late answer shows as a repeated state (the pipeline ticks again on it and the
next command still moves the physics by one tick) and is counted. Against the same seed run
directly (:func:`~quadcatch.sim.episode.run_episode`) the wire adds the fixed point of the
commands (1/256 N m, 1/32 N m/rad, 1/16 N m s/rad), float32 states, and those late answers;
``scripts/loopback_episodes.py`` measures the difference and the loop's timing.
"""

from __future__ import annotations

import dataclasses
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.errors import ConfigError
from quadcatch.hardware.clock import EpisodeClock
from quadcatch.hardware.go1_lowlevel import Go1Config, Go1LowLevelRobot, LinkTiming
from quadcatch.hardware.live import LiveSummary, arm_when_kneeling, run_live
from quadcatch.robot.interface import RobotState
from quadcatch.robot.safety import EmergencyStop, SafeRobot, SafetyConfig, SafetyLayer
from quadcatch.sim.episode import Episode, EpisodeConfig, EpisodeResult
from quadcatch.sim.faults import CameraWrapper
from quadcatch.sim.go1_board import BoardConfig, Go1Board, free_udp_port
from quadcatch.sim.world import World


@dataclass(frozen=True)
class LoopbackConfig:
    """How the loopback episode talks to its board.

    Attributes:
        safety: the safety layer of the live run (arming required, as on the robot).
        power_protect_level: the SDK's PowerProtect level (``--power-protect``).
        guard_timeout_s: the adapter's guard thread (``Go1Config.guard_timeout_s``).
        board: the board's settings (its host, port and peer are chosen here: 127.0.0.1, free
            ports).
        go1_ip: the board's address; only loopback.
    """

    safety: SafetyConfig = field(default_factory=lambda: SafetyConfig(require_arming=True))
    power_protect_level: int = 1
    guard_timeout_s: float | None = 0.05
    board: BoardConfig = field(default_factory=BoardConfig)
    go1_ip: str = "127.0.0.1"


@dataclass
class LoopTiming:
    """The control loop's timing on loopback [s].

    Attributes:
        periods_s: the wall time between consecutive control ticks (between their commands'
            sends, :func:`tick_periods`).
        latency_s: per command, from its ``Send()`` to the arrival of the first state the
            board computed after applying it (the sequence number the board echoes).
    """

    periods_s: np.ndarray
    latency_s: np.ndarray

    def summary(self, control_dt_s: float) -> dict[str, float | int]:
        """Median and p99 latency [ms], missed 1 kHz cycles (a period over 1.5 control
        periods), period jitter (standard deviation and p99 of |period − dt|) [ms]."""
        per, lat = self.periods_s, self.latency_s
        dev = np.abs(per - control_dt_s) if per.size else np.zeros(1)
        return {
            "ticks": int(per.size),
            "latency_median_ms": _ms(np.median(lat)) if lat.size else float("nan"),
            "latency_p99_ms": _ms(np.percentile(lat, 99)) if lat.size else float("nan"),
            "latency_max_ms": _ms(np.max(lat)) if lat.size else float("nan"),
            "missed_cycles": int(np.sum(per > 1.5 * control_dt_s)),
            "jitter_std_ms": _ms(np.std(per)) if per.size else float("nan"),
            "jitter_p99_ms": _ms(np.percentile(dev, 99)),
        }


def _ms(x: float) -> float:
    return round(float(x) * 1e3, 4)


def tick_periods(timing: LinkTiming, first: int, ticks: int) -> np.ndarray:
    """The wall time between consecutive control ticks [s], from when their commands left: each
    of the loop's ``ticks`` steps sends one (the first is ``timing.sent[first]``), and the
    damped stop after them one more; ``ticks`` periods (a damping the adapter's guard sent
    between two ticks splits that period in two)."""
    t = np.array([ts for _, ts in timing.sent[first : first + ticks + 1]], dtype=float)
    return np.diff(t)


def command_latencies(timing: LinkTiming) -> np.ndarray:
    """Per command sent, the time until the first new state echoing its sequence number (or a
    later one) arrived [s]; commands no state answered are left out."""
    sent = np.array(timing.sent, dtype=float).reshape(-1, 2)
    fresh = np.array(timing.fresh, dtype=float).reshape(-1, 3)
    if not len(sent) or not len(fresh):
        return np.zeros(0)
    t_arr, echo = fresh[:, 0], fresh[:, 2]
    best = np.maximum.accumulate(echo)  # the newest command a state so far reflects
    idx = np.searchsorted(best, sent[:, 0], side="left")
    ok = idx < len(best)
    return t_arr[idx[ok]] - sent[ok, 1]


@dataclass
class LoopbackResult:
    """A loopback episode: the episode's judged result, the live loop's summary, the board's
    and the link's counts, the loop's timing."""

    result: EpisodeResult
    live: LiveSummary
    board: dict[str, Any]
    timing: LoopTiming
    control_dt_s: float

    def to_dict(self) -> dict[str, Any]:
        d = self.result.to_dict()
        d["loopback"] = {
            "live": self.live.to_dict(),
            "board": self.board,
            "timing": self.timing.summary(self.control_dt_s),
        }
        return d


class _LockedCamera(CameraWrapper):
    """The pipeline's view of the simulated camera, whose captures the board thread makes."""

    def __init__(self, camera: Any, lock: threading.Lock) -> None:
        super().__init__(camera)
        self._lock = lock

    def frames_until(self, t_s: float) -> list[Any]:
        with self._lock:
            return list(self.camera.frames_until(t_s))


class _OnBoardTime:
    """The pipeline as ``run_live`` drives it, fed each state at the world's time of its tick."""

    def __init__(self, pipeline: Any, go1: Go1LowLevelRobot, board: Go1Board) -> None:
        self._pipeline, self._go1, self._board = pipeline, go1, board

    def __getattr__(self, name: str) -> Any:
        return getattr(self._pipeline, name)

    def _shifted(self, state: RobotState) -> RobotState:
        tick = self._go1.tick
        if tick is None:
            return state
        return dataclasses.replace(state, t_s=self._board.time_of_tick(tick))

    def reset(self, state: RobotState, T_C_trunk0: np.ndarray) -> None:
        self._pipeline.reset(self._shifted(state), T_C_trunk0)

    def tick(self, state: RobotState) -> Any:
        return self._pipeline.tick(self._shifted(state))


class _EpisodeHooks:
    """The world's side of the episode's ticks, run by the board thread."""

    def __init__(self, episode: Episode) -> None:
        self.episode = episode

    def before_step(self, world: World) -> None:
        if not self.episode.done:
            self.episode.before_physics(world.t_s)

    def after_step(self, world: World, t_before_s: float) -> None:
        if not self.episode.done:
            self.episode.after_physics(t_before_s, world.measured_state())


def run_loopback_episode(
    cfg: EpisodeConfig,
    seed: int,
    lcfg: LoopbackConfig | None = None,
    *,
    estop: EmergencyStop | None = None,
    log_path: str | None = None,
    command_log: str | Path | None = None,
) -> LoopbackResult:
    """Run one throw over the real SDK, UDP and the simulated board (module docstring).

    Args:
        cfg: the episode (perception, method, object, aim, ...); it starts kneeling.
        seed: the throw's seed (the same as ``run_episode``'s).
        lcfg: the link's and the safety layer's settings.
        estop: the emergency stop the safety layer watches (signals, keys).
        log_path: the episode log (JSON lines), as ``run_episode`` writes it.
        command_log: every command the safety layer filtered, as JSON lines.

    Raises:
        ConfigError: ``start="standup"`` (the stand-up runs before the link exists), or a
            board address that is not loopback.
        SafetyError: the robot was not kneeling when the run tried to arm.
    """
    lcfg = lcfg if lcfg is not None else LoopbackConfig()
    if cfg.start != "kneel":
        raise ConfigError(
            f"the loopback episode starts kneeling (start='kneel'), got start={cfg.start!r}: "
            "the simulated stand-up does not go through the board"
        )
    episode = Episode(cfg, seed, log_path=log_path)
    world = episode.world
    lock = threading.Lock()
    episode.pipeline.camera = _LockedCamera(episode.pipeline.camera, lock)
    local = free_udp_port()
    bcfg = dataclasses.replace(
        lcfg.board,
        pace="command",
        host=lcfg.go1_ip,
        port=0,
        peer=(lcfg.go1_ip, local),
        max_run_s=max(lcfg.board.max_run_s, cfg.max_time_s + 10.0),
    )
    clock = EpisodeClock()
    board = Go1Board(world, bcfg, hooks=_EpisodeHooks(episode), lock=lock, clock=clock)
    go1: Go1LowLevelRobot | None = None
    robot: SafeRobot | None = None
    try:
        clock.start()
        board.start()
        go1 = Go1LowLevelRobot(
            Go1Config(
                robot_ip=lcfg.go1_ip, robot_port=board.port, local_port=local,
                power_protect_level=lcfg.power_protect_level,
                guard_timeout_s=lcfg.guard_timeout_s, stamp_sequence=True, record_timing=True,
            ),
            clock=clock,
        )  # fmt: skip
        layer = SafetyLayer(lcfg.safety, control_dt_s=go1.control_dt_s, estop=estop)
        robot = SafeRobot(go1, layer, wall_clock=clock, log_path=command_log)
        arm_when_kneeling(go1, robot)  # sends nothing: no command yet
        n_before = len(go1.timing.sent) if go1.timing is not None else 0
        pipeline: Any = _OnBoardTime(episode.pipeline, go1, board)
        live = run_live(
            pipeline, robot, duration_s=cfg.max_time_s + 1.0, clock=clock,
            T_C_trunk0=episode.T_C_trunk0, until=lambda: episode.done,
        )  # fmt: skip
    finally:
        if robot is not None:
            robot.close()
        if go1 is not None:
            go1.close()
        board.stop()
    link = go1.timing or LinkTiming([], [])
    timing = LoopTiming(tick_periods(link, n_before, live.ticks), command_latencies(link))
    with lock:
        result = episode.finish()
    result.extra["safety"] = {"counts": live.safety_counts, "stop_reason": live.stop_reason}
    return LoopbackResult(result, live, board.counts.to_dict(), timing, go1.control_dt_s)
