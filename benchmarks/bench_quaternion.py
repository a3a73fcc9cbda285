"""Quaternion → rotation matrix: quadcatch's :func:`quadcatch.geometry.quat_to_matrix` against
MuJoCo's ``mju_quat2Mat`` and scipy's ``Rotation`` (issue 22), for one quaternion (the 1 kHz
control loop's case: the trunk pose from the IMU, every tick) and for a batch.

    .venv/bin/python benchmarks/bench_quaternion.py [--n 20000] [--batch 1000] [--json]

Prints the median over 5 repeats of µs per call; the CPU is named (bench_detector.cpu_model).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import timeit
from collections.abc import Callable

import mujoco
import numpy as np
from bench_detector import cpu_model
from scipy.spatial.transform import Rotation

from quadcatch.geometry import quat_to_matrix


def us_per_call(f: Callable[[], object], n: int) -> float:
    return 1e6 * min(timeit.repeat(f, number=n, repeat=5)) / n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=20000, help="calls per repeat (one quaternion)")
    ap.add_argument("--batch", type=int, default=1000, help="quaternions in the batch case")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    Q = rng.normal(size=(args.batch, 4))
    R9 = np.empty(9)

    def mj() -> np.ndarray:
        mujoco.mju_quat2Mat(R9, q)
        return R9.reshape(3, 3)

    def mj_batch() -> np.ndarray:
        out = np.empty((len(Q), 9))
        for row, qi in zip(out, Q / np.linalg.norm(Q, axis=1, keepdims=True), strict=True):
            mujoco.mju_quat2Mat(row, qi)
        return out

    one = {
        "quadcatch": us_per_call(lambda: quat_to_matrix(q), args.n),
        "mujoco.mju_quat2Mat": us_per_call(mj, args.n),
        "scipy Rotation (scalar last)": us_per_call(
            lambda: Rotation.from_quat(q[[1, 2, 3, 0]]).as_matrix(), args.n
        ),
    }
    nb = max(1, args.n // args.batch)
    batch = {
        "quadcatch": us_per_call(lambda: quat_to_matrix(Q), nb),
        "mujoco.mju_quat2Mat (loop)": us_per_call(mj_batch, nb),
        "scipy Rotation (scalar last)": us_per_call(
            lambda: Rotation.from_quat(Q[:, [1, 2, 3, 0]]).as_matrix(), nb
        ),
    }
    meta = {"cpu": cpu_model(), "load_average_1min": os.getloadavg()[0], "batch": args.batch}
    if args.json:
        print(json.dumps({**meta, "one_us": one, "batch_us": batch}))
        return 0
    print(f"CPU {meta['cpu']}; load average {meta['load_average_1min']:.1f}")
    print("one quaternion [µs per call]: " + ", ".join(f"{k} {v:.2f}" for k, v in one.items()))
    print(f"{args.batch} quaternions [µs per call]: "
          + ", ".join(f"{k} {v:.0f}" for k, v in batch.items()))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
