"""One simulated throw and catch: the world, the thrower, the camera and the catching pipeline,
ticked together at 1 kHz until the object is held, falls, or time runs out.

:func:`run_episode` (``EpisodeConfig``, seed) → :class:`EpisodeResult`. The robot starts kneeling
(the stand-up's end pose); the thrower carries the object along its arc and releases it ≈ 2 m in
front; the onboard camera delivers 30 fps frames (oracle: ground truth through the sensor model,
nothing rendered; yolo: rendered RGB-D + the shipped detector); the :class:`CatchPipeline` turns
them into targets and torques, every command passing the safety layer (:class:`SafeRobot`) and
the actuator model on its way to the joints.

**Success** (seed paper Sec. IV: "the legs close and hold the object without it falling"), here,
anchored on the object's **true arrival** ``t_arrival`` (its contact-free path crossing the catch
plane x = x_offset) and not on the controller's own close time — a strategy that declared "close"
early would otherwise shorten the hold it must survive: the feet closed, the object never touched
the floor from release until ``t_arrival + hold_s``, and it was *held* — touching the left and
the right front leg's calf/foot at the same time — at ``t_arrival + hold_s`` and in ≥ 95 % of the
ticks from ``t_arrival + 0.5 s`` to ``t_arrival + hold_s`` (hold_s = 1 s). Resting on the trunk
alone or hanging on one foot is not held.

**Contact.** Every robot–object contact is an explicit pair with physically sourced parameters
(:mod:`quadcatch.sim.contact`); with ``contact="ensemble"`` (the default) each throw draws its
materials from the stated ranges from its own seed stream, sets them on the cached world after
the reset, and stores them in the result (``extra["contact"]``), so the seed replays the throw
exactly. The physics step is :data:`~quadcatch.conventions.CATCH_SIM_DT_S` (0.2 ms), fine enough
for the stiffest contact of the ranges.

**Failure reasons**, checked in this order:

``never_closed``
    no target ever made ``t_remain < t_thresh`` (no prediction, or the object never came).
``out_of_reach``
    the frozen target had to be clipped by more than 2 cm onto the closed-feet workspace, or
    the object's true path never entered that workspace.
``dropped``
    the object was held (≥ 20 consecutive ticks) but not at the end.
``closed_too_late``
    the feet were told to close only after the true path had reached the frozen catch point.
``knocked_away``
    the object hit the robot before the feet closed (and was not held afterwards).
``closed_too_early``
    the first contact with a front calf/foot came more than 15 ms before the object's true path
    reached the frozen catch point: the closing feet were in its way.
``closed_too_late``
    no front calf/foot contact at all, or the first one came more than 15 ms after the true
    arrival: the object went through the open feet.
``knocked_away`` (again)
    the object touched the feet on time but bounced off.
``standup_failed``
    only with ``start="standup"``: the stand-up did not end in a held kneel.

The ±15 ms band is the catch's timing tolerance measured by the project's early feasibility
study.

**Power** (:mod:`quadcatch.sim.power`): measured motor torques and joint velocities over the
window 0.5 s before to 1 s after the true arrival (the free-flight path's crossing of
``x = x_offset``).

**Speed.** Worlds are compiled once per process and configuration and reset for each episode
(``mj_resetData`` clears all state, so a reused world runs bit for bit as a fresh one; a test
checks it). Oracle perception renders nothing.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from typing import Any, Protocol

import numpy as np

from quadcatch.catching import assembly
from quadcatch.catching.episode_log import EpisodeLog
from quadcatch.catching.estimator import Estimator
from quadcatch.catching.pipeline import CatchPipeline
from quadcatch.config import to_dict
from quadcatch.conventions import X_OFFSET_M
from quadcatch.perception.frame import Camera
from quadcatch.perception.measurement import Locator
from quadcatch.perception.sensor_model import SensorModel
from quadcatch.robot.interface import Robot, RobotState
from quadcatch.robot.safety import SafeRobot, SafetyLayer
from quadcatch.robot.workspace import Workspace
from quadcatch.seeds import episode_streams, fault_stream
from quadcatch.sim.episode_config import REASONS, EpisodeConfig
from quadcatch.sim.episode_result import (
    EpisodeResult,
    EpisodeTrace,
    TruePath,
    build_result,
    standup_failed,
)
from quadcatch.sim.episode_world import get_flight, get_world, set_contact
from quadcatch.sim.faults import FaultyCamera, FaultyLocator, MissedCycles
from quadcatch.sim.object_contacts import ObjectContacts
from quadcatch.sim.perception import make_perception
from quadcatch.sim.thrower import FlightModel, Thrower, ThrowPlan, plan_throw, plane_crossing
from quadcatch.sim.world import World

#: the names of the episode's interface, importable from here: run it with an
#: :class:`EpisodeConfig`, get an :class:`EpisodeResult` with one of :data:`REASONS`
__all__ = [
    "REASONS",
    "Episode",
    "EpisodeConfig",
    "EpisodeResult",
    "TickObserver",
    "build_pipeline",
    "get_world",
    "run_episode",
]


# --------------------------------------------------------------------------------------------
# The episode
# --------------------------------------------------------------------------------------------
class Operator(Estimator, Protocol):
    """A stand-in for the estimator that knows the throw (the demonstrations' operator): told
    the plan, the true path and the workspace at the start, then it makes the targets."""

    def start(
        self, plan: ThrowPlan, path: tuple[np.ndarray, np.ndarray], workspace: Workspace
    ) -> None: ...


class TickObserver:
    """Hooks for videos and live views: called after every tick (override what you need)."""

    def on_start(self, world: World, pipeline: CatchPipeline, thrower: Thrower) -> None: ...

    def on_tick(self, world: World, pipeline: CatchPipeline) -> None: ...


def _true_path(
    flight: FlightModel, plan: ThrowPlan, t_end_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """The object's contact-free true path after release (the world's own flight dynamics)."""
    n = max(2, math.ceil((t_end_s - plan.release_t_s) / flight.timestep_s) + 1)
    ps, _ = flight.simulate(
        plan.release_pos_C, plan.release_vel_C, plan.release_quat_C, plan.spin_C_rad_s, n
    )
    ts = plan.release_t_s + flight.timestep_s * np.arange(n + 1)
    return ts, ps


def build_pipeline(
    cfg: EpisodeConfig,
    world: World,
    camera: Camera,
    locator: Locator,
    log: EpisodeLog | None = None,
    estimator: Estimator | None = None,
) -> CatchPipeline:
    """The :class:`CatchPipeline` of an episode: :func:`quadcatch.catching.assembly.build_pipeline`
    from the episode's catching settings, on the world as the rig."""
    return assembly.build_pipeline(cfg.catch_settings, world, camera, locator, log, estimator)


