#!/usr/bin/env python3
"""Accuracy of the predicted catch point 0.15 s before arrival, per predictor and method, on
throws seen through the D455 sensor model — and its ratio to the Cramér–Rao bound of the
known-gravity model under that noise.

    .venv/bin/python benchmarks/bench_accuracy.py [--throws 400] [--seed 0] [--json FILE]

Throws (CONTRACT defaults, drag off): released 2.0 m in front of C's origin, 1.0–1.2 m above
the ground (front hips 0.588 m above it), flight time U(0.40, 0.50) s to an aim 4 cm (σ per
axis) around the nominal centre between the feet; 30 fps frames with a random phase; the
oracle observation of each frame through :class:`~quadcatch.perception.sensor_model.SensorModel`
(correlated depth noise σ_z = z² σ_subpixel/(f B), pixel jitter, 1 mm quantisation, holes). The
camera sits at (0.05, 0, 0.10) m in C, tilted 10° down, 640×480, 90° HFOV. Every frame captured
up to 0.15 s before the arrival at the catch plane is fed to each predictor (with its
covariance); each method then selects its target with "now" = that instant.

Error: |target − the same method's target on the true trajectory| [mm]. Bound: for the
known-gravity model (parameters a_x, b_x, a_y, b_y, b_z, c_z) the Fisher information is
Σ Hᵢᵀ Σᵢ⁻¹ Hᵢ over the frames used, Σᵢ the sensor model's covariance at the true point; the
catch point's covariance bound is J F⁻¹ Jᵀ with J the Jacobian of the method's target with
respect to the parameters (central differences). Ratio = RMS error / √(mean trace of the bound).
"""

from __future__ import annotations

import argparse
import json
import math
import os
from collections import defaultdict
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from quadcatch.catching.reach_gmm import ReachGmm
from quadcatch.catching.selection import GmmMaxLikelihood, MinDistanceToCenter, PlaneIntersection
from quadcatch.conventions import (
    AIM_SCATTER_SIGMA_M,
    CAMERA_FPS,
    COLOR_HFOV_DEG,
    FLIGHT_TIME_HALF_WIDTH_S,
    FLIGHT_TIME_S,
    GRAVITY_M_S2,
    RELEASE_DISTANCE_M,
    RELEASE_HEIGHT_RANGE_M,
    T_THRESH_PAPER_S,
)
from quadcatch.estimation.ballistic import PREDICTOR_KINDS, make_predictor
from quadcatch.perception.camera import CameraPose, Intrinsics
from quadcatch.perception.sensor_model import SensorModel

G = GRAVITY_M_S2
HIP_HEIGHT_M = 0.588  # front hips above the ground in the kneeling pose (SIM-NOTES)
CENTER = np.array([0.215, 0.0, -0.067])  # ≈ Workspace.nominal_center_C


class FixedTrajectory:
    """A known parabola behind the predictor interface the selectors read."""

    def __init__(self, theta7: np.ndarray, t0: float = 0.0):
        self.ready = True
        self.t0 = t0
        self._th = theta7

    def coefficients(self) -> dict[str, list[float]]:
        th = self._th
        return {"x": [th[0], th[1]], "y": [th[2], th[3]], "z": [th[4], th[5], th[6]]}


def known_g_theta(th6: np.ndarray) -> np.ndarray:
    return np.array([th6[0], th6[1], th6[2], th6[3], -0.5 * G, th6[4], th6[5]])


def H6(tau: float) -> np.ndarray:
    H = np.zeros((3, 6))
    H[0, 0], H[0, 1] = tau, 1.0
    H[1, 2], H[1, 3] = tau, 1.0
    H[2, 4], H[2, 5] = tau, 1.0
    return H


def target_of(sel: Any, th6: np.ndarray, t_now: float) -> np.ndarray | None:
    t = sel.select(FixedTrajectory(known_g_theta(th6)), t_now)
    return None if not t else np.asarray(t.position_m)


