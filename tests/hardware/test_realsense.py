"""The RealSense adapter through librealsense's own software path (``software_device``):
rendered simulator frames in, the adapter's frames out, equal to the simulator camera's to within
depth quantisation; alignment and colour intrinsics; timestamp mapping; drops and stalls."""

from __future__ import annotations

import sys

import mujoco
import numpy as np
import pytest

from quadcatch.errors import ConfigError, HardwareError
from quadcatch.hardware.calibration import CameraMount
from quadcatch.hardware.clock import ClockMapperConfig
from quadcatch.hardware.realsense import RealSenseCamera, RealSenseConfig
from quadcatch.hardware.realsense_sources import import_realsense
from quadcatch.hardware.software_d455 import SoftwareD455
from quadcatch.perception.camera import CameraPose, Intrinsics
from quadcatch.perception.sensor_model import SensorModel
from quadcatch.sim.objects import OBJECT_JOINT, add_object
from quadcatch.sim.render import CameraConfig, OnboardCamera, camera_extra
from quadcatch.sim.scene import add_scene
from quadcatch.sim.thrower import set_free_state
from quadcatch.sim.world import World

DEVICE_EPOCH_MS = 81234.5  # the device clock's reading at episode time 0
LATENCY_S = 0.08


class FakeClock:
    def __init__(self, t: float = 0.0) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


def assert_same_K(a: Intrinsics, b: Intrinsics) -> None:
    """Equal up to librealsense's float32 storage of the intrinsics."""
    assert (a.width, a.height, a.model) == (b.width, b.height, b.model)
    np.testing.assert_allclose([a.fx, a.fy, a.ppx, a.ppy], [b.fx, b.fy, b.ppx, b.ppy], rtol=1e-6)
    np.testing.assert_allclose(a.coeffs, b.coeffs, atol=1e-7)


def measure(frame, mask) -> np.ndarray:
    """A simple locator: the mask's pixel centroid + median valid depth → point in C."""
    vs, us = np.nonzero(mask)
    d = frame.depth_m[vs, us]
    d = d[d > 0]
    pose = CameraPose.from_T(frame.T_C_cam)
    return pose.pixel_to_C(
        frame.intrinsics, float(us.mean()), float(vs.mean()), float(np.median(d))
    )


@pytest.fixture(scope="module")
def rendered():
    """Ten frames of the simulator's onboard camera (RGB + depth through the sensor model) while
    object B flies towards the kneeling robot."""
    ccfg = CameraConfig(width=320, height=240, latency_s=LATENCY_S, tilt_deg=10.0)
    world = World(extras=[lambda s: add_object(s, "B"), camera_extra(ccfg), lambda s: add_scene(s)])
    world.reset(0)
    jnt = world.model.joint(OBJECT_JOINT)
    T = world.T_world_C
    p_W = T[:3, :3] @ np.array([1.6, 0.0, 0.1]) + T[:3, 3]
    v_W = T[:3, :3] @ np.array([-3.0, 0.0, 1.5])
    set_free_state(
        world.data,
        int(jnt.qposadr[0]),
        int(jnt.dofadr[0]),
        p_W,
        np.array([1.0, 0, 0, 0]),
        v_W,
        np.zeros(3),
    )
    mujoco.mj_forward(world.model, world.data)
    cam = OnboardCamera(world, ccfg, SensorModel(), seed=1)
    frames = []
    while len(frames) < 10:
        if cam.capture_due():
            frames.append(cam.capture())
        world.robot.command(world.kneel_hold_command())
        world.robot.step()
    masks = [cam.object_mask(f) for f in frames]
    cam.close()
    return ccfg, frames, masks


def sim_poses(frames):
    """``t_capture → T_C_cam`` of the simulated camera (what the trunk's estimated pose × mount
    gives on hardware)."""
    poses = {round(f.t_capture_s, 6): f.T_C_cam for f in frames}
    return lambda t: poses[round(t, 6)]


