"""Training smoke test: render a handful of tiny frames, train one epoch offline, export ONNX, load
it with the runtime detector and run it (needs the [train] extra)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quadcatch.errors import ConfigError, InputError
from quadcatch.perception.dataset import DatasetConfig
from quadcatch.perception.detector import DetectorConfig, OnnxYoloDetector
from quadcatch.perception.training import TrainConfig, train

pytestmark = [pytest.mark.integration, pytest.mark.train]


def test_one_epoch_train_export_load_run(tmp_path):
    data = tmp_path / "data"
    # rendered in a child process: MuJoCo's EGL context and torch's lazy imports crash when they
    # share one process (segfault in torch._inductor's import after an EGL render)
    cmd = [sys.executable, "-m", "quadcatch.cli.main", "dataset", "make", "--out", str(data)]
    cmd += ["--n", "10", "--seed", "5", "--imgsz", "64", "--frame-size", "128x96", "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    n_train = DatasetConfig(n_images=10).split_counts()["train"]
    assert summary["splits"]["train"]["images"] == n_train
    # training runs in a child process too, so that this test process never imports torch
    cmd = [sys.executable, "-m", "quadcatch.cli.main", "detector", "train", "--data", str(data)]
    cmd += ["--epochs", "1", "--imgsz", "64", "--batch", "4", "--threads", "1", "--export-hw"]
    cmd += ["64x96", "--project", str(tmp_path / "runs"), "--name", "smoke", "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=240, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads(proc.stdout)
    assert Path(result["best_pt"]).is_file()
    assert Path(result["onnx"]).is_file()
    assert result["epochs_done"] == 1
    assert {"val_map50", "val_map50_95"} <= set(result)
    # the exported model loads in the runtime detector (dynamic axes) and runs on a frame
    cfg = DetectorConfig(input_hw=(96, 128), conf_threshold=0.0)
    det = OnnxYoloDetector(result["onnx"], cfg)
    rgb = np.zeros((96, 128, 3), np.uint8)
    out = det.detect(rgb)
    assert len(out) <= det.cfg.max_detections
    for d in out:
        x1, y1, x2, y2 = d.xyxy
        assert 0 <= x1 <= x2 <= 128 and 0 <= y1 <= y2 <= 96
    # resuming a run that does not exist is refused before ultralytics is imported
    with pytest.raises(InputError, match="nothing to resume"):
        train(TrainConfig(), data / "data.yaml", tmp_path / "runs", name="other", resume=True)
    meta = [json.loads(x) for x in (data / "meta" / "train.jsonl").read_text().splitlines()]
    assert len(meta) == n_train


def test_train_config_rejects_bad_values(tmp_path):
    with pytest.raises(ConfigError, match="pretrained weights cannot be downloaded"):
        TrainConfig(model=str(tmp_path / "yolov8n.pt"))
    with pytest.raises(ConfigError, match="architecture yaml"):
        TrainConfig(model="yolov8n")
    with pytest.raises(ConfigError, match="multiple of 32"):
        TrainConfig(imgsz=100)
    with pytest.raises(InputError, match="dataset yaml"):
        train(TrainConfig(epochs=1), tmp_path / "missing.yaml", tmp_path / "runs")
