"""Training smoke test: render a handful of tiny frames, train one epoch offline, export ONNX, load
it with the runtime detector and run it (needs the [train] extra)."""

from __future__ import annotations

import json
import subprocess
import sys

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
    cfg = TrainConfig(
        epochs=1, imgsz=64, batch=4, export_hw=(64, 96), threads=1, extra={"val": True}
    )
    result = train(cfg, data / "data.yaml", tmp_path / "runs", name="smoke")
    assert result.best_pt.is_file()
    assert result.onnx_path.is_file()
    assert result.epochs_done == 1
    assert set(result.metrics) >= {"val_map50", "val_map50_95"}
    # the exported model loads in the runtime detector (dynamic axes) and runs on a frame
    det = OnnxYoloDetector(result.onnx_path, DetectorConfig(input_hw=(96, 128), conf_threshold=0.0))
    rgb = np.zeros((96, 128, 3), np.uint8)
    out = det.detect(rgb)
    assert len(out) <= det.cfg.max_detections
    for d in out:
        x1, y1, x2, y2 = d.xyxy
        assert 0 <= x1 <= x2 <= 128 and 0 <= y1 <= y2 <= 96
    # resuming a finished run is refused by ultralytics' own check, but a missing one is ours
    with pytest.raises(InputError, match="nothing to resume"):
        train(cfg, data / "data.yaml", tmp_path / "runs", name="other", resume=True)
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