def make_camera(K: Intrinsics, depth_K: Intrinsics | None = None, clock=None, pose_at=None, **kw):
    dev = SoftwareD455(K, depth_K, depth_to_color_m=kw.pop("depth_to_color_m", (0.0, 0.0, 0.0)))
    cfg = RealSenseConfig(
        width=K.width,
        height=K.height,
        clock=ClockMapperConfig(min_latency_s=kw.pop("min_latency_s", LATENCY_S)),
        **kw,
    )
    clock = clock or FakeClock()
    cam = RealSenseCamera(
        cfg, CameraPose.from_tilt(np.radians(10.0)), clock=clock, source=dev, pose_at=pose_at
    )
    return dev, cam, clock


def warm_up(dev: SoftwareD455, cam: RealSenseCamera, clock: FakeClock) -> None:
    """librealsense's syncer hands out the very first pair unpaired (it has not yet seen both
    streams); a real D455 does the same at start. Push one pair before the episode."""
    K = dev.color_K
    dev.push(
        0,
        DEVICE_EPOCH_MS - 1000.0 / 30.0,
        np.zeros((K.height, K.width, 3), np.uint8),
        np.zeros((K.height, K.width)),
    )
    clock.t = -1.0 / 30.0 + LATENCY_S
    assert cam.frames_until(clock.t) == []


def test_rendered_frames_round_trip_through_librealsense(rendered):
    ccfg, frames, masks = rendered
    K = ccfg.K
    dev, cam, clock = make_camera(K, pose_at=sim_poses(frames))
    out = []
    for f in frames:
        dev.push(f.index, DEVICE_EPOCH_MS + 1000.0 * f.t_capture_s, f.rgb, f.depth_m)
        clock.t = f.t_available_s
        got = cam.frames_until(clock.t)
        assert len(got) == 1
        out.append(got[0])
    assert_same_K(cam.intrinsics, K)
    for f, g, mask in zip(frames, out, masks, strict=True):
        assert g.index == f.index
        assert g.t_capture_s == pytest.approx(f.t_capture_s, abs=1e-6)
        assert g.t_available_s == f.t_available_s
        np.testing.assert_array_equal(g.rgb, f.rgb)
        assert g.depth_m.dtype == np.float32
        np.testing.assert_allclose(g.depth_m, f.depth_m, atol=0.5e-3 + 1e-6)  # 1 mm z16 units
        np.testing.assert_array_equal(g.depth_m == 0, f.depth_m == 0)
        np.testing.assert_allclose(g.T_C_cam, f.T_C_cam)
        if mask.sum() > 20:
            np.testing.assert_allclose(measure(g, mask), measure(f, mask), atol=1e-3)
    h = cam.health()
    assert (h.frames, h.dropped, h.stalls) == (10, 0, 0)
    assert h.timestamp_domain == "hardware_clock"
    assert h.depth_units_m == pytest.approx(1e-3)
    assert cam.depth_scale_m == pytest.approx(1e-3)
    assert sum(int(m.sum() > 20) for m in masks) >= 5  # the object was in view
    cam.close()


def test_alignment_uses_colour_intrinsics_and_the_extrinsics():
    """Depth from a D455-like depth imager (other resolution, focal length and a 5 cm offset)
    of a wall at 2 m with a box at 1.5 m comes out in colour pixels with colour intrinsics."""
    Kc = Intrinsics.from_hfov(160, 120, 70.0)
    Kd = Intrinsics.from_hfov(128, 96, 87.0)
    tx = -0.05  # depth → colour translation along x [m]
    dev, cam, clock = make_camera(Kc, Kd, depth_to_color_m=(tx, 0.0, 0.0))
    u, v = np.meshgrid(np.arange(Kd.width), np.arange(Kd.height))
    X = (u - Kd.ppx) / Kd.fx * 2.0
    Y = (v - Kd.ppy) / Kd.fy * 2.0
    depth = np.full((Kd.height, Kd.width), 2.0)
    box = (np.abs(X) < 0.3) & (np.abs(Y) < 0.3)  # the box's footprint as seen at 2 m
    depth[box] = 1.5
    rgb = np.full((Kc.height, Kc.width, 3), 128, np.uint8)
    dev.push(1, DEVICE_EPOCH_MS, rgb, depth)
    clock.t = LATENCY_S
    (f,) = cam.frames_until(clock.t)
    assert f.intrinsics == cam.intrinsics
    assert_same_K(f.intrinsics, Kc)
    assert f.depth_m.shape == (Kc.height, Kc.width)
    # The wall at 2 m, far from the box, reads 2 m at colour pixels.
    assert f.depth_m[5, 5] == pytest.approx(2.0, abs=1e-3)
    # The box's centre (depth-frame x = 0 at 1.5 m) lands at colour u = fx·(0 + tx)/1.5 + ppx.
    uc = Kc.fx * tx / 1.5 + Kc.ppx
    vc = Kc.ppy
    assert f.depth_m[round(vc), round(uc)] == pytest.approx(1.5, abs=1e-3)
    # and its edge moved with the parallax: not where the wall point at 2 m would be.
    row = f.depth_m[round(vc)]
    box_cols = np.nonzero(np.isclose(row, 1.5, atol=1e-3))[0]
    centre = 0.5 * (box_cols.min() + box_cols.max())
    assert centre == pytest.approx(uc, abs=1.5)
    cam.close()


