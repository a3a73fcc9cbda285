"""The live session (hardware/session.py) with the fakes of test_live: rendered frames through
librealsense's software device on a fake clock for perception only, the simulated Go1 board over
the real binding on loopback for a whole run — each writing a log that replays exactly, with the
catching settings stored whole in its header."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from go1_link import RELAXED_S, board_and_robot
from test_live import LATENCY_S, BlueBoxLocator, DeviceAtTheirTimes, FakeClock, throw_frames  # noqa: F401

from quadcatch.catching.episode_log import read_log
from quadcatch.catching.replay import replay
from quadcatch.catching.settings import CatchSettings
from quadcatch.errors import InputError
from quadcatch.hardware.calibration import CameraMount
from quadcatch.hardware.clock import ClockMapperConfig
from quadcatch.hardware.realsense import RealSenseCamera, RealSenseConfig
from quadcatch.hardware.session import LiveSession, run_session
from quadcatch.hardware.software_d455 import SoftwareD455
from quadcatch.perception.camera import CameraPose
from quadcatch.robot.safety import SafetyConfig
from quadcatch.sim.go1_board import BoardConfig
from quadcatch.sim.world import World

MOUNT = CameraMount(tilt_deg=10.0)


def _camera(ccfg, frames, clock):
    source = DeviceAtTheirTimes(SoftwareD455(ccfg.K), frames, clock)
    poses = {round(f.t_capture_s, 6): f.T_C_cam for f in frames}
    return RealSenseCamera(
        RealSenseConfig(width=ccfg.width, height=ccfg.height,
                        clock=ClockMapperConfig(min_latency_s=LATENCY_S)),
        CameraPose.from_tilt(np.radians(10.0)), clock=clock, source=source,
        pose_at=lambda t: poses[min(poses, key=lambda k: abs(k - t))],
    )  # fmt: skip


def test_a_perception_only_session_logs_what_replays(throw_frames, tmp_path):  # noqa: F811
    ccfg, frames, _ = throw_frames
    clock = FakeClock()
    settings = CatchSettings(method="plane", controller="catch", t_thresh_s="published")
    s = LiveSession(catch=settings, mount=MOUNT, duration_s=0.7, log_path=tmp_path / "desk.jsonl",
                    watch_keys=False)  # fmt: skip
    recs: list[dict] = []
    d = run_session(s, emit=recs.append, clock=clock, camera=_camera(ccfg, frames, clock),
                    locator=BlueBoxLocator(), sleep=clock.sleep)  # fmt: skip
    assert d["type"] == "summary" and d["robot"] == "none" and d["frames"] == len(frames)
    assert len(recs) == len(frames) and d["targets"] >= 3
    log = read_log(tmp_path / "desk.jsonl")
    # the settings whole in the header, and read back as they were given
    assert log.header["catch"] == json.loads(json.dumps(settings.to_dict()))
    assert CatchSettings.from_mapping(log.header["catch"]) == settings
    assert log.header["controller"]["t_thresh_s"] == 0.15  # "published", parsed once
    assert log.header["hardware"]["robot"] == "none"
    rep = replay(log)
    assert rep.exact and rep.n_frames == len(frames)


def test_a_session_drives_the_board_over_the_wire(throw_frames, tmp_path):  # noqa: F811
    """A whole live run through run_session: the kneel check, arming, the loop, the damped stop
    and the clean-up, on the simulated board's Go1 over the real binding, in real time."""
    ccfg, frames, _ = throw_frames
    safety = SafetyConfig(
        require_arming=True, stale_state_timeout_s=RELAXED_S, max_tick_gap_s=RELAXED_S
    )
    plant = World()
    plant.reset(0)
    with board_and_robot(plant, BoardConfig(max_run_s=30.0, record=True)) as (board, go1, clock):
        t0 = clock()
        shifted = [
            replace(f, t_capture_s=f.t_capture_s + t0, t_available_s=f.t_available_s + t0)
            for f in frames
        ]
        s = LiveSession(
            catch=CatchSettings(method="plane"), mount=MOUNT, robot="go1",
            make_robot=lambda _clock: go1, duration_s=0.75, log_path=tmp_path / "live.jsonl",
            command_log=tmp_path / "commands.jsonl", watch_keys=False, safety=safety,
        )  # fmt: skip
        d = run_session(s, clock=clock, camera=_camera(ccfg, shifted, clock),
                        locator=BlueBoxLocator())  # fmt: skip
        assert board.counts.received > 0
    assert d["robot"] == "go1" and d["stop_reason"] == "end of run", d
    assert d["frames"] == len(frames) and d["closed"]
    rep = replay(read_log(tmp_path / "live.jsonl"))
    assert rep.exact and rep.n_targets_logged == d["targets"]
    assert (tmp_path / "commands.jsonl").stat().st_size > 0


def test_bad_sessions_are_refused_naming_the_fix():
    with pytest.raises(InputError, match="torque-fraction"):
        LiveSession(catch=CatchSettings(), mount=MOUNT, torque_fraction=1.5)
    with pytest.raises(InputError, match="robot factory"):
        LiveSession(catch=CatchSettings(), mount=MOUNT, robot="go1")
    with pytest.raises(InputError, match="none, go1 or sim"):
        LiveSession(catch=CatchSettings(), mount=MOUNT, robot="spot")
    assert LiveSession(catch=CatchSettings(), mount=MOUNT, camera="bag:x.bag").recording == "x.bag"
