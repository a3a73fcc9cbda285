"""Fine-tuning YOLOv8 with ultralytics and exporting it to ONNX (paper Sec. III-B1) — the
``[train]`` extra.

The paper fine-tunes a pretrained YOLOv8s for 100 epochs with AdamW (lr 0.002, momentum 0.9) and
the augmentations horizontal flip, ±15° rotation and Gaussian blur. Pretrained weights cannot be
downloaded here, so the default starts from the architecture yaml (``yolov8n.yaml`` or
``yolov8s.yaml``, random initialisation); a local ``.pt`` checkpoint is accepted as a start.
Horizontal flip and rotation are ultralytics hyper-parameters (``fliplr``, ``degrees``); its blur
needs the optional ``albumentations`` package, so the Gaussian blur is applied when the dataset is
written instead (:mod:`quadcatch.detector_tools.dataset`, a random σ on a share of the training
images).

ultralytics is imported lazily: the runtime (ONNX Runtime inference) never needs it. The run is
made offline-safe (``YOLO_OFFLINE``, no plots and their font download, no hub sync), saves
``last.pt`` every epoch so that ``resume=True`` continues an interrupted run, and exports the best
checkpoint to ONNX at a rectangular input that keeps the camera's aspect.
"""

from __future__ import annotations

import os
import shutil
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadcatch.errors import ConfigError, InputError, ModelError

TRAIN_EXTRA_HINT = (
    "training needs the [train] extra (ultralytics, torch, onnx): "
    "pip install 'quadcatch[train]' (here: pip install torch==2.14.1 torchvision==0.29.1 "
    "ultralytics onnx onnxslim, which installs torch from this machine's disk)"
)


@dataclass(frozen=True)
class TrainConfig:
    """Training settings; defaults are the paper's (Sec. III-B1) where it gives them.

    Attributes:
        model: ``yolov8n.yaml`` / ``yolov8s.yaml`` (random init) or a local ``.pt`` to start from.
        epochs: training epochs (paper: 100).
        imgsz: square training size [px] (ultralytics letterboxes and mosaics to it).
        batch: images per batch.
        nbs: nominal batch size: ultralytics accumulates gradients over ``nbs / batch`` batches
            per optimizer step (its default 64 gives only ≈ 6 steps per epoch on ≈ 400 images
            with batch 16, far too few to train from scratch in ≈ 100 epochs); ``nbs = batch``
            steps after every batch.
        optimizer: paper: AdamW.
        lr0: initial learning rate (paper: 0.002).
        momentum: AdamW β1 (paper: 0.9).
        fliplr: probability of a horizontal flip (ultralytics' default 0.5).
        degrees: random rotation range ± [deg] (paper: 15°).
        mosaic: probability of ultralytics' mosaic augmentation.
        scale: random scale gain ± (covers the full-frame and full-resolution-crop scales).
        close_mosaic: last epochs trained without mosaic.
        warmup_epochs: ultralytics' learning-rate warm-up [epochs] (fewer when continuing from a
            trained checkpoint, whose features a long warm-up at a high rate would first undo).
        hours: wall-clock budget [h]; when set, ultralytics re-plans the epochs (and the
            learning-rate schedule) after the first one so that the run fits it.
        cache: keep the decoded training images in RAM (saves the PNG decode every epoch).
        patience: early-stop patience [epochs].
        seed: training seed (ultralytics ``deterministic`` mode).
        workers: data-loader workers (0: in the main process; 2-core machine).
        threads: torch intra-op threads.
        export_hw: ONNX input ``(height, width)`` [px], multiples of 32, e.g. (192, 320) for 16:9.
        export_dynamic: export with dynamic input axes (one model for full frames and crops).
        extra: further ultralytics train arguments, passed through.
    """

    model: str = "yolov8n.yaml"
    epochs: int = 100
    imgsz: int = 320
    batch: int = 16
    nbs: int = 16
    optimizer: str = "AdamW"
    lr0: float = 0.002
    momentum: float = 0.9
    fliplr: float = 0.5
    degrees: float = 15.0
    mosaic: float = 1.0
    scale: float = 0.5
    close_mosaic: int = 10
    warmup_epochs: float = 3.0
    hours: float | None = None
    cache: bool = False
    patience: int = 100
    seed: int = 0
    workers: int = 0
    threads: int = 2
    export_hw: tuple[int, int] = (192, 320)
    export_dynamic: bool = True
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.epochs < 1:
            raise ConfigError(f"epochs must be ≥ 1, got {self.epochs}")
        if self.imgsz < 32 or self.imgsz % 32:
            raise ConfigError(f"imgsz must be a positive multiple of 32, got {self.imgsz}")
        if self.batch < 1:
            raise ConfigError(f"batch must be ≥ 1, got {self.batch}")
        if self.nbs < self.batch:
            raise ConfigError(f"nbs must be ≥ batch ({self.batch}), got {self.nbs}")
        if self.lr0 <= 0:
            raise ConfigError(f"lr0 must be > 0, got {self.lr0}")
        if self.hours is not None and self.hours <= 0:
            raise ConfigError(f"hours must be > 0 when given, got {self.hours}")
        if self.warmup_epochs < 0:
            raise ConfigError(f"warmup_epochs must be ≥ 0, got {self.warmup_epochs}")
        if not 0.0 <= self.fliplr <= 1.0:
            raise ConfigError(f"fliplr must be a probability, got {self.fliplr}")
        if self.threads < 1:
            raise ConfigError(f"threads must be ≥ 1, got {self.threads}")
        if len(self.export_hw) != 2 or any(s <= 0 or s % 32 for s in self.export_hw):
            raise ConfigError(
                f"export_hw must be (height, width) in multiples of 32, got {self.export_hw}"
            )
        m = self.model
        if not (m.endswith(".yaml") or m.endswith(".pt")):
            raise ConfigError(
                f"model must be an architecture yaml (yolov8n.yaml, yolov8s.yaml) or a local "
                f".pt checkpoint, got {m!r}"
            )
        if m.endswith(".pt") and not Path(m).is_file():
            raise ConfigError(
                f"checkpoint {m} not found; pretrained weights cannot be downloaded here, "
                "start from yolov8n.yaml or give a local .pt"
            )


