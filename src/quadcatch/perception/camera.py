"""The camera model: librealsense intrinsics, pixel ↔ point, and the camera's pose in C.

Pixel convention (librealsense ``rs2_intrinsics``): ``u`` to the right, ``v`` down, the centre of
the top-left pixel at ``(0, 0)``; so the image covers ``-0.5 ≤ u < width - 0.5`` and
``-0.5 ≤ v < height - 0.5``. The optical frame is librealsense's: x right, y down, z forward, and
the depth is the z coordinate (not the range along the ray).

:func:`deproject` and :func:`project` reproduce ``rs2_deproject_pixel_to_point`` and
``rs2_project_point_to_pixel`` of librealsense 2.59 (``src/rs.cpp`` / ``rsutil.h``) for the models a
D455 reports: ``none``, ``brown_conrady`` (10 fixed-point iterations to undistort) and
``inverse_brown_conrady`` (10 iterations of librealsense's own variant); computed in float64, they
agree with pyrealsense2's float32 results to float32 precision (tests/perception/test_camera.py).

:class:`CameraPose` maps optical-frame points to C. :meth:`CameraPose.from_tilt` builds the pose
of the seed paper's camera tilted by θ from horizontal; with zero position, ``pixel_to_C`` is
exactly the paper's three equations of Sec. III-B2::

    x = d cos θ − d (v − ppy)/fy sin θ
    y = −d (u − ppx)/fx            (the paper prints +; quadcatch's y points left, CONTRACT)
    z = −(d sin θ + d (v − ppy)/fy cos θ)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Final, Protocol

import numpy as np

from quadcatch.config import require
from quadcatch.conventions import DEPTH_MAX_RANGE_M
from quadcatch.errors import ConfigError, InvalidMeasurement


class RsIntrinsics(Protocol):
    """What :meth:`Intrinsics.from_rs` reads of a ``pyrealsense2.intrinsics``."""

    fx: float
    fy: float
    ppx: float
    ppy: float
    width: int
    height: int
    model: object
    coeffs: Sequence[float]


#: a coordinate, or an array of them (the distortion models broadcast)
FloatOrArray = float | np.ndarray

#: The distortion models quadcatch projects/deprojects (the ones a D455 stream reports).
DISTORTION_MODELS: Final[tuple[str, ...]] = ("none", "brown_conrady", "inverse_brown_conrady")
_RS_ITERATIONS: Final[int] = 10  # librealsense's fixed iteration count ("determined empirically")

ArrayLike = Any


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics with librealsense's names and distortion models.

    Attributes:
        fx: focal length along u [px].
        fy: focal length along v [px].
        ppx: principal point u [px] from the left edge (pixel centres at integers).
        ppy: principal point v [px] from the top edge.
        width: image width [px].
        height: image height [px].
        model: ``"none"``, ``"brown_conrady"`` or ``"inverse_brown_conrady"``.
        coeffs: the five coefficients ``(k1, k2, p1, p2, k3)`` in librealsense's order.
    """

    fx: float
    fy: float
    ppx: float
    ppy: float
    width: int
    height: int
    model: str = "none"
    coeffs: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("fx", "fy", "ppx", "ppy"):
            value = getattr(self, name)
            require(
                isinstance(value, (int, float, np.integer, np.floating))
                and not isinstance(value, bool)
                and math.isfinite(value),
                f"Intrinsics.{name} must be a finite number, got {value!r}",
            )
            object.__setattr__(self, name, float(value))
        require(self.fx > 0 and self.fy > 0, f"focal lengths must be > 0, got {self.fx}, {self.fy}")
        for name in ("width", "height"):
            value = getattr(self, name)
            require(
                isinstance(value, (int, np.integer))
                and not isinstance(value, bool)
                and int(value) > 0,
                f"Intrinsics.{name} must be a positive integer, got {value!r}",
            )
            object.__setattr__(self, name, int(value))
        require(
            self.model in DISTORTION_MODELS,
            f"unsupported distortion model {self.model!r}; "
            f"supported: {', '.join(DISTORTION_MODELS)}",
        )
        coeffs = tuple(float(c) for c in self.coeffs)
        require(
            len(coeffs) == 5 and all(math.isfinite(c) for c in coeffs),
            f"coeffs must be 5 finite numbers (k1, k2, p1, p2, k3), got {self.coeffs!r}",
        )
        object.__setattr__(self, "coeffs", coeffs)

    @classmethod
    def from_rs(cls, rs_intr: RsIntrinsics) -> Intrinsics:
        """Convert a ``pyrealsense2.intrinsics`` (or anything with its attributes).

        Raises:
            ConfigError: the model is one quadcatch does not handle (e.g. ``ftheta``).
        """
        model = getattr(rs_intr.model, "name", str(rs_intr.model)).split(".")[-1]
        return cls(
            fx=float(rs_intr.fx),
            fy=float(rs_intr.fy),
            ppx=float(rs_intr.ppx),
            ppy=float(rs_intr.ppy),
            width=int(rs_intr.width),
            height=int(rs_intr.height),
            model=model,
            coeffs=tuple(float(c) for c in rs_intr.coeffs),  # type: ignore[arg-type]  # 5 checked
        )

    @classmethod
    def from_hfov(cls, width: int, height: int, hfov_deg: float) -> Intrinsics:
        """Ideal intrinsics: square pixels, principal point at the image centre, no distortion.

        ``fx = fy = (width / 2) / tan(hfov / 2)``, ``ppx = (width − 1)/2``, ``ppy = (height − 1)/2``
        (the centre in librealsense's pixel-centre convention).
        """
        require(0 < hfov_deg < 180, f"hfov_deg must be in (0, 180), got {hfov_deg!r}")
        f = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
        return cls(f, f, (width - 1) / 2.0, (height - 1) / 2.0, width, height)

    def inside(self, u: ArrayLike, v: ArrayLike) -> np.ndarray:
        """True where ``(u, v)`` lies on the image (``-0.5 ≤ u < width − 0.5``, same for v)."""
        u = np.asarray(u, dtype=float)
        v = np.asarray(v, dtype=float)
        result: np.ndarray = (
            (u >= -0.5) & (u < self.width - 0.5) & (v >= -0.5) & (v < self.height - 0.5)
        )
        return result

    def to_dict(self) -> dict[str, Any]:
        return {
            "fx": self.fx,
            "fy": self.fy,
            "ppx": self.ppx,
            "ppy": self.ppy,
            "width": self.width,
            "height": self.height,
            "model": self.model,
            "coeffs": list(self.coeffs),
        }


