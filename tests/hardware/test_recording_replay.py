"""A RealSense recording through the live pipeline (``--camera bag:FILE``): rendered simulator
frames recorded by librealsense's own recorder (``rs.recorder`` on the software D455; pyrealsense2
2.59 records ROS2 ``.db3`` only, and plays ``.db3`` and ROS1 ``.bag``), played back in real time
by :class:`RecordingSource` into :class:`RealSenseCamera`: the recorded pixels, depth units,
intrinsics and hardware timestamps come out; ``quadcatch run`` replays it to its end."""

from __future__ import annotations

import json
import time

import mujoco
import numpy as np
import pytest

from quadcatch.cli.main import main
from quadcatch.errors import HardwareError
from quadcatch.hardware.clock import ClockMapperConfig, EpisodeClock
from quadcatch.hardware.realsense import RealSenseCamera, RealSenseConfig
from quadcatch.hardware.realsense_sources import RecordingSource
from quadcatch.hardware.software_d455 import SoftwareD455
from quadcatch.perception.camera import CameraPose
from quadcatch.perception.sensor_model import SensorModel
from quadcatch.sim.objects import OBJECT_JOINT, add_object
from quadcatch.sim.render import CameraConfig, OnboardCamera, camera_extra
from quadcatch.sim.thrower import set_free_state
from quadcatch.sim.world import World

EPOCH_MS = 123456.0  # the recorded device clock at the first frame


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """Eight rendered frames of object B flying at the kneeling robot, recorded at 30 fps."""
    ccfg = CameraConfig(width=320, height=240, tilt_deg=10.0)
    world = World(extras=[lambda s: add_object(s, "B"), camera_extra(ccfg)])
    world.reset(0)
    jnt = world.model.joint(OBJECT_JOINT)
    T = world.T_world_C
    set_free_state(
        world.data, int(jnt.qposadr[0]), int(jnt.dofadr[0]),
        T[:3, :3] @ np.array([1.6, 0.0, 0.1]) + T[:3, 3], np.array([1.0, 0, 0, 0]),
        T[:3, :3] @ np.array([-3.0, 0.0, 1.5]), np.zeros(3),
    )  # fmt: skip
    mujoco.mj_forward(world.model, world.data)
    cam = OnboardCamera(world, ccfg, SensorModel(), seed=1)
    frames = []
    while len(frames) < 8:
        if cam.capture_due():
            frames.append(cam.capture())
        world.robot.command(world.kneel_hold_command())
        world.robot.step()
    cam.close()
    path = tmp_path_factory.mktemp("rec") / "throw.db3"
    dev = SoftwareD455(frames[0].intrinsics, record_to=str(path))
    stamps = []
    for i, f in enumerate(frames):
        stamps.append(EPOCH_MS + 1000.0 * (f.t_capture_s - frames[0].t_capture_s))
        dev.push(i + 1, stamps[-1], f.rgb, f.depth_m)
        time.sleep(1.0 / 30.0)  # the recorder stores arrival times: playback is paced by them
    dev.stop()
    del dev
    return path, frames, np.array(stamps)


def test_a_recording_plays_through_the_camera_with_its_own_timestamps(recording):
    path, frames, stamps = recording
    clock = EpisodeClock()
    source = RecordingSource(str(path))
    assert source.size == (320, 240) and source.depth_scale_m == pytest.approx(0.001)
    camera = RealSenseCamera(
        RealSenseConfig(width=320, height=240, clock=ClockMapperConfig(min_latency_s=0.0)),
        CameraPose.from_tilt(np.radians(10.0)),
        clock=clock,
        source=source,
    )
    got = []
    t0 = time.monotonic()
    while not camera.ended:
        assert time.monotonic() - t0 < 10.0, "the recording never ended"
        got += camera.frames_until(clock())
        time.sleep(0.005)
    camera.close()
    # librealsense's syncer hands the first pair out unpaired (as a live D455 does at start),
    # and the playback's end can leave the last one unpaired: the rest, in order, unchanged. A
    # machine too loaded to keep the 30 fps pace loses frames — at recording (the recorder
    # pairs by arrival) or to librealsense's playback queue (counted as dropped) — so the count
    # has a floor, not an exact value (seen on CI's 2 cores: 5 of 8, none counted)
    h = camera.health()
    assert len(got) >= 3 and len(got) + h.dropped <= len(frames)
    which = [next(i for i, f in enumerate(frames) if np.array_equal(f.rgb, g.rgb)) for g in got]
    assert which == sorted(set(which))
    for out, i in zip(got, which, strict=True):
        src = frames[i]
        ok = src.depth_m > 0
        np.testing.assert_allclose(out.depth_m[ok], src.depth_m[ok], atol=0.0006)
        assert np.all(out.depth_m[~ok] == 0)
        a, b = out.intrinsics, src.intrinsics  # librealsense stores them as float32
        assert (a.width, a.height, a.model) == (b.width, b.height, b.model)
        np.testing.assert_allclose([a.fx, a.fy, a.ppx, a.ppy], [b.fx, b.fy, b.ppx, b.ppy], 1e-6)
        assert out.t_capture_s <= out.t_available_s
    # each capture time is the frame's recorded hardware timestamp plus ClockMapper's offset,
    # which only ever falls (the smallest arrival − stamp so far; the playback's arrival jitter
    # on a loaded machine moves it by milliseconds): the recorded stamps, not arrival times
    offsets = np.array([f.t_capture_s for f in got]) - stamps[which] * 1e-3
    assert np.all(np.diff(offsets) <= 1e-9)
    assert np.ptp(offsets) < 0.1
    assert h.timestamp_domain == "hardware_clock" and h.stalls == 0
    assert h.depth_units_m == pytest.approx(0.001)


def test_quadcatch_run_replays_a_recording_to_its_end(recording, tmp_path, capsys):
    path, frames, _ = recording
    cal = tmp_path / "cal.toml"
    cal.write_text("[mount]\ntilt_deg = 10.0\nposition_C_m = [0.05, 0.0, 0.3]\n")
    t0 = time.monotonic()
    rc = main(["run", "--camera", f"bag:{path}", "--robot", "none", "--calibration", str(cal),
               "--duration", "30"])  # fmt: skip
    took = time.monotonic() - t0
    lines = [json.loads(s) for s in capsys.readouterr().out.splitlines()]
    assert rc == 0
    *recs, summary = lines
    assert summary["type"] == "summary" and summary["recording"] == str(path)
    cam = summary["camera"]
    assert summary["frames"] == len(recs) == cam["frames"] >= 2
    # the detector is slower than 30 fps on a loaded machine: librealsense's queue drops what
    # it cannot keep, and the camera counts the gaps
    assert cam["frames"] + cam["dropped"] >= len(frames) - 2
    assert took < 30.0  # ended with the recording, not with --duration
    assert all(r["type"] == "frame" for r in recs)


def test_bad_recordings_are_named(tmp_path, capsys):
    assert main(["run", "--camera", "bag:/no/such.bag", "--robot", "none"]) == 2
    assert "no recording at" in capsys.readouterr().err
    assert main(["run", "--camera", f"bag:{tmp_path / 'x.mp4'}", "--robot", "none"]) == 2
    assert ".bag (ROS1) or .db3" in capsys.readouterr().err
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"not a bag")
    with pytest.raises(HardwareError, match="could not play the RealSense recording"):
        RecordingSource(str(junk))
