#!/usr/bin/env python3
"""Does outlier gating cost accuracy when the configured measurement noise is wrong, and how does
it compare with a RANSAC parabola fit (Forrai et al.) when there are outliers?

    .venv/bin/python benchmarks/bench_gating.py [--throws 300] [--seed 0] [--json FILE]

Throws: released 2.0 m in front of C's origin at 1.0–1.2 m, flight U(0.40, 0.50) s to an aim
4 cm (σ per axis) around (0.215, 0, −0.067) m in C; 30 fps frames with a random phase, each
point the true centre plus isotropic Gaussian noise σ_true, **without** a covariance (so the
predictor uses its configured ``measurement_sigma_m`` = 1 cm). Every frame up to 0.15 s before the
arrival at the catch plane is fed; the catch point is the plane intersection at x = 0.25 m.
Error: |predicted − true intersection|.

1. Clean throws, σ_true / σ_configured ∈ {0.5, 1, 1.5, 2}: the median error of the gated paper
   fit over that of the same fit without the gate, with a paired bootstrap 95 % interval.
2. 15 % outliers (a point replaced by one 0.1–0.5 m away in a random direction), σ_true = 1 cm:
   the gated paper fit against scikit-learn's RANSACRegressor fitting the parabola of known
   gravity (x, y, z + g τ²/2 linear in τ; Forrai et al.'s model), residual threshold 3 σ_true √3
   on the summed absolute residual (its best case: the true σ is given).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import warnings
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from quadcatch.conventions import GRAVITY_M_S2
from quadcatch.estimation.ballistic import make_predictor

G = GRAVITY_M_S2
X_PLANE = 0.25
SIGMA_CFG = 0.01
FPS = 30.0


def throw(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """(frame times, true points, arrival time, true intersection) of one throw."""
    T = rng.uniform(0.40, 0.50)
    p0 = np.array([2.0, rng.normal(0, 0.02), rng.uniform(1.0, 1.2) - 0.588])
    aim = np.array([0.215, 0.0, -0.067]) + rng.normal(0, 0.04, 3)
    v0 = (aim - p0 - np.array([0, 0, -0.5 * G * T * T])) / T

    def at(t: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(t)[:, None]
        return p0 + v0 * t + np.array([0, 0, -0.5 * G]) * t * t

    t_arr = (X_PLANE - p0[0]) / v0[0]
    phase = rng.uniform(0, 1 / FPS)
    ts = np.arange(phase, t_arr - 0.15, 1 / FPS)
    return ts, at(ts), t_arr, at(np.array([t_arr]))[0]


def plane_point(coef: dict[str, list[float]], t0: float) -> np.ndarray | None:
    ax, bx = coef["x"]
    if ax >= 0:
        return None
    tau = (X_PLANE - bx) / ax
    ay, by = coef["y"]
    az, bz, cz = coef["z"]
    return np.array([X_PLANE, ay * tau + by, (az * tau + bz) * tau + cz])


def fit_predictor(ts: np.ndarray, ps: np.ndarray, gate: bool) -> np.ndarray | None:
    p = make_predictor("paper", gate=gate, measurement_sigma_m=SIGMA_CFG)
    for t, x in zip(ts, ps, strict=True):
        p.update(float(t), x)
    if not p.ready:
        return None
    return plane_point(p.coefficients(), p.t0)


def fit_ransac(ts: np.ndarray, ps: np.ndarray, sigma: float, seed: int) -> np.ndarray | None:
    from sklearn.linear_model import LinearRegression, RANSACRegressor

    tau = ts - ts[0]
    X = tau[:, None]
    Y = ps.copy()
    Y[:, 2] += 0.5 * G * tau * tau  # known gravity: every axis is then linear in τ
    r = RANSACRegressor(
        LinearRegression(),
        min_samples=2,
        residual_threshold=3 * sigma * math.sqrt(3),
        max_trials=200,
        random_state=seed,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            r.fit(X, Y)
        except ValueError:
            return None
    v = r.estimator_.coef_[:, 0]  # (3,) velocities
    p0 = r.estimator_.intercept_
    if v[0] >= 0:
        return None
    t = (X_PLANE - p0[0]) / v[0]
    return np.array([X_PLANE, p0[1] + v[1] * t, p0[2] + v[2] * t - 0.5 * G * t * t])


def bootstrap_ratio(a: np.ndarray, b: np.ndarray, rng: np.random.Generator,
                    n_boot: int = 2000) -> tuple[float, float, float]:  # fmt: skip
    """median(a) / median(b) with a paired bootstrap 95 % interval."""
    n = len(a)
    est = float(np.median(a) / np.median(b))
    idx = rng.integers(0, n, size=(n_boot, n))
    r = np.median(a[idx], axis=1) / np.median(b[idx], axis=1)
    lo, hi = np.percentile(r, [2.5, 97.5])
    return est, float(lo), float(hi)


def run(n: int, seed: int) -> dict[str, Any]:
    out: dict[str, Any] = {"throws": n, "seed": seed, "clean": {}, "outliers": {}}
    for ratio in (0.5, 1.0, 1.5, 2.0):
        rng = np.random.default_rng([seed, int(ratio * 10)])
        eg, eu = [], []
        for _ in range(n):
            ts, ps, _, truth = throw(rng)
            obs = ps + rng.normal(0, ratio * SIGMA_CFG, ps.shape)
            g = fit_predictor(ts, obs, True)
            u = fit_predictor(ts, obs, False)
            if g is None or u is None:
                continue
            eg.append(np.linalg.norm(g - truth))
            eu.append(np.linalg.norm(u - truth))
        a, b = np.array(eg), np.array(eu)
        est, lo, hi = bootstrap_ratio(a, b, np.random.default_rng(seed))
        out["clean"][f"{ratio:g}"] = {
            "n": len(a), "median_gated_mm": 1e3 * float(np.median(a)),
            "median_ungated_mm": 1e3 * float(np.median(b)), "ratio": est, "ci": [lo, hi],
        }  # fmt: skip
    rng = np.random.default_rng([seed, 99])
    eg, er = [], []
    for i in range(n):
        ts, ps, _, truth = throw(rng)
        obs = ps + rng.normal(0, SIGMA_CFG, ps.shape)
        bad = rng.random(len(ts)) < 0.15
        d = rng.normal(size=(int(bad.sum()), 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        obs[bad] += d * rng.uniform(0.1, 0.5, (int(bad.sum()), 1))
        g = fit_predictor(ts, obs, True)
        r = fit_ransac(ts, obs, SIGMA_CFG, seed + i)
        if g is None or r is None:
            continue
        eg.append(np.linalg.norm(g - truth))
        er.append(np.linalg.norm(r - truth))
    a, b = np.array(eg), np.array(er)
    est, lo, hi = bootstrap_ratio(a, b, np.random.default_rng(seed))
    out["outliers"] = {
        "fraction": 0.15, "n": len(a), "median_gated_mm": 1e3 * float(np.median(a)),
        "median_ransac_mm": 1e3 * float(np.median(b)), "ratio": est, "ci": [lo, hi],
    }  # fmt: skip
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--throws", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    res = run(args.throws, args.seed)
    print(f"gated / ungated paper fit, median catch-point error, {args.throws} clean throws:")
    for k, v in res["clean"].items():
        print(f"  σ_true/σ_cfg {k:>4}: {v['median_gated_mm']:.2f} / {v['median_ungated_mm']:.2f} mm"
              f" = {v['ratio']:.3f} [{v['ci'][0]:.3f}, {v['ci'][1]:.3f}]")  # fmt: skip
    o = res["outliers"]
    print(f"15 % outliers: gated {o['median_gated_mm']:.2f} mm vs RANSAC "
          f"{o['median_ransac_mm']:.2f} mm = {o['ratio']:.3f} "
          f"[{o['ci'][0]:.3f}, {o['ci'][1]:.3f}]")  # fmt: skip
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(res, fh, indent=1)


if __name__ == "__main__":
    main()
