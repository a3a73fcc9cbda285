"""The numpy bilinear resize and letterbox the detector used before it called OpenCV (issue 22),
kept as the reference that the OpenCV path is tested (tests/perception/test_detector.py) and timed
(benchmarks/bench_resize.py) against."""

from __future__ import annotations

import numpy as np

from quadcatch.perception.detector import LETTERBOX_PAD_VALUE, Letterbox


def resize_bilinear_numpy(img: np.ndarray, out_hw: tuple[int, int]) -> np.ndarray:
    """Bilinear resize of an ``(H, W, C)`` uint8 image, pixel centres aligned, in float32."""
    h, w = img.shape[:2]
    oh, ow = out_hw
    if (oh, ow) == (h, w):
        return img
    ys = np.clip((np.arange(oh) + 0.5) * (h / oh) - 0.5, 0, h - 1)
    xs = np.clip((np.arange(ow) + 0.5) * (w / ow) - 0.5, 0, w - 1)
    y0 = np.floor(ys).astype(np.intp)
    x0 = np.floor(xs).astype(np.intp)
    y1 = np.minimum(y0 + 1, h - 1)
    x1 = np.minimum(x0 + 1, w - 1)
    wy = (ys - y0)[:, None, None].astype(np.float32)
    wx = (xs - x0)[None, :, None].astype(np.float32)
    f = img.astype(np.float32)
    top = f[y0][:, x0] * (1 - wx) + f[y0][:, x1] * wx
    bot = f[y1][:, x0] * (1 - wx) + f[y1][:, x1] * wx
    out = top * (1 - wy) + bot * wy
    return np.clip(out + 0.5, 0, 255).astype(np.uint8)


def letterbox_numpy(rgb: np.ndarray, input_hw: tuple[int, int]) -> tuple[np.ndarray, Letterbox]:
    """The detector's letterbox with :func:`resize_bilinear_numpy` and a numpy pad."""
    h, w = rgb.shape[:2]
    ih, iw = input_hw
    scale = min(ih / h, iw / w)
    nh, nw = max(1, round(h * scale)), max(1, round(w * scale))
    out = np.full((ih, iw, 3), LETTERBOX_PAD_VALUE, dtype=np.uint8)
    top, left = (ih - nh) // 2, (iw - nw) // 2
    out[top : top + nh, left : left + nw] = resize_bilinear_numpy(rgb, (nh, nw))
    return out, Letterbox(scale=nw / w, pad_x=float(left), pad_y=float(top))