def run_episode(
    cfg: EpisodeConfig,
    seed: int,
    *,
    log_path: str | None = None,
    log_ticks: bool = True,
    observer: TickObserver | None = None,
    operator: Operator | None = None,
    render_scene: bool = False,
) -> EpisodeResult:
    """Run one throw and catch (see the module docstring): an :class:`Episode` ticked until it
    is done.

    Args:
        cfg: the episode's settings.
        seed: the throw's seed (a campaign derives it per throw; the same seed gives the same
            episode bit for bit).
        log_path: write the episode log (JSON lines) there.
        log_ticks: include every tick's command in the log.
        observer: per-tick hooks (videos).
        operator: a replacement for the estimator (demonstrations): an object with
            ``process(measurement, t_now_s) -> FrameOutcome`` and ``start(plan, path, ws)``.
        render_scene: build the world with the rendered scene (textures, lights, the thrower's
            body, external cameras) even for oracle perception — for videos. Physics is the
            same (the scene's geoms are visual only).

    Raises:
        ConfigError / ArtifactError: bad settings or a missing GMM file.
    """
    episode = Episode(
        cfg, seed, log_path=log_path, log_ticks=log_ticks, observer=observer,
        operator=operator, render_scene=render_scene,
    )  # fmt: skip
    while not episode.done:
        episode.tick()
    return episode.finish()


