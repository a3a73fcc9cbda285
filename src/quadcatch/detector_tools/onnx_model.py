"""What is done to an exported ONNX detector after training — the ``[train]`` extra: int8
post-training quantisation with ONNX Runtime's static quantiser calibrated on the dataset's
images (:func:`quantize_int8`), and the PyTorch checkpoint recovered from an ONNX file's weights
(:func:`checkpoint_from_onnx`), so that a shipped detector can be fine-tuned further."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from quadcatch.detector_tools.training import TRAIN_EXTRA_HINT, import_ultralytics
from quadcatch.errors import ConfigError, InputError, ModelError

if TYPE_CHECKING:
    import numpy as np
    import onnx
    import torch
    from ultralytics.nn.modules.conv import Conv


def _calibration_images(data_dir: str | os.PathLike[str], n: int) -> list[Path]:
    """``n`` evenly spaced training images of a dataset (A–C only: nothing of D calibrates)."""
    import numpy as np

    if n < 1:
        raise ConfigError(f"n_calib must be ≥ 1, got {n}")
    files = sorted((Path(data_dir) / "images" / "train").glob("*.png"))
    if not files:
        raise InputError(
            f"{data_dir} has no training images to calibrate on (images/train/*.png); "
            "make a dataset with `quadcatch dataset make`"
        )
    return [files[i] for i in np.linspace(0, len(files) - 1, min(n, len(files))).astype(int)]


def _calibration_tensor(path: Path, input_hw: tuple[int, int]) -> Any:
    """One calibration image as the detector feeds it: letterboxed to ``input_hw``, NCHW float."""
    import imageio.v3 as iio
    import numpy as np

    from quadcatch.perception.detector import letterbox, to_input_tensor

    return to_input_tensor(letterbox(np.asarray(iio.imread(path))[..., :3], input_hw)[0])


def checkpoint_from_onnx(
    onnx_path: str | os.PathLike[str],
    data_dir: str | os.PathLike[str],
    out_path: str | os.PathLike[str],
    *,
    model_yaml: str = "yolov8n.yaml",
    n_calib: int = 64,
    input_hw: tuple[int, int] = (256, 320),
) -> dict[str, float]:
    """Turn an exported float detector back into a trainable ultralytics checkpoint.

    ultralytics fuses every Conv–BatchNorm pair before export, so the ONNX file holds each
    convolution's fused weight ``W'`` and bias ``b`` and no normalisation. Training needs the
    BatchNorm back: with ``y = W' * x`` a convolution's output, this sets the BatchNorm's running
    mean and variance to the channel statistics ``μ, σ²`` of ``y`` over ``n_calib`` training
    images (letterboxed to ``input_hw``), its scale to ``sqrt(σ² + eps)`` and its shift to
    ``μ + b``. In eval mode the module then computes exactly ``y + b`` (the exported network); in
    train mode, where BatchNorm uses the batch's own statistics, it computes ``y + b`` up to the
    batch's deviation from ``μ, σ²``, so fine-tuning starts from the exported weights instead of
    from scratch. This is how the shipped model is fine-tuned without shipping a ``.pt``.

    Args:
        onnx_path: a float ONNX model exported by :func:`export_onnx` (not the int8 one).
        data_dir: a dataset folder whose ``images/train`` calibrate the statistics.
        out_path: where to write the ``.pt`` checkpoint (``--model`` of ``detector train``).
        model_yaml: the architecture the model was trained from.
        n_calib: calibration images.
        input_hw: calibration input size (H, W).

    Returns:
        ``max_abs_diff`` between the checkpoint's eval-mode output and ONNX Runtime's on a
        calibration image, the output's ``max_abs`` and the number of ``tensors`` loaded.

    Raises:
        InputError: the model or the training images are missing.
        ModelError: the ONNX file does not match ``model_yaml`` (a tensor missing or of another
            shape), is quantised, or the [train] extra is not installed.
    """
    import numpy as np
    import onnxruntime as ort

    onnx_path, out_path = Path(onnx_path), Path(out_path)
    if not onnx_path.is_file():
        raise InputError(f"model {onnx_path} not found")
    picks = _calibration_images(data_dir, n_calib)
    ul = import_ultralytics()
    try:
        import onnx
        import torch
        from ultralytics.nn.tasks import DetectionModel
    except ImportError as exc:
        raise ModelError(f"{TRAIN_EXTRA_HINT} ({exc})") from exc

    graph = onnx.load(str(onnx_path)).graph
    if any(n.op_type in ("QuantizeLinear", "DequantizeLinear") for n in graph.node):
        raise ModelError(f"{onnx_path} is quantised; convert the float model it was made from")
    model = DetectionModel(cfg=model_yaml, nc=1, verbose=False)
    model.names = {0: "box"}
    loader = _FusedLoader(_conv_tensors(graph), f"{onnx_path}", model_yaml)
    convs = loader.load(model)
    model.eval()
    batch = [_calibration_tensor(f, input_hw) for f in picks]
    _calibrate_batchnorm(model, convs, np.concatenate(batch))
    used = loader.used

    # the checkpoint must compute what the ONNX model computes
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    ref = sess.run(None, {sess.get_inputs()[0].name: batch[0]})[0]
    with torch.no_grad():
        got = model(torch.from_numpy(batch[0]))
    got = (got[0] if isinstance(got, (list, tuple)) else got).numpy()
    out_path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(
        {
            "model": model,
            "ema": None,
            "train_args": {"model": model_yaml, "task": "detect"},
            "date": time.strftime("%Y-%m-%dT%H:%M:%S"),
            "version": ul.__version__,
            "source": f"checkpoint_from_onnx({onnx_path.name})",
        },
        out_path,
    )
    return {
        "max_abs_diff": float(np.abs(got - ref).max()),
        "max_abs": float(np.abs(ref).max()),
        "tensors": float(len(used)),
    }


def _conv_tensors(graph: onnx.GraphProto) -> dict[str, np.ndarray]:
    """Each convolution's weight and bias by its module's name, read from the Conv node's scope
    (``/model.22/cv2.2/cv2.2.2/Conv`` → ``model.22.cv2.2.2``): the simplifier may rename or merge
    identical initializers (an untrained head's equal biases), so their names are not kept."""
    from onnx import numpy_helper

    arrays = {i.name: numpy_helper.to_array(i) for i in graph.initializer}
    inits: dict[str, np.ndarray] = {}
    for node in graph.node:
        if node.op_type != "Conv" or not node.name.endswith("/Conv"):
            continue
        parts: list[str] = []
        for seg in node.name.strip("/").split("/")[:-1]:
            if parts and seg.startswith(parts[-1] + "."):
                parts[-1] = seg  # a container's child, named relative to the same parent
            else:
                parts.append(seg)
        module = ".".join(parts)
        for suffix, inp in zip(("weight", "bias"), node.input[1:3], strict=False):
            if inp in arrays:
                inits[f"{module}.{suffix}"] = arrays[inp]
    return inits


class _FusedLoader:
    """Copies an export's fused convolution tensors into a fresh ultralytics model: each Conv–BN
    block gets its fused weight, its BatchNorm the identity in eval mode with the fused bias as
    its shift; plain convolutions their weight and bias. ``used`` names every tensor taken."""

    def __init__(self, inits: dict[str, np.ndarray], source: str, model_yaml: str) -> None:
        self.inits, self.source, self.model_yaml = inits, source, model_yaml
        self.used: set[str] = set()

    def take(self, name: str, like: torch.Tensor) -> torch.Tensor:
        """The tensor ``name`` shaped and typed as ``like`` (refused when missing or mismatched)."""
        import torch

        self.used.add(name)
        if name not in self.inits:
            raise ModelError(f"{self.source} has no tensor {name}: not a {self.model_yaml} export")
        arr = self.inits[name]
        if tuple(arr.shape) != tuple(like.shape):
            raise ModelError(
                f"{self.source}: {name} has shape {arr.shape}, {self.model_yaml} needs "
                f"{tuple(like.shape)}; pass the model's own --model-yaml"
            )
        return torch.from_numpy(arr.copy()).to(like.dtype)

    def load(self, model: torch.nn.Module) -> dict[str, tuple[Conv, torch.Tensor]]:
        """Load every convolution; returns the Conv–BN blocks, name → (module, fused bias)."""
        import torch
        from ultralytics.nn.modules.conv import Conv

        convs: dict[str, tuple[Conv, torch.Tensor]] = {}
        done: set[str] = set()
        with torch.no_grad():
            for name, mod in model.named_modules():
                if isinstance(mod, Conv) and isinstance(mod.bn, torch.nn.BatchNorm2d):
                    mod.conv.weight.copy_(self.take(f"{name}.conv.weight", mod.conv.weight))
                    bias = self.take(f"{name}.conv.bias", mod.bn.bias)
                    bn = mod.bn
                    bn.weight.fill_(1.0)
                    bn.bias.copy_(bias)
                    assert bn.running_mean is not None and bn.running_var is not None
                    bn.running_mean.zero_()
                    bn.running_var.fill_(1.0 - bn.eps)  # eval: (y - 0) / sqrt(1) + b
                    convs[name] = (mod, bias)
                    done.add(f"{name}.conv")
            for name, mod in model.named_modules():
                if isinstance(mod, torch.nn.Conv2d) and name not in done:
                    mod.weight.copy_(self.take(f"{name}.weight", mod.weight))
                    if mod.bias is not None:
                        mod.bias.copy_(self.take(f"{name}.bias", mod.bias))
        return convs


def _calibrate_batchnorm(
    model: torch.nn.Module, convs: dict[str, tuple[Conv, torch.Tensor]], images: np.ndarray
) -> None:
    """Set each Conv–BN block's BatchNorm from the channel statistics ``μ, σ²`` of its
    convolution's raw output ``y = W' * x`` over ``images`` (N, 3, H, W): running mean μ,
    running variance σ², scale ``sqrt(σ² + eps)``, shift ``μ + b`` — eval mode computes ``y + b``
    exactly, the exported network."""
    import torch

    sums: dict[str, list[Any]] = {n: [0.0, 0.0, 0] for n in convs}

    def hook(name: str) -> Callable[[object, object, torch.Tensor], None]:
        def record(_m: object, _inp: object, y: torch.Tensor) -> None:
            s = sums[name]
            s[0] = s[0] + y.sum(dim=(0, 2, 3)).double()
            s[1] = s[1] + (y.double() ** 2).sum(dim=(0, 2, 3))
            s[2] += y.shape[0] * y.shape[2] * y.shape[3]

        return record

    handles = [mod.conv.register_forward_hook(hook(n)) for n, (mod, _) in convs.items()]
    x = torch.from_numpy(images)
    with torch.no_grad():
        for i in range(0, len(x), 16):
            model(x[i : i + 16])
    for h in handles:
        h.remove()
    with torch.no_grad():
        for name, (mod, bias) in convs.items():
            s0, s1, n = sums[name]
            mean = s0 / n
            var = (s1 / n - mean**2).clamp(min=0.0)
            bn = mod.bn
            assert bn.running_mean is not None and bn.running_var is not None
            bn.running_mean.copy_(mean.float())
            bn.running_var.copy_(var.float())
            bn.weight.copy_(torch.sqrt(var + bn.eps).float())
            bn.bias.copy_((mean + bias.double()).float())


def _detect_head_prefix(model: Any) -> str | None:
    """The node-name prefix of the detect head (the last ``/model.N/`` module), e.g.
    ``/model.22/`` for YOLOv8n/s."""
    import re

    idx = [int(m.group(1)) for n in model.graph.node if (m := re.match(r"/model\.(\d+)/", n.name))]
    return f"/model.{max(idx)}/" if idx else None


def quantize_int8(
    model_path: str | os.PathLike[str],
    data_dir: str | os.PathLike[str],
    out_path: str | os.PathLike[str],
    *,
    n_calib: int = 100,
    input_hw: tuple[int, int] = (256, 320),
) -> Path:
    """Static int8 quantisation of an exported detector with ONNX Runtime's quantizer.

    QDQ format, per-channel int8 weights and uint8 activations, MinMax calibration on
    ``n_calib`` evenly spaced *training* images of ``data_dir`` (objects A–C; nothing of D),
    letterboxed to ``input_hw`` as the detector feeds them. The detect head's decode — every
    non-Conv node of the last module (the distribution-focal-loss softmax, anchor arithmetic,
    concatenations) and its ``dfl`` expectation conv — stays in float: box coordinates in
    pixels do not survive an 8-bit scale.
    The result keeps the dynamic input axes. On this project's AVX-512-VNNI CPU the int8 model
    runs ≈ 1.9× faster than the float one (``benchmarks/bench_detector.py``).

    Raises:
        InputError: the model or the dataset's training images are missing.
        ModelError: the ``onnx`` package (the [train] extra) is not installed.
    """
    import tempfile

    model_path, out_path = Path(model_path), Path(out_path)
    if not model_path.is_file():
        raise InputError(
            f"model {model_path} not found; export one with `quadcatch detector train`"
        )
    picks = _calibration_images(data_dir, n_calib)
    try:
        import onnx
        from onnxruntime.quantization import (
            CalibrationDataReader,
            QuantFormat,
            QuantType,
            quantize_static,
        )
        from onnxruntime.quantization.shape_inference import quant_pre_process
    except ImportError as exc:
        raise ModelError(f"{TRAIN_EXTRA_HINT} ({exc})") from exc

    model = onnx.load(str(model_path))
    input_name = model.graph.input[0].name
    head = _detect_head_prefix(model)
    exclude = [
        n.name
        for n in model.graph.node
        if head
        and n.name.startswith(head)
        and (n.op_type != "Conv" or n.name.startswith(f"{head}dfl/"))
    ]

    class _Images(CalibrationDataReader):
        def __init__(self) -> None:
            self._it = iter(picks)

        def get_next(self) -> dict[str, np.ndarray] | None:
            f = next(self._it, None)
            if f is None:
                return None
            return {input_name: _calibration_tensor(f, input_hw)}

    out_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        pre = Path(tmp) / "pre.onnx"
        quant_pre_process(str(model_path), str(pre), skip_symbolic_shape=True)
        quantize_static(
            str(pre),
            str(out_path),
            _Images(),
            quant_format=QuantFormat.QDQ,
            activation_type=QuantType.QUInt8,
            weight_type=QuantType.QInt8,
            per_channel=True,
            nodes_to_exclude=exclude,
        )
    return out_path