def test_timestamps_map_to_the_episode_clock_with_jittered_arrivals():
    K = Intrinsics.from_hfov(64, 48, 90.0)
    dev, cam, clock = make_camera(K)
    rng = np.random.default_rng(3)
    black = np.zeros((48, 64, 3), np.uint8)
    flat = np.full((48, 64), 1.0)
    errs = []
    for k in range(60):
        t_cap = k / 30.0
        jitter = rng.exponential(0.004) if k % 7 else 0.0  # queueing only adds delay
        dev.push(1 + k, DEVICE_EPOCH_MS + 1000.0 * t_cap, black, flat)
        clock.t = t_cap + LATENCY_S + jitter
        (f,) = cam.frames_until(clock.t)
        assert f.t_available_s == clock.t
        assert f.t_capture_s <= f.t_available_s
        errs.append(f.t_capture_s - t_cap)
    errs = np.abs(np.array(errs))
    assert errs[0] < 1e-6  # the first pair had no jitter (k = 0)
    assert errs.max() < 1e-6  # the minimum filter locks on the fastest arrival
    assert cam.mapper.offset_s == pytest.approx(-DEVICE_EPOCH_MS * 1e-3, abs=1e-6)


def test_frame_drops_are_counted_and_keep_their_gap():
    K = Intrinsics.from_hfov(64, 48, 90.0)
    dev, cam, clock = make_camera(K)
    black = np.zeros((48, 64, 3), np.uint8)
    flat = np.full((48, 64), 1.0)
    got = []
    for n in (1, 2, 3, 6, 7):
        dev.push(n, DEVICE_EPOCH_MS + 1000.0 * (n - 1) / 30.0, black, flat)
        clock.t = (n - 1) / 30.0 + LATENCY_S
        got += cam.frames_until(clock.t)
    assert [f.index for f in got] == [0, 1, 2, 5, 6]
    assert cam.health().dropped == 2
    assert [f.t_capture_s for f in got] == pytest.approx(
        [0, 1 / 30, 2 / 30, 5 / 30, 6 / 30], abs=1e-6
    )


def test_a_stalled_stream_is_reported_then_raises():
    K = Intrinsics.from_hfov(64, 48, 90.0)
    dev, cam, clock = make_camera(K, stall_timeout_s=0.2, stall_error_s=1.0)
    black = np.zeros((48, 64, 3), np.uint8)
    dev.push(1, DEVICE_EPOCH_MS, black, np.ones((48, 64)))
    clock.t = LATENCY_S
    assert len(cam.frames_until(clock.t)) == 1
    clock.t += 0.1
    cam.frames_until(clock.t)
    assert not cam.health().stalled
    clock.t += 0.2
    cam.frames_until(clock.t)
    h = cam.health()
    assert h.stalled and h.stalls == 1
    dev.push(2, DEVICE_EPOCH_MS + 1000.0 / 30, black, np.ones((48, 64)))
    cam.frames_until(clock.t)
    assert not cam.health().stalled and cam.health().longest_gap_s == pytest.approx(0.3)
    clock.t += 1.5
    with pytest.raises(HardwareError, match="stalled"):
        cam.frames_until(clock.t)


