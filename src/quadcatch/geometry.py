"""Rotations and frame flips used across the package, defined once.

Quaternions are (w, x, y, z), as MuJoCo and the Unitree SDK write them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Final

import numpy as np

#: optical frame (x right, y down, z forward; librealsense's) ↔ MuJoCo camera frame (x right,
#: y up, looking along −z): its own inverse
OPTICAL_TO_MUJOCO_CAMERA: Final[np.ndarray] = np.diag([1.0, -1.0, -1.0])


def quat_to_matrix(quat_wxyz: np.ndarray | Sequence[float]) -> np.ndarray:
    """Rotation matrix of a quaternion (w, x, y, z), normalised here: the package's one
    implementation, tested equal to MuJoCo's ``mju_quat2Mat`` and to scipy's
    ``Rotation.from_quat`` (which takes the scalar *last*: (x, y, z, w)).

    One quaternion (the 1 kHz control loop's case) takes a scalar path in Python floats: ≈ 3 µs,
    against scipy ``Rotation``'s ≈ 20 (``benchmarks/bench_quaternion.py``); an ``(..., 4)`` array
    gives ``(..., 3, 3)`` with the same arithmetic vectorised, bit-identical per quaternion.

    Raises:
        ValueError: a zero (or non-finite) quaternion, or not 4 components.
    """
    if isinstance(quat_wxyz, np.ndarray) and quat_wxyz.ndim > 1:
        return _quat_to_matrix_batch(quat_wxyz)
    wxyz = (
        quat_wxyz.tolist() if isinstance(quat_wxyz, np.ndarray) else [float(v) for v in quat_wxyz]
    )
    if len(wxyz) != 4:
        raise ValueError(f"a quaternion has 4 components (w, x, y, z), got {quat_wxyz!r}")
    w, x, y, z = wxyz
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not n > 0:
        raise ValueError(f"not a quaternion: {quat_wxyz!r}")
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _quat_to_matrix_batch(q: np.ndarray) -> np.ndarray:
    if q.shape[-1] != 4:
        raise ValueError(f"quaternions are (..., 4) arrays (w, x, y, z), got shape {q.shape}")
    q = q.astype(np.float64, copy=False)
    n = np.sqrt(np.sum(q * q, axis=-1))
    if not np.all(n > 0):
        raise ValueError("not a quaternion: a zero or non-finite row")
    w, x, y, z = np.moveaxis(q, -1, 0) / n
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)
