"""The onboard camera: exact intrinsics (projection vs rendered centroid), exact depth with the
sensor model off and the sensor model's own output with it on, segmentation, mount pose, timing
and latency, and bad configurations."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pytest
from c_world_helpers import world_with_camera

from quadcatch.errors import ConfigError, ModelError
from quadcatch.perception.camera import CameraPose, Intrinsics, project
from quadcatch.perception.frame import Camera
from quadcatch.perception.sensor_model import SensorConfig, SensorModel
from quadcatch.sim.objects import OBJECT_JOINT, add_object
from quadcatch.sim.render import (
    CameraConfig,
    FrameClock,
    OnboardCamera,
    camera_extra,
    colorize_depth,
    set_intrinsics,
)

EXACT = SensorModel(SensorConfig(enabled=False))


def _place_object(world, p_C: np.ndarray, R_C_obj: np.ndarray | None = None) -> None:
    m, d = world.model, world.data
    j = m.joint(OBJECT_JOINT)
    a = int(j.qposadr[0])
    T = world.T_world_C
    d.qpos[a : a + 3] = T[:3, :3] @ p_C + T[:3, 3]
    R = T[:3, :3] @ (np.eye(3) if R_C_obj is None else R_C_obj)
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, R.ravel())
    d.qpos[a + 3 : a + 7] = q
    d.qvel[int(j.dofadr[0]) : int(j.dofadr[0]) + 6] = 0.0


def _exact_camera(width: int, height: int, scene: bool) -> tuple[Any, OnboardCamera]:
    """A reset world with its noise-free onboard camera, kinematics and lights up to date."""
    world, cc = world_with_camera(width, height, scene=scene)
    world.reset(0)
    cam = OnboardCamera(world, cc, EXACT)
    mujoco.mj_kinematics(world.model, world.data)
    mujoco.mj_camlight(world.model, world.data)
    return world, cam


def _head_on(pose: CameraPose) -> np.ndarray:
    """R_C_obj that turns B's 0.09×0.06 face towards the camera (its x axis along the optical
    axis)."""
    Rc = pose.R_C_cam
    return np.column_stack([Rc[:, 2], Rc[:, 0], Rc[:, 1]])


def _in_view_points(cam: OnboardCamera, K: Intrinsics) -> list[np.ndarray]:
    """Points in C spread over the image at 1–2.5 m (from the camera's pose)."""
    pose = CameraPose.from_T(cam.T_C_cam_now())
    pts = []
    for fu, fv, z in (
        (0.5, 0.5, 2.0),
        (0.2, 0.3, 1.5),
        (0.8, 0.25, 2.5),
        (0.3, 0.7, 1.2),
        (0.75, 0.6, 1.0),
    ):
        u, v = fu * (K.width - 1), fv * (K.height - 1)
        p_cam = np.array([(u - K.ppx) / K.fx * z, (v - K.ppy) / K.fy * z, z])
        pts.append(pose.to_C(p_cam))
    return pts


@pytest.mark.parametrize("size", [(640, 480), (424, 240)])
def test_projection_hits_the_rendered_centroid(size):
    world, cc = world_with_camera(*size, scene=False)
    world.reset(0)
    cam = OnboardCamera(world, cc, EXACT)
    try:
        K = cam.intrinsics
        m = world.model
        cid = cam.cam_id
        np.testing.assert_array_equal(m.cam_resolution[cid], [K.width, K.height])
        mujoco.mj_kinematics(m, world.data)
        mujoco.mj_camlight(m, world.data)
        for p_C in _in_view_points(cam, K):
            _place_object(world, p_C)
            f = cam.capture()
            mask = cam.object_mask(f)
            assert mask.sum() > 20
            vs, us = np.nonzero(mask)
            u, v = project(K, CameraPose.from_T(f.T_C_cam).to_cam(f.truth_p_C_m))
            assert np.hypot(us.mean() - u, vs.mean() - v) <= 2.0, (
                p_C,
                us.mean() - u,
                vs.mean() - v,
            )
    finally:
        cam.close()


def test_explicit_off_centre_intrinsics_are_rendered_exactly():
    K = Intrinsics(fx=300.0, fy=305.0, ppx=190.0, ppy=131.5, width=424, height=240)
    cc = CameraConfig(intrinsics=K)
    spec = mujoco.MjSpec()
    spec.visual.global_.offwidth, spec.visual.global_.offheight = 640, 480
    cam = spec.worldbody.add_camera(name="c")  # looks along −z, y up
    set_intrinsics(cam, cc.K)
    pts_opt = [np.array([0.3, -0.2, 2.0]), np.array([-0.5, 0.25, 1.5]), np.array([0.0, 0.0, 1.0])]
    for p in pts_opt:
        b = spec.worldbody.add_body(pos=[p[0], -p[1], -p[2]])
        b.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02, 0, 0])
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    r = mujoco.Renderer(m, K.height, K.width)
    r.update_scene(d, camera="c")
    r.enable_segmentation_rendering()
    seg = r.render()
    r.close()
    for i, p in enumerate(pts_opt):
        vs, us = np.nonzero((seg[..., 0] == i) & (seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM))
        u, v = project(K, p)
        assert np.hypot(us.mean() - u, vs.mean() - v) < 0.5


