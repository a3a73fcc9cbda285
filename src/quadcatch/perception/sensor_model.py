"""The one D455-like error model (CONTRACT "The D455-like sensor"): the renderer's depth images
(:meth:`SensorModel.corrupt_depth`) and the oracle perception (:meth:`SensorModel.observe`) both go
through it; nothing else models the sensor.

What it models, with defaults and sources:

* **Stereo depth noise** ``σ_z = z² · σ_subpixel / (f · B)`` along the ray (B = 95 mm,
  σ_subpixel = 0.08 px; f the depth focal length in pixels at the depth stream's resolution,
  ``(W/2)/tan(HFOV/2)`` with the D455's 87° depth HFOV): ≈ 7.5 mm at 2 m at 848 px wide,
  ≈ 10 mm at 640 px.
* **Spatial correlation within a frame**: a fraction ``correlated_fraction`` (0.9) of the noise
  variance is a smooth per-frame field (unit-variance Gaussian nodes every
  ``correlation_length_px`` = 128 pixels, bilinearly upsampled and renormalised to unit variance
  per pixel), the rest is per-pixel speckle. A median over a detection box therefore keeps most
  of σ_z (measured: ≈ 0.94 for a 20-px box, ≈ 0.92 for 50 px, ≈ 0.86 for 100 px — a thrown box
  spans ≈ 16–50 px between 2 m and 1 m at 640 px); frames are independent of each other.
* **Minimum range** 0.52 m at 1280 px wide, scaling linearly with the depth width (0.26 m at 640).
* **Holes**: random ``hole_block_px``-square blocks with probability ``hole_prob``;
  **edge dropouts** at depth jumps > ``edge_jump_m`` (and at the border of ``mask``), each edge
  pixel lost with probability ``edge_dropout_prob``; beyond ``max_range_m`` → 0.
* **1 mm quantisation** (librealsense's default depth unit).
* **Detection pixel jitter**: σ = ``pixel_jitter_px`` per axis on the detected centre (oracle).

Every random draw goes through the caller's :class:`numpy.random.Generator`; ``enabled=False``
turns every corruption off (exact copies, quantisation-free), ``noise_scale`` scales the depth
noise and the pixel jitter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import numpy.typing as npt

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import (
    DEPTH_HFOV_DEG,
    DEPTH_MAX_RANGE_M,
    DEPTH_MIN_RANGE_1280_M,
    DEPTH_QUANTUM_M,
    STEREO_BASELINE_M,
    STEREO_SUBPIXEL_PX,
)
from quadcatch.errors import InvalidMeasurement
from quadcatch.perception.camera import CameraPose, Intrinsics, check_pixel_depth, project
from quadcatch.perception.measurement import Measurement

_BAND_ROWS = 32  # corrupt_depth works on bands of rows that stay in the CPU cache
_VARIANCE_FLOOR_M2 = 1e-8  # (0.1 mm)²: keeps the covariance invertible with the noise switched off


@dataclass(frozen=True)
class SensorConfig:
    """Parameters of the D455-like sensor (CONTRACT defaults).

    Attributes:
        enabled: False → no corruption at all (ideal depth, ideal detections).
        noise_scale: multiplies the depth noise σ and the pixel jitter σ (0 = noise-free).
        baseline_m: stereo baseline B [m].
        subpixel_px: stereo matching error σ_subpixel [px].
        depth_hfov_deg: horizontal field of view of the depth imager [deg].
        depth_width_px: width of the depth stream [px]; ``None`` → the frame's width (depth
            streamed at the colour resolution and aligned to it).
        min_range_1280_m: minimum range at 1280 px wide [m] (scales with the depth width).
        max_range_m: depth beyond this reads as "no data" [m].
        quantum_m: depth unit [m].
        correlated_fraction: share of the depth-noise variance that is spatially correlated.
        correlation_length_px: node spacing of the correlated field [px].
        hole_prob: probability that a hole block has no depth.
        hole_block_px: side of a hole block [px] (rounded down to an even number, ≥ 2).
        edge_jump_m: a depth step larger than this between neighbours is an edge [m].
        edge_dropout_prob: probability that an edge pixel has no depth (resolved in 1/256).
        pixel_jitter_px: σ of the detection centre per axis [px] (oracle observations).
        depth_noise, holes, edges, min_range, quantise, pixel_jitter: switch each effect.
    """

    enabled: bool = True
    noise_scale: float = 1.0
    baseline_m: float = STEREO_BASELINE_M
    subpixel_px: float = STEREO_SUBPIXEL_PX
    depth_hfov_deg: float = DEPTH_HFOV_DEG
    depth_width_px: int | None = None
    min_range_1280_m: float = DEPTH_MIN_RANGE_1280_M
    max_range_m: float = DEPTH_MAX_RANGE_M
    quantum_m: float = DEPTH_QUANTUM_M
    correlated_fraction: float = 0.9
    correlation_length_px: float = 128.0
    hole_prob: float = 0.01
    hole_block_px: int = 4
    edge_jump_m: float = 0.05
    edge_dropout_prob: float = 0.5
    pixel_jitter_px: float = 1.0
    depth_noise: bool = True
    holes: bool = True
    edges: bool = True
    min_range: bool = True
    quantise: bool = True
    pixel_jitter: bool = True

    def __post_init__(self) -> None:
        require_non_negative("noise_scale", self.noise_scale)
        for name in ("baseline_m", "subpixel_px", "max_range_m", "quantum_m"):
            require_positive(name, getattr(self, name))
        require(0 < self.depth_hfov_deg < 180, "depth_hfov_deg must be in (0, 180)")
        require(
            self.depth_width_px is None or self.depth_width_px > 0,
            f"depth_width_px must be None or > 0, got {self.depth_width_px!r}",
        )
        require_non_negative("min_range_1280_m", self.min_range_1280_m)
        require(0 <= self.correlated_fraction <= 1, "correlated_fraction must be in [0, 1]")
        require(self.correlation_length_px >= 2, "correlation_length_px must be ≥ 2")
        require(0 <= self.hole_prob <= 1, "hole_prob must be in [0, 1]")
        require(self.hole_block_px >= 1, "hole_block_px must be ≥ 1")
        require_positive("edge_jump_m", self.edge_jump_m)
        require(0 <= self.edge_dropout_prob <= 1, "edge_dropout_prob must be in [0, 1]")
        require_non_negative("pixel_jitter_px", self.pixel_jitter_px)


@lru_cache(maxsize=16)
def _field_basis(h: int, w: int, length_px: float) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Bilinear interpolation matrices (H×gh, gw×W) with per-pixel unit-variance normalisation
    folded into them (separable: var = (wy²+(1−wy)²)(wx²+(1−wx)²))."""

    def axis(n: int) -> tuple[np.ndarray, int]:
        g = math.ceil((n - 1) / length_px) + 2
        pos = np.arange(n) / length_px
        i0 = np.floor(pos).astype(int)
        f = pos - i0
        A = np.zeros((n, g), dtype=np.float32)
        A[np.arange(n), i0] = 1 - f
        A[np.arange(n), i0 + 1] = f
        A /= np.sqrt((1 - f) ** 2 + f**2)[:, None].astype(np.float32)
        return A, g

    Ay, gh = axis(h)
    Ax, gw = axis(w)
    return Ay, np.ascontiguousarray(Ax.T), gh, gw


