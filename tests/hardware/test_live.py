"""The hardware loop end to end: rendered frames of a throw through librealsense's software
device → RealSenseCamera → the simulation's CatchPipeline → SafeRobot → Go1LowLevelRobot → the
real SDK binding → UDP on loopback → the simulated Go1 board. Nothing here touches hardware."""

from __future__ import annotations

import time
from dataclasses import replace

import mujoco
import numpy as np
import pytest
from go1_link import RELAXED_S, board_and_robot, is_damping

from quadcatch.catching.assembly import build_pipeline, log_header
from quadcatch.catching.episode_log import EpisodeLog, read_log
from quadcatch.catching.replay import replay
from quadcatch.catching.settings import CatchSettings
from quadcatch.conventions import GRAVITY_M_S2
from quadcatch.errors import HardwareError, SafetyError
from quadcatch.hardware.clock import ClockMapperConfig
from quadcatch.hardware.live import (
    PacedRobot,
    arm_when_kneeling,
    run_live,
    run_perception,
)
from quadcatch.hardware.realsense import RealSenseCamera, RealSenseConfig
from quadcatch.hardware.software_d455 import SoftwareD455
from quadcatch.perception.camera import CameraPose
from quadcatch.perception.measurement import Measurement
from quadcatch.robot.rig import load_rig
from quadcatch.robot.safety import SafeRobot, SafetyConfig, SafetyLayer
from quadcatch.sim.go1_board import BoardConfig
from quadcatch.sim.objects import OBJECT_JOINT, add_object
from quadcatch.sim.render import CameraConfig, OnboardCamera, camera_extra
from quadcatch.sim.thrower import set_free_state
from quadcatch.sim.world import World

LATENCY_S = 0.06


class FakeClock:
    """Episode clock that advances only when slept on."""

    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        self.t += dt


class BlueBoxLocator:
    """A test locator for object B (blue) on a plain background: blue-dominant pixels → centroid
    + median depth → C. Stands in for the YOLO locator, which needs the shipped model."""

    name = "test-colour"
    processing_time_s = 0.005

    def locate(self, frame):
        rgb = frame.rgb.astype(int)
        mask = (rgb[..., 2] > rgb[..., 0] + 60) & (rgb[..., 2] > rgb[..., 1] + 30)
        d = frame.depth_m[mask]
        if mask.sum() < 6 or not np.any(d > 0):
            return Measurement.rejected(
                frame.t_capture_s, frame.t_available_s, "no_detection", source=self.name
            )
        vs, us = np.nonzero(mask)
        p = CameraPose.from_T(frame.T_C_cam).pixel_to_C(
            frame.intrinsics, float(us.mean()), float(vs.mean()), float(np.median(d[d > 0]))
        )
        return Measurement(
            frame.t_capture_s, frame.t_available_s, p, np.eye(3) * 1e-4, source=self.name
        )


@pytest.fixture(scope="module")
def throw_frames():
    """A free ballistic throw of object B from 2 m towards the catch point, rendered at 30 fps."""
    ccfg = CameraConfig(width=320, height=240, latency_s=LATENCY_S, tilt_deg=10.0)
    world = World(extras=[lambda s: add_object(s, "B"), camera_extra(ccfg)])
    world.reset(0)
    T = world.T_world_C
    p0, p1, tf = np.array([2.0, 0.0, 0.25]), world.workspace.nominal_center_C, 0.45
    v = (p1 - p0) / tf + np.array([0.0, 0.0, 0.5 * GRAVITY_M_S2 * tf])
    jnt = world.model.joint(OBJECT_JOINT)
    t_release = 0.1
    cam = OnboardCamera(world, ccfg, seed=2)
    frames = []
    while world.t_s < t_release + tf + 0.05:
        if abs(world.t_s - t_release) < 5e-4:
            set_free_state(
                world.data, int(jnt.qposadr[0]), int(jnt.dofadr[0]), T[:3, :3] @ p0 + T[:3, 3],
                np.array([1.0, 0, 0, 0]), T[:3, :3] @ v, np.zeros(3),
            )  # fmt: skip
            mujoco.mj_forward(world.model, world.data)
        if cam.capture_due():
            frames.append(cam.capture())
        world.robot.command(world.kneel_hold_command())
        world.robot.step()
    masks = [cam.object_mask(f) for f in frames]
    cam.close()
    return ccfg, frames, masks


