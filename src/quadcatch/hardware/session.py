"""A live catching session — the counterpart of the simulated episode
(:mod:`quadcatch.sim.episode`) on a real camera: open the camera (a RealSense or a recording of
one), build the pipeline from the catching settings, write the episode log and the Rerun
recording, install the emergency stop, put the robot behind the safety layer, arm it once it is
kneeling, run the loop, and close everything, in that order and whatever goes wrong.

The robot is handed in as a factory (:class:`LiveSession` ``make_robot``): the real Go1 over its
SDK, or — from the command line only — the simulated one paced to the wall clock, so this module
never imports the simulator. ``quadcatch run --camera realsense|bag:FILE`` only parses its options
into a :class:`LiveSession` and calls :func:`run_session`.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadcatch.catching.assembly import build_pipeline, log_header
from quadcatch.catching.episode_log import EpisodeLog
from quadcatch.catching.pipeline import CatchPipeline
from quadcatch.catching.settings import CatchSettings
from quadcatch.errors import InputError
from quadcatch.hardware.calibration import CameraMount
from quadcatch.hardware.clock import EpisodeClock
from quadcatch.hardware.live import LiveSummary, arm_when_kneeling, run_live, run_perception
from quadcatch.hardware.realsense import RealSenseCamera, RealSenseConfig
from quadcatch.hardware.realsense_sources import RecordingSource
from quadcatch.perception.frame import Camera
from quadcatch.perception.locate import default_yolo_locator
from quadcatch.perception.measurement import Locator
from quadcatch.perception.sensor_model import SensorModel
from quadcatch.robot.interface import Robot, RobotState
from quadcatch.robot.rig import ModelRig, load_rig
from quadcatch.robot.safety import EmergencyStop, SafeRobot, SafetyConfig, SafetyLayer

#: what a session's robot factory gets (the session's clock) and gives (the raw robot)
RobotFactory = Callable[[Callable[[], float]], Robot]
#: called after every tick with the robot's state (``None`` with perception only)
TickHook = Callable[[RobotState | None], None]


@dataclass(frozen=True)
class LiveSession:
    """One live run's settings.

    Attributes:
        catch: how the pipeline catches (method, predictor, controller, threshold, …).
        mount: the camera's mount in C (``--calibration``).
        camera: ``"realsense"`` or ``"bag:FILE"`` (a recording played in real time).
        robot: ``"none"`` (perception only), ``"go1"`` or ``"sim"``.
        make_robot: the raw robot behind the safety layer (not used with ``robot="none"``).
        dry_run: run the whole loop and log the commands, send none.
        torque_fraction: fraction (0, 1] of the Go1's torque limits the safety layer allows.
        duration_s: how long to run [s].
        width_px, height_px, serial: the RealSense stream (ignored for a recording).
        log_path: the episode log (JSON lines), or ``None``.
        command_log: the safety layer's command log (JSON lines), or ``None``.
        rerun_path: a Rerun recording, or ``None``.
        watch_keys: stop on Enter when the standard input is a terminal.
        safety: the safety layer's settings (default: arming required, ``torque_fraction`` of
            the limits).
        hardware: more to note in the episode log's header (``hardware`` table).
    """

    catch: CatchSettings
    mount: CameraMount
    camera: str = "realsense"
    robot: str = "none"
    make_robot: RobotFactory | None = None
    dry_run: bool = False
    torque_fraction: float = 0.5
    duration_s: float = 10.0
    width_px: int = 848
    height_px: int = 480
    serial: str | None = None
    log_path: Path | None = None
    command_log: Path | None = None
    rerun_path: Path | None = None
    watch_keys: bool = True
    safety: SafetyConfig | None = None
    hardware: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not 0.0 < self.torque_fraction <= 1.0:
            raise InputError(f"--torque-fraction must be in (0, 1], got {self.torque_fraction}")
        if self.robot not in ("none", "go1", "sim"):
            raise InputError(f"robot must be none, go1 or sim, got {self.robot!r}")
        if self.robot != "none" and self.make_robot is None:
            raise InputError(f"robot {self.robot!r} needs a robot factory (make_robot)")

    @property
    def recording(self) -> str | None:
        """The recording of ``camera="bag:FILE"`` (``None`` for a live camera)."""
        return self.camera[4:] if self.camera.startswith("bag:") else None


def open_camera(
    s: LiveSession, clock: Callable[[], float], log: Callable[[str], None]
) -> RealSenseCamera:
    """The session's camera: a live RealSense, or a recording played in real time."""
    bag = s.recording
    if bag is None:
        cfg = RealSenseConfig(width=s.width_px, height=s.height_px, serial=s.serial)
        return RealSenseCamera(cfg, s.mount, clock=clock)
    source = RecordingSource(bag)
    width, height = source.size
    log(f"replaying {bag} ({width}×{height}) in real time")
    return RealSenseCamera(
        RealSenseConfig(width=width, height=height), s.mount, clock=clock, source=source
    )


def _episode_log(s: LiveSession, rig: ModelRig) -> EpisodeLog | None:
    if s.log_path is None:
        return None
    hardware = {"camera": s.camera, "robot": s.robot, "dry_run": s.dry_run,
                "mount": s.mount.to_toml(), **s.hardware}  # fmt: skip
    header = log_header(s.catch, rig, seed=None, hardware=hardware)
    return EpisodeLog(s.log_path, header, ticks=s.robot != "none")


