"""Average precision against hand-computed answers, and the evaluation on a constant-output model
over a tiny dataset written by hand."""

from __future__ import annotations

import json
import math

import imageio.v3 as iio
import numpy as np
import pytest

from onnx_fixtures import constant_model, head
from quadcatch.detector_tools.evaluate import EvalConfig, detect_labelled, evaluate, format_report
from quadcatch.detector_tools.labels import write_data_yaml, yolo_line
from quadcatch.detector_tools.metrics import average_precision, average_precision_ci
from quadcatch.perception.camera import CameraPose, Intrinsics, project
from quadcatch.perception.locate import FACE_OFFSET_RATIO


def img(dets, confs, gts, ignore=None):
    gts = np.asarray(gts, float).reshape(-1, 4)
    ig = np.zeros(len(gts), bool) if ignore is None else np.asarray(ignore, bool)
    return (np.asarray(dets, float).reshape(-1, 4), np.asarray(confs, float), gts, ig)


GT = [10, 10, 30, 30]


def test_ap_perfect_and_localisation_threshold():
    shifted = [13, 10, 33, 30]  # IoU = 17·20 / (2·400 − 340) = 0.739
    assert average_precision([img([GT], [0.9], [GT])], 0.5) == pytest.approx(1.0)
    assert average_precision([img([shifted], [0.9], [GT])], 0.5) == pytest.approx(1.0)
    assert average_precision([img([shifted], [0.9], [GT])], 0.75) == pytest.approx(0.0)


def test_ap_with_a_more_confident_false_positive_is_one_half():
    data = [img([[100, 100, 120, 120], GT], [0.95, 0.6], [GT])]
    assert average_precision(data, 0.5) == pytest.approx(0.5)


def test_ap_half_recall_is_51_of_101_recall_levels():
    data = [img([GT], [0.9], [GT]), img([], [], [[50, 50, 70, 70]])]
    assert average_precision(data, 0.5) == pytest.approx(51 / 101)


def test_ap_ignored_ground_truth_and_small_detections():
    # a detection of an ignored object is neither true nor false
    data = [img([GT, [50, 50, 54, 54]], [0.9, 0.99], [GT, [50, 50, 54, 54]], [False, True])]
    assert average_precision(data, 0.5) == pytest.approx(1.0)
    # an unmatched small detection is ignored only with min_det_size_px
    data = [img([GT, [80, 80, 84, 84]], [0.9, 0.99], [GT])]
    assert average_precision(data, 0.5) == pytest.approx(0.5)
    assert average_precision(data, 0.5, min_det_size_px=12) == pytest.approx(1.0)
    assert math.isnan(average_precision([img([GT], [0.9], [GT], [True])], 0.5))
    assert average_precision([img([], [], [GT])], 0.5) == 0.0