def _undistort(
    K: Intrinsics, x: FloatOrArray, y: FloatOrArray
) -> tuple[FloatOrArray, FloatOrArray]:
    """Normalised distorted → undistorted coordinates, as librealsense 2.59 iterates them."""
    k1, k2, p1, p2, k3 = K.coeffs
    if K.model == "none":
        return x, y
    xo, yo = x, y
    for _ in range(_RS_ITERATIONS):
        r2 = x * x + y * y
        icdist = 1.0 / (1.0 + ((k3 * r2 + k2) * r2 + k1) * r2)
        if K.model == "inverse_brown_conrady":
            xq, yq = x / icdist, y / icdist
        else:  # brown_conrady
            xq, yq = x, y
        dx = 2 * p1 * xq * yq + p2 * (r2 + 2 * xq * xq)
        dy = 2 * p2 * xq * yq + p1 * (r2 + 2 * yq * yq)
        x = (xo - dx) * icdist
        y = (yo - dy) * icdist
    return x, y


def _distort(K: Intrinsics, x: FloatOrArray, y: FloatOrArray) -> tuple[FloatOrArray, FloatOrArray]:
    """Normalised undistorted → distorted coordinates (``rs2_project_point_to_pixel``)."""
    k1, k2, p1, p2, k3 = K.coeffs
    if K.model == "none":
        return x, y
    r2 = x * x + y * y
    f = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
    if K.model == "inverse_brown_conrady":
        x, y = x * f, y * f
        xd = x + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y + 2 * p2 * x * y + p1 * (r2 + 2 * y * y)
    else:  # brown_conrady
        xd = x * f + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * f + 2 * p2 * x * y + p1 * (r2 + 2 * y * y)
    return xd, yd