class SensorModel:
    """The D455-like sensor: truth in, what the camera would report out (seeded, pure)."""

    def __init__(self, cfg: SensorConfig | None = None):
        self.cfg = cfg if cfg is not None else SensorConfig()
        # full-size work buffers of corrupt_depth, reused across frames of one size: fresh
        # 1 MB arrays cost more in page faults than the arithmetic on them
        self._work: dict[tuple[int, int], dict[str, np.ndarray]] = {}

    def _buffers(self, h: int, w: int) -> dict[str, np.ndarray]:
        buf = self._work.get((h, w))
        if buf is None:
            buf = {
                "clean": np.empty((h, w), dtype=np.float32),
                "noise": np.empty((h, w), dtype=np.float32),
                "speckle": np.empty((h, w), dtype=np.float32),
                "drop": np.empty((h, w), dtype=bool),
                "tmp": np.empty((h, w), dtype=bool),
                "bad": np.empty((h, w), dtype=bool),
            }
            self._work = {(h, w): buf}  # one size at a time
        return buf

    # --- the noise model ---------------------------------------------------------------------
    def depth_focal_px(self, K: Intrinsics) -> float:
        """Depth focal length f [px] at the depth stream's resolution."""
        w = self.cfg.depth_width_px if self.cfg.depth_width_px is not None else K.width
        return (w / 2.0) / math.tan(math.radians(self.cfg.depth_hfov_deg) / 2.0)

    def min_range_m(self, K: Intrinsics) -> float:
        """Minimum range at the depth resolution: 0.52 m × width / 1280."""
        w = self.cfg.depth_width_px if self.cfg.depth_width_px is not None else K.width
        return self.cfg.min_range_1280_m * w / 1280.0

    def depth_sigma_m(self, z_m: npt.ArrayLike, K: Intrinsics) -> np.ndarray:
        """σ_z = z² σ_subpixel / (f B) × noise_scale [m] (0 when disabled)."""
        if not (self.cfg.enabled and self.cfg.depth_noise):
            none: np.ndarray = 0.0 * np.asarray(z_m, dtype=float)
            return none
        f = self.depth_focal_px(K)
        result: np.ndarray = (
            self.cfg.noise_scale
            * np.asarray(z_m, dtype=float) ** 2
            * self.cfg.subpixel_px
            / (f * self.cfg.baseline_m)
        )
        return result

    def _jitter_px(self) -> float:
        if not (self.cfg.enabled and self.cfg.pixel_jitter):
            return 0.0
        return self.cfg.noise_scale * self.cfg.pixel_jitter_px

    def covariance_cam(self, p_cam: npt.ArrayLike, K: Intrinsics) -> np.ndarray:
        """(3, 3) covariance [m²] of an optical-frame point measured at ``p_cam``.

        First-order propagation of the pixel jitter (σ_u = σ_v) and the depth noise (σ_z plus
        the quantisation variance q²/12) through ``p = d · [(u−ppx)/fx, (v−ppy)/fy, 1]`` (the
        undistorted ray: lens distortion is left out of the Jacobian). The depth term lies
        along the ray. A floor of (0.1 mm)² keeps it invertible.
        """
        x, y, z = (float(c) for c in np.asarray(p_cam, dtype=float))
        s_px = self._jitter_px()
        s_z = float(self.depth_sigma_m(z, K))
        q = self.cfg.quantum_m if (self.cfg.enabled and self.cfg.quantise) else 0.0
        var_z = s_z * s_z + q * q / 12.0
        ray = np.array([x / z, y / z, 1.0])
        cov = var_z * np.outer(ray, ray)
        cov[0, 0] += (z * s_px / K.fx) ** 2
        cov[1, 1] += (z * s_px / K.fy) ** 2
        cov += _VARIANCE_FLOOR_M2 * np.eye(3)
        result: np.ndarray = cov
        return result

    def covariance_C(self, p_C: npt.ArrayLike, pose: CameraPose, K: Intrinsics) -> np.ndarray:
        """(3, 3) covariance [m²] of a measurement of ``p_C``, expressed in C."""
        p_cam = pose.to_cam(p_C)
        if p_cam[2] <= 0:
            raise InvalidMeasurement("behind_camera", f"point {p_C!r} is behind the camera")
        R = pose.R_C_cam
        result: np.ndarray = R @ self.covariance_cam(p_cam, K) @ R.T
        return result

    # --- the oracle ---------------------------------------------------------------------------
    def observe(
        self,
        p_C_true: npt.ArrayLike,
        pose: CameraPose,
        K: Intrinsics,
        rng: np.random.Generator,
        t_capture_s: float,
        t_available_s: float,
        source: str = "oracle",
    ) -> Measurement:
        """What the camera + an ideal detector would report for an object centred at ``p_C_true``.

        The true centre is projected, its pixel jittered, its depth corrupted along the ray
        (σ_z, quantised), and deprojected again with the pose. Rejections (a
        :class:`Measurement` with a reason, never an exception): ``"behind_camera"``,
        ``"outside_image"``, ``"min_range"``, ``"out_of_range"``, ``"no_depth"`` (a hole).
        """
        return self.observe_Rt(
            p_C_true, pose.R_C_cam, pose.p_C_cam, K, rng, t_capture_s, t_available_s, source
        )

    def observe_Rt(
        self,
        p_C_true: npt.ArrayLike,
        R_C_cam: np.ndarray,
        p_C_cam: np.ndarray,
        K: Intrinsics,
        rng: np.random.Generator,
        t_capture_s: float,
        t_available_s: float,
        source: str = "oracle",
    ) -> Measurement:
        """:meth:`observe` with the pose as its rotation (3, 3) and origin (3,) arrays, which
        the caller has checked (a rotation, finite) — the oracle's per-frame path.

        The same IEEE operations in the same order as :func:`project`, :func:`deproject`,
        :meth:`CameraPose.to_cam` / :meth:`~CameraPose.to_C` and :meth:`covariance_C` (the
        3-vector and 3×3 products are the same numpy calls on the same arrays; the scalar work
        is in Python floats instead of numpy scalars and 0-d arrays): bit for bit the same
        measurement (``tests/perception/test_oracle.py``).
        """
        cfg = self.cfg
        p_cam = (np.asarray(p_C_true, dtype=float) - p_C_cam) @ R_C_cam
        x_c, y_c, z = p_cam.tolist()
        if not math.isfinite(z) or z <= 0:
            return Measurement.rejected(t_capture_s, t_available_s, "behind_camera", source)
        if K.model != "none":
            u, v = project(K, p_cam)
        elif not (math.isfinite(x_c) and math.isfinite(y_c)):
            raise InvalidMeasurement("nan", f"point {p_cam!r} is not finite")
        else:
            u = x_c / z * K.fx + K.ppx
            v = y_c / z * K.fy + K.ppy
        if not (-0.5 <= u < K.width - 0.5 and -0.5 <= v < K.height - 0.5):
            return Measurement.rejected(t_capture_s, t_available_s, "outside_image", source)
        on = cfg.enabled
        if on and cfg.min_range and z < self.min_range_m(K):
            return Measurement.rejected(t_capture_s, t_available_s, "min_range", source)
        if z > cfg.max_range_m:
            return Measurement.rejected(t_capture_s, t_available_s, "out_of_range", source)
        if on and cfg.holes and rng.random() < cfg.hole_prob:
            return Measurement.rejected(t_capture_s, t_available_s, "no_depth", source)
        s_px = self._jitter_px()
        if s_px > 0:
            du, dv = rng.standard_normal(2).tolist()
            u, v = u + s_px * du, v + s_px * dv
            # a detection centre stays on the image
            u = min(max(u, -0.5), K.width - 0.5 - 1e-9)
            v = min(max(v, -0.5), K.height - 0.5 - 1e-9)
        d = z + self._sigma_z(z, K) * (float(rng.standard_normal()) if on else 0.0)
        if on and cfg.quantise:
            d = round(d / cfg.quantum_m) * cfg.quantum_m
        reason = check_pixel_depth(K, u, v, d, cfg.max_range_m)
        if reason is not None:
            return Measurement.rejected(t_capture_s, t_available_s, reason, source)
        if K.model != "none":
            p_C = CameraPose(R_C_cam, p_C_cam).pixel_to_C(K, u, v, d, max_range_m=cfg.max_range_m)
        else:
            p_C = np.array([d * ((u - K.ppx) / K.fx), d * ((v - K.ppy) / K.fy), d]) @ R_C_cam.T
            p_C += p_C_cam
        # covariance_C, its checks and arithmetic as there
        xc, yc, zc = ((p_C - p_C_cam) @ R_C_cam).tolist()
        if zc <= 0:
            raise InvalidMeasurement("behind_camera", f"point {p_C!r} is behind the camera")
        s_z = self._sigma_z(zc, K)
        q = cfg.quantum_m if (on and cfg.quantise) else 0.0
        var_z = s_z * s_z + q * q / 12.0
        r0, r1 = xc / zc, yc / zc
        f = _VARIANCE_FLOOR_M2
        c01, c02, c12 = var_z * (r0 * r1) + 0.0, var_z * r0 + 0.0, var_z * r1 + 0.0
        cov = np.array(
            [
                [var_z * (r0 * r0) + (zc * s_px / K.fx) ** 2 + f, c01, c02],
                [c01, var_z * (r1 * r1) + (zc * s_px / K.fy) ** 2 + f, c12],
                [c02, c12, var_z + f],
            ]
        )
        return Measurement(
            t_capture_s,
            t_available_s,
            p_C_m=p_C,
            cov_C_m2=R_C_cam @ cov @ R_C_cam.T,
            source=source,
            pixel_uv=(u, v),
        )

    def _sigma_z(self, z: float, K: Intrinsics) -> float:
        """:meth:`depth_sigma_m` of one depth, in floats (the same operations in its order)."""
        cfg = self.cfg
        if not (cfg.enabled and cfg.depth_noise):
            return 0.0 * z
        f = self.depth_focal_px(K)
        return cfg.noise_scale * (z * z) * cfg.subpixel_px / (f * cfg.baseline_m)

    # --- rendered depth -------------------------------------------------------------------------
    def correlated_field(
        self, h: int, w: int, rng: np.random.Generator, out: np.ndarray | None = None
    ) -> np.ndarray:
        """(H, W) float32 smooth unit-variance Gaussian field, fresh per call (per frame)."""
        Ay, AxT, gh, gw = _field_basis(h, w, float(self.cfg.correlation_length_px))
        G = rng.standard_normal((gh, gw), dtype=np.float32)
        if out is None:
            result: np.ndarray = (Ay @ G) @ AxT
            return result
        return np.matmul(Ay @ G, AxT, out=out)

    def corrupt_depth(
        self,
        depth_true_m: np.ndarray,
        K: Intrinsics,
        rng: np.random.Generator,
        mask: np.ndarray | None = None,
    ) -> np.ndarray:
        """A true (H, W) depth image → what the D455 would deliver (float32, 0 = no data).

        Args:
            depth_true_m: (H, W) true optical-z depth [m] (non-finite or ≤ 0: no surface).
            K: the image's intrinsics (sets the depth focal length and minimum range).
            rng: the random source.
            mask: optional (H, W) bool object mask; its border counts as an edge too.

        Returns:
            (H, W) float32 depth [m], quantised to ``quantum_m``, 0 where there is no data.
        """
        depth = np.asarray(depth_true_m)
        if depth.ndim != 2:
            raise ValueError(f"depth_true_m must be (H, W), got shape {depth.shape}")
        h, w = depth.shape
        cfg = self.cfg
        if not cfg.enabled:
            out = np.array(depth, dtype=np.float32, copy=True)
            with np.errstate(invalid="ignore"):
                np.copyto(out, np.float32(0), where=~(out > 0) | ~np.isfinite(out))
            return out
        # 1. block-level dropouts (edges, holes) from a half-resolution view of the truth
        hb, wb = (h + 1) // 2, (w + 1) // 2
        lost = np.zeros((hb, wb), dtype=bool)
        if cfg.edges and cfg.edge_dropout_prob > 0:
            half = np.array(depth[::2, ::2], dtype=np.float32)
            with np.errstate(invalid="ignore"):
                half[~(half > 0) | ~np.isfinite(half)] = 0.0
            if mask is not None and np.shape(mask) != depth.shape:
                raise ValueError(
                    f"mask shape {np.shape(mask)} differs from the depth's {depth.shape}"
                )
            edge = self._edges(
                half, None if mask is None else np.asarray(mask, dtype=bool)[::2, ::2]
            )
            coin = np.frombuffer(rng.bytes(edge.size), dtype=np.uint8).reshape(edge.shape)
            lost |= edge & (coin < round(cfg.edge_dropout_prob * 256))
        if cfg.holes and cfg.hole_prob > 0:
            n = max(1, cfg.hole_block_px // 2)  # hole side in 2×2 blocks
            gh, gw = -(-hb // n), -(-wb // n)
            holes = rng.random((gh, gw), dtype=np.float32) < cfg.hole_prob
            if holes.any():
                grid = np.empty((gh, n, gw, n), dtype=bool)
                grid[...] = holes[:, None, :, None]
                lost |= grid.reshape(gh * n, gw * n)[:hb, :wb]
        # 2. per-pixel noise, range limits and quantisation, in bands of rows that stay in cache
        noisy = cfg.depth_noise and cfg.noise_scale > 0
        c = cfg.correlated_fraction
        if noisy:
            f = self.depth_focal_px(K)
            k = np.float32(cfg.noise_scale * cfg.subpixel_px / (f * cfg.baseline_m))
            Ay, AxT, gh, gw = _field_basis(h, w, float(cfg.correlation_length_px))
            AyG = Ay @ rng.standard_normal((gh, gw), dtype=np.float32)
            AyG *= np.float32(math.sqrt(c))
            # a byte is uniform on 0..255: variance (256² − 1)/12
            s_sp = np.float32(math.sqrt((1 - c) * 12.0 / (256.0**2 - 1)))
        lo = np.float32(self.min_range_m(K)) if cfg.min_range else np.float32(0)
        hi = np.float32(cfg.max_range_m)
        inv_q, q = np.float32(1.0 / cfg.quantum_m), np.float32(cfg.quantum_m)
        out = np.empty((h, w), dtype=np.float32)
        band = _BAND_ROWS
        buf = self._buffers(min(band, h), w)
        # NaN/inf of "no surface" pixels may flow through the arithmetic: they are dropped
        with np.errstate(invalid="ignore", over="ignore"):
            for r0 in range(0, h, band):
                r1 = min(h, r0 + band)
                m = r1 - r0
                z, drop, tmp = buf["clean"][:m], buf["drop"][:m], buf["tmp"][:m]
                np.copyto(z, depth[r0:r1], casting="unsafe")
                np.greater_equal(z, lo, out=drop)  # False for NaN
                np.less_equal(z, hi, out=tmp)  # False for NaN and beyond the range
                drop &= tmp
                np.greater(z, np.float32(0), out=tmp)
                drop &= tmp
                np.logical_not(drop, out=drop)  # no surface, too close or too far
                o = out[r0:r1]
                if noisy:
                    np.matmul(AyG[r0:r1], AxT, out=o)
                    if c < 1:
                        # per-pixel speckle, uniform on 256 levels (random bytes: cheap; its sum
                        # with the Gaussian field is Gaussian to within a few per cent of the
                        # variance)
                        u8 = np.frombuffer(rng.bytes(m * w), dtype=np.uint8).reshape(m, w)
                        sp = np.multiply(u8, s_sp, out=buf["speckle"][:m], dtype=np.float32)
                        o += sp
                        o -= np.float32(127.5) * s_sp
                    o *= z  # NaN/inf here only where drop is set: zeroed below
                    o *= z
                    o *= k
                    o += z
                else:
                    np.copyto(o, z)
                if cfg.quantise:
                    o *= inv_q
                    np.rint(o, out=o)
                    o *= q
                np.copyto(o, np.float32(0), where=drop)
        if lost.any():
            ys, xs = np.nonzero(lost)  # few: expand each lost 2×2 block by hand
            for dy in (0, 1):
                for dx in (0, 1):
                    yy, xx = 2 * ys + dy, 2 * xs + dx
                    keep = (yy < h) & (xx < w)
                    out[yy[keep], xx[keep]] = 0.0
        return out

    def _edges(self, c: np.ndarray, m: np.ndarray | None) -> np.ndarray:
        """Half-resolution bool: 2×2 blocks beside a depth step > ``edge_jump_m`` (no surface
        counts as depth 0) or on the border of the mask ``m``; ``c`` is the half-resolution
        depth (every other pixel), ``m`` the same view of the mask."""
        jump = np.float32(self.cfg.edge_jump_m)
        edge = np.zeros(c.shape, dtype=bool)
        dx = np.abs(c[:, 1:] - c[:, :-1]) > jump
        dy = np.abs(c[1:, :] - c[:-1, :]) > jump
        if m is not None:
            dx |= m[:, 1:] != m[:, :-1]
            dy |= m[1:, :] != m[:-1, :]
        edge[:, 1:] |= dx
        edge[:, :-1] |= dx
        edge[1:, :] |= dy
        edge[:-1, :] |= dy
        edge &= c > 0
        return edge