@dataclass(frozen=True)
class TrainResult:
    """What a training run produced."""

    run_dir: Path
    best_pt: Path
    onnx_path: Path
    seconds: float
    epochs_done: int
    metrics: dict[str, float]


def import_ultralytics() -> Any:
    """Import ultralytics offline-safe, or raise :class:`ModelError` naming the [train] extra."""
    os.environ.setdefault("YOLO_OFFLINE", "1")
    os.environ.setdefault("YOLO_VERBOSE", "False")
    try:
        import ultralytics
        from ultralytics.utils import SETTINGS
    except ImportError as exc:
        raise ModelError(f"{TRAIN_EXTRA_HINT} ({exc})") from exc
    # no hub sync and no experiment-tracker callbacks (none can reach a server from here)
    off = ("sync", "hub", "mlflow", "raytune", "clearml", "comet", "dvc", "neptune", "wandb")
    updates = {k: False for k in off if k in SETTINGS.defaults and SETTINGS.get(k) is not False}
    if updates:
        SETTINGS.update(updates)
    return ultralytics


def _use_threads(n: int) -> None:
    """Make torch train on ``n`` threads. ultralytics' device selection resets torch to its
    ``NUM_THREADS`` = min(8, cpu_count − 1) — one thread on a 2-core machine, half of it idle —
    so that value is set as well."""
    import torch
    import ultralytics.utils.torch_utils as torch_utils

    torch_utils.NUM_THREADS = n  # read by select_device() at train time
    torch.set_num_threads(n)


def _train_args(cfg: TrainConfig, data_yaml: Path, project: Path, name: str) -> dict[str, Any]:
    args: dict[str, Any] = {
        "data": str(data_yaml),
        "epochs": cfg.epochs,
        "imgsz": cfg.imgsz,
        "batch": cfg.batch,
        "nbs": cfg.nbs,
        "optimizer": cfg.optimizer,
        "lr0": cfg.lr0,
        "momentum": cfg.momentum,
        "fliplr": cfg.fliplr,
        "degrees": cfg.degrees,
        "mosaic": cfg.mosaic,
        "scale": cfg.scale,
        "close_mosaic": cfg.close_mosaic,
        "warmup_epochs": cfg.warmup_epochs,
        "cache": "ram" if cfg.cache else False,
        "patience": cfg.patience,
        "seed": cfg.seed,
        "deterministic": True,
        "workers": cfg.workers,
        "device": "cpu",
        "amp": False,
        "plots": False,
        "pretrained": cfg.model.endswith(".pt"),  # a local checkpoint: start from its weights
        "project": str(project),
        "name": name,
        "exist_ok": True,
        "save_period": -1,  # last.pt is still written after every epoch (that is what resumes)
        "verbose": True,
    }
    if cfg.hours is not None:
        args["time"] = cfg.hours
    args.update(cfg.extra)
    return args


def combined_data_yaml(
    data_yaml: str | os.PathLike[str],
    extra_train: Sequence[str | os.PathLike[str]],
    out_path: str | os.PathLike[str],
) -> Path:
    """A dataset yaml whose training images are those of ``data_yaml`` plus the ``train`` splits
    of further datasets (e.g. rendered in parallel with other seeds); val and test stay those of
    ``data_yaml``, so that metrics remain comparable between runs.

    Raises:
        InputError: a dataset folder or its training images are missing.
    """
    import yaml

    base = Path(data_yaml)
    spec = yaml.safe_load(base.read_text())
    if not isinstance(spec, dict) or "train" not in spec:
        raise InputError(f"{base} is not a YOLO dataset yaml (no 'train' entry)")
    root = Path(spec.get("path") or base.parent)
    if not root.is_absolute():
        root = (base.parent / root).resolve()

    def absolute(v: str) -> str:
        return str(Path(v) if Path(v).is_absolute() else root / v)

    trains = spec["train"] if isinstance(spec["train"], list) else [spec["train"]]
    train_dirs = [absolute(v) for v in trains]
    for d in extra_train:
        img = Path(d).resolve() / "images" / "train"
        if not img.is_dir() or not any(img.iterdir()):
            raise InputError(
                f"{d} has no training images ({img}); make it with "
                "`quadcatch dataset make --out DIR --split-fractions 1,0,0`"
            )
        train_dirs.append(str(img))
    out = dict(spec)
    out["path"] = str(root)
    out["train"] = train_dirs
    for split in ("val", "test"):
        if spec.get(split):
            out[split] = absolute(spec[split])
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text(yaml.safe_dump(out, sort_keys=False))
    return out_path