def check_pixel_depth(
    K: Intrinsics, u: float, v: float, depth_m: float, max_range_m: float = DEPTH_MAX_RANGE_M
) -> str | None:
    """The reason a pixel + depth cannot be used, or ``None`` when it can.

    Reasons: ``"nan"`` (a non-finite pixel or depth), ``"outside_image"``, ``"no_depth"``
    (depth ≤ 0, librealsense's "no data"), ``"out_of_range"`` (depth > ``max_range_m``).
    """
    if not (math.isfinite(u) and math.isfinite(v) and math.isfinite(depth_m)):
        return "nan"
    if not (-0.5 <= u < K.width - 0.5 and -0.5 <= v < K.height - 0.5):
        return "outside_image"
    if depth_m <= 0.0:
        return "no_depth"
    if depth_m > max_range_m:
        return "out_of_range"
    return None


def _raise_for(reason: str, u: float, v: float, depth_m: float, K: Intrinsics, rng: float) -> None:
    messages = {
        "nan": f"pixel ({u}, {v}) or depth {depth_m} is not finite",
        "outside_image": (
            f"pixel ({u}, {v}) lies outside the {K.width}×{K.height} image "
            f"(valid: -0.5 ≤ u < {K.width - 0.5}, -0.5 ≤ v < {K.height - 0.5})"
        ),
        "no_depth": f"depth {depth_m} m ≤ 0 means the camera has no depth at ({u}, {v})",
        "out_of_range": f"depth {depth_m} m is beyond the trusted maximum range {rng} m",
    }
    raise InvalidMeasurement(reason, messages[reason])


def deproject(
    K: Intrinsics, u: float, v: float, depth_m: float, *, max_range_m: float = DEPTH_MAX_RANGE_M
) -> np.ndarray:
    """Pixel + depth → point in the optical frame, as ``rs2_deproject_pixel_to_point``.

    Args:
        K: the intrinsics of the image the pixel belongs to (colour, after alignment).
        u: pixel column [px]; v: pixel row [px].
        depth_m: the depth (optical z) at that pixel [m].
        max_range_m: depths beyond it are rejected.

    Returns:
        (3,) ``[x, y, z]`` in the optical frame [m].

    Raises:
        InvalidMeasurement: depth ≤ 0, NaN/inf, beyond ``max_range_m``, or a pixel off the image;
            ``.reason`` says which.
    """
    u, v, depth_m = float(u), float(v), float(depth_m)
    reason = check_pixel_depth(K, u, v, depth_m, max_range_m)
    if reason is not None:
        _raise_for(reason, u, v, depth_m, K, max_range_m)
    x, y = _undistort(K, np.float64((u - K.ppx) / K.fx), np.float64((v - K.ppy) / K.fy))
    return np.array([depth_m * float(x), depth_m * float(y), depth_m])


@dataclass(frozen=True)
class DeprojectedBatch:
    """Result of :func:`deproject_batch`: points where valid, reasons where not.

    Attributes:
        points_m: (N, 3) optical-frame points; rows that are not ``ok`` are NaN on purpose
            (check ``ok``/``reasons`` before use).
        ok: (N,) bool.
        reasons: N entries, ``None`` for valid rows, else the reason of :func:`check_pixel_depth`.
    """

    points_m: np.ndarray
    ok: np.ndarray
    reasons: list[str | None] = field(default_factory=list)


