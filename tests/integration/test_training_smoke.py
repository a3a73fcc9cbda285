"""Training smoke test: render a handful of tiny frames, train one epoch offline, export ONNX, load
it with the runtime detector and run it (needs the [train] extra)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quadcatch.detector_tools.dataset import DatasetConfig
from quadcatch.detector_tools.training import TrainConfig, train
from quadcatch.errors import ConfigError, InputError
from quadcatch.perception.detector import DetectorConfig, OnnxYoloDetector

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
    # int8 quantisation of the exported model (in a child process: it imports onnx) loads and runs
    q8 = tmp_path / "q8.onnx"
    cmd = [sys.executable, "-m", "quadcatch.cli.main", "detector", "quantize", "--model"]
    cmd += [result["onnx"], "--data", str(data), "--out", str(q8), "--calib", "3"]
    cmd += ["--input-hw", "64x96"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=240, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    import onnx

    qm = onnx.load(str(q8))
    ops = {n.op_type for n in qm.graph.node}
    assert {"QuantizeLinear", "DequantizeLinear"} <= ops
    # the detect head's decode stays float: nothing around its DFL softmax is quantised
    softmax = [n for n in qm.graph.node if n.op_type == "Softmax"]
    assert softmax
    producers = {o: n for n in qm.graph.node for o in n.output}
    for sm in softmax:
        assert producers[sm.input[0]].op_type != "DequantizeLinear"
        consumers = [n for n in qm.graph.node if sm.output[0] in n.input]
        assert consumers and all(n.op_type != "QuantizeLinear" for n in consumers)
    q_det = OnnxYoloDetector(q8, cfg)
    assert q_det.dynamic
    assert len(q_det.detect(rgb)) <= q_det.cfg.max_detections
    # the float export turns back into a trainable checkpoint computing what the ONNX model does
    ck = tmp_path / "ck.pt"
    cmd = [sys.executable, "-m", "quadcatch.cli.main", "detector", "checkpoint", "--model"]
    cmd += [result["onnx"], "--data", str(data), "--out", str(ck), "--calib", "4", "--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=240, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    check = json.loads(proc.stdout)
    assert check["tensors"] > 100  # every convolution's weight and bias of yolov8n
    assert check["max_abs_diff"] <= 1e-4 * max(1.0, check["max_abs"])
    # ... which `detector train --model` fine-tunes
    cmd = [sys.executable, "-m", "quadcatch.cli.main", "detector", "train", "--data", str(data)]
    cmd += ["--model", str(ck), "--epochs", "1", "--imgsz", "64", "--batch", "4", "--threads"]
    cmd += ["1", "--export-hw", "64x96", "--project", str(tmp_path / "runs"), "--name", "ft"]
    cmd += ["--json"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=240, check=False)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert json.loads(proc.stdout)["epochs_done"] == 1
    # the int8 model cannot be turned back: its weights are rounded
    cmd = [sys.executable, "-m", "quadcatch.cli.main", "detector", "checkpoint", "--model"]
    cmd += [str(q8), "--data", str(data), "--out", str(tmp_path / "q.pt")]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=240, check=False)
    assert proc.returncode != 0 and "quantised" in proc.stderr
    # resuming a run that does not exist is refused before ultralytics is imported
    with pytest.raises(InputError, match="nothing to resume"):
        train(TrainConfig(), data / "data.yaml", tmp_path / "runs", name="other", resume=True)
    meta = [json.loads(x) for x in (data / "meta" / "train.jsonl").read_text().splitlines()]
    assert len(meta) == n_train


def test_combined_data_yaml_adds_train_splits_keeps_val_test(tmp_path):
    import yaml

    from quadcatch.detector_tools.labels import write_data_yaml
    from quadcatch.detector_tools.training import combined_data_yaml

    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        (d / "images" / "train").mkdir(parents=True)
        (d / "images" / "train" / "x.png").write_bytes(b"")
        write_data_yaml(d)
    out = yaml.safe_load(combined_data_yaml(a / "data.yaml", [b], tmp_path / "c.yaml").read_text())
    assert out["train"] == [str(a / "images/train"), str(b / "images/train")]
    assert out["val"] == str(a / "images/val") and out["test"] == str(a / "images/test")
    assert out["names"] == {0: "box"}
    with pytest.raises(InputError, match="no training images"):
        combined_data_yaml(a / "data.yaml", [tmp_path / "missing"], tmp_path / "d.yaml")


def test_quantize_rejects_missing_inputs(tmp_path):
    from quadcatch.detector_tools.onnx_model import quantize_int8

    with pytest.raises(InputError, match="not found"):
        quantize_int8(tmp_path / "m.onnx", tmp_path, tmp_path / "q.onnx")
    (tmp_path / "m.onnx").write_bytes(b"")
    with pytest.raises(InputError, match="no training images"):
        quantize_int8(tmp_path / "m.onnx", tmp_path, tmp_path / "q.onnx")


def test_train_config_rejects_bad_values(tmp_path):
    with pytest.raises(ConfigError, match="pretrained weights cannot be downloaded"):
        TrainConfig(model=str(tmp_path / "yolov8n.pt"))
    with pytest.raises(ConfigError, match="architecture yaml"):
        TrainConfig(model="yolov8n")
    with pytest.raises(ConfigError, match="multiple of 32"):
        TrainConfig(imgsz=100)
    with pytest.raises(ConfigError, match="hours"):
        TrainConfig(hours=0)
    with pytest.raises(ConfigError, match="warmup_epochs"):
        TrainConfig(warmup_epochs=-1)
    with pytest.raises(InputError, match="dataset yaml"):
        train(TrainConfig(epochs=1), tmp_path / "missing.yaml", tmp_path / "runs")
