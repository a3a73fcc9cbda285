"""The oracle locator: the object's **true** position passed through the one D455 sensor model —
no rendering, no detector. For fast simulated runs (campaigns, tuning, demonstrations).

What it keeps from a real camera: the frame's capture time and delivery time, the camera's pose at
capture, the stereo depth noise along the viewing ray, pixel jitter, the minimum range and depth
holes (all from :class:`quadcatch.perception.sensor_model.SensorModel`). What it leaves out: the
detector (missed or misplaced boxes), occlusion by the thrower's hand or the robot's own legs, and
the object's extent (the true *centre* is observed, while a real depth reading sees the front face;
the YOLO locator corrects face → centre itself). When the frame carries the object's true
silhouette box (the simulated camera's ``truth_bbox_xyxy``), the measurement carries it as a
perfect detector's box with the half-width it implies at the observed centre's depth. Its results
are therefore an upper bound on what the rendered pipeline achieves.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from quadcatch.errors import ConfigError
from quadcatch.perception.measurement import Measurement, half_width_from_box

if TYPE_CHECKING:
    from quadcatch.perception.frame import Frame
    from quadcatch.perception.sensor_model import SensorModel

#: The pipeline's default processing time for the oracle [s]: the median cost of one
#: :meth:`OracleLocator.locate` on this project's shared 2-core machines when it was set (98 µs,
#: ``benchmarks/bench_episode.py`` prints the current figure: ≈ 40 µs since issue 23's float
#: path). Deliberately not lowered with the code's speed: a faster loop must not make catches
#: easier, and every documented oracle result was charged this value.
ORACLE_PROCESSING_TIME_S: float = 1e-4


class OracleLocator:
    """Frame → :class:`Measurement` from the frame's ground truth through the sensor model.

    Args:
        sensor: the sensor model (its noise, jitter, holes and minimum range apply).
        rng: the random generator for the sensor noise (seeded by the episode).
        processing_time_s: what this locator reports as its processing time (the pipeline's
            default).

    Raises (from :meth:`locate`): nothing for a bad frame — a frame without ground truth is
    rejected with reason ``"no_truth"``.
    """

    name = "oracle"

    def __init__(
        self,
        sensor: SensorModel,
        rng: np.random.Generator,
        processing_time_s: float = ORACLE_PROCESSING_TIME_S,
    ) -> None:
        self.sensor = sensor
        self.rng = rng
        self.processing_time_s = float(processing_time_s)

    def locate(self, frame: Frame) -> Measurement:
        """The true centre at capture, observed through the sensor model (``source="oracle"``)."""
        if frame.truth_p_C_m is None:
            return Measurement.rejected(
                frame.t_capture_s, frame.t_available_s, "no_truth", source=self.name
            )
        R, p = _pose_arrays(frame.T_C_cam)
        m = self.sensor.observe_Rt(
            np.asarray(frame.truth_p_C_m, dtype=float),
            R,
            p,
            frame.intrinsics,
            self.rng,
            frame.t_capture_s,
            frame.t_available_s,
            source=self.name,
        )
        box = frame.truth_bbox_xyxy
        if box is None or m.p_C_m is None:
            return m
        # a perfect detector's box at the observed centre's depth along the optical axis
        depth = float((m.p_C_m - p) @ R[:, 2])
        half = half_width_from_box(box, depth, frame.intrinsics.fx)
        return m if half is None else dataclasses.replace(m, half_width_m=half, bbox_xyxy=box)


def _pose_arrays(T_C_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rotation and origin of a frame's 4×4 pose, checked as
    :meth:`quadcatch.perception.camera.CameraPose.from_T` checks them (a finite rotation: RᵀR = I
    to ``numpy.allclose``'s tolerances, det ≥ 0), in Python floats instead of ≈ 60 µs of numpy
    calls per frame. Returns the same views of ``T_C_cam`` that ``CameraPose`` holds.

    Raises:
        ConfigError: not 4×4, not finite, or not a rotation (CameraPose's messages).
    """
    T = np.asarray(T_C_cam, dtype=float)
    if T.shape != (4, 4):
        raise ConfigError(f"T_C_cam must be 4×4, got {T.shape}")
    R, p = T[:3, :3], T[:3, 3]
    (a, b, c), (d, e, f), (g, h, i) = rows = R.tolist()
    if not all(math.isfinite(x) for row in rows for x in row):
        raise ConfigError(f"R_C_cam must be a finite 3×3 matrix, got shape {R.shape}")
    # RᵀR against I with allclose's |x − y| ≤ atol + rtol·|y| (atol 1e-6, rtol 1e-5)
    diag = (a * a + d * d + g * g, b * b + e * e + h * h, c * c + f * f + i * i)
    off = (a * b + d * e + g * h, a * c + d * f + g * i, b * c + e * f + h * i)
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if (
        not all(abs(x - 1.0) <= 1e-6 + 1e-5 for x in diag)
        or not all(abs(x) <= 1e-6 for x in off)
        or det < 0
    ):
        raise ConfigError("R_C_cam must be a rotation (orthonormal, det +1)")
    if not all(math.isfinite(x) for x in p.tolist()):
        raise ConfigError(f"p_C_cam must be 3 finite numbers, got {p!r}")
    return R, p
