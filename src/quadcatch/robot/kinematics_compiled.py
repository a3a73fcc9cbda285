"""The compiled (numba) leg kinematics the catch controller runs every tick — an opt-in
(``CatchControllerConfig.compiled``) beside :mod:`quadcatch.robot.kinematics`, which stays the
reference; the kernels themselves are in :mod:`quadcatch.robot.kinematics_kernels`.

:func:`gravity_torques` is :func:`quadcatch.robot.kinematics.gravity_torques` for the two front
legs: τ = −Σᵢ mᵢ J_iᵀ g with the link frames ``R0 = R_x(q0)``, ``R1 = R0 R_y(q1)``,
``R2 = R1 R_y(q2)`` and the moments ``(a × (com − p)) · f`` about the abduction axis at the hip,
the rotated y axis at the thigh joint and at the knee. The reference forms the frames with
numpy's ``matmul`` (BLAS kernels, which fuse multiply-adds); here they are plain sums, so the
results agree to ≈ 1e-15 N m, not bit for bit (``tests/robot/test_kinematics_compiled.py``): a
controller that uses it makes new bits in every episode, hence an opt-in recorded in the
controller's config (and so in every campaign id).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence

import numpy as np

from quadcatch.errors import ConfigError
from quadcatch.robot.go1_constants import FRONT_LEGS
from quadcatch.robot.kinematics import link_tables


@functools.lru_cache(maxsize=1)
def _kernel() -> Callable[..., None] | None:
    """The compiled gravity kernel (:func:`quadcatch.robot.kinematics_kernels.front_gravity`),
    or ``None`` without numba (compiled at first use, then cached on disk)."""
    try:
        from quadcatch.robot import kinematics_kernels
    except ImportError:
        return None
    result: Callable[..., None] = kinematics_kernels.front_gravity
    return result


def leg_table(legs: Sequence[str]) -> np.ndarray:
    """Per leg ``(h_x, h_y, h_z, s·d)`` (n, 4) [m]: the abduction joint in the trunk frame and
    the thigh joint's signed lateral offset — what the compiled foot kinematics read."""
    hips, vecs, _ = link_tables(legs)
    return np.ascontiguousarray(np.column_stack([hips, vecs[:, 0, 1]]))


def available() -> bool:
    """Whether the compiled kernels can run here (numba importable)."""
    return _kernel() is not None


class FrontGravity:
    """The front legs' gravity torques (6,) [N m], compiled: ``gravity(q6, g_trunk)`` with the
    front legs' angles (FR then FL) [rad] and gravity in the trunk frame [m/s²]."""

    def __init__(self) -> None:
        kernel = _kernel()
        if kernel is None:
            raise ConfigError(
                "the compiled kinematics need numba (pip install numba); without it set the "
                "controller's compiled = false (numpy's gravity compensation)"
            )
        self._kernel = kernel
        self._tables = link_tables(FRONT_LEGS)
        self._out = np.empty(6)

    def __call__(self, q6: np.ndarray, g_trunk_m_s2: np.ndarray) -> np.ndarray:
        hips, vecs, masses = self._tables
        self._kernel(np.ascontiguousarray(q6, dtype=float), np.asarray(g_trunk_m_s2, float),
                     hips, vecs, masses, self._out)  # fmt: skip
        return self._out
