"""The shipped detector on freshly rendered onboard frames of simulated throws (the simulator's own
camera, scene and thrower; seeds and scenes never in the training data): IoU ≥ 0.7 with the
segmentation box on ≥ 95 % of the frames where the object is at least 12 px in the model input
and visible enough for the dataset to label it;
and the ``detect`` / ``detector eval`` commands end to end."""

from __future__ import annotations

import json
import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest

from quadcatch.detector_tools.episode_boxes import (
    CLOSED_LOOP_EPISODES,
    record_episode_frames,
    top_box_ious,
)
from quadcatch.detector_tools.evaluate import LARGE_PX
from quadcatch.perception.detector import load_shipped_detector

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def episodes():
    return record_episode_frames(CLOSED_LOOP_EPISODES)


# Issue 6's criterion: IoU >= 0.7 on >= 95 % of the frames where the object is >= 12 px in the
# model input, for the most confident box of the whole frame (what the locator takes before it
# has a prediction). The frames are those the dataset would label as a box (label_from_mask with
# the dataset's min_visible_fraction): a sliver of the object behind the robot's foot after the
# catch is "ambiguous" there, neither taught nor scored, and is not scored here either (before
# this rule, such slivers counted as misses for every model: with stage 5 driving, 8 of its 57
# frames were slivers that no model detects). These are the simulator's own episodes (its default
# scene); on the dataset's held-out backgrounds the same share is lower (quadcatch detector eval's
# top_iou70_large, docs/detector-training/TRAINING.md). The shipped model: 100 % of 49 frames on an
# Intel Xeon without AVX-512 VNNI with the motion-gated locator driving (98.0 % of 49 before it;
# the renders, and so the episodes, differ slightly between machines and locators).
IOU_TARGET_FRACTION = 0.95


def test_shipped_detector_boxes_on_fresh_frames(episodes):
    frames, _ = episodes
    ious = top_box_ious(frames, load_shipped_detector())
    assert len(ious) >= 30, f"only {len(ious)} labelled frames with the object ≥ {LARGE_PX} px"
    good = np.mean(np.asarray(ious) >= 0.7)
    print(f"IoU >= 0.7 on {good:.1%} of {len(ious)} frames (target {IOU_TARGET_FRACTION:.0%})")
    assert good >= IOU_TARGET_FRACTION, (
        f"IoU ≥ 0.7 on {good:.1%} of {len(ious)} frames: {np.round(ious, 2)}"
    )


def test_yolo_perception_episode_produces_measurements(episodes):
    _, results = episodes
    for r in results:
        d = r.to_dict()
        assert d["n_used"] >= 3, d  # the predictor used YOLO measurements


def test_detect_and_eval_commands(episodes, tmp_path):
    frames, _ = episodes
    rgb = next(f.rgb for f in frames if f.mask.sum() > 400)
    path = tmp_path / "frame.png"
    iio.imwrite(path, rgb)
    cmd = [sys.executable, "-m", "quadcatch.cli.main", "detect", str(path), "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=True)
    res = json.loads(out.stdout)
    assert res["width"] == 640 and res["detections"], res
    text = subprocess.run(cmd[:-1], capture_output=True, text=True, timeout=120, check=True)
    assert "detection(s)" in text.stdout and "box" in text.stdout  # results on stdout
    bad = subprocess.run(
        [sys.executable, "-m", "quadcatch.cli.main", "detect", str(tmp_path / "nope.png")],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert bad.returncode == 2 and "no such file" in bad.stderr
    data = tmp_path / "data"
    make = [sys.executable, "-m", "quadcatch.cli.main", "dataset", "make", "--out", str(data)]
    subprocess.run(
        [*make, "--n", "8", "--seed", "11"], capture_output=True, timeout=300, check=True
    )
    ev = [sys.executable, "-m", "quadcatch.cli.main", "detector", "eval", "--data", str(data)]
    out = subprocess.run([*ev, "--json"], capture_output=True, text=True, timeout=300, check=True)
    res = json.loads(out.stdout)
    for key in (
        "map50",
        "map50_95",
        "map50_large",
        "recall_by_range",
        "loc_err_median_m",
        "latency_ms_median",
    ):
        assert key in res