def _recording_hook(
    s: LiveSession, pipeline: CatchPipeline, rig: ModelRig, outputs: contextlib.ExitStack
) -> tuple[Any, TickHook | None]:
    """The Rerun recording (written atomically, closed with ``outputs``) and its tick hook."""
    if s.rerun_path is None:
        return None, None
    from quadcatch.catching.recording import PipelineRecording
    from quadcatch.fileio import atomic_path

    tmp = outputs.enter_context(atomic_path(s.rerun_path))
    recording = PipelineRecording(tmp, name=f"quadcatch run {s.robot}")
    outputs.callback(recording.close)
    recording.attach(pipeline)
    hook = recording.live_hook(pipeline, None if s.robot == "none" else rig.T_C_trunk0)
    return recording, hook


def _drive(
    s: LiveSession,
    pipeline: CatchPipeline,
    rig: ModelRig,
    clock: Callable[[], float],
    sleep: Callable[[float], None],
    estop: EmergencyStop,
    emit: Callable[[dict[str, Any]], None],
    on_tick: TickHook | None,
    until: Callable[[], bool],
    closers: contextlib.ExitStack,
    log: Callable[[str], None],
) -> LiveSummary:
    """The loop: perception only, or the robot behind the safety layer, armed when kneeling."""
    if s.robot == "none":
        log("perception only: one JSON line per processed frame; Ctrl-C or Enter stops")
        return run_perception(pipeline, duration_s=s.duration_s, clock=clock, emit=emit,
                              estop=estop, on_tick=on_tick, until=until, sleep=sleep)  # fmt: skip
    assert s.make_robot is not None  # checked when the session was made
    raw = s.make_robot(clock)
    if s.robot == "go1":
        closers.callback(raw.close)  # type: ignore[attr-defined]
    safety = s.safety or SafetyConfig(torque_limit_fraction=s.torque_fraction, require_arming=True)
    layer = SafetyLayer(safety, control_dt_s=raw.control_dt_s, estop=estop)
    robot = SafeRobot(raw, layer, dry_run=s.dry_run, wall_clock=clock, log_path=s.command_log)
    closers.callback(robot.close)
    arm_when_kneeling(raw, robot)
    log(f"armed ({'dry run: nothing is sent' if s.dry_run else 'LIVE'}); Ctrl-C, `kill -USR1` "
        "or Enter stops")  # fmt: skip
    return run_live(pipeline, robot, duration_s=s.duration_s, clock=clock,
                    T_C_trunk0=rig.T_C_trunk0, emit=emit, on_tick=on_tick, until=until)  # fmt: skip


def run_session(
    s: LiveSession,
    *,
    emit: Callable[[dict[str, Any]], None] = lambda rec: None,
    log: Callable[[str], None] = lambda msg: None,
    clock: Callable[[], float] | None = None,
    camera: Camera | None = None,
    locator: Locator | None = None,
    sleep: Callable[[float], None] = time.sleep,
) -> dict[str, Any]:
    """Run one live session and return its summary (``type: summary``, the camera, the robot,
    the loop's counts; the recording and the Rerun file when there are).

    Args:
        emit: called with every processed frame's record (perception only) or every tick's.
        log: called with the session's progress messages (stderr in the CLI).
        clock, camera, locator, sleep: the session's episode clock, camera, locator and
            perception-loop sleep in place of the real ones (a wall clock, the RealSense of
            ``s.camera``, the shipped YOLO locator, ``time.sleep``) — tests and other cameras.
    """
    rig = load_rig()
    clock = clock if clock is not None else EpisodeClock()
    estop = EmergencyStop()
    cam = camera if camera is not None else open_camera(s, clock, log)
    elog = None
    with contextlib.ExitStack() as outputs:  # the recording appears once complete
        closers = outputs.enter_context(contextlib.ExitStack())  # robot, Go1, camera: first
        closers.callback(cam.close)
        closers.callback(estop.restore_signal_handlers)
        loc = locator if locator is not None else default_yolo_locator(SensorModel())
        elog = _episode_log(s, rig)
        pipeline = build_pipeline(s.catch, rig, cam, loc, log=elog)
        recording, on_tick = _recording_hook(s, pipeline, rig, outputs)
        estop.install_signal_handlers((signal.SIGINT, signal.SIGUSR1))
        if s.watch_keys and sys.stdin is not None and sys.stdin.isatty():
            estop.watch_keys()
        summary = _drive(s, pipeline, rig, clock, sleep, estop, emit, on_tick,
                         lambda: bool(getattr(cam, "ended", False)), closers, log)  # fmt: skip
        if recording is not None:
            recording.close(summary.to_dict())
    d = {"type": "summary", "camera": s.camera, "robot": s.robot, "dry_run": s.dry_run,
         **summary.to_dict()}  # fmt: skip
    if s.recording is not None:
        d["recording"] = s.recording
    if elog is not None:
        elog.result(d)
        elog.close()
    if s.rerun_path is not None:
        d["rerun"] = str(s.rerun_path)
    return d
