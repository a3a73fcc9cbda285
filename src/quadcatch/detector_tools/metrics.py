"""Detection metrics on per-image arrays, without pycocotools: detections matched to the labelled
boxes greedily by confidence at an IoU threshold, per image (:func:`match_detections`; objects
marked ignored neither count nor penalise, as COCO's area ranges), COCO's average precision —
the 101-point interpolated area under the precision–recall envelope (:func:`average_precision`;
equal to ``COCOeval`` to 1e-12, ``tests/detector_tools/test_evaluate.py``) — and its
percentile-bootstrap interval over images (:func:`average_precision_ci`)."""

from __future__ import annotations

import math

import numpy as np

from quadcatch.config import require
from quadcatch.perception.detector import (
    box_iou,
)


def match_detections(
    per_image: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
    iou_threshold: float,
    min_det_size_px: float = 0.0,
) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """Each image's detections scored as true or false positives (the matching of
    :func:`average_precision`, which is per image).

    Returns:
        per image ``(scores (K,), true_positive (K,) bool, n_gt)``: the confidences of the
        detections that count, whether each matched a non-ignored object, and the number of
        non-ignored objects.
    """
    out: list[tuple[np.ndarray, np.ndarray, int]] = []
    for det, conf, gt, ignore in per_image:
        ignore = np.asarray(ignore, dtype=bool)
        matched = np.zeros(len(gt), dtype=bool)
        ious = box_iou(det, gt) if len(gt) else np.zeros((len(det), 0))
        scores: list[float] = []
        tps: list[bool] = []
        for i in np.argsort(-conf, kind="stable"):
            j_best = -1
            for want_ignored in (False, True):
                cand = np.flatnonzero((~matched) & (ignore == want_ignored))
                cand = cand[ious[i, cand] >= iou_threshold]
                if cand.size:
                    j_best = int(cand[np.argmax(ious[i, cand])])
                    break
            if j_best >= 0:
                matched[j_best] = True
                if not ignore[j_best]:
                    scores.append(float(conf[i]))
                    tps.append(True)
                continue
            w, h = det[i, 2] - det[i, 0], det[i, 3] - det[i, 1]
            if math.sqrt(max(w, 0.0) * max(h, 0.0)) < min_det_size_px:
                continue
            scores.append(float(conf[i]))
            tps.append(False)
        out.append((np.asarray(scores, dtype=float), np.asarray(tps, dtype=bool),
                    int((~ignore).sum())))  # fmt: skip
    return out


def _ap_from_matches(scores: np.ndarray, tps: np.ndarray, n_gt: int) -> float:
    """101-point interpolated area under the precision–recall curve of scored detections."""
    if n_gt == 0:
        return float("nan")
    if not scores.size:
        return 0.0
    order = np.argsort(-scores, kind="stable")
    tp = tps[order].astype(float)
    ctp, cfp = np.cumsum(tp), np.cumsum(1.0 - tp)
    recall = ctp / n_gt
    precision = ctp / np.maximum(ctp + cfp, 1e-12)
    # precision envelope (non-increasing from the right), sampled at 101 recall levels
    envelope = np.maximum.accumulate(precision[::-1])[::-1]
    grid = np.linspace(0.0, 1.0, 101)
    idx = np.searchsorted(recall, grid, side="left")
    sampled = np.where(idx < len(envelope), envelope[np.minimum(idx, len(envelope) - 1)], 0.0)
    return float(sampled.mean())


def average_precision(
    per_image: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
    iou_threshold: float,
    min_det_size_px: float = 0.0,
) -> float:
    """COCO-style average precision over images.

    Args:
        per_image: per image ``(det_xyxy (N, 4), det_conf (N,), gt_xyxy (M, 4), gt_ignore (M,))``.
        iou_threshold: IoU for a true positive.
        min_det_size_px: unmatched detections smaller than this (√(w·h)) are ignored instead
            of counted as false positives (COCO's area-range rule; 0 = count all).

    Detections are matched greedily in descending confidence to the unmatched ground truth of
    highest IoU ≥ the threshold, non-ignored ground truth first; a detection matched to an
    ignored one is dropped.

    Returns:
        the 101-point interpolated area under the precision–recall curve; ``nan`` without any
        non-ignored ground truth.
    """
    m = match_detections(per_image, iou_threshold, min_det_size_px)
    if not m:
        return float("nan")
    return _ap_from_matches(
        np.concatenate([s for s, _, _ in m]), np.concatenate([t for _, t, _ in m]),
        sum(n for _, _, n in m),
    )  # fmt: skip


def average_precision_ci(
    per_image: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]],
    iou_threshold: float,
    min_det_size_px: float = 0.0,
    *,
    n_boot: int = 1000,
    level: float = 0.95,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile-bootstrap confidence interval of :func:`average_precision`, resampling images.

    A split's objects are few (36 at least 12 px in the test split of ``runs/data_v2``), so
    one object found or missed moves AP by ≈ 0.02–0.03; the interval says how far a figure can
    be trusted. Images are drawn with replacement (``n_boot`` resamples, ``seed``), each
    keeping its own matching, so the objects and false positives of a frame stay together.

    Returns:
        ``(low, high)``; ``(nan, nan)`` without any non-ignored ground truth.
    """
    require(0.0 < level < 1.0, f"level must be in (0, 1), got {level}")
    require(n_boot >= 1, f"n_boot must be ≥ 1, got {n_boot}")
    m = match_detections(per_image, iou_threshold, min_det_size_px)
    if not m or sum(n for _, _, n in m) == 0:
        return float("nan"), float("nan")
    sizes = np.array([len(s) for s, _, _ in m])
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
    scores = np.concatenate([s for s, _, _ in m])
    tps = np.concatenate([t for _, t, _ in m])
    n_gt = np.array([n for _, _, n in m])
    rng = np.random.default_rng(seed)
    aps = np.empty(n_boot)
    for b in range(n_boot):
        pick = rng.integers(len(m), size=len(m))
        lens = sizes[pick]
        # the picked images' detections, in order: each image's start, then 0, 1, … within it
        offsets = np.repeat(starts[pick] - (np.cumsum(lens) - lens), lens)
        idx = offsets + np.arange(int(lens.sum()))
        aps[b] = _ap_from_matches(scores[idx], tps[idx], int(n_gt[pick].sum()))
    aps = aps[np.isfinite(aps)]
    if not aps.size:
        return float("nan"), float("nan")
    lo, hi = np.percentile(aps, [50 * (1 - level), 50 * (1 + level)])
    return float(lo), float(hi)
