"""ONNX YOLO detector: letterbox, decode and NMS against known answers, the ONNX Runtime path on
constant-output models, and clear errors for bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from numpy_resize_reference import letterbox_numpy, resize_bilinear_numpy
from onnx_fixtures import constant_model, head
from quadcatch.errors import ArtifactError, ConfigError, InputError
from quadcatch.perception.detector import (
    LETTERBOX_PAD_VALUE,
    SHIPPED_INPUT_HW,
    Detection,
    DetectorConfig,
    OnnxYoloDetector,
    block_mean,
    box_iou,
    decode_yolov8,
    letterbox,
    nms,
    resize_bilinear,
)


# --- geometry helpers ---------------------------------------------------------------------------
def test_box_iou_known_answers():
    a = np.array([[0, 0, 10, 10]])
    b = np.array([[0, 0, 10, 10], [5, 0, 15, 10], [20, 20, 30, 30], [0, 0, 5, 5]])
    np.testing.assert_allclose(box_iou(a, b)[0], [1.0, 50 / 150, 0.0, 0.25])


def test_nms_keeps_best_of_overlapping_and_separate_boxes():
    boxes = np.array([[0, 0, 10, 10], [1, 0, 11, 10], [50, 50, 60, 60], [0, 0, 10, 10.5]])
    scores = np.array([0.8, 0.9, 0.5, 0.7])
    keep = nms(boxes, scores, iou_threshold=0.5)
    assert keep.tolist() == [1, 2]
    # a threshold above every overlap keeps everything, best first
    assert nms(boxes, scores, iou_threshold=0.99).tolist() == [1, 0, 3, 2]


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(*(st.floats(0, 100),) * 4, st.floats(0.01, 1)), min_size=1, max_size=12))
def test_nms_kept_boxes_never_overlap_above_threshold(rows):
    boxes = np.array(
        [[min(a, c), min(b, d), max(a, c) + 1, max(b, d) + 1] for a, b, c, d, _ in rows]
    )
    scores = np.array([r[4] for r in rows])
    keep = nms(boxes, scores, 0.45)
    if len(keep) > 1:
        iou = box_iou(boxes[keep], boxes[keep])
        np.fill_diagonal(iou, 0)
        assert iou.max() <= 0.45
    assert scores[keep[0]] == scores.max()


def test_decode_threshold_nms_and_corners():
    raw = head([(50, 40, 20, 10), (51, 40, 20, 10), (200, 100, 30, 30)], [0.9, 0.6, 0.3])
    boxes, conf = decode_yolov8(raw, conf_threshold=0.25, iou_threshold=0.45, max_detections=10)
    np.testing.assert_allclose(boxes, [[40, 35, 60, 45], [185, 85, 215, 115]])
    np.testing.assert_allclose(conf, [0.9, 0.3], rtol=1e-6)
    boxes, conf = decode_yolov8(raw, conf_threshold=0.5, iou_threshold=0.45, max_detections=10)
    assert conf.tolist() == pytest.approx([0.9])
    boxes, conf = decode_yolov8(raw, 0.95, 0.45, 10)
    assert boxes.shape == (0, 4) and conf.shape == (0,)


def test_decode_multi_class_takes_best_class_score():
    raw = np.zeros((1, 6, 3), np.float32)
    raw[0, :4, 0] = (10, 10, 4, 4)
    raw[0, 4:, 0] = (0.2, 0.7)
    _, conf = decode_yolov8(raw, 0.5, 0.45, 10)
    assert conf.tolist() == pytest.approx([0.7])


def test_decode_rejects_foreign_output_shape():
    with pytest.raises(ArtifactError, match="YOLOv8 detect output"):
        decode_yolov8(np.zeros((1, 84)), 0.25, 0.45, 10)


def test_letterbox_keeps_aspect_and_maps_back():
    rgb = np.zeros((360, 640, 3), np.uint8)
    rgb[100:140, 300:380] = 255
    img, lb = letterbox(rgb, (192, 320))
    assert img.shape == (192, 320, 3)
    assert lb.scale == pytest.approx(0.5)
    assert (lb.pad_x, lb.pad_y) == (0.0, 6.0)
    assert np.all(img[:6] == LETTERBOX_PAD_VALUE) and np.all(img[-6:] == LETTERBOX_PAD_VALUE)
    # the white patch lands at (150..190, 56..76) in the input
    assert img[6 + 60, 170].min() == 255 and img[6 + 45, 170].max() == 0
    back = lb.to_frame(np.array([[150.0, 56.0, 190.0, 76.0]]))
    np.testing.assert_allclose(back, [[300, 100, 380, 140]])


def test_resize_bilinear_constant_and_identity():
    img = np.full((7, 9, 3), 77, np.uint8)
    assert np.all(resize_bilinear(img, (4, 5)) == 77)
    rng = np.random.default_rng(0)
    img = rng.integers(0, 255, (6, 8, 3), dtype=np.uint8)
    assert resize_bilinear(img, (6, 8)) is img
    # exact 2× down-sampling averages each 2×2 block (pixel-centre alignment)
    down = resize_bilinear(img, (3, 4)).astype(float)
    blocks = img.astype(float).reshape(3, 2, 4, 2, 3).mean(axis=(1, 3))
    assert np.abs(down - blocks).max() <= 0.5 + 1e-9


@settings(max_examples=80, deadline=None)
@given(
    st.integers(1, 40),
    st.integers(1, 40),
    st.integers(1, 40),
    st.integers(1, 40),
    st.sampled_from([1, 3]),
    st.integers(0, 2**32 - 1),
)
def test_opencv_resize_is_within_one_grey_level_of_exact_bilinear(h, w, oh, ow, channels, seed):
    img = np.random.default_rng(seed).integers(0, 256, (h, w, channels), np.uint8)
    out = resize_bilinear(img, (oh, ow))
    assert out.dtype == np.uint8 and out.shape == (oh, ow, channels)
    ref = resize_bilinear_numpy(img, (oh, ow))
    assert np.abs(out.astype(int) - ref).max() <= 1


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 24), st.integers(1, 24), st.integers(0, 2**32 - 1))
def test_resize_halving_is_bit_identical_to_exact_bilinear(h2, w2, seed):
    # the whole 640×480 frame → 320×240 and crop mode's 2× window: each output pixel is the
    # rounded mean of a 2×2 block, and OpenCV's fixed point gives exactly that
    img = np.random.default_rng(seed).integers(0, 256, (2 * h2, 2 * w2, 3), np.uint8)
    np.testing.assert_array_equal(
        resize_bilinear(img, (h2, w2)), resize_bilinear_numpy(img, (h2, w2))
    )


def test_resize_takes_a_window_of_a_larger_frame():
    frame = np.random.default_rng(1).integers(0, 256, (48, 64, 3), np.uint8)
    window = frame[8:40, 10:50]  # not contiguous, as crop mode passes it
    np.testing.assert_array_equal(
        resize_bilinear(window, (16, 20)), resize_bilinear(window.copy(), (16, 20))
    )


def test_letterbox_matches_the_numpy_letterbox_it_replaced():
    rgb = np.random.default_rng(2).integers(0, 256, (480, 640, 3), np.uint8)
    img, lb = letterbox(rgb, SHIPPED_INPUT_HW)
    ref, lb_ref = letterbox_numpy(rgb, SHIPPED_INPUT_HW)
    assert lb == lb_ref and img.shape == ref.shape == (*SHIPPED_INPUT_HW, 3)
    assert np.abs(img.astype(int) - ref).max() <= 1
    np.testing.assert_array_equal(img[:8], ref[:8])  # the grey bands are exact


# --- the ONNX Runtime path ----------------------------------------------------------------------
def test_detector_full_frame_maps_input_boxes_to_frame(tmp_path):
    # a box at input (160, 96) 20×10 px → frame (320, 180) 40×20 px for 640×360 into 192×320
    path = constant_model(tmp_path / "c.onnx", head([(160, 96, 20, 10)], [0.8]), (192, 320))
    det = OnnxYoloDetector(path, DetectorConfig(intra_op_threads=1))
    assert det.input_hw == (192, 320)
    out = det.detect(np.zeros((360, 640, 3), np.uint8))
    assert len(out) == 1
    np.testing.assert_allclose(out[0].xyxy, (300, 170, 340, 190), atol=1e-4)
    assert out[0].confidence == pytest.approx(0.8)
    assert out[0].center_uv == pytest.approx((320, 180))
    assert out[0].size_wh == pytest.approx((40, 20))


def test_detector_crop_mode_runs_at_full_resolution(tmp_path):
    path = constant_model(tmp_path / "d.onnx", head([(80, 80, 12, 8)], [0.9]), None)
    cfg = DetectorConfig(input_hw=(192, 320), crop_hw=(160, 160), intra_op_threads=1)
    det = OnnxYoloDetector(path, cfg)
    rgb = np.zeros((360, 640, 3), np.uint8)
    # centred on (400, 100): the window starts at (320, 20); the box centre → (400, 100)
    out = det.detect(rgb, roi_center_uv=(400.0, 100.0))
    np.testing.assert_allclose(out[0].center_uv, (400, 100), atol=1e-4)
    np.testing.assert_allclose(out[0].size_wh, (12, 8), atol=1e-4)
    # near the border the window is clamped inside the frame: starts at (480, 200)
    out = det.detect(rgb, roi_center_uv=(639.0, 359.0))
    np.testing.assert_allclose(out[0].center_uv, (560, 280), atol=1e-4)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.integers(1, 12), st.integers(1, 5), st.integers(0, 2**32 - 1))
def test_block_mean_is_the_rounded_mean_of_each_block(h, w, k, seed):
    img = np.random.default_rng(seed).integers(0, 256, (k * h, k * w, 3), np.uint8)
    out = block_mean(img, k)
    ref = img.astype(float).reshape(h, k, w, k, 3).mean(axis=(1, 3))
    assert out.dtype == np.uint8 and out.shape == (h, w, 3)
    assert np.abs(out - ref).max() <= 0.5 + 1e-9
    if k == 2:  # the 2× reduction is also bilinear, as the whole frame is reduced
        np.testing.assert_array_equal(out, resize_bilinear(img, (h, w)))


def test_block_mean_rejects_sides_that_are_not_multiples():
    with pytest.raises(InputError, match="multiples of k=3"):
        block_mean(np.zeros((10, 9, 3), np.uint8), 3)


def test_detector_crop_mode_grows_and_downscales_the_window(tmp_path):
    # the constant head says: a 12×8 box centred at (80, 80) of the 160×160 input
    path = constant_model(tmp_path / "g.onnx", head([(80, 80, 12, 8)], [0.9]), None)
    cfg = DetectorConfig(input_hw=(192, 320), crop_hw=(160, 160), intra_op_threads=1)
    det = OnnxYoloDetector(path, cfg)
    rgb = np.zeros((360, 640, 3), np.uint8)
    # roi_scale 2: a 320×320 window starting at (240, 20), down-scaled by 2 into the input
    out = det.detect(rgb, roi_center_uv=(400.0, 180.0), roi_scale=2.0)
    np.testing.assert_allclose(out[0].center_uv, (240 + 160, 20 + 160), atol=1e-4)
    np.testing.assert_allclose(out[0].size_wh, (24, 16), atol=1e-4)
    # 1.3 is rounded up to 2
    out = det.detect(rgb, roi_center_uv=(400.0, 180.0), roi_scale=1.3)
    np.testing.assert_allclose(out[0].size_wh, (24, 16), atol=1e-4)
    # larger than the frame allows: clamped to the largest integer window, 2× (320×320)
    out = det.detect(rgb, roi_center_uv=(0.0, 0.0), roi_scale=10.0)
    np.testing.assert_allclose(out[0].center_uv, (160, 160), atol=1e-4)
    np.testing.assert_allclose(out[0].size_wh, (24, 16), atol=1e-4)
    for bad in (0.5, float("nan")):
        with pytest.raises(InputError, match="roi_scale"):
            det.detect(rgb, roi_center_uv=(400.0, 180.0), roi_scale=bad)


def test_detector_clips_boxes_to_the_frame(tmp_path):
    path = constant_model(tmp_path / "e.onnx", head([(2, 100, 20, 20)], [0.9]), (192, 320))
    out = OnnxYoloDetector(path).detect(np.zeros((360, 640, 3), np.uint8))
    assert out[0].xyxy[0] == 0.0


@pytest.mark.parametrize(
    ("rgb", "match"),
    [
        (np.zeros((360, 640), np.uint8), "shape"),
        (np.zeros((360, 640, 4), np.uint8), "shape"),
        (np.zeros((360, 640, 3), np.float32), "uint8"),
        ([[0, 0, 0]], "numpy array"),
    ],
)
def test_detector_rejects_bad_images(tmp_path, rgb, match):
    path = constant_model(tmp_path / "f.onnx", head([(10, 10, 4, 4)], [0.9]), (192, 320))
    with pytest.raises(InputError, match=match):
        OnnxYoloDetector(path).detect(rgb)


def test_detector_rejects_missing_or_foreign_models(tmp_path):
    with pytest.raises(ArtifactError, match="not found"):
        OnnxYoloDetector(tmp_path / "missing.onnx")
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not a model")
    with pytest.raises(ArtifactError, match="not a loadable ONNX model"):
        OnnxYoloDetector(junk)
    dyn = constant_model(tmp_path / "g.onnx", head([(10, 10, 4, 4)], [0.9]), None)
    assert OnnxYoloDetector(dyn).input_hw == SHIPPED_INPUT_HW  # dynamic: the shipped input
    fixed = constant_model(tmp_path / "h.onnx", head([(10, 10, 4, 4)], [0.9]), (192, 320))
    with pytest.raises(ConfigError, match="dynamic axes"):
        OnnxYoloDetector(fixed, DetectorConfig(input_hw=(256, 448)))


def test_detector_config_validation():
    with pytest.raises(ConfigError, match="multiples of 32"):
        DetectorConfig(input_hw=(190, 320))
    with pytest.raises(ConfigError, match="conf_threshold"):
        DetectorConfig(conf_threshold=1.5)
    with pytest.raises(ConfigError, match="intra_op_threads"):
        DetectorConfig(intra_op_threads=0)


def test_detection_is_a_value():
    d = Detection((1.0, 2.0, 5.0, 10.0), 0.5)
    assert d == Detection((1.0, 2.0, 5.0, 10.0), 0.5)
    assert d.center_uv == (3.0, 6.0)


# --- the shipped models on rendered frames --------------------------------------------------------
def _top_box_shifts(det: OnnxYoloDetector, frames: list[np.ndarray], monkeypatch) -> np.ndarray:
    """Per frame where both letterboxes give a box of confidence ≥ 0.5: the largest corner shift
    [px] of the best box between the OpenCV letterbox and the numpy one it replaced."""
    from quadcatch.perception import detector as detector_module

    new = [det.detect(rgb) for rgb in frames]
    with monkeypatch.context() as m:
        m.setattr(detector_module, "letterbox", letterbox_numpy)
        old = [det.detect(rgb) for rgb in frames]
    return np.array(
        [
            np.abs(np.subtract(a[0].xyxy, b[0].xyxy)).max()
            for a, b in zip(new, old, strict=True)
            if a and b and min(a[0].confidence, b[0].confidence) >= 0.5
        ]
    )


def test_detector_boxes_are_unchanged_by_the_opencv_letterbox(monkeypatch):
    """OpenCV's resize moves a pixel by at most one grey level. On rendered frames of held-out
    throws the float model's best box moves by < 0.1 px (measured: ≤ 0.07 px on 31 frames); the
    shipped int8 model's integer activations turn that into up to a few pixels on a few frames
    (measured on 34 frames: median 0.4 px, 29 of 34 under 1 px, largest 3.2 px, IoU ≥ 0.84)."""
    from quadcatch.detector_tools.appearance import TEST_BACKGROUNDS
    from quadcatch.detector_tools.render import RenderConfig, ThrowScene
    from quadcatch.perception.detector import float_model_path, load_shipped_detector

    frames = []
    for seed, background in ((7, TEST_BACKGROUNDS[0]), (8, TEST_BACKGROUNDS[1])):
        scene = ThrowScene(RenderConfig(), np.random.default_rng(seed), "D", background)
        try:
            frames += [scene.render(float(t)).rgb for t in np.linspace(-0.3, scene.flight_s, 8)]
        finally:
            scene.close()
    cfg = DetectorConfig(intra_op_threads=1, input_hw=SHIPPED_INPUT_HW)
    shift_float = _top_box_shifts(OnnxYoloDetector(float_model_path(), cfg), frames, monkeypatch)
    assert len(shift_float) >= 5 and shift_float.max() < 0.1, shift_float
    shift_int8 = _top_box_shifts(load_shipped_detector(cfg), frames, monkeypatch)
    assert len(shift_int8) >= 5, shift_int8
    assert np.median(shift_int8) < 1.0 and np.mean(shift_int8 < 1.0) >= 0.75, shift_int8