def export_onnx(pt_path: Path, out_path: Path, export_hw: tuple[int, int], dynamic: bool) -> Path:
    """Export a checkpoint to ONNX (opset 17, simplified) and copy it to ``out_path``."""
    ul = import_ultralytics()
    model = ul.YOLO(str(pt_path))
    exported = model.export(
        format="onnx",
        imgsz=list(export_hw),
        dynamic=dynamic,
        simplify=True,
        opset=17,
        device="cpu",
        verbose=False,
    )
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    if Path(exported).resolve() != out_path.resolve():
        shutil.copyfile(exported, out_path)
    return out_path


def _read_results(run_dir: Path) -> tuple[int, dict[str, float]]:
    """The last row of ultralytics' ``results.csv``: epochs done and the validation metrics."""
    csv_path = run_dir / "results.csv"
    if not csv_path.is_file():
        return 0, {}
    lines = [ln for ln in csv_path.read_text().splitlines() if ln.strip()]
    if len(lines) < 2:
        return 0, {}
    header = [h.strip() for h in lines[0].split(",")]
    last = [c.strip() for c in lines[-1].split(",")]
    row = dict(zip(header, last, strict=False))
    metrics: dict[str, float] = {}
    for key, name in (
        ("metrics/mAP50(B)", "val_map50"),
        ("metrics/mAP50-95(B)", "val_map50_95"),
        ("metrics/precision(B)", "val_precision"),
        ("metrics/recall(B)", "val_recall"),
    ):
        if key in row:
            metrics[name] = float(row[key])
    return len(lines) - 1, metrics


def train(
    cfg: TrainConfig,
    data_yaml: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    name: str = "train",
    resume: bool = False,
    onnx_out: str | os.PathLike[str] | None = None,
    extra_train: Sequence[str | os.PathLike[str]] = (),
) -> TrainResult:
    """Fine-tune on a YOLO-format dataset and export the best checkpoint to ONNX.

    Args:
        cfg: :class:`TrainConfig`.
        data_yaml: the dataset's yaml (``quadcatch dataset make`` writes ``data.yaml``).
        out_dir: ultralytics project folder; the run lives in ``out_dir/name``.
        name: run name.
        resume: continue ``out_dir/name/weights/last.pt`` (an interrupted run).
        onnx_out: where to copy the exported model (default ``out_dir/name/weights/best.onnx``).
        extra_train: further dataset folders whose ``train`` splits are added
            (:func:`combined_data_yaml`, written to ``out_dir/name/data.yaml``).

    Raises:
        InputError: the dataset yaml or the checkpoint to resume is missing.
        ModelError: ultralytics is not installed.
    """
    data_yaml = Path(data_yaml)
    if not data_yaml.is_file():
        raise InputError(
            f"dataset yaml {data_yaml} not found; make one with `quadcatch dataset make --out DIR`"
        )
    project = Path(out_dir).resolve()
    run_dir = project / name
    last = run_dir / "weights" / "last.pt"
    if resume and not last.is_file():
        raise InputError(f"nothing to resume: {last} does not exist; start without --resume")
    ul = import_ultralytics()
    _use_threads(cfg.threads)
    t0 = time.perf_counter()
    if resume:
        model = ul.YOLO(str(last))
        model.train(resume=True, workers=cfg.workers, device="cpu", plots=False)
    else:
        if extra_train:
            data_yaml = combined_data_yaml(data_yaml, extra_train, run_dir / "data.yaml")
        model = ul.YOLO(cfg.model)
        model.train(**_train_args(cfg, data_yaml.resolve(), project, name))
    seconds = time.perf_counter() - t0
    best = run_dir / "weights" / "best.pt"
    if not best.is_file():
        best = last
    if not best.is_file():
        raise ModelError(f"training produced no checkpoint in {run_dir / 'weights'}")
    onnx_path = Path(onnx_out) if onnx_out is not None else best.with_suffix(".onnx")
    export_onnx(best, onnx_path, cfg.export_hw, cfg.export_dynamic)
    epochs_done, metrics = _read_results(run_dir)
    return TrainResult(run_dir, best, onnx_path, seconds, epochs_done, metrics)