class DeviceAtTheirTimes:
    """A SoftwareD455 whose frames appear when the (fake) clock reaches their delivery time."""

    def __init__(self, dev: SoftwareD455, frames, clock, epoch_ms: float = 4.2e6) -> None:
        self.dev, self.frames, self.clock, self.epoch_ms = dev, list(frames), clock, epoch_ms

    ended = False  # a FramesetSource: a live camera never ends

    @property
    def depth_scale_m(self) -> float:
        return self.dev.depth_scale_m

    def poll(self):
        while self.frames and self.frames[0].t_available_s <= self.clock():
            f = self.frames.pop(0)
            self.dev.push(f.index, self.epoch_ms + 1000.0 * f.t_capture_s, f.rgb, f.depth_m)
        return self.dev.poll()

    def stop(self) -> None:
        self.dev.stop()


def test_the_colour_locator_finds_the_rendered_object(throw_frames):
    _, frames, masks = throw_frames
    loc = BlueBoxLocator()
    errs = []
    for f, mask in zip(frames, masks, strict=True):
        m = loc.locate(f)
        if mask.sum() > 30:
            assert m.ok, m.reason
            errs.append(float(np.linalg.norm(m.p_C_m - f.truth_p_C_m)))
    assert len(errs) >= 6
    assert np.median(errs) < 0.08  # no face → centre correction: within the box (½ diagonal 8 cm)


def test_live_loop_catches_over_the_wire(throw_frames, tmp_path):
    """In real time: the frames appear at their delivery times on the host's clock, the robot is
    the board's simulated Go1 over the real binding (watchdog relaxed to 250 ms: two shared CI
    cores; the 10 ms default is exercised in test_wire_faults)."""
    ccfg, frames, _ = throw_frames
    plant_world = World()
    plant_world.reset(0)
    safety = SafetyConfig(
        require_arming=True, stale_state_timeout_s=RELAXED_S, max_tick_gap_s=RELAXED_S
    )
    with board_and_robot(plant_world, BoardConfig(max_run_s=30.0, record=True)) as (
        board,
        go1,
        clock,
    ):
        layer = SafetyLayer(safety, control_dt_s=go1.control_dt_s)
        robot = SafeRobot(go1, layer, wall_clock=clock, keep_records=True)
        assert layer.stop_reason == "disarmed"

        dev = SoftwareD455(ccfg.K)
        source = DeviceAtTheirTimes(dev, frames, clock)
        t0 = clock()
        shifted = [
            replace(f, t_capture_s=f.t_capture_s + t0, t_available_s=f.t_available_s + t0)
            for f in frames
        ]
        source.frames = shifted
        poses = {round(f.t_capture_s, 6): f.T_C_cam for f in shifted}
        camera = RealSenseCamera(
            RealSenseConfig(
                width=ccfg.width,
                height=ccfg.height,
                clock=ClockMapperConfig(min_latency_s=LATENCY_S),
            ),
            CameraPose.from_tilt(np.radians(10.0)),
            clock=clock,
            source=source,
            pose_at=lambda t: poses[min(poses, key=lambda k: abs(k - t))],
        )
        rig = load_rig()
        settings = CatchSettings(method="plane")
        log_path = tmp_path / "live.jsonl"
        hardware = {"camera": "realsense", "robot": "go1"}
        elog = EpisodeLog(log_path, log_header(settings, rig, seed=None, hardware=hardware))
        pipeline = build_pipeline(settings, rig, camera, BlueBoxLocator(), log=elog)
        # as `quadcatch run` does: camera, pipeline, then the robot's states, the kneel check and
        # arming right before the loop (a state read long before it would be stale)
        arm_when_kneeling(go1, robot)
        assert layer.armed
        assert board.counts.received == 0  # arming reads, it sends nothing
        summary = run_live(pipeline, robot, duration_s=0.75, clock=clock, T_C_trunk0=rig.T_C_trunk0)
        elog.result(summary.to_dict())
        elog.close()
        time.sleep(0.02)  # the last command's datagram reaches the board
        applied = list(board.applied)
    assert summary.stop_reason == "end of run", summary.stop_reason
    # The live run's log is one `quadcatch replay` reads, and replays to the same targets.
    rep = replay(read_log(log_path))
    assert rep.exact and rep.n_frames == len(frames) and rep.n_targets_logged == summary.targets

    assert summary.frames == len(frames)
    assert summary.targets >= 3
    assert summary.closed, "the feet closed on the predicted catch point"
    assert summary.stop_reason == "end of run"
    assert summary.camera["dropped"] == 0
    assert summary.link["sent"] == len(applied) == summary.ticks + 1
    assert is_damping(applied[-1].command, layer.cfg.kd_stop_nms_rad)  # the damped stop arrived
    # The front feet were commanded away from the hold (the catching PD), within the limits.
    hold_tau = rig.kneel_hold_command().tau_ff_nm
    moved = max(float(np.max(np.abs(a.command.tau_ff_nm[:6] - hold_tau[:6]))) for a in applied)
    assert moved > 0.5
    tmax = layer.cfg.torque_max_nm
    assert all(np.all(np.abs(r.torque_nm) <= tmax + 1e-6) for r in robot.records)