def deproject_batch(
    K: Intrinsics,
    u: ArrayLike,
    v: ArrayLike,
    depth_m: ArrayLike,
    *,
    max_range_m: float = DEPTH_MAX_RANGE_M,
) -> DeprojectedBatch:
    """Vectorised :func:`deproject` that rejects bad rows with a reason instead of raising."""
    u_a, v_a, d_a = (np.atleast_1d(np.asarray(a, dtype=float)).ravel() for a in (u, v, depth_m))
    if not (u_a.shape == v_a.shape == d_a.shape):
        raise ValueError(
            f"u, v, depth_m must have one length, got {u_a.shape}, {v_a.shape}, {d_a.shape}"
        )
    finite = np.isfinite(u_a) & np.isfinite(v_a) & np.isfinite(d_a)
    with np.errstate(invalid="ignore"):
        inside = K.inside(u_a, v_a)
        reasons_arr = np.where(
            ~finite,
            "nan",
            np.where(
                ~inside,
                "outside_image",
                np.where(d_a <= 0, "no_depth", np.where(d_a > max_range_m, "out_of_range", "")),
            ),
        )
    ok = reasons_arr == ""
    x, y = _undistort(K, (u_a - K.ppx) / K.fx, (v_a - K.ppy) / K.fy)
    pts = np.stack([d_a * x, d_a * y, d_a], axis=-1)
    pts[~ok] = np.nan
    reasons: list[str | None] = [None if r == "" else str(r) for r in reasons_arr]
    return DeprojectedBatch(pts, ok, reasons)


def project(K: Intrinsics, p_cam: ArrayLike) -> tuple[Any, Any]:
    """Optical-frame point(s) → pixel ``(u, v)``, as ``rs2_project_point_to_pixel``.

    Args:
        K: intrinsics.
        p_cam: (3,) or (N, 3) points with z > 0 [m].

    Returns:
        ``(u, v)`` floats for one point, arrays for several.

    Raises:
        InvalidMeasurement: a point at or behind the camera (z ≤ 0) or not finite.
    """
    p = np.asarray(p_cam, dtype=float)
    if p.shape[-1] != 3:
        raise ValueError(f"p_cam must have shape (3,) or (N, 3), got {p.shape}")
    z = p[..., 2]
    if not np.all(np.isfinite(p)):
        raise InvalidMeasurement("nan", f"point {p_cam!r} is not finite")
    if np.any(z <= 0):
        raise InvalidMeasurement(
            "behind_camera", f"point(s) with z ≤ 0 cannot be projected: {p_cam!r}"
        )
    x, y = _distort(K, p[..., 0] / z, p[..., 1] / z)
    u = x * K.fx + K.ppx
    v = y * K.fy + K.ppy
    if p.ndim == 1:
        return float(u), float(v)
    return u, v


@dataclass(frozen=True)
class CameraPose:
    """The pose of the optical frame in C: ``p_C = R_C_cam @ p_cam + p_C_cam``.

    Attributes:
        R_C_cam: (3, 3) rotation, columns = the optical axes expressed in C.
        p_C_cam: (3,) optical centre in C [m].
    """

    R_C_cam: np.ndarray
    p_C_cam: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        R = np.asarray(self.R_C_cam, dtype=float)
        p = np.asarray(self.p_C_cam, dtype=float)
        if R.shape != (3, 3) or not np.all(np.isfinite(R)):
            raise ConfigError(f"R_C_cam must be a finite 3×3 matrix, got shape {R.shape}")
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise ConfigError("R_C_cam must be a rotation (orthonormal, det +1)")
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ConfigError(f"p_C_cam must be 3 finite numbers, got {self.p_C_cam!r}")
        R.setflags(write=False)
        p.setflags(write=False)
        object.__setattr__(self, "R_C_cam", R)
        object.__setattr__(self, "p_C_cam", p)

    @classmethod
    def from_T(cls, T_C_cam: ArrayLike) -> CameraPose:
        """From a 4×4 homogeneous transform (e.g. :attr:`Frame.T_C_cam`)."""
        T = np.asarray(T_C_cam, dtype=float)
        if T.shape != (4, 4):
            raise ConfigError(f"T_C_cam must be 4×4, got {T.shape}")
        return cls(T[:3, :3], T[:3, 3])

    @classmethod
    def from_tilt(cls, theta_rad: float, position_m: ArrayLike = (0.0, 0.0, 0.0)) -> CameraPose:
        """The paper's camera: looking along +x of C, tilted by θ from horizontal (Sec. III-B2).

        Positive θ pitches the optical axis down (its z component in C is −sin θ), which is the
        sign of the paper's equations. Optical x (right) maps to −y of C (y points left).
        """
        c, s = math.cos(theta_rad), math.sin(theta_rad)
        R = np.array(
            [
                [0.0, -s, c],
                [-1.0, 0.0, 0.0],
                [0.0, -c, -s],
            ]
        )
        return cls(R, np.asarray(position_m, dtype=float))

    @property
    def T(self) -> np.ndarray:
        """4×4 homogeneous ``T_C_cam``."""
        T = np.eye(4)
        T[:3, :3] = self.R_C_cam
        T[:3, 3] = self.p_C_cam
        return T

    def to_C(self, p_cam: ArrayLike) -> np.ndarray:
        """Optical-frame point(s) (3,) or (N, 3) → C."""
        result: np.ndarray = np.asarray(p_cam, dtype=float) @ self.R_C_cam.T + self.p_C_cam
        return result

    def to_cam(self, p_C: ArrayLike) -> np.ndarray:
        """C point(s) (3,) or (N, 3) → optical frame."""
        result: np.ndarray = (np.asarray(p_C, dtype=float) - self.p_C_cam) @ self.R_C_cam
        return result

    def pixel_to_C(
        self,
        K: Intrinsics,
        u: float,
        v: float,
        depth_m: float,
        *,
        max_range_m: float = DEPTH_MAX_RANGE_M,
    ) -> np.ndarray:
        """Pixel + depth → (3,) point in C; raises :class:`InvalidMeasurement` when unusable."""
        return self.to_C(deproject(K, u, v, depth_m, max_range_m=max_range_m))


