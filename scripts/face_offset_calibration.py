"""How far the YOLO locator's front face → centre offset is from the truth, by range, on the
training objects' simulated throws — and the range-dependent size ratio κ(z) = κ₀ + κ₁·z that
would remove the bias (``LocatorConfig.face_offset = "size-range"``).

    MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python scripts/face_offset_calibration.py \\
        [--throws 6] [--seed 7100] [--objects A,B,C] [--throw-style lab] [--json]

Every frame located after the release: the offset that would have put the measurement on the
object's true centre, ``o* = (p_true − p_face)·ray`` (p_face: the deprojected face point), over
the apparent size ``s = √(w h)·z/f`` of the detection, against the measured face depth z. Prints
the bias of today's κ·s by range, the least-squares κ₀, κ₁ and the residual spread, and how
much wider the detector's box is than the object's true silhouette. Training
objects only; D is refused.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np

from quadcatch.conventions import TRAINING_OBJECTS
from quadcatch.experiments.campaign import throw_seeds


class _Frames:
    """Observer: wraps the locator to record (z, s, o*, o) for every located frame after the
    release."""

    def __init__(self) -> None:
        self.rows: list[tuple[float, float, float, float, float]] = []

    def on_start(self, world: Any, pipeline: Any, thrower: Any) -> None:
        loc, rows = pipeline.locator, self.rows
        locate = loc.locate

        def recording(frame: Any) -> Any:
            m = locate(frame)
            if not (m.ok and thrower.released and frame.truth_p_C_m is not None):
                return m
            p_cam = frame.T_C_cam[:3, 3]
            o = float(m.extra["face_offset_m"])
            z = float(m.extra["depth_m"])
            ray = m.p_C_m - p_cam
            ray /= np.linalg.norm(ray)
            p_face = m.p_C_m - o * ray
            o_true = float((np.asarray(frame.truth_p_C_m) - p_face) @ ray)
            x1, y1, x2, y2 = m.bbox_xyxy
            K = frame.intrinsics
            s = math.sqrt(max(x2 - x1, 0.0) * max(y2 - y1, 0.0)) * z / math.sqrt(K.fx * K.fy)
            tb = frame.truth_bbox_xyxy  # the true silhouette's box: how much wider YOLO's is
            ratio = (x2 - x1) / (tb[2] - tb[0]) if tb is not None and tb[2] > tb[0] else math.nan
            rows.append((z, s, o_true, o, ratio))
            return m

        loc.locate = recording

    def on_tick(self, world: Any, pipeline: Any) -> None:
        return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--throws", type=int, default=6)
    ap.add_argument("--seed", type=int, default=7100)
    ap.add_argument("--objects", default="A,B,C")
    ap.add_argument("--throw-style", default="lab")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    objects = [o.strip() for o in args.objects.split(",") if o.strip()]
    if any(o not in TRAINING_OBJECTS for o in objects):
        print("face_offset_calibration: training objects A-C only", file=sys.stderr)
        return 2
    from quadcatch.sim.episode import EpisodeConfig, run_episode

    obs = _Frames()
    for o in objects:
        for seed in throw_seeds(args.seed, args.throws):
            cfg = EpisodeConfig(object_name=o, perception="yolo", throw_style=args.throw_style)
            run_episode(cfg, seed, observer=obs)
    a = np.array(obs.rows)
    # a face more than 20 cm from the centre is another object's (a false detection), not a face
    keep = np.abs(a[:, 2]) <= 0.2
    a, dropped = a[keep], int((~keep).sum())
    z, s, o_true, o, box_ratio = a.T
    from scipy.optimize import least_squares

    # robust (soft-L1, 1 cm scale) fit of the offset itself: a few frames of a partly hidden or
    # cut box must not decide it
    fit = least_squares(
        lambda k: (k[0] + k[1] * z) * s - o_true, x0=[0.32, 0.0], loss="soft_l1", f_scale=0.01
    )
    k0, k1 = (float(v) for v in fit.x)
    resid = (k0 + k1 * z) * s - o_true
    mad = float(1.4826 * np.median(np.abs(resid - np.median(resid))))
    out: dict[str, Any] = {"frames": len(a), "dropped": dropped, "kappa0": k0, "kappa1_per_m": k1,
                           "residual_robust_sigma_m": mad, "by_range": []}  # fmt: skip
    for lo, hi in ((0.0, 0.75), (0.75, 1.0), (1.0, 1.5), (1.5, 2.0), (2.0, 3.0)):
        sel = (z >= lo) & (z < hi)
        if sel.sum() < 3:
            continue
        out["by_range"].append({
            "depth_m": [lo, hi], "frames": int(sel.sum()),
            "bias_size_model_cm": float(100 * np.median(o[sel] - o_true[sel])),
            "bias_size_range_model_cm": float(100 * np.median(
                (k0 + k1 * z[sel]) * s[sel] - o_true[sel])),
            "box_width_over_silhouette": float(np.nanmedian(box_ratio[sel])),
        })  # fmt: skip
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"{out['frames']} frames ({dropped} false detections dropped); "
          f"κ(z) = {k0:.4f} + {k1:+.4f}·z [1/m]; "
          f"residual (robust σ) {100 * mad:.2f} cm")  # fmt: skip
    for r in out["by_range"]:
        print(f"  depth {r['depth_m'][0]:.2f}–{r['depth_m'][1]:.2f} m: {r['frames']:3d} frames, "
              f"offset − truth: κ·s {r['bias_size_model_cm']:+.2f} cm, "
              f"κ(z)·s {r['bias_size_range_model_cm']:+.2f} cm; "
              f"box / silhouette width {r['box_width_over_silhouette']:.2f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
