"""Running the catching pipeline live: a real camera, a real (or simulated) robot, real time.

The pipeline object is the one simulation builds
(:func:`quadcatch.catching.assembly.build_pipeline`); what changes on hardware is only where
frames and states come from and what clock runs:

* the rig — the robot-model quantities the pipeline needs: the catch frame C of the kneeling
  pose, the reachable workspace, the kneel hold (joint PD towards the keyframe + the model's
  feed-forward), the floor's height in C — comes from the shipped artefact
  (:func:`quadcatch.robot.rig.load_rig`) that the simulator writes from the one Go1 model; on a
  real robot it is the starting point a calibration refines (``docs/hardware.md``). Nothing here
  imports the simulator.
* :func:`run_live` — the 1 kHz loop over any :class:`~quadcatch.robot.safety.SafeRobot`:
  ``state → pipeline.tick → SafeRobot.command → step`` until the duration ends, a stop latches
  (emergency stop, watchdog) or the camera fails; the stop goes out before it returns.
* :func:`run_perception` — no robot at all: frames → locator → estimator; every processed
  measurement with its prediction and catch target is emitted (``quadcatch run --robot none``).
* :class:`PacedRobot` — a simulated robot stepped no faster than the wall clock, so that a real
  camera can drive it (``--camera realsense --robot sim``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quadcatch.catching.estimator import FrameOutcome
from quadcatch.catching.pipeline import CatchPipeline
from quadcatch.errors import HardwareError
from quadcatch.perception.measurement import measurement_dict
from quadcatch.robot.interface import JointCommand, Robot, RobotState
from quadcatch.robot.safety import EmergencyStop, SafeRobot

Emit = Callable[[dict[str, Any]], None]
#: called after every control tick with the new state (``run_live``), or after every poll of the
#: camera with None (``run_perception``): a recording's hook (``quadcatch run --rerun``)
OnTick = Callable[[RobotState | None], None]


def outcome_record(out: FrameOutcome) -> dict[str, Any]:
    """One processed measurement as a JSON-able record (``--robot none`` output, one per line)."""
    return {
        "type": "frame",
        "t_s": float(out.t_processed_s),
        "measurement": measurement_dict(out.measurement),
        "throw_started": bool(out.throw_started),
        "used": bool(out.used),
        "prediction": out.prediction,
        "target": out.target_dict(),
    }


@dataclass
class LiveSummary:
    """What a live run did."""

    ticks: int
    duration_s: float
    frames: int
    targets: int
    stop_reason: str | None
    closed: bool
    safety_counts: dict[str, int]
    late_ticks: int
    camera: dict[str, Any]
    link: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def _camera_health(camera: object) -> dict[str, Any]:
    health = getattr(camera, "health", None)
    return dict(health().__dict__) if callable(health) else {}


def arm_when_kneeling(robot: Robot, safety: SafeRobot, *, settle_ticks: int = 20) -> None:
    """Read a few fresh states from ``robot`` (nothing is commanded), check the kneeling pose
    (:func:`~quadcatch.robot.safety.check_kneeling`), then arm ``safety``'s layer.

    Raises:
        SafetyError: the robot is not kneeling (joints, trunk elevation, or still moving).
    """
    from quadcatch.errors import SafetyError
    from quadcatch.robot.safety import check_kneeling

    for _ in range(settle_ticks):
        robot.step()
    ok, why = check_kneeling(robot.state())
    if not ok:
        raise SafetyError(f"not arming: the robot is not kneeling: {why}")
    safety.layer.arm()


def run_live(
    pipeline: CatchPipeline,
    robot: SafeRobot,
    *,
    duration_s: float,
    clock: Callable[[], float],
    T_C_trunk0: np.ndarray,
    emit: Emit | None = None,
    on_tick: OnTick | None = None,
    until: Callable[[], bool] | None = None,
) -> LiveSummary:
    """Tick ``pipeline`` on ``robot`` for ``duration_s`` of the episode clock, or until a stop
    (or ``until()`` is true: a simulated episode that is over).

    The robot paces the loop (its ``step`` waits for the next control tick). Every processed
    measurement is passed to ``emit``, every new state to ``on_tick``. The safety layer's stop
    (damped) is sent before return, also when the loop fails.
    """
    state = robot.state()
    pipeline.reset(state, T_C_trunk0)
    n_out = 0
    ticks = late = 0
    t_end = clock() + duration_s
    prev = clock()
    dt = robot.control_dt_s
    try:
        while clock() < t_end and not robot.stopped and not (until is not None and until()):
            cmd = pipeline.tick(state)
            robot.command(cmd)
            state = robot.step()
            ticks += 1
            now = clock()
            if now - prev > 2.0 * dt:
                late += 1
            prev = now
            if emit is not None:
                for out in pipeline.outcomes[n_out:]:
                    emit(outcome_record(out))
            n_out = len(pipeline.outcomes)
            if on_tick is not None:
                on_tick(state)
    finally:
        if not robot.stopped:
            robot.layer.trip("end of run")
        robot.step()  # the damped stop goes out
    ctl = pipeline.controller
    return LiveSummary(
        ticks=ticks,
        duration_s=float(clock() - (t_end - duration_s)),
        frames=len(pipeline.outcomes),
        targets=sum(1 for o in pipeline.outcomes if o.target_position_C_m is not None),
        stop_reason=robot.stop_reason,
        closed=bool(getattr(ctl, "closed", False)),
        safety_counts=dict(robot.layer.counts),
        late_ticks=late,
        camera=_camera_health(pipeline.camera),
        link=_link_counts(robot.robot),
    )


def _link_counts(robot: object) -> dict[str, int]:
    counts = getattr(robot, "link_counts", None)
    return dict(counts()) if callable(counts) else {}


def run_perception(
    pipeline: CatchPipeline,
    *,
    duration_s: float,
    clock: Callable[[], float],
    emit: Emit,
    estop: EmergencyStop | None = None,
    poll_s: float = 0.002,
    sleep: Callable[[float], None] = time.sleep,
    on_tick: OnTick | None = None,
    until: Callable[[], bool] | None = None,
) -> LiveSummary:
    """Perception and prediction only (no robot): frames → locator → estimator, each processed
    measurement emitted with its prediction and catch target, for ``duration_s`` (or until
    ``until()``: a recording that has played to its end).

    Honest timing as in the pipeline: a measurement is used at the later of its own
    ``t_available_s`` and the frame's delivery + the pipeline's processing time.
    """
    camera, locator, est = pipeline.camera, pipeline.locator, pipeline.estimator
    t_end = clock() + duration_s
    frames = targets = 0
    while clock() < t_end and not (estop is not None and estop.is_set()):
        if until is not None and until():
            break
        for frame in camera.frames_until(clock()):
            m = locator.locate(frame)
            t_use = max(m.t_available_s, frame.t_available_s + pipeline.processing_time_s, clock())
            out = est.process(m, t_use)
            pipeline.outcomes.append(out)
            if pipeline.log is not None:
                pipeline.log.frame(out)
            frames += 1
            targets += int(out.target_position_C_m is not None)
            emit(outcome_record(out))
        if on_tick is not None:
            on_tick(None)
        sleep(poll_s)
    return LiveSummary(
        ticks=0,
        duration_s=float(clock() - (t_end - duration_s)),
        frames=frames,
        targets=targets,
        stop_reason=None if estop is None else estop.reason,
        closed=False,
        safety_counts={},
        late_ticks=0,
        camera=_camera_health(camera),
    )


class PacedRobot:
    """A (simulated) robot stepped no faster than real time: ``step`` returns once the wall
    clock has reached the new state's time (on the episode clock, ``clock``)."""

    def __init__(
        self, robot: Robot, clock: Callable[[], float], sleep: Callable[[float], None] = time.sleep
    ):
        self.robot = robot
        self._clock = clock
        self._sleep = sleep
        self._offset = float(clock()) - robot.state().t_s

    @property
    def control_dt_s(self) -> float:
        return self.robot.control_dt_s

    def state(self) -> RobotState:
        st = self.robot.state()
        return _shift(st, self._offset)

    def command(self, cmd: JointCommand) -> None:
        self.robot.command(cmd)

    def step(self) -> RobotState:
        st = self.robot.step()
        wait = st.t_s + self._offset - float(self._clock())
        if wait > 0:
            self._sleep(wait)
        elif wait < -0.1:
            raise HardwareError(
                f"the simulated robot runs {-wait * 1e3:.0f} ms behind real time; this machine is "
                "too slow for --robot sim with a live camera"
            )
        return _shift(st, self._offset)


def _shift(st: RobotState, offset: float) -> RobotState:
    from dataclasses import replace

    return replace(st, t_s=st.t_s + offset)