def test_arming_is_refused_when_the_robot_is_not_kneeling():
    w = World()
    w.reset(0, keyframe="home")  # standing on four legs
    with board_and_robot(w) as (board, go1, clock):
        robot = SafeRobot(go1, SafetyConfig(require_arming=True), wall_clock=clock)
        with pytest.raises(SafetyError, match="not kneeling"):
            arm_when_kneeling(go1, robot)
        assert not robot.layer.armed
        assert board.counts.received == 0  # nothing was ever sent


def test_perception_only_emits_measurements_predictions_and_targets(throw_frames):
    """``--robot none``: a rendered throw through the software D455, no robot: one record per
    frame, in order, each used no earlier than delivery + processing, targets once predicting."""
    ccfg, frames, _ = throw_frames
    clock = FakeClock()
    source = DeviceAtTheirTimes(SoftwareD455(ccfg.K), frames, clock)
    poses = {round(f.t_capture_s, 6): f.T_C_cam for f in frames}
    camera = RealSenseCamera(
        RealSenseConfig(
            width=ccfg.width, height=ccfg.height, clock=ClockMapperConfig(min_latency_s=LATENCY_S)
        ),
        CameraPose.from_tilt(np.radians(10.0)),
        clock=clock,
        source=source,
        pose_at=lambda t: poses[round(t, 6)],
    )
    pipeline = build_pipeline(CatchSettings(method="plane"), load_rig(), camera, BlueBoxLocator())
    recs: list[dict] = []
    summary = run_perception(
        pipeline, duration_s=0.7, clock=clock, emit=recs.append, sleep=clock.sleep
    )
    assert summary.frames == len(recs) == len(frames)
    assert [r["measurement"]["t_capture_s"] for r in recs] == pytest.approx(
        [f.t_capture_s for f in frames]
    )
    for r, f in zip(recs, frames, strict=True):
        assert r["t_s"] >= f.t_available_s + BlueBoxLocator.processing_time_s - 1e-9
    targets = [r["target"]["position_m"] for r in recs if r["target"]["position_m"] is not None]
    assert summary.targets == len(targets) >= 3
    assert all(t[0] == pytest.approx(0.25, abs=0.02) for t in targets)  # the plane method's plane


def test_paced_robot_never_runs_ahead_of_the_clock():
    w = World()
    w.reset(0)
    clock = FakeClock(t=5.0)
    paced = PacedRobot(w.robot, clock, sleep=clock.sleep)
    assert paced.state().t_s == pytest.approx(5.0)
    for _ in range(10):
        paced.command(w.kneel_hold_command())
        st = paced.step()
        assert st.t_s <= clock() + 1e-9
    assert clock() == pytest.approx(5.010)
    clock.t += 0.5  # the host fell far behind the simulated robot's real time
    with pytest.raises(HardwareError, match="behind real time"):
        paced.step()
