"""Every predictor kind and catch-point method on 240 noisy seeded throws (outliers, with and
without covariances), every fit and target as exact float hex, one JSON document on stdout —
to check that two trees compute the same numbers bit for bit:

    PYTHONPATH=/tmp/perf-base/src .venv/bin/python benchmarks/estimation_outputs.py > /tmp/a.json
    PYTHONPATH=src .venv/bin/python benchmarks/estimation_outputs.py > /tmp/b.json
    cmp /tmp/a.json /tmp/b.json && echo identical
"""

from __future__ import annotations

import json

import numpy as np

from quadcatch.catching.reach_gmm import ReachGmm
from quadcatch.catching.selection import GmmMaxLikelihood, MinDistanceToCenter, PlaneIntersection
from quadcatch.estimation.ballistic import make_predictor


def main() -> None:
    rng = np.random.default_rng(5)
    out: list[list[object]] = []
    cov1 = np.array([np.diag([0.03, 0.05, 0.04]) ** 2])
    gm1 = ReachGmm(np.array([1.0]), np.array([[0.215, 0.0, -0.067]]), cov1)
    means3 = np.array([[0.215, 0.0, -0.067], [0.235, 0.08, -0.037], [0.215, -0.08, -0.117]])
    gm3 = ReachGmm(
        np.array([0.5, 0.3, 0.2]), means3, np.array([np.diag([0.03, 0.04, 0.04]) ** 2] * 3)
    )
    sels = [
        MinDistanceToCenter(center_m=(0.215, 0.0, -0.067)),
        GmmMaxLikelihood(gm1),
        GmmMaxLikelihood(gm3),
        PlaneIntersection(),
    ]
    for kind in ("paper", "ols", "known-g", "weighted"):
        for k in range(60):
            pred = make_predictor(kind)
            v0 = np.array([-4.0, rng.normal(0, 0.3), 1.0 + rng.normal(0, 0.3)])
            for i in range(14):
                t = i / 30.0
                p = np.array([2.0, 0.02, 0.4]) + v0 * t + np.array([0, 0, -4.905 * t * t])
                p = p + rng.normal(0, 0.01, 3)
                if rng.random() < 0.1:
                    p += rng.normal(0, 0.3, 3)  # an outlier
                cov = np.diag(rng.uniform(1e-5, 3e-4, 3)) if k % 2 else None
                row: list[object] = [kind, k, i, bool(pred.update(t, p, cov))]
                if pred.ready:
                    row.append([float(v).hex() for v in pred.theta()])
                    for s in sels:
                        tg = s.select(pred, t)
                        row.append(
                            None
                            if not tg or tg.position_m is None or tg.t_s is None
                            else [float(v).hex() for v in tg.position_m] + [float(tg.t_s).hex()]
                        )
                out.append(row)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