# --- silhouettes -----------------------------------------------------------------------------
def _hull_area(pts: np.ndarray) -> float:
    """Area of the convex hull of 2-D points (monotone chain + shoelace)."""
    p = sorted(map(tuple, pts))
    if len(p) < 3:
        return 0.0

    def cross(o: tuple[float, ...], a: tuple[float, ...], b: tuple[float, ...]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, ...]] = []
    for q in p:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], q) <= 0:
            lower.pop()
        lower.append(q)
    upper: list[tuple[float, ...]] = []
    for q in reversed(p):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], q) <= 0:
            upper.pop()
        upper.append(q)
    hull = np.array(lower[:-1] + upper[:-1])
    x, y = hull[:, 0], hull[:, 1]
    return float(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def silhouette_area_px(
    size_m: tuple[float, float, float],
    p_cam: np.ndarray,
    R_cam_obj: np.ndarray,
    K: Intrinsics,
) -> float:
    """Area of a box's silhouette in the image [px²], unoccluded and not clipped by the border
    (the convex hull of its 8 projected corners; exact for a convex box fully in front)."""
    uv = _box_corners_px(size_m, p_cam, R_cam_obj, K)
    return 0.0 if uv is None else _hull_area(uv)


def silhouette_box_px(
    size_m: tuple[float, float, float],
    p_cam: np.ndarray,
    R_cam_obj: np.ndarray,
    K: Intrinsics,
) -> tuple[float, float, float, float] | None:
    """The box ``(x₁, y₁, x₂, y₂)`` [px] around a box's silhouette, unoccluded and not clipped by
    the border — what a perfect detector would draw; ``None`` when it is not fully in front."""
    uv = _box_corners_px(size_m, p_cam, R_cam_obj, K)
    if uv is None:
        return None
    (x1, y1), (x2, y2) = uv.min(axis=0).tolist(), uv.max(axis=0).tolist()
    return (x1, y1, x2, y2)


_CORNER_SIGNS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])


def _box_corners_px(
    size_m: tuple[float, float, float], p_cam: np.ndarray, R_cam_obj: np.ndarray, K: Intrinsics
) -> np.ndarray | None:
    """The 8 projected corners (8, 2) [px] of a box of full sizes ``size_m`` at ``p_cam`` with
    orientation ``R_cam_obj``; ``None`` when a corner is within 5 cm of the camera plane."""
    corners = p_cam + (_CORNER_SIGNS * (0.5 * np.asarray(size_m))) @ R_cam_obj.T
    if np.any(corners[:, 2] <= 0.05):
        return None
    u = K.fx * corners[:, 0] / corners[:, 2] + K.ppx
    v = K.fy * corners[:, 1] / corners[:, 2] + K.ppy
    return np.stack([u, v], axis=1)