class Episode:
    """One throw and catch that its owner ticks: :func:`run_episode` runs it to the end, the
    Gymnasium environment (:mod:`quadcatch.envs`) steps it one control tick at a time.

    Construction sets the episode up (world reset, contact draw, the optional stand-up, the
    throw's plan, perception, faults, the pipeline); then each control tick is
    :meth:`begin_tick` (the thrower's hand, the camera's capture, a missed cycle's draw, the
    pipeline taking in the measurements usable now — the targets the controller will act on)
    followed by :meth:`end_tick` (the controller's command through the safety layer, the
    physics, the trace, the stop rule); :meth:`tick` is both. Between the two halves, the
    pipeline's state is what the robot knows at this tick, and the controller can be driven
    from outside (:meth:`~quadcatch.catching.controller.CatchController.drive_externally`).
    :meth:`finish` judges the run (:func:`~quadcatch.sim.episode_result.build_result`, the one
    success rule) and closes the log and the camera. ``done`` is set when the stop rule ends
    the run (or a stand-up failed at setup: :meth:`finish` then returns that result).
    """

    def __init__(
        self,
        cfg: EpisodeConfig,
        seed: int,
        *,
        log_path: str | None = None,
        log_ticks: bool = True,
        observer: TickObserver | None = None,
        operator: Operator | None = None,
        render_scene: bool = False,
    ) -> None:
        self.cfg = cfg
        self.seed = seed
        self.observer = observer
        self._wall0 = time.perf_counter()
        self._result: EpisodeResult | None = None
        self.done = False
        rng_throw, rng_sensor, world_seed, rng_contact = episode_streams(seed)
        rendered = cfg.perception != "oracle"
        world = self.world = get_world(cfg, rendered or render_scene)
        world.reset(world_seed, keyframe="kneel")  # sets C from the kneeling keyframe
        self.contact_info = set_contact(world, cfg, rng_contact)
        t0 = 0.0
        self.standup: dict[str, Any] | None = None
        if cfg.start == "standup":
            self.standup = _stand_up(world, world_seed, cfg, observer)
            t0 = world.t_s
            if not self.standup["success"]:
                self._result = standup_failed(
                    cfg, seed, self.standup, time.perf_counter() - self._wall0
                )
                self.done = True
                return
            world.set_catch_frame_here()  # C where the robot knelt, not where the keyframe kneels
        self.t0_s = t0
        self.plan, self.thrower, self.path = _plan_throw(world, cfg, rng_throw, t0)
        if operator is not None:
            operator.start(self.plan, (self.path.ts, self.path.ps), world.workspace)

        camera, locator = make_perception(cfg, world, rng_sensor, rendered, t0)
        self.faults = _inject_faults(cfg, seed, camera, locator, self.plan)
        self.camera, locator = self.faults.camera, self.faults.locator
        self.log: EpisodeLog | None = None
        if log_path is not None:
            header = _log_header(cfg, seed, world, self.plan)
            self.log = EpisodeLog(log_path, header, ticks=log_ticks)
        self.pipeline = build_pipeline(cfg, world, self.camera, locator, self.log, operator)
        self.robot: Robot = world.robot
        if cfg.safety:
            # the compiled tick path checks commands compiled too (the same bits)
            compiled = world.tick_path == "compiled"
            layer = SafetyLayer(control_dt_s=world.robot.control_dt_s, compiled=compiled)
            self.robot = SafeRobot(world.robot, layer)
        self.state: RobotState = self.robot.state()
        # the trunk's actual pose in C now (= the keyframe's pose after a reset; after the
        # stand-up, wherever the stand-up ended); the controller's pose estimate starts from it
        self.T_C_trunk0 = world.catch_frame.T_C_world @ world.truth(contacts=False).T_world_trunk
        self.pipeline.reset(self.state, self.T_C_trunk0)
        if observer is not None:
            observer.on_start(world, self.pipeline, self.thrower)
        self._contacts = ObjectContacts(world.model)
        dt = world.cfg.control_dt_s
        self._n_max = math.ceil(cfg.max_time_s / dt) + 1
        self._t_end = t0 + cfg.max_time_s
        self.trace = EpisodeTrace(self._n_max)
        self._object_C = functools.partial(self.thrower.object_C, world.data)
        self._begun = False
        self._missed = False

    @property
    def t_s(self) -> float:
        """The episode clock at the current tick [s] (the robot state's time)."""
        return float(self.state.t_s)

    def begin_tick(self) -> None:
        """The first half of a control tick at :attr:`t_s`: the thrower's hand, the camera's
        capture when due, the missed-cycle draw, and (unless the cycle is missed) the pipeline
        taking in the measurements usable now (:meth:`CatchPipeline.perceive`)."""
        if self.done or self._begun:
            raise RuntimeError("Episode.begin_tick: the episode is done or the tick has begun")
        t = self.t_s
        self.before_physics(t)
        self._c0 = time.perf_counter()
        missed = self.faults.missed
        self._missed = missed is not None and missed.miss()  # a missed cycle: the last command
        if not self._missed:
            self.pipeline.perceive(t)
        self._begun = True

    def end_tick(self) -> bool:
        """The second half of the control tick: the controller's command (none on a missed
        cycle: the last one holds) through the safety layer, the physics, the trace, and the
        stop rule — the hold is judged until ``t_arrival + hold_s``, the object is lost, or
        ``max_time_s``. Returns :attr:`done`."""
        if not self._begun:
            raise RuntimeError("Episode.end_tick before begin_tick")
        self._begun = False
        t, trace = self.t_s, self.trace
        c0 = self._c0
        if self._missed:
            c1 = c2 = c0
        else:
            cmd = self.pipeline.control(self.state)
            c1 = time.perf_counter()
            self.robot.command(cmd)
            c2 = time.perf_counter()
        self.state = state = self.robot.step()
        c3 = time.perf_counter()
        trace.ctl_s += c1 - c0
        trace.cmd_s += c2 - c1
        trace.step_s += c3 - c2
        return self.after_physics(t, state)

    def before_physics(self, t: float) -> None:
        """The world's side of a tick before the physics step at ``t``: the thrower's hand and
        the camera's capture when due (the loopback board calls it from its own tick)."""
        trace = self.trace
        self.thrower.before_step(self.world)
        if self.camera.capture_due(t):
            self.camera.capture()
            if trace.first_capture is None:
                trace.first_capture = t

    def after_physics(self, t: float, state: RobotState) -> bool:
        """The world's side of a tick after the physics step that began at ``t`` (``state``:
        the measured state after it): the thrower, the trace (contacts, power), the observer
        and the stop rule — the hold is judged until ``t_arrival + hold_s``, the object is
        lost, or ``max_time_s``. Returns :attr:`done`."""
        trace, cfg = self.trace, self.cfg
        self.thrower.after_step(self.world)
        ctl = self.pipeline.controller
        trace.record(
            t, state, self._contacts.touching(self.world.data), self.thrower.released,
            ctl.closed, self._object_C,
        )  # fmt: skip
        if self.observer is not None:
            self.observer.on_tick(self.world, self.pipeline)
        # --- when to stop: the hold is judged until t_arrival + hold_s, power until + 1 s
        t_arrival = self.path.t_arrival_s
        if ctl.closed and ctl.t_close_s is not None:
            self._t_end = t_arrival + max(cfg.hold_s, 1.0)
        elif t > t_arrival + 0.6:
            self._t_end = t
        if trace.floor_contact and trace.t_floor is not None and t > trace.t_floor + 0.05:
            self._t_end = min(self._t_end, t)
        if t >= self._t_end - 1e-9 or trace.n >= self._n_max:
            self.done = True
        return self.done

    def tick(self) -> bool:
        """One whole control tick (:meth:`begin_tick` then :meth:`end_tick`); returns
        :attr:`done`."""
        self.begin_tick()
        return self.end_tick()

    def finish(self) -> EpisodeResult:
        """The episode's :class:`EpisodeResult` (the success rule and the failure's reason of
        :func:`build_result`); writes the log's result line and closes the log and the camera.
        Called once, when :attr:`done` (a run stopped early is judged as it stands)."""
        if self._result is not None:
            return self._result
        cfg, seed, trace, path = self.cfg, self.seed, self.trace, self.path
        final_pos = self.thrower.object_C(self.world.data).copy()
        sim_wall = time.perf_counter() - self._wall0
        result = build_result(
            cfg, seed, self.plan, self.pipeline, self.world, path, trace, final_pos, sim_wall
        )
        result.extra["contact"] = self.contact_info
        result.extra["tick_path"] = self.world.tick_path
        result.extra["first_front_contact_t_s"] = trace.first_front_contact
        result.extra["first_contact_minus_arrival_s"] = (
            None
            if trace.first_front_contact is None
            else trace.first_front_contact - path.t_arrival_s
        )
        result.extra["max_penetration_m"] = trace.max_penetration
        if cfg.faults.any:
            result.extra["faults"] = self.faults.counts()
        robot = self.robot
        if isinstance(robot, SafeRobot):
            result.extra["safety"] = {
                "counts": dict(robot.layer.counts),
                "stop_reason": robot.stop_reason,
            }
        if self.standup is not None:
            result.extra["standup"] = self.standup
        if self.log is not None:
            self.log.result(result.to_dict())
            self.log.close()
        self.camera.close()
        self._result = result
        return result