def _synthetic_split(seed: int, n_images: int = 40):
    """Images with 0–3 objects of 4–60 px and 0–6 scored detections: jittered copies of the
    objects (some far off, some duplicates) and boxes anywhere; scores with ties."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_images):
        gts = []
        for _ in range(rng.integers(0, 4)):
            x, y, s = rng.uniform(0, 200), rng.uniform(0, 200), rng.uniform(4, 60)
            gts.append([x, y, x + s * rng.uniform(0.6, 1.4), y + s])
        dets = []
        for g in gts:
            for _ in range(rng.integers(0, 3)):
                w = g[2] - g[0]
                dets.append(np.add(g, rng.normal(0, 0.15 * w, 4)))
        for _ in range(rng.integers(0, 3)):
            x, y, s = rng.uniform(0, 200), rng.uniform(0, 200), rng.uniform(3, 50)
            dets.append([x, y, x + s, y + s])
        d = np.asarray(dets, float).reshape(-1, 4)
        d[:, 2:] = np.maximum(d[:, 2:], d[:, :2] + 0.5)
        conf = np.round(rng.uniform(0.001, 1.0, len(d)), 2)  # rounded: ties across images
        out.append((d, conf, np.asarray(gts, float).reshape(-1, 4)))
    return out


def _coco_ap(split, min_size_px: float) -> np.ndarray:
    """pycocotools' AP at each IoU of 0.50:0.05:0.95, objects and unmatched detections below
    ``min_size_px`` (√area) outside the area range, at most 100 detections per image."""
    from pycocotools.coco import COCO
    from pycocotools.cocoeval import COCOeval

    def xywh(b):
        return [float(b[0]), float(b[1]), float(b[2] - b[0]), float(b[3] - b[1])]

    anns, dets = [], []
    for i, (d, conf, gts) in enumerate(split):
        for g in gts:
            w, h = g[2] - g[0], g[3] - g[1]
            anns.append({"id": len(anns) + 1, "image_id": i, "category_id": 1,
                         "bbox": xywh(g), "area": float(w * h), "iscrowd": 0})  # fmt: skip
        dets += [{"image_id": i, "category_id": 1, "bbox": xywh(b), "score": float(c)}
                 for b, c in zip(d, conf, strict=True)]  # fmt: skip
    gt = COCO()
    gt.dataset = {"images": [{"id": i} for i in range(len(split))], "annotations": anns,
                  "categories": [{"id": 1, "name": "object"}]}  # fmt: skip
    gt.createIndex()
    ev = COCOeval(gt, gt.loadRes(dets), "bbox")
    ev.params.areaRng, ev.params.areaRngLbl = [[min_size_px**2, 1e10]], ["range"]
    ev.params.maxDets = [100]
    ev.evaluate()
    ev.accumulate()
    p = ev.eval["precision"][:, :, 0, 0, 0]  # (IoU thresholds, 101 recall levels)
    return np.where((p > -1).any(axis=1), np.where(p > -1, p, 0).mean(axis=1), np.nan)


@pytest.mark.parametrize(("seed", "min_size_px"), [(0, 0.0), (1, 0.0), (2, 12.0), (3, 20.0)])
def test_ap_equals_pycocotools_on_the_same_detections(seed, min_size_px, capsys):
    """The same matching and the same 101-point interpolation as COCO's evaluator: equal to
    rounding at every IoU threshold, with and without an area range (map50_large's rule)."""
    import pycocotools  # noqa: F401 - the [dev] extra; a missing one fails, not skips

    split = _synthetic_split(seed)
    per_image = [
        img(d, c, g, np.sqrt(np.prod(g[:, 2:] - g[:, :2], axis=1)) < min_size_px)
        for d, c, g in split
    ]
    ours = [average_precision(per_image, t, min_size_px) for t in np.linspace(0.5, 0.95, 10)]
    coco = _coco_ap(split, min_size_px)
    capsys.readouterr()  # pycocotools prints its progress
    assert 0.05 < ours[0] < 0.95  # neither trivial nor perfect
    np.testing.assert_allclose(ours, coco, rtol=0, atol=1e-12)


def test_ap_ci_of_a_perfect_detector_is_a_point():
    data = [img([GT], [0.9], [GT])] * 5 + [img([], [], [])]
    assert average_precision_ci(data, 0.5) == pytest.approx((1.0, 1.0))


def test_ap_ci_brackets_the_estimate_and_narrows_with_more_images():
    # 3 of 4 objects found, one false positive above them all: AP 0.75 · 0.75 … a mixed case
    one = [img([GT], [0.9], [GT]), img([GT], [0.8], [GT]), img([], [], [GT]),
           img([GT], [0.95], [])]  # fmt: skip
    ap = average_precision(one, 0.5)
    lo, hi = average_precision_ci(one * 5, 0.5, seed=1)
    assert lo <= ap <= hi and hi - lo > 0.05
    lo4, hi4 = average_precision_ci(one * 80, 0.5, seed=1)
    assert lo4 <= average_precision(one * 80, 0.5) <= hi4
    assert hi4 - lo4 < (hi - lo) / 2  # √16 = 4 times as many images: about a quarter as wide
    assert average_precision_ci(one * 5, 0.5, seed=1) == (lo, hi)  # seeded


def test_ap_ci_without_ground_truth_and_bad_arguments():
    assert all(math.isnan(v) for v in average_precision_ci([img([GT], [0.9], [])], 0.5))
    with pytest.raises(ValueError, match="level"):
        average_precision_ci([img([GT], [0.9], [GT])], 0.5, level=1.0)
    with pytest.raises(ValueError, match="n_boot"):
        average_precision_ci([img([GT], [0.9], [GT])], 0.5, n_boot=0)


def test_evaluate_on_a_hand_made_dataset(tmp_path):
    """Two frames: the model's box is exactly the labelled box in the first (black, score 0.5);
    the second is empty and grey (score 0.5 + 0.4 × 0.5), so the same box is a more confident
    false positive there."""
    K = Intrinsics.from_hfov(640, 480, 90.0)
    pose = CameraPose.from_tilt(0.0)
    c_cam = np.array([0.0, 0.0, 1.6])
    u, v = project(K, c_cam)
    cu, cv = u + 0.5, v + 0.5
    box = (cu - 20, cv - 10, cu + 20, cv + 10)
    (tmp_path / "meta").mkdir()
    for sub in ("images/test", "labels/test", "depth/test"):
        (tmp_path / sub).mkdir(parents=True)
    recs = []
    # the face lies the size model's κ·s in front of the centre along the (on-axis) ray, with
    # s = sqrt(40·20 px)·z_face/f and z_face = 1.6 − off
    a = FACE_OFFSET_RATIO * np.sqrt(40.0 * 20.0) / np.sqrt(K.fx * K.fy)
    off = a * 1.6 / (1.0 + a)
    for i, (kind, label) in enumerate((("box", yolo_line(box, 640, 480)), ("empty", ""))):
        name = f"test_{i:05d}"
        grey = np.full((480, 640, 3), 0 if kind == "box" else 255, np.uint8)
        iio.imwrite(tmp_path / "images/test" / f"{name}.png", grey)
        (tmp_path / "labels/test" / f"{name}.txt").write_text(label)
        depth = np.full((480, 640), round((1.6 - off) * 1000), np.uint16)
        iio.imwrite(tmp_path / "depth/test" / f"{name}.png", depth)
        recs.append(
            {
                "image": f"images/test/{name}.png",
                "depth": f"depth/test/{name}.png",
                "kind": kind,
                "distance_m": 1.6,
                "p_C_m": pose.to_C(c_cam).tolist(),
                "T_C_cam": pose.T.tolist(),
                "intrinsics": K.to_dict(),
            }
        )
    (tmp_path / "meta" / "test.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs))
    write_data_yaml(tmp_path)
    # 640×480 → 320×240 in a 256×320 input (pad 8 px): the input box is the frame box / 2
    raw = head([(cu / 2, cv / 2 + 8, 20, 10)], [0.5])
    model = constant_model(tmp_path / "c.onnx", raw, (256, 320), score_gain=0.4)
    res = evaluate(tmp_path, model, EvalConfig(threads=1))
    assert res["n_images"] == 2 and res["n_objects"] == 1 and res["n_empty"] == 1
    assert res["map50"] == pytest.approx(0.5)  # one TP after a more confident FP
    # the box is 20×10 px in the input (≥ 12 px): its top box is the label itself
    assert res["top_iou70_large"] == 1.0 and res["n_top_iou_large"] == 1
    report = format_report(res)
    assert "mAP@50 0.500" in report
    assert "IoU ≥ 0.7 (objects ≥ 12 px, whole frame) 1.000 of 1" in report
    assert res["recall_by_range"] == {"1.5-2.0": 1.0}
    assert res["false_positive_rate_empty"] == 1.0
    assert res["loc_err_median_m"] == pytest.approx(0.0, abs=2e-3)  # 1 mm depth quantisation
    assert res["latency_ms_median"] > 0
    # one frame's labels and whole-frame boxes, as the evaluation (and the misses script) see it
    from quadcatch.perception.detector import DetectorConfig, OnnxYoloDetector

    det = OnnxYoloDetector(model, DetectorConfig(conf_threshold=0.001, intra_op_threads=1))
    fr = detect_labelled(det, tmp_path, recs[0])
    assert fr.rgb.shape == (480, 640, 3) and fr.depth is not None and fr.scale == 0.5
    np.testing.assert_allclose(fr.gt_xyxy, [box], atol=1e-3)
    np.testing.assert_allclose(fr.sizes_px, [0.5 * math.sqrt(40 * 20)], rtol=1e-4)
    np.testing.assert_allclose(fr.xyxy[0], box, atol=1e-3)
    # 0.5 + 0.4 × the input's mean: the black frame's grey letterbox bands (16 of 256 rows)
    assert fr.conf[0] == pytest.approx(0.5 + 0.4 * (16 / 256) * (114 / 255), abs=1e-3)