def test_exact_depth_and_segmentation():
    world, cam = _exact_camera(424, 240, scene=True)
    try:
        pose = CameraPose.from_T(cam.T_C_cam_now())
        # object B straight ahead on the optical axis, its 0.09×0.06 face towards the camera
        p_C = pose.to_C(np.array([0.0, 0.0, 1.5]))
        _place_object(world, p_C, _head_on(pose))
        f = cam.capture()
        K = cam.intrinsics
        u, v = (round(x) for x in project(K, pose.to_cam(p_C)))
        expected = float(pose.to_cam(p_C)[2]) - 0.06  # half of B's 0.12 m length
        assert f.depth_m is not None and f.depth_m.dtype == np.float32
        assert f.depth_m[v, u] == pytest.approx(expected, abs=2e-4)
        mask = cam.object_mask(f)
        assert mask[v, u]
        # inside the mask the depth is the face's; just outside it is the back wall's, far away
        assert np.all(np.abs(f.depth_m[mask] - expected) < 0.08)
        assert f.segmentation is not None and f.segmentation.dtype == np.int32
        assert f.rgb is not None and f.rgb.shape == (240, 424, 3) and f.rgb.dtype == np.uint8
        # the RGB pass's depth equals the flat pass's (nothing drawn only in one of them)
        cam._gl.update(world.data, cam.cam_id)
        _, d_lit = cam._gl.rgb_depth(True)
        _, d_flat = cam._gl.seg_depth(True)
        np.testing.assert_allclose(d_lit, d_flat, atol=1e-5)
    finally:
        cam.close()


def test_object_silhouette_is_the_unoccluded_area():
    """Closed form head-on (B's 0.09 × 0.06 face towards the camera: the hull is that face's
    projection), and the visible fraction of an unoccluded, tilted box in view is ≈ 1."""
    world, cam = _exact_camera(640, 480, scene=False)
    try:
        pose = CameraPose.from_T(cam.T_C_cam_now())
        K = cam.intrinsics
        z = 0.8  # near: rasterising the border adds ≈ 2 % here (5 % at 1.5 m)
        _place_object(world, pose.to_C(np.array([0.0, 0.0, z])), _head_on(pose))
        area = cam.object_silhouette_px_now()
        zf = z - 0.06  # the front face
        assert area == pytest.approx(K.fx * 0.09 / zf * K.fy * 0.06 / zf, rel=1e-9)
        f = cam.capture()
        assert cam.object_mask(f).sum() / area == pytest.approx(1.0, abs=0.05)
        R_tilt = np.array([[0.8, -0.6, 0.0], [0.6, 0.8, 0.0], [0.0, 0.0, 1.0]]) @ np.array(
            [[1.0, 0.0, 0.0], [0.0, 0.6, -0.8], [0.0, 0.8, 0.6]]
        )
        for p_C in _in_view_points(cam, K):
            _place_object(world, p_C, R_tilt)
            area = cam.object_silhouette_px_now()
            f = cam.capture()
            assert cam.object_mask(f).sum() / area == pytest.approx(1.0, abs=0.1), p_C
        _place_object(world, pose.to_C(np.array([0.0, 0.0, -1.0])))  # behind the camera
        assert cam.object_silhouette_px_now() == 0.0
    finally:
        cam.close()


def test_depth_goes_through_the_one_sensor_model():
    world, cc = world_with_camera(424, 240, scene=True)
    world.reset(0)
    sensor = SensorModel()
    cam = OnboardCamera(world, cc, sensor, seed=7)
    exact = OnboardCamera(world, cc, EXACT)
    try:
        mujoco.mj_kinematics(world.model, world.data)
        mujoco.mj_camlight(world.model, world.data)
        pose = CameraPose.from_T(cam.T_C_cam_now())
        _place_object(world, pose.to_C(np.array([0.1, -0.05, 2.0])))
        noisy = cam.capture()
        truth = exact.capture()
        again = sensor.corrupt_depth(
            truth.depth_m, cam.intrinsics, np.random.default_rng(7), mask=exact.object_mask(truth)
        )
        np.testing.assert_array_equal(noisy.depth_m, again)
        ok = (noisy.depth_m > 0) & exact.object_mask(truth)
        err = noisy.depth_m[ok] - truth.depth_m[ok]
        sigma = float(sensor.depth_sigma_m(2.0, cam.intrinsics))
        assert np.all(np.abs(err) < 6 * sigma + 1e-3)
        assert np.all(np.abs(np.round(noisy.depth_m / 0.001) * 0.001 - noisy.depth_m) < 1e-6)
    finally:
        cam.close()
        exact.close()


