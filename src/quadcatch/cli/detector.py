"""``quadcatch detector train`` / ``quadcatch detector eval`` — fine-tune YOLOv8 on a synthetic
dataset and export ONNX; evaluate a model on a dataset's test split."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from quadcatch.cli import _args
from quadcatch.cli._common import log, print_json
from quadcatch.cli._options import add_option
from quadcatch.fileio import check_path_length


def _hw(text: str) -> tuple[int, int]:
    """A model input ``HxW``: multiples of 32 in 32 … 1920 (YOLOv8's stride)."""
    try:
        h, w = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected HxW like 256x320, got {text!r}") from None
    if not all(32 <= v <= 1920 and v % 32 == 0 for v in (h, w)):
        raise argparse.ArgumentTypeError(
            f"H and W must be multiples of 32 in 32 … 1920, got {text!r}"
        )
    return h, w


def _dataset(value: str, option: str = "--data") -> Path:
    """A dataset given as its folder or its ``data.yaml``: a folder, or a regular file (links
    followed; a FIFO or a device refused before anything reads it). A missing one is left to the
    dataset reader, whose message says how to make one."""
    p = check_path_length(value, option=option)  # before anything looks the path up
    if not p.exists() and not p.is_symlink():
        return p
    if p.is_dir():
        out = _args.input_dir(value, option=option, what="dataset folder")
    else:
        out = _args.input_file(value, option=option, what="dataset folder or its data.yaml")
    assert out is not None
    return out


def register(sub: Any) -> None:
    p = sub.add_parser("detector", help="train and evaluate the YOLOv8 object detector")
    dsub = p.add_subparsers(dest="detector_command", metavar="SUBCOMMAND")
    dsub.required = True

    _register_train(dsub)
    _register_quantize(dsub)
    _register_checkpoint(dsub)
    _register_eval(dsub)


def _register_train(dsub: Any) -> None:
    t = dsub.add_parser(
        "train",
        help="fine-tune YOLOv8 (ultralytics, [train] extra) and export ONNX",
        description="Fine-tune YOLOv8 with the seed paper's settings (AdamW, lr0 0.002, momentum "
        "0.9, horizontal flip, ±15° rotation; Gaussian blur is in the dataset) and export the "
        "best checkpoint to ONNX. Starts from the architecture yaml (no pretrained download) or "
        "a local .pt.",
    )
    add_option(t, "--data", required=True, help="dataset folder or its data.yaml")
    t.add_argument(
        "--add-train",
        nargs="+",
        default=[],
        metavar="DIR",
        help="more dataset folders whose train splits are added (val/test stay --data's)",
    )
    add_option(t, "--model", default="yolov8n.yaml", help="yolov8n.yaml, yolov8s.yaml or a .pt")
    t.add_argument(
        "--epochs", type=_args.integer(1, 10_000), default=100, help="epochs (paper: 100)"
    )
    t.add_argument(
        "--hours",
        type=_args.real(0.0, 1000.0, lo_open=True, unit="h"),
        default=None,
        help="wall-clock budget [h]: ultralytics re-plans the epochs after the first to fit it",
    )
    t.add_argument(
        "--lr0",
        type=_args.real(0.0, 1.0, lo_open=True),
        default=0.002,
        help="initial learning rate (paper 0.002)",
    )
    t.add_argument(
        "--warmup-epochs",
        type=_args.real(0.0, 100.0),
        default=3.0,
        help="learning-rate warm-up (default 3)",
    )
    t.add_argument(
        "--close-mosaic",
        type=_args.integer(0, 10_000),
        default=10,
        help="last epochs without mosaic (default 10)",
    )
    t.add_argument("--cache", action="store_true", help="keep decoded training images in RAM")
    t.add_argument(
        "--imgsz",
        type=_args.integer(32, 1920),
        default=320,
        help="training size [px] (default 320)",
    )
    t.add_argument(
        "--batch", type=_args.integer(1, 1024), default=16, help="batch size (default 16)"
    )
    t.add_argument(
        "--nbs",
        type=_args.integer(1, 4096),
        default=16,
        help="images per optimizer step (default 16 = every batch)",
    )
    add_option(t, "--seed", default=0, help="training seed (default 0)")
    add_option(t, "--threads", default=2, help="torch threads (default 2)")
    t.add_argument("--project", default="runs/detector", help="run folder (default runs/detector)")
    t.add_argument("--name", default="train", help="run name (default train)")
    t.add_argument(
        "--export-hw", type=_hw, default=(256, 320), help="ONNX input HxW (default 256x320)"
    )
    t.add_argument("--onnx-out", default=None, help="copy the exported ONNX here")
    t.add_argument("--resume", action="store_true", help="continue an interrupted run")
    add_option(t, "--json", help="print the result as one JSON object")
    t.set_defaults(func=handle_train)


def _register_quantize(dsub: Any) -> None:
    q = dsub.add_parser(
        "quantize",
        help="static int8 quantisation of an exported detector ([train] extra)",
        description="Quantise an exported ONNX detector to int8 (ONNX Runtime, QDQ, per-channel "
        "weights), calibrated on a dataset's training images; the detect head's decode stays "
        "float. About 1.9x faster on a CPU with AVX-512 VNNI.",
    )
    add_option(q, "--model", required=True, help="float ONNX model (from `detector train`)")
    add_option(q, "--data", required=True, help="dataset folder whose train images calibrate")
    q.add_argument("--out", required=True, help="where to write the int8 model")
    q.add_argument(
        "--calib",
        type=_args.integer(1, 100_000),
        default=100,
        help="calibration images (default 100)",
    )
    q.add_argument(
        "--input-hw", type=_hw, default=(256, 320), help="calibration input HxW (default 256x320)"
    )
    _args.add_force(q)
    q.set_defaults(func=handle_quantize)


def _register_checkpoint(dsub: Any) -> None:
    k = dsub.add_parser(
        "checkpoint",
        help="turn an exported float ONNX detector back into a trainable .pt ([train] extra)",
        description="Rebuild an ultralytics checkpoint from a float ONNX export (e.g. the shipped "
        "quadcatch_yolov8n.onnx) so that `detector train --model OUT.pt` fine-tunes it: the "
        "fused Conv-BatchNorm pairs get their BatchNorm back from channel statistics over a "
        "dataset's training images. The checkpoint's eval output equals the ONNX model's.",
    )
    add_option(k, "--model", required=True, help="float ONNX model (not the int8 one)")
    add_option(k, "--data", required=True, help="dataset folder whose train images calibrate")
    k.add_argument("--out", required=True, help="where to write the .pt checkpoint")
    k.add_argument(
        "--model-yaml", default="yolov8n.yaml", help="the architecture (default yolov8n.yaml)"
    )
    k.add_argument(
        "--calib",
        type=_args.integer(1, 100_000),
        default=64,
        help="calibration images (default 64)",
    )
    add_option(k, "--json", help="print the check as one JSON object")
    _args.add_force(k)
    k.set_defaults(func=handle_checkpoint)


def _register_eval(dsub: Any) -> None:
    e = dsub.add_parser(
        "eval",
        help="mAP, recall by range, localisation error and latency on a dataset's test split",
    )
    add_option(e, "--data", required=True, help="dataset folder (made by `quadcatch dataset make`)")
    add_option(e, "--model", default=None, help="ONNX model (default: the shipped one)")
    e.add_argument(
        "--split",
        default="test",
        choices=("train", "val", "test"),
        help="split to evaluate (default test)",
    )
    e.add_argument("--input-hw", type=_hw, default=None, help="model input HxW (default shipped)")
    e.add_argument(
        "--conf", type=_args.real(0.0, 1.0), default=None, help="confidence threshold override"
    )
    e.add_argument(
        "--noise", action="store_true", help="pass depth through the sensor model (default: off)"
    )
    add_option(e, "--seed", default=0, help="sensor-noise seed (default 0)")
    add_option(e, "--threads", default=2, help="ONNX Runtime threads (default 2)")
    add_option(e, "--json", help="print the metrics as one JSON object")
    e.set_defaults(func=handle_eval)


def handle_train(args: argparse.Namespace) -> int:
    from quadcatch.detector_tools.training import TrainConfig, train

    data = _dataset(args.data)
    for extra in args.add_train:
        _dataset(extra, option="--add-train")
    data_yaml = data / "data.yaml" if data.is_dir() else data
    cfg = TrainConfig(
        model=args.model,
        epochs=args.epochs,
        imgsz=args.imgsz,
        batch=args.batch,
        nbs=args.nbs,
        seed=args.seed,
        threads=args.threads,
        export_hw=args.export_hw,
        hours=args.hours,
        lr0=args.lr0,
        warmup_epochs=args.warmup_epochs,
        close_mosaic=args.close_mosaic,
        cache=args.cache,
    )
    res = train(
        cfg,
        data_yaml,
        args.project,
        name=args.name,
        resume=args.resume,
        onnx_out=args.onnx_out,
        extra_train=args.add_train,
    )
    out = {
        "run_dir": str(res.run_dir),
        "best_pt": str(res.best_pt),
        "onnx": str(res.onnx_path),
        "seconds": res.seconds,
        "epochs_done": res.epochs_done,
        **res.metrics,
    }
    if args.json:
        print_json(out)
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return 0


def handle_quantize(args: argparse.Namespace) -> int:
    from quadcatch.detector_tools.onnx_model import quantize_int8

    _args.input_file(args.model, option="--model", what="float ONNX model")
    _dataset(args.data)
    _args.output_file(args, "out", (".onnx",))
    out = quantize_int8(args.model, args.data, args.out, n_calib=args.calib, input_hw=args.input_hw)
    print(f"int8 model written: {out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0


def handle_checkpoint(args: argparse.Namespace) -> int:
    from quadcatch.detector_tools.onnx_model import checkpoint_from_onnx

    _args.input_file(args.model, option="--model", what="float ONNX model")
    _dataset(args.data)
    _args.output_file(args, "out", (".pt",))
    r = checkpoint_from_onnx(
        args.model, args.data, args.out, model_yaml=args.model_yaml, n_calib=args.calib
    )
    line = (
        f"checkpoint written: {args.out} ({int(r['tensors'])} tensors; eval output vs ONNX: "
        f"max |diff| {r['max_abs_diff']:.2e} of max |output| {r['max_abs']:.1f})"
    )
    if args.json:
        log(line)
        print_json(r)
    else:
        print(line)
    return 0


def handle_eval(args: argparse.Namespace) -> int:
    from quadcatch.detector_tools.evaluate import EvalConfig, evaluate, format_report

    _dataset(args.data)
    _args.input_file(args.model, option="--model", what="ONNX model")
    cfg = EvalConfig(
        split=args.split,
        input_hw=args.input_hw,
        conf_threshold=args.conf,
        sensor_noise=args.noise,
        seed=args.seed,
        threads=args.threads,
    )
    res = evaluate(args.data, args.model, cfg)
    if args.json:
        print_json(res)
    else:
        print(format_report(res))
    return 0