def run(n_throws: int, seed: int) -> dict[str, Any]:
    K = Intrinsics.from_hfov(640, 480, COLOR_HFOV_DEG)
    pose = CameraPose.from_tilt(math.radians(10.0), (0.05, 0.0, 0.10))
    sensor = SensorModel()
    gmm = ReachGmm(np.array([1.0]), CENTER[None], np.array([np.diag([0.03, 0.05, 0.04]) ** 2]))
    methods = {
        "plane": PlaneIntersection(),
        "min-distance": MinDistanceToCenter(center_m=CENTER),
        "gmm": GmmMaxLikelihood(gmm),
    }
    sq_err: dict[tuple[str, str], list[float]] = defaultdict(list)
    bound: dict[str, list[float]] = defaultdict(list)
    n_frames = []
    for ss in np.random.SeedSequence(seed).spawn(n_throws):
        rng = np.random.default_rng(ss)
        T = FLIGHT_TIME_S + rng.uniform(-FLIGHT_TIME_HALF_WIDTH_S, FLIGHT_TIME_HALF_WIDTH_S)
        p0 = np.array(
            [
                RELEASE_DISTANCE_M,
                rng.normal(0.0, 0.02),
                rng.uniform(*RELEASE_HEIGHT_RANGE_M) - HIP_HEIGHT_M,
            ]
        )
        aim = CENTER + rng.normal(0.0, AIM_SCATTER_SIGMA_M, 3)
        v0 = (aim - p0 - 0.5 * np.array([0, 0, -G]) * T * T) / T
        th6 = np.array([v0[0], p0[0], v0[1], p0[1], v0[2], p0[2]])
        t_arrival = (0.25 - p0[0]) / v0[0]
        t_now = t_arrival - T_THRESH_PAPER_S
        phase = rng.uniform(0.0, 1.0 / CAMERA_FPS)
        frames = np.arange(phase, t_now + 1e-12, 1.0 / CAMERA_FPS)
        preds = {k: make_predictor(k) for k in PREDICTOR_KINDS}
        F = np.zeros((6, 6))
        used = 0
        for t in frames:
            p_true = known_g_theta(th6)[[1, 3, 6]] + np.array(
                [v0[0] * t, v0[1] * t, v0[2] * t - 0.5 * G * t * t]
            )
            m = sensor.observe(p_true, pose, K, rng, float(t), float(t))
            if not m.ok:
                continue
            used += 1
            for pred in preds.values():
                pred.update(m.t_capture_s, m.p_C_m, m.cov_C_m2)
            H = H6(float(t))
            F += H.T @ np.linalg.inv(sensor.covariance_C(p_true, pose, K)) @ H
        n_frames.append(used)
        Finv = np.linalg.inv(F)
        for mname, sel in methods.items():
            truth = target_of(sel, th6, t_now)
            if truth is None:
                continue
            J = np.zeros((3, 6))
            for j in range(6):
                h = 1e-6 * max(1.0, abs(th6[j]))
                e = np.zeros(6)
                e[j] = h
                fp, fm = target_of(sel, th6 + e, t_now), target_of(sel, th6 - e, t_now)
                assert fp is not None and fm is not None
                J[:, j] = (fp - fm) / (2 * h)
            bound[mname].append(float(np.trace(J @ Finv @ J.T)))
            for kind, pred in preds.items():
                tgt = sel.select(pred, t_now)
                err = np.inf if not tgt else float(np.linalg.norm(tgt.position_m - truth))
                sq_err[(kind, mname)].append(err * err)
    rows = []
    for mname in methods:
        crb_rms = math.sqrt(float(np.mean(bound[mname])))
        for kind in PREDICTOR_KINDS:
            e2 = np.array(sq_err[(kind, mname)])
            rmse = math.sqrt(float(np.mean(e2)))
            rows.append(
                {
                    "method": mname,
                    "predictor": kind,
                    "rmse_mm": 1e3 * rmse,
                    "median_mm": 1e3 * float(np.median(np.sqrt(e2))),
                    "crb_rms_mm": 1e3 * crb_rms,
                    "ratio_to_crb": rmse / crb_rms,
                    "n": int(e2.size),
                }
            )
    return {
        "throws": n_throws,
        "seed": seed,
        "frames_used_mean": float(np.mean(n_frames)),
        "rows": rows,
    }


def box_median_sigma(frames: int = 600, seed: int = 2) -> dict[int, float]:
    """σ of the median over a centred box / σ_z at 2 m, per box side [px]: how much of the
    sensor's within-frame correlated error survives a median (CONTRACT: most of it)."""
    from quadcatch.perception.sensor_model import SensorConfig

    K = Intrinsics.from_hfov(640, 480, COLOR_HFOV_DEG)
    sm = SensorModel(SensorConfig(holes=False, edges=False))
    depth = np.full((480, 640), 3.0, dtype=np.float32)
    depth[150:330, 200:440] = 2.0
    rng = np.random.default_rng(seed)
    meds: dict[int, list[float]] = {20: [], 50: [], 100: []}
    for _ in range(frames):
        out = sm.corrupt_depth(depth, K, rng)
        for side in meds:
            h = side // 2
            meds[side].append(float(np.median(out[240 - h : 240 + h, 320 - h : 320 + h])))
    sigma = float(sm.depth_sigma_m(2.0, K))
    return {side: float(np.std(v)) / sigma for side, v in meds.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--throws", type=int, default=400)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", metavar="FILE", help="also write the table as JSON")
    args = ap.parse_args()
    res = run(args.throws, args.seed)
    print(
        f"{res['throws']} throws (seed {res['seed']}), {res['frames_used_mean']:.1f} frames used "
        "on average, catch point 0.15 s before arrival"
    )
    print(f"{'method':<13} {'predictor':<9} {'RMSE':>8} {'median':>8} {'CRB':>8} {'ratio':>6}")
    for r in res["rows"]:
        print(
            f"{r['method']:<13} {r['predictor']:<9} {r['rmse_mm']:6.1f}mm {r['median_mm']:6.1f}mm "
            f"{r['crb_rms_mm']:6.1f}mm {r['ratio_to_crb']:6.2f}"
        )
    ratios = box_median_sigma()
    res["box_median_sigma_over_sigma_z"] = {str(k): v for k, v in ratios.items()}
    print(
        "sensor model: σ of a box median / σ_z at 2 m (600 frames): "
        + ", ".join(f"{k} px {v:.2f}" for k, v in ratios.items())
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=2)


if __name__ == "__main__":
    main()