def test_mount_pose_is_the_paper_tilt_in_the_kneeling_keyframe():
    world, cc = world_with_camera(424, 240, scene=False)
    world.reset(0)
    cam = OnboardCamera(world, cc, EXACT)
    try:
        mujoco.mj_kinematics(world.model, world.data)
        mujoco.mj_camlight(world.model, world.data)
        T = cam.T_C_cam_now()
        # world.reset places the trunk exactly in the keyframe the tilt is defined in
        np.testing.assert_allclose(T[:3, :3], CameraPose.from_tilt(cc.tilt_rad).R_C_cam, atol=1e-3)
        assert 0.05 < T[2, 3] < 0.2  # above the front hips, on the head
    finally:
        cam.close()


def test_capture_times_latency_and_delivery():
    world, _ = world_with_camera(424, 240, scene=False)
    world.reset(0)
    cfg = CameraConfig(width=424, height=240, rgb=False, depth=False, segmentation=False)
    cam = OnboardCamera(world, cfg)
    assert isinstance(cam, Camera)
    hold = world.kneel_hold_command()
    delivered = []
    while world.t_s < 0.5:
        if cam.capture_due():
            f = cam.capture()
            assert f.rgb is None and f.depth_m is None and f.truth_p_C_m is not None
        got = cam.frames_until(world.t_s)
        for f in got:
            assert f.t_available_s <= world.t_s + 1e-9
            assert f.t_available_s == pytest.approx(f.t_capture_s + cfg.latency_s)
        delivered += got
        world.robot.command(hold)
        world.step_control()
    idx = [f.index for f in delivered]
    assert idx == list(range(len(idx)))
    caps = np.array([f.t_capture_s for f in delivered])
    nominal = np.arange(len(caps)) / cfg.fps
    assert np.all(np.abs(caps - nominal) <= 0.0005 + 1e-9)  # on the 1 ms grid
    # frames captured in the last 80 ms are not delivered yet
    assert caps[-1] <= 0.5 - cfg.latency_s + 0.034
    cam.close()


def test_reset_reuses_the_camera():
    world, _ = world_with_camera(424, 240, scene=False)
    world.reset(0)
    cfg = CameraConfig(width=424, height=240)
    cam = OnboardCamera(world, cfg, SensorModel(), seed=3)
    try:
        a = cam.capture()
        cam.reset(seed=3)
        assert cam.frames_until(10.0) == []
        b = cam.capture()
        assert b.index == 0 and a.index == 0
        np.testing.assert_array_equal(a.depth_m, b.depth_m)  # same state, same seed
    finally:
        cam.close()


def test_frame_clock():
    c = FrameClock(30.0, phase_s=0.01, step_s=0.001)
    assert not c.due(0.0) and c.due(0.0095)
    assert c.tick() == 0 and c.next_t_s == pytest.approx(0.01 + 1 / 30)


def test_bad_camera_configs_fail_clearly():
    with pytest.raises(ConfigError, match="pinhole"):
        CameraConfig(
            intrinsics=Intrinsics(300, 300, 200, 120, 424, 240, "brown_conrady", (0.1, 0, 0, 0, 0))
        )
    with pytest.raises(ConfigError, match="fps"):
        CameraConfig(fps=0)
    with pytest.raises(ConfigError, match="latency"):
        CameraConfig(latency_s=-0.01)
    spec = mujoco.MjSpec()
    add_object(spec, "B")
    with pytest.raises(ModelError, match="camera_mount"):
        camera_extra(CameraConfig())(spec)
    world, _ = world_with_camera(424, 240, scene=False)
    with pytest.raises(ConfigError, match="same CameraConfig"):
        OnboardCamera(world, CameraConfig(width=640, height=480))
    with pytest.raises(ModelError, match="no camera"):
        OnboardCamera(world, CameraConfig(), name="nope")


def test_colorize_depth():
    d = np.array([[0.0, 1.0, 5.9]], dtype=np.float32)
    img = colorize_depth(d)
    assert img.shape == (1, 3, 3) and img.dtype == np.uint8
    assert np.all(img[0, 0] == 0)
    assert img[0, 1, 0] > img[0, 1, 2] and img[0, 2, 2] > img[0, 2, 0]  # near warm, far cold