@dataclasses.dataclass
class _Faults:
    camera: Any
    locator: Any
    missed: MissedCycles | None

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for part in (self.camera, self.locator):
            if isinstance(part, (FaultyCamera, FaultyLocator)):
                out.update(part.counts)
        out["missed_cycles"] = self.missed.count if self.missed is not None else 0
        return out


def _inject_faults(
    cfg: EpisodeConfig, seed: int, camera: Camera, locator: Locator, plan: ThrowPlan
) -> _Faults:
    """Wrap the camera and the locator in the episode's faults (:mod:`quadcatch.sim.faults`)."""
    fc = cfg.faults
    if not fc.any:
        return _Faults(camera, locator, None)
    rng = fault_stream(seed)
    if fc.camera_faults:
        camera = FaultyCamera(camera, fc, rng, plan.release_t_s)
    if fc.locator_faults:
        sensor = getattr(locator, "sensor", None) or SensorModel()
        hand = np.asarray(plan.release_pos_C, dtype=float)
        locator = FaultyLocator(locator, sensor, fc, rng, hand)
    missed = MissedCycles(fc, rng) if fc.missed_cycle_prob else None
    return _Faults(camera, locator, missed)


def _plan_throw(
    world: World, cfg: EpisodeConfig, rng_throw: np.random.Generator, t0: float
) -> tuple[Any, Thrower, TruePath]:
    """The throw's plan (released ``release_time_s`` after ``t0``), the thrower holding the
    object, and the object's true contact-free path with its arrival at the catch plane."""
    flight = get_flight(world, cfg)
    tcfg = cfg.throw_config()
    if t0 > 0:
        tcfg = dataclasses.replace(tcfg, release_time_s=t0 + cfg.release_time_s)
    plan = plan_throw(tcfg, rng_throw, world.workspace, cfg.aim, flight=flight)
    thrower = Thrower(world, plan, tcfg)
    thrower.reset(world)
    ts_true, ps_true = _true_path(flight, plan, plan.release_t_s + 2.5 * plan.flight_time_s)
    cross = plane_crossing(ts_true, ps_true, X_OFFSET_M)
    t_arrival = cross[0] if cross is not None else plan.release_t_s + plan.flight_time_s
    arrival_point = None if cross is None else cross[1]
    return plan, thrower, TruePath(ts_true, ps_true, t_arrival, arrival_point)


