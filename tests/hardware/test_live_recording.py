"""``quadcatch run --camera realsense --robot go1 --dry-run --rerun FILE``: the live loop's
recording, on the stand-in SDK and camera of ``test_without_sim`` (the simulator blocked, no
MuJoCo loaded): the file reads back with every control tick's commanded and measured feet."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from test_live import LATENCY_S, throw_frames  # noqa: F401 - the rendered throw (a fixture)
from test_without_sim import dry_run_with_the_simulator_blocked

from rrd_reading import read_rrd


def test_the_live_loop_records_its_ticks_without_the_simulator(tmp_path: Path) -> None:
    rrd = tmp_path / "live.rrd"
    summary, report = dry_run_with_the_simulator_blocked(tmp_path, "--rerun", str(rrd))
    assert summary["rerun"] == str(rrd)
    assert "mujoco" not in report["modules"]
    rows, timelines = read_rrd(rrd)
    assert timelines == {"episode_time"}
    ticks = summary["ticks"]
    assert ticks > 0  # as many as this (shared, loaded) machine ran in 0.2 s
    assert rows["/world/robot/closed"] == ticks
    assert rows["/world/robot/feet/measured"] == rows["/world/robot/feet/desired"] == ticks + 1
    assert rows["/events"] == 1  # the result line (no frames came: nothing else happened)


def test_perception_only_records_every_frame_with_its_measurement(throw_frames, tmp_path):  # noqa: F811
    """``--robot none`` on the software D455: each rendered frame, its measurement with the
    covariance, and the predictions reach the file through the recording's writer thread."""
    from test_live import BlueBoxLocator, DeviceAtTheirTimes, FakeClock

    from quadcatch.catching.assembly import build_pipeline
    from quadcatch.catching.recording import PipelineRecording
    from quadcatch.catching.settings import CatchSettings
    from quadcatch.hardware.clock import ClockMapperConfig
    from quadcatch.hardware.live import run_perception
    from quadcatch.hardware.realsense import RealSenseCamera, RealSenseConfig
    from quadcatch.hardware.software_d455 import SoftwareD455
    from quadcatch.perception.camera import CameraPose
    from quadcatch.robot.rig import load_rig

    ccfg, frames, _ = throw_frames
    clock = FakeClock()
    source = DeviceAtTheirTimes(SoftwareD455(ccfg.K), frames, clock)
    poses = {round(f.t_capture_s, 6): f.T_C_cam for f in frames}
    camera = RealSenseCamera(
        RealSenseConfig(width=ccfg.width, height=ccfg.height,
                        clock=ClockMapperConfig(min_latency_s=LATENCY_S)),
        CameraPose.from_tilt(np.radians(10.0)), clock=clock, source=source,
        pose_at=lambda t: poses[round(t, 6)],
    )  # fmt: skip
    pipeline = build_pipeline(CatchSettings(method="plane"), load_rig(), camera, BlueBoxLocator())
    rrd = tmp_path / "desk.rrd"
    rec = PipelineRecording(rrd)
    rec.attach(pipeline)
    hook = rec.live_hook(pipeline)
    summary = run_perception(pipeline, duration_s=0.7, clock=clock, emit=lambda r: None,
                             sleep=clock.sleep, on_tick=hook)  # fmt: skip
    rec.close(summary.to_dict())
    rows, _ = read_rrd(rrd)
    assert rows["/world/camera"] == summary.frames == len(frames)
    assert rows["/world/camera/image"] == len(frames) + 1  # every frame + the pinhole
    n_ok = sum(1 for o in pipeline.outcomes if o.measurement.ok)
    assert rows["/world/object/measurements"] == rows["/world/object/covariance"] == n_ok
    assert rows["/world/prediction/catch_point"] == summary.targets >= 3
