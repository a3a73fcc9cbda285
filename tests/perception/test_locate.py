"""YOLO locator: robust depth edge cases, choosing/gating detections, the closed-form 3-D answer
through the camera model with the face → centre correction, rejections and the crop/track path."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.conventions import OBJECTS
from quadcatch.errors import ConfigError
from quadcatch.perception.camera import CameraPose, Intrinsics, project
from quadcatch.perception.detector import Detection
from quadcatch.perception.frame import Frame
from quadcatch.perception.locate import (
    FACE_OFFSET_RATIO,
    FACE_OFFSET_RATIO_SIGMA,
    FACE_TO_CENTER_M,
    LocatorConfig,
    YoloLocator,
    choose_detection,
    face_offset_model,
    robust_depth,
)
from quadcatch.perception.sensor_model import SensorConfig, SensorModel

K = Intrinsics.from_hfov(640, 480, 90.0)


class FakeDetector:
    """Returns fixed detections and records how it was called."""

    supports_crop = True

    def __init__(self, dets: list[Detection]):
        self.dets = dets
        self.calls: list[tuple[float, float] | None] = []
        self.scales: list[float] = []

    def detect(self, rgb, roi_center_uv=None, roi_scale=1.0):
        self.calls.append(roi_center_uv)
        self.scales.append(roi_scale)
        return list(self.dets)


class FakePredictor:
    ready = True

    def __init__(self, p_C):
        self.p_C = np.asarray(p_C, dtype=float)

    def position(self, t_s):
        return self.p_C


def frame_with(depth: np.ndarray, pose: CameraPose, index: int = 0) -> Frame:
    return Frame(
        index=index,
        t_capture_s=0.1 * index,
        t_available_s=0.1 * index + 0.08,
        rgb=np.zeros((480, 640, 3), np.uint8),
        depth_m=depth,
        intrinsics=K,
        T_C_cam=pose.T,
    )


# --- robust depth -------------------------------------------------------------------------------
def test_robust_depth_constant_patch_and_holes():
    d = np.zeros((480, 640), np.float32)
    d[100:140, 200:260] = 2.0
    z, n = robust_depth(d, (200, 100, 260, 140))
    assert z == pytest.approx(2.0) and n == 30 * 20
    d[115:125, 220:240] = 0.0  # a hole in the middle: ignored
    z, n = robust_depth(d, (200, 100, 260, 140))
    assert z == pytest.approx(2.0) and n == 30 * 20 - 10 * 20
    d[:] = np.nan  # no data at all
    assert robust_depth(d, (200, 100, 260, 140)) == (None, 0)


def test_robust_depth_ignores_background_outside_the_central_region_and_past_an_edge():
    d = np.full((480, 640), 5.0, np.float32)  # background wall
    d[100:140, 200:260] = 2.0
    # the box is loose (includes background at its borders): the centre half is all object
    z, _ = robust_depth(d, (190, 90, 270, 150), central_fraction=0.5)
    assert z == pytest.approx(2.0)
    # background pixels inside the centre (less than half) are dropped by the band
    d[110:118, 215:245] = 5.0  # 240 of the 600 central pixels
    z, _ = robust_depth(d, (200, 100, 260, 140))
    assert z == pytest.approx(2.0)


def test_robust_depth_tiny_box_uses_its_centre_pixel_and_clips_at_the_border():
    d = np.zeros((480, 640), np.float32)
    d[10, 20] = 1.5
    assert robust_depth(d, (19.6, 9.6, 21.4, 11.4), min_pixels=1) == (pytest.approx(1.5), 1)
    assert robust_depth(d, (19.6, 9.6, 21.4, 11.4), min_pixels=2)[0] is None
    d[:, :] = 3.0
    # a box hanging over the corner: its central region is clipped to the image
    assert robust_depth(d, (-20, -20, 4, 4), min_pixels=1) == (pytest.approx(3.0), 1)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.05, 0.6))
def test_robust_depth_equals_median_of_valid_central_pixels(seed, hole_share):
    rng = np.random.default_rng(seed)
    d = rng.uniform(1.9, 2.1, (60, 80)).astype(np.float32)
    d[rng.random(d.shape) < hole_share] = 0.0
    z, n = robust_depth(d, (0, 0, 80, 60), central_fraction=0.5, min_pixels=1, band_m=10.0)
    centre = d[15:45, 20:60]
    valid = centre[centre > 0]
    if valid.size == 0:
        assert z is None
    else:
        assert z == pytest.approx(float(np.median(valid)))
        assert n == valid.size


# --- choosing -----------------------------------------------------------------------------------
def test_choose_detection_confidence_and_gate():
    a = Detection((100, 100, 120, 120), 0.9)
    b = Detection((300, 200, 316, 216), 0.6)
    assert choose_detection([], None, 40, 1) == (None, "no_detection")
    assert choose_detection([b, a], None, 40, 1) == (a, None)
    assert choose_detection([a, b], (305, 205), 40, 1) == (b, None)
    assert choose_detection([a, b], (500, 400), 40, 1) == (None, "gated_out")


# --- the 3-D answer -----------------------------------------------------------------------------
BOX_PX = 16.0  # the known detection's side


def size_model_offset(c_cam: np.ndarray, box_px: float = BOX_PX) -> float:
    """The size model's offset for a ``box_px`` square around the projection of ``c_cam``:
    off = κ·box·z_face/f with z_face = c_z·(1 − off/|c|), solved for off."""
    a = FACE_OFFSET_RATIO * box_px * c_cam[2] / np.sqrt(K.fx * K.fy)
    return float(a / (1.0 + a / np.linalg.norm(c_cam)))


def locate_known(pose: CameraPose, c_cam: np.ndarray, off: float | None = None):
    """A frame whose detection (a ``BOX_PX`` square) is centred on the projection of ``c_cam``
    and whose depth is that of the point ``off`` (default: the size model's) in front of the
    centre along the ray."""
    if off is None:
        off = size_model_offset(c_cam)
    u, v = project(K, c_cam)
    p_face = c_cam * (1.0 - off / np.linalg.norm(c_cam))
    depth = np.zeros((480, 640), np.float32)
    cu, cv = u + 0.5, v + 0.5  # continuous image coordinates of the detection centre
    depth[int(cv) - 6 : int(cv) + 7, int(cu) - 6 : int(cu) + 7] = p_face[2]
    det = Detection(_square((cu, cv), BOX_PX), 0.9)
    return frame_with(depth, pose), FakeDetector([det])


@pytest.mark.parametrize("tilt_deg", [0.0, 10.0, -5.0])
def test_locate_recovers_the_centre_through_pose_and_face_offset(tilt_deg):
    pose = CameraPose.from_tilt(np.radians(tilt_deg), position_m=(0.05, 0.0, 0.1))
    c_cam = np.array([0.21, -0.13, 1.9])
    frame, det = locate_known(pose, c_cam)
    sensor = SensorModel(SensorConfig(enabled=False))
    m = YoloLocator(det, sensor).locate(frame)
    assert m.ok, m.reason
    # the depth image holds float32 values: the answer is exact to float32 rounding
    np.testing.assert_allclose(m.p_C_m, pose.to_C(c_cam), atol=2e-6)
    assert m.source == "yolo" and m.confidence == pytest.approx(0.9)
    assert m.t_capture_s == frame.t_capture_s and m.t_available_s == frame.t_available_s
    cov = m.cov_C_m2
    assert cov is not None and np.allclose(cov, cov.T) and np.all(np.linalg.eigvalsh(cov) > 0)
    # the largest uncertainty lies along the viewing ray (the face offset and depth terms)
    ray = pose.to_C(c_cam) - pose.p_C_cam
    ray /= np.linalg.norm(ray)
    _w, vecs = np.linalg.eigh(cov)
    assert abs(vecs[:, -1] @ ray) > 0.99


def test_face_offset_ratio_is_the_monte_carlo_of_the_training_objects():
    kappa, sigma = face_offset_model()
    assert kappa == pytest.approx(FACE_OFFSET_RATIO, abs=2e-3)
    assert sigma == pytest.approx(FACE_OFFSET_RATIO_SIGMA, abs=2e-3)
    # the ratio hardly depends on the proportions: the unseen D gets nearly A–C's κ
    assert face_offset_model(("D",))[0] == pytest.approx(kappa, abs=0.01)


def test_constant_face_offset_is_the_training_objects_mean_half_extent():
    halves = [s / 2 for n in ("A", "B", "C") for s in OBJECTS[n].size_m]
    assert pytest.approx(np.mean(halves)) == FACE_TO_CENTER_M
    pose = CameraPose.from_tilt(0.0)
    c_cam = np.array([0.0, 0.0, 2.0])
    frame, det = locate_known(pose, c_cam, off=FACE_TO_CENTER_M)
    sensor = SensorModel(SensorConfig(enabled=False))
    m = YoloLocator(det, sensor, LocatorConfig(face_offset="constant")).locate(frame)
    assert m.p_C_m is not None
    np.testing.assert_allclose(m.p_C_m, pose.to_C(c_cam), atol=2e-6)
    # without the correction the point sits on the face, that far in front of the centre
    cfg = LocatorConfig(face_offset="constant", face_to_center_m=0)
    m = YoloLocator(det, sensor, cfg).locate(frame)
    assert m.p_C_m is not None
    err = np.linalg.norm(m.p_C_m - pose.to_C(c_cam))
    assert err == pytest.approx(FACE_TO_CENTER_M, abs=1e-6)


@pytest.mark.parametrize("box_px", [8.0, 16.0, 40.0])
def test_size_model_offset_scales_with_the_apparent_size(box_px):
    pose = CameraPose.from_tilt(0.0)
    c_cam = np.array([0.1, 0.05, 1.5])
    frame, det = locate_known(pose, c_cam, off=0.0)  # depth on the centre itself
    det.dets = [Detection(_square(d.center_uv, box_px), d.confidence) for d in det.dets]
    sensor = SensorModel(SensorConfig(enabled=False))
    m = YoloLocator(det, sensor).locate(frame)
    assert m.ok and m.p_C_m is not None
    expected = FACE_OFFSET_RATIO * box_px * c_cam[2] / np.sqrt(K.fx * K.fy)
    assert m.extra["face_offset_m"] == pytest.approx(expected, rel=1e-6)
    err = np.linalg.norm(m.p_C_m - pose.to_C(c_cam))
    assert err == pytest.approx(expected, abs=1e-5)


@pytest.mark.parametrize("depth", [0.6, 1.5, 2.5])
def test_size_range_model_scales_the_ratio_with_the_face_depth(depth):
    pose = CameraPose.from_tilt(0.0)
    c_cam = np.array([0.1, 0.05, depth])
    frame, det = locate_known(pose, c_cam, off=0.0)
    det.dets = [Detection(_square(d.center_uv, 20.0), d.confidence) for d in det.dets]
    sensor = SensorModel(SensorConfig(enabled=False))
    cfg = LocatorConfig(face_offset="size-range", face_offset_range_kappa=(0.1, 0.2))
    m = YoloLocator(det, sensor, cfg).locate(frame)
    assert m.ok
    size = 20.0 * depth / np.sqrt(K.fx * K.fy)
    assert m.extra["face_offset_m"] == pytest.approx((0.1 + 0.2 * depth) * size, rel=1e-6)
    # the half-width it reports is the box at the face depth
    assert m.half_width_m == pytest.approx(0.5 * 20.0 * depth / K.fx, rel=1e-6)  # float32 depth


def test_the_width_calibration_divides_the_half_width():
    """LocatorConfig.box_width_ratio r: the reported half-width is the box's at its depth / r."""
    pose = CameraPose.from_tilt(0.0)
    c_cam = np.array([0.1, 0.05, 1.2])
    sensor = SensorModel(SensorConfig(enabled=False))
    widths = []
    for ratio in (1.0, 1.25):
        frame, det = locate_known(pose, c_cam, off=0.0)
        det.dets = [Detection(_square(d.center_uv, 24.0), d.confidence) for d in det.dets]
        m = YoloLocator(det, sensor, LocatorConfig(box_width_ratio=ratio)).locate(frame)
        assert m.ok and m.half_width_m is not None
        widths.append(m.half_width_m)
    assert widths[1] == pytest.approx(widths[0] / 1.25, rel=1e-12)
    with pytest.raises(ConfigError, match="box_width_ratio"):
        LocatorConfig(box_width_ratio=3.0)


def _square(center_uv: tuple[float, float], side: float) -> tuple[float, float, float, float]:
    cu, cv = center_uv
    return (cu - side / 2, cv - side / 2, cu + side / 2, cv + side / 2)


def test_face_offset_config_is_checked():
    with pytest.raises(ConfigError, match="face_offset"):
        LocatorConfig(face_offset="mean")
    with pytest.raises(ConfigError, match="face_offset_range_kappa"):
        LocatorConfig(face_offset_range_kappa=(0.1, float("nan")))


def test_locate_rejections_carry_reasons():
    pose = CameraPose.from_tilt(0.0)
    sensor = SensorModel(SensorConfig(enabled=False))
    depth = np.zeros((480, 640), np.float32)
    det = FakeDetector([Detection((300, 200, 320, 220), 0.8)])
    assert YoloLocator(det, sensor).locate(frame_with(depth, pose)).reason == "no_depth"
    assert YoloLocator(FakeDetector([]), sensor).locate(frame_with(depth, pose)).reason == (
        "no_detection"
    )
    far = np.full((480, 640), 9.0, np.float32)
    assert YoloLocator(det, sensor).locate(frame_with(far, pose)).reason == "out_of_range"
    no_rgb = Frame(0, 0.0, 0.0, None, depth, K, pose.T)
    assert YoloLocator(det, sensor).locate(no_rgb).reason == "no_rgb"
    no_depth = Frame(0, 0.0, 0.0, np.zeros((480, 640, 3), np.uint8), None, K, pose.T)
    assert YoloLocator(det, sensor).locate(no_depth).reason == "no_depth_image"


def test_predictor_gates_and_crops():
    pose = CameraPose.from_tilt(0.0)
    sensor = SensorModel(SensorConfig(enabled=False))
    c_cam = np.array([0.3, 0.1, 2.0])
    frame, _ = locate_known(pose, c_cam)
    u, v = project(K, c_cam)
    near = Detection((u + 0.5 - 8, v + 0.5 - 8, u + 0.5 + 8, v + 0.5 + 8), 0.5)
    far = Detection((10, 10, 30, 30), 0.95)  # more confident, but nowhere near the prediction
    det = FakeDetector([far, near])
    loc = YoloLocator(det, sensor, predictor=FakePredictor(pose.to_C(c_cam)))
    m = loc.locate(frame)
    assert m.ok and m.confidence == pytest.approx(0.5)
    assert det.calls[0] == pytest.approx((u + 0.5, v + 0.5))  # crop around the prediction
    assert m.extra["crop"] == 1.0


def test_pixel_track_predicts_the_next_window():
    pose = CameraPose.from_tilt(0.0)
    sensor = SensorModel(SensorConfig(enabled=False))
    depth = np.full((480, 640), 2.0, np.float32)
    det = FakeDetector([Detection((100, 100, 110, 110), 0.9)])
    loc = YoloLocator(det, sensor)
    loc.locate(frame_with(depth, pose, index=0))
    assert det.calls[-1] is None  # nothing known yet: whole frame
    det.dets = [Detection((110, 104, 120, 114), 0.9)]
    loc.locate(frame_with(depth, pose, index=1))
    assert det.calls[-1] == (105.0, 105.0)  # one detection: look where it was
    loc.locate(frame_with(depth, pose, index=2))
    assert det.calls[-1] == pytest.approx((125.0, 113.0))  # constant pixel velocity
    loc.reset()
    loc.locate(frame_with(depth, pose, index=3))
    assert det.calls[-1] is None


def test_close_objects_grow_the_crop_window():
    pose = CameraPose.from_tilt(0.0)
    sensor = SensorModel(SensorConfig(enabled=False))
    depth = np.full((480, 640), 0.8, np.float32)
    det = FakeDetector([Detection((150, 50, 450, 350), 0.9)])  # 300 px: more than the window
    det.crop_hw = (256, 320)
    loc = YoloLocator(det, sensor, LocatorConfig(crop_max_fill=0.5))
    assert loc.crop_scale() == 1.0  # nothing seen yet
    for i in range(3):
        loc.locate(frame_with(depth, pose, index=i))
    # first frame: no prediction → whole frame; then the one-box track predicts its pixel and
    # the window grows so that the 300-px box is crop_max_fill (0.5) of its smaller side
    assert det.calls[0] is None
    assert det.calls[1:] == [pytest.approx((300.0, 200.0))] * 2
    assert det.scales[1:] == [pytest.approx(300 / (0.5 * 256))] * 2
    loc = YoloLocator(det, sensor)  # the default: grow once the box exceeds the window
    for i in range(2):
        loc.locate(frame_with(depth, pose, index=i))
    assert loc.crop_scale() == pytest.approx(300 / 256)
    small = FakeDetector([Detection((300, 190, 320, 210), 0.9)])  # 20 px
    small.crop_hw = (256, 320)
    loc = YoloLocator(small, sensor)
    loc.locate(frame_with(depth, pose, index=0))
    loc.locate(frame_with(depth, pose, index=1))
    assert small.scales[1] == 1.0 and loc.crop_scale() == 1.0  # full resolution


def frame_rgb(rgb: np.ndarray, depth: np.ndarray, pose: CameraPose, index: int) -> Frame:
    f = frame_with(depth, pose, index=index)
    return Frame(
        index=f.index,
        t_capture_s=f.t_capture_s,
        t_available_s=f.t_available_s,
        rgb=rgb,
        depth_m=f.depth_m,
        intrinsics=f.intrinsics,
        T_C_cam=f.T_C_cam,
    )


def test_a_still_scene_is_searched_whole_only_every_nth_frame():
    pose = CameraPose.from_tilt(0.0)
    sensor = SensorModel(SensorConfig(enabled=False))
    depth = np.full((480, 640), 2.0, np.float32)
    det = FakeDetector([])
    loc = YoloLocator(det, sensor, LocatorConfig(whole_frame_every_n=3))
    reasons = [loc.locate(frame_with(depth, pose, index=i)).reason for i in range(7)]
    # frame 0: no previous frame → whole; then nothing moves: two frames without a detector
    # run, the third searches the whole frame again
    assert det.calls == [None, None, None]
    assert reasons == 2 * ["no_detection", "no_motion", "no_motion"] + ["no_detection"]
    off = FakeDetector([])
    loc = YoloLocator(off, sensor, LocatorConfig(motion_search=False))
    for i in range(4):
        loc.locate(frame_with(depth, pose, index=i))
    assert off.calls == [None] * 4  # without motion search: the whole frame every frame


def test_a_moving_object_is_searched_in_crop_mode_where_it_moved():
    pose = CameraPose.from_tilt(0.0)
    sensor = SensorModel(SensorConfig(enabled=False))
    depth = np.full((480, 640), 2.0, np.float32)
    det = FakeDetector([])
    det.crop_hw = (128, 160)
    loc = YoloLocator(det, sensor)
    a = np.zeros((480, 640, 3), np.uint8)
    b = a.copy()
    a[200:212, 300:312] = 255
    b[200:212, 320:332] = 255
    loc.locate(frame_rgb(a, depth, pose, 0))
    m = loc.locate(frame_rgb(b, depth, pose, 1))
    assert det.calls[0] is None and m.reason == "no_detection"
    u, v = det.calls[1]
    assert 300 <= u <= 332 and 200 <= v <= 212 and det.scales[1] == 1.0
    # found there: the measurement says so, and the next frame crops around the track
    det.dets = [Detection((320, 200, 332, 212), 0.9)]
    m = loc.locate(frame_rgb(a, depth, pose, 2))
    assert m.ok and m.extra["motion"] == 1.0 and m.extra["crop"] == 0.0
    m = loc.locate(frame_rgb(b, depth, pose, 3))
    assert m.ok and m.extra["crop"] == 1.0 and det.calls[-1] == pytest.approx((326.0, 206.0))


def test_locator_config_validation():
    with pytest.raises(ConfigError, match="central_fraction"):
        LocatorConfig(central_fraction=0.0)
    with pytest.raises(ConfigError, match="min_depth_px"):
        LocatorConfig(min_depth_px=0)
    with pytest.raises(ConfigError, match="whole_frame_every_n"):
        LocatorConfig(whole_frame_every_n=0)