def _stand_up(world: World, seed: int, cfg: EpisodeConfig, observer: Any) -> dict[str, Any]:
    """Run the shipped stand-up (``quadcatch.standup``) on this world, from the standing "home"
    pose onto the rear legs, and hold ``standup_hold_s``; the catch continues from there."""
    from quadcatch.sim.objects import OBJECT_JOINT, PARKING_POS_M
    from quadcatch.sim.standup_run import StandupRunConfig, run_standup

    j = world.model.joint(OBJECT_JOINT)
    qa, va = int(j.qposadr[0]), int(j.dofadr[0])

    def tick(w: Any) -> None:
        # the object waits, still, at its parking spot (off the floor) until the thrower takes it
        w.data.qpos[qa : qa + 7] = (*PARKING_POS_M, 1.0, 0.0, 0.0, 0.0)
        w.data.qvel[va : va + 6] = 0.0
        if observer is not None and hasattr(observer, "standup_tick"):
            observer.standup_tick(w)

    res = run_standup(
        StandupRunConfig(hold_s=cfg.standup_hold_s, world=world.cfg),
        world=world,
        seed=seed,
        on_tick=tick,
    )
    d = res.to_dict()
    keys = ("success", "reason", "final_pitch_deg", "target_pitch_deg", "final_height_m", "held_s")
    return {k: d[k] for k in keys}


def _log_header(cfg: EpisodeConfig, seed: int, world: World, plan: ThrowPlan) -> dict[str, Any]:
    return assembly.log_header(
        cfg.catch_settings, world, seed=seed, episode=to_dict(cfg), throw=plan.to_dict()
    )