def test_frames_wait_for_their_delivery_time():
    K = Intrinsics.from_hfov(64, 48, 90.0)
    dev, cam, clock = make_camera(K)
    dev.push(1, DEVICE_EPOCH_MS, np.zeros((48, 64, 3), np.uint8), np.ones((48, 64)))
    clock.t = LATENCY_S
    assert cam.frames_until(LATENCY_S - 0.01) == []  # asked for an earlier time: not yet
    assert len(cam.frames_until(LATENCY_S)) == 1


def test_missing_mount_and_missing_library_are_explained(monkeypatch):
    K = Intrinsics.from_hfov(64, 48, 90.0)
    with pytest.raises(HardwareError, match="mounting pose"):
        RealSenseCamera(RealSenseConfig(width=64, height=48), None, source=SoftwareD455(K))
    monkeypatch.setitem(sys.modules, "pyrealsense2", None)
    with pytest.raises(HardwareError, match=r"pip install 'quadcatch\[realsense\]'"):
        import_realsense()


def test_config_errors_named():
    with pytest.raises(ConfigError, match="depth_width"):
        RealSenseConfig(depth_width=640)
    with pytest.raises(ConfigError, match="stall_error_s"):
        RealSenseConfig(stall_timeout_s=1.0, stall_error_s=0.5)


def test_calibration_file_round_trip(tmp_path, rendered):
    ccfg, frames, _ = rendered
    mount = CameraMount(tilt_deg=ccfg.tilt_deg, position_C_m=(0.05, 0.0, 0.28))
    p = tmp_path / "cal.toml"
    p.write_text(mount.to_toml())
    back = CameraMount.from_toml(p)
    assert back == mount
    np.testing.assert_allclose(
        back.pose().T, CameraPose.from_tilt(np.radians(ccfg.tilt_deg), (0.05, 0, 0.28)).T
    )
    # The simulated camera's orientation at rest is the tilt-θ mount (the paper's simple case).
    R_sim = frames[0].T_C_cam[:3, :3]
    cos = (np.trace(back.pose().R_C_cam.T @ R_sim) - 1) / 2
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))) < 1.0
    full = CameraMount(
        R_C_cam=tuple(tuple(r) for r in R_sim.tolist()), position_C_m=(0.0, 0.0, 0.3)
    )
    p.write_text(full.to_toml())
    np.testing.assert_allclose(CameraMount.from_toml(p).pose().R_C_cam, R_sim, atol=1e-12)


def test_calibration_errors_named(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[mount]\ntilt_deg = 10.0\nposition = [0, 0, 0]\n")
    with pytest.raises(ConfigError, match=r"mount\.position.*valid keys"):
        CameraMount.from_toml(p)
    p.write_text("[mount]\nposition_C_m = [0, 0, 0]\n")
    with pytest.raises(ConfigError, match="exactly one"):
        CameraMount.from_toml(p)
    p.write_text("[mount]\nR_C_cam = [[1, 0, 0], [0, 1, 0], [0, 0, 2]]\n")
    with pytest.raises(ConfigError, match="rotation"):
        CameraMount.from_toml(p)
    p.write_text("[camera]\n")
    with pytest.raises(ConfigError, match=r"no \[mount\] table"):
        CameraMount.from_toml(p)


def test_forced_librealsense_alignment_of_already_aligned_depth(rendered):
    """``align="always"`` on depth that already has the colour geometry: librealsense's align
    resamples pixel footprints and so moves values by a pixel or leaves holes at a few boundary
    pixels; the located object moves by under 1 mm."""
    ccfg, frames, masks = rendered
    dev, cam, clock = make_camera(ccfg.K, pose_at=sim_poses(frames), align="always")
    changed = []
    for f, mask in zip(frames, masks, strict=True):
        dev.push(f.index, DEVICE_EPOCH_MS + 1000.0 * f.t_capture_s, f.rgb, f.depth_m)
        clock.t = f.t_available_s
        (g,) = cam.frames_until(clock.t)
        changed.append(float(np.mean(np.abs(g.depth_m - f.depth_m) > 0.5e-3 + 1e-6)))
        if mask.sum() > 20:
            d = np.linalg.norm(measure(g, mask) - measure(f, mask))
            assert d < 1e-3, d
    print(f"pixels changed by rs.align on identity geometry: {100 * np.mean(changed):.2f} %")
    assert 0.0 < np.mean(changed) < 0.05
