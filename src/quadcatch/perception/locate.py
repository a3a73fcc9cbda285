"""Detections + depth → a 3-D :class:`Measurement` in C: the YOLO locator (paper Sec. III-B).

Per frame (:meth:`YoloLocator.locate`):

1. **Where to look.** Once the object's position can be predicted — from the trajectory predictor
   when one is attached and ready (its position at the frame's capture time projected with the
   frame's camera pose), else from the last two accepted detections at constant pixel velocity —
   the detector runs in crop mode on a full-resolution window around that pixel
   (:meth:`~quadcatch.perception.detector.OnnxYoloDetector.detect` with ``roi_center_uv``), grown
   and down-scaled to the same input once the object is close and large (``roi_scale``,
   :meth:`YoloLocator.crop_scale`). Without a prediction, or when the crop finds nothing, the
   frame is *searched*: in the regions that moved since the last frame
   (:class:`~quadcatch.perception.motion.MotionProposer`), each in crop mode — a thrown object
   moves, the waiting robot's camera does not, and a full-resolution window sees a far object
   twice as large as the down-scaled whole frame, at a third of its cost — and in the whole
   frame when no proposal can be made (first frame, the camera moved, the whole image changed)
   or at least every ``whole_frame_every_n``-th search frame. Nothing moved → no detector run
   (``"no_motion"``).
2. **Which detection.** With a predicted pixel, detections whose centre lies farther than the gate
   (``gate_px`` plus ``gate_box_factor`` box sizes) are discarded; the most confident remaining
   one is the object. No detection → ``"no_detection"``; none inside the gate → ``"gated_out"``.
3. **Robust depth.** The median of the valid depth pixels (0 = librealsense's "no data", holes
   and edge dropouts are ignored) in the central ``central_fraction`` of the box, refined once by
   dropping pixels farther than ``depth_band_m`` from that median (background seen past an edge).
   Fewer than ``min_depth_px`` valid pixels → ``"no_depth"``.
4. **To C.** The box centre (continuous image coordinates → librealsense's pixel-centre
   convention, −0.5 px) and the depth are deprojected (librealsense-exact, the paper's Sec. III-B2
   equations for a tilted camera) and moved to C with the frame's camera pose at capture.
5. **Front face → centre.** Depth sees the object's front face; the centre lies farther along the
   viewing ray. By default (``face_offset="size"``) the offset scales with the object's apparent
   size ``s = sqrt(w·h)·z/f`` measured from the box: ``κ·s`` with κ = :data:`FACE_OFFSET_RATIO`,
   the ratio of the median central-region depth's distance to the centre over ``s`` for
   uniformly random orientations of the *training* objects A–C (:func:`face_offset_model`,
   CONTRACT sizes). The ratio barely depends on the box's proportions (A–C and D: 0.32–0.33), so
   an unseen object of another size gets its own offset — nothing is tuned on D. A fixed offset
   (``face_offset="constant"``, ``face_to_center_m``, A–C's mean half-extent 0.049 m) would put
   D's centre ≈ 1.3 cm too far.
6. **Covariance** from the one sensor model (:meth:`SensorModel.covariance_C`: depth noise along
   the ray, pixel jitter) plus the face-offset uncertainty along the ray (``κ_σ·s``, the spread
   of the Monte Carlo's ratio, or ``face_offset_sigma_m``).

The measurement becomes usable at the frame's delivery time plus the locator's processing time;
the pipeline adds :attr:`YoloLocator.processing_time_s` (the benchmark's mean, rounded up) to
``t_available_s``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Final, Protocol, cast

import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import OBJECTS, TRAINING_OBJECTS
from quadcatch.errors import InputError, InvalidMeasurement
from quadcatch.perception.camera import CameraPose, Intrinsics, project
from quadcatch.perception.detector import CroppingDetector, Detection, Detector
from quadcatch.perception.measurement import Measurement, half_width_from_box
from quadcatch.perception.motion import MotionConfig, MotionProposer

if TYPE_CHECKING:
    from quadcatch.perception.frame import Frame
    from quadcatch.perception.sensor_model import SensorModel


class PositionPredictor(Protocol):
    """What the locator reads of the estimator's predictor to crop and gate around the
    predicted pixel (:class:`~quadcatch.estimation.protocols.Predictor` has it)."""

    @property
    def ready(self) -> bool: ...

    def position(self, t_s: float) -> np.ndarray: ...


def _training_half_extent() -> tuple[float, float]:
    """Mean and standard deviation of the half-extents of the training objects [m]."""
    halves = np.array([0.5 * s for name in TRAINING_OBJECTS for s in OBJECTS[name].size_m])
    return float(halves.mean()), float(halves.std())


FACE_TO_CENTER_M: Final[float] = _training_half_extent()[0]  # ≈ 0.049 m for A–C
FACE_OFFSET_SIGMA_M: Final[float] = _training_half_extent()[1]  # ≈ 0.014 m for A–C


def face_offset_model(
    objects: tuple[str, ...] = TRAINING_OBJECTS,
    n_orientations: int = 2000,
    grid: int = 9,
    central_fraction: float = 0.5,
    seed: int = 0,
) -> tuple[float, float]:
    """κ and κ_σ of the size-scaled face → centre offset, by Monte Carlo over orientations.

    For each object and uniformly random orientation (scipy's ``Rotation.random``), the box is
    seen along the optical axis (orthographic: the object is small against its distance): the
    apparent size is ``s = sqrt(w·h)`` of its projected extent, and the measured face depth is
    the median over a ``grid × grid`` raster of rays in the central ``central_fraction`` of that
    extent (what :func:`robust_depth` takes) of the ray–box entry depths (slab test). κ is the
    least-squares ratio offset ≈ κ·s through the origin over all samples, κ_σ the spread of
    offset/s around it.

    Returns:
        ``(kappa, kappa_sigma)``; for A–C ≈ (0.321, 0.107) (:data:`FACE_OFFSET_RATIO`).
    """
    from scipy.spatial.transform import Rotation

    rots = Rotation.random(n_orientations, random_state=seed).as_matrix()  # box → camera
    g = (np.arange(grid) + 0.5) / grid - 0.5
    gx, gy = (a.ravel() for a in np.meshgrid(g, g))
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    to_box = rots.transpose(0, 2, 1)
    d_b = to_box[:, :, 2][:, None, :]  # the optical axis in each box frame
    offs, sizes = [], []
    for name in objects:
        half = 0.5 * np.asarray(OBJECTS[name].size_m)
        corners = np.einsum("nij,kj->nki", rots, signs * half)
        lo, hi = corners[:, :, :2].min(axis=1), corners[:, :, :2].max(axis=1)
        ext, mid = hi - lo, 0.5 * (lo + hi)
        start = -10.0  # ray origins this far in front of the centre [m]
        ox = mid[:, 0, None] + central_fraction * ext[:, 0, None] * gx[None]
        oy = mid[:, 1, None] + central_fraction * ext[:, 1, None] * gy[None]
        origin = np.stack([ox, oy, np.full_like(ox, start)], axis=-1)
        o_b = np.einsum("nij,nmj->nmi", to_box, origin)
        with np.errstate(divide="ignore", invalid="ignore"):
            t1, t2 = (-half - o_b) / d_b, (half - o_b) / d_b
        t_in = np.fmin(t1, t2).max(axis=-1)
        t_out = np.fmax(t1, t2).min(axis=-1)
        z_face = np.where(t_out >= t_in, t_in + start, np.nan)  # entry depth, centre at z = 0
        offs.append(-np.nanmedian(z_face, axis=1))
        sizes.append(np.sqrt(ext[:, 0] * ext[:, 1]))
    off, size = np.concatenate(offs), np.concatenate(sizes)
    kappa = float(off @ size / (size @ size))
    return kappa, float(np.std(off / size - kappa))


#: κ, κ_σ of :func:`face_offset_model` for A–C (tests/perception/test_locate.py recomputes them)
FACE_OFFSET_RATIO: Final[float] = 0.321
FACE_OFFSET_RATIO_SIGMA: Final[float] = 0.107
#: (κ₀, κ₁ [1/m]) of the range-dependent size ratio κ(z) = κ₀ + κ₁·z for **lab** throws of A–C:
#: the robust fit of ``scripts/face_offset_calibration.py --throws 6 --seed 7100`` (269 frames
#: after the release, 25 false detections dropped; the bias by range of κ·s, +1.0 … −3.0 cm,
#: becomes −0.4 … +0.8 cm). Lab throws show their end face far away and end + top near, which
#: the uniform-orientation κ does not know.
FACE_OFFSET_RANGE_KAPPA: Final[tuple[float, float]] = (0.1259, 0.2090)
#: The front face → centre models :class:`LocatorConfig` accepts.
FACE_OFFSET_MODELS: Final[tuple[str, ...]] = ("size", "size-range", "constant")
#: Detect + locate time per frame of the shipped configuration on this project's 2-core machine
#: [s], charged by the pipeline to every measurement: ``benchmarks/bench_detector.py``'s mean on
#: the slowest machine measured, rounded up (the measurements: docs/detector.md).
YOLO_PROCESSING_TIME_S: Final[float] = 0.015


@dataclass(frozen=True)
class LocatorConfig:
    """Settings of :class:`YoloLocator`.

    Attributes:
        central_fraction: side share of the box whose depth pixels are used (0.5 = the middle
            quarter of its area).
        min_depth_px: fewest valid depth pixels for a measurement.
        depth_band_m: after the first median, pixels farther than this from it are dropped [m].
        face_offset: ``"size"`` (offset κ·s from the box's apparent size s), ``"size-range"``
            (κ(z)·s with κ(z) = κ₀ + κ₁·z at the face depth z: calibrated on lab throws of A–C,
            ``scripts/face_offset_calibration.py``) or ``"constant"``.
        face_offset_range_kappa: (κ₀, κ₁ [1/m]) of the ``"size-range"`` model.
        face_offset_ratio: κ of the size model.
        face_offset_ratio_sigma: κ_σ: the size model's offset uncertainty is κ_σ·s.
        face_to_center_m: the constant model's front face → centre offset along the ray [m].
        face_offset_sigma_m: its uncertainty [m] (added to the covariance along the ray).
        gate_px: gate radius around the predicted pixel [px] (plus ``gate_box_factor`` × size).
        gate_box_factor: gate growth with the detection's size [box sizes].
        use_crop: search a full-resolution window around the predicted pixel once there is one.
        crop_max_fill: the crop window grows (down-scaled to the same input) once the last
            box's larger side exceeds this share of the window's smaller side (a close object
            would be cut), :meth:`YoloLocator.crop_scale`. 1: the model finds a close object
            better in the full-resolution window than down-scaled (crop-mode recall at 0–1 m on
            the test split 0.95 at 1, 0.86 at 0.5, 0.77 at 0.35; ``detector eval``).
        motion_search: without a predicted pixel (or when its crop finds nothing), search
            the regions that moved since the last frame (:mod:`quadcatch.perception.motion`) in
            crop mode instead of the whole frame; nothing moved → no search.
        whole_frame_every_n: a motion search replaces at most ``n − 1`` whole-frame searches
            in a row: the whole frame is searched at least every ``n``-th search frame, so that
            an object the motion proposals miss is still found.
        motion: the proposals' :class:`~quadcatch.perception.motion.MotionConfig`.
        track_max_gap_frames: the pixel track predicts from detections at most this many frames
            old.
        source: the measurements' ``source``.
        box_width_ratio: the detector's measured half-width over the object's true lateral
            half-extent, as calibrated (the half-width of :func:`half_width_from_box` is divided
            by it): 1 trusts the box; the shipped detector's boxes in the simulator give 1.12
            at the close on lab throws of A–C (docs/detector.md, "The measured width") —
            a real camera's needs its own calibration.
    """

    central_fraction: float = 0.5
    min_depth_px: int = 3
    depth_band_m: float = 0.15
    face_offset: str = "size"
    face_offset_range_kappa: tuple[float, float] = FACE_OFFSET_RANGE_KAPPA
    face_offset_ratio: float = FACE_OFFSET_RATIO
    face_offset_ratio_sigma: float = FACE_OFFSET_RATIO_SIGMA
    face_to_center_m: float = FACE_TO_CENTER_M
    face_offset_sigma_m: float = FACE_OFFSET_SIGMA_M
    gate_px: float = 40.0
    gate_box_factor: float = 1.0
    use_crop: bool = True
    crop_max_fill: float = 1.0
    motion_search: bool = True
    whole_frame_every_n: int = 5
    motion: MotionConfig = field(default_factory=MotionConfig)
    track_max_gap_frames: int = 3
    source: str = "yolo"
    box_width_ratio: float = 1.0

    def __post_init__(self) -> None:
        require(
            0.0 < self.central_fraction <= 1.0,
            f"central_fraction must be in (0, 1], got {self.central_fraction}",
        )
        require(self.min_depth_px >= 1, f"min_depth_px must be ≥ 1, got {self.min_depth_px}")
        require_positive("depth_band_m", self.depth_band_m)
        require(
            self.face_offset in FACE_OFFSET_MODELS,
            f"face_offset must be one of {', '.join(FACE_OFFSET_MODELS)}, got {self.face_offset!r}",
        )
        k = tuple(self.face_offset_range_kappa)
        require(
            len(k) == 2 and all(math.isfinite(float(v)) for v in k),
            f"face_offset_range_kappa must be (κ₀, κ₁ [1/m]), got {self.face_offset_range_kappa!r}",
        )
        require_non_negative("face_offset_ratio", self.face_offset_ratio)
        require_non_negative("face_offset_ratio_sigma", self.face_offset_ratio_sigma)
        require_non_negative("face_to_center_m", self.face_to_center_m)
        require_non_negative("face_offset_sigma_m", self.face_offset_sigma_m)
        require_positive("gate_px", self.gate_px)
        require(
            math.isfinite(self.box_width_ratio) and 0.5 <= self.box_width_ratio <= 2.0,
            f"box_width_ratio must be in [0.5, 2] (the detector's half-width over the true one), "
            f"got {self.box_width_ratio!r}",
        )
        require_non_negative("gate_box_factor", self.gate_box_factor)
        require(self.track_max_gap_frames >= 1, "track_max_gap_frames must be ≥ 1")
        require(0.0 < self.crop_max_fill <= 1.0, "crop_max_fill must be in (0, 1]")
        require(
            self.whole_frame_every_n >= 1,
            f"whole_frame_every_n must be ≥ 1, got {self.whole_frame_every_n}",
        )


def robust_depth(
    depth_m: np.ndarray,
    xyxy: tuple[float, float, float, float],
    central_fraction: float = 0.5,
    min_pixels: int = 3,
    band_m: float = 0.15,
) -> tuple[float | None, int]:
    """Median depth of the valid pixels in the central part of a box.

    Args:
        depth_m: (H, W) depth [m], 0 (or non-finite) = no data.
        xyxy: the box in continuous image coordinates [px].
        central_fraction: side share of the box used, centred on its centre.
        min_pixels: fewest valid pixels for an answer.
        band_m: second pass keeps the pixels within ± this of the first median [m].

    Returns:
        ``(depth, n_pixels)``; depth is ``None`` when fewer than ``min_pixels`` are valid.
    """
    h, w = depth_m.shape
    x1, y1, x2, y2 = xyxy
    cx, cy = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
    hw = 0.5 * central_fraction * (x2 - x1)
    hh = 0.5 * central_fraction * (y2 - y1)
    # pixels whose centres (i + 0.5) lie inside the central region; at least the centre pixel
    c0 = max(0, min(w - 1, math.ceil(cx - hw - 0.5)))
    c1 = max(c0 + 1, min(w, math.floor(cx + hw - 0.5) + 1))
    r0 = max(0, min(h - 1, math.ceil(cy - hh - 0.5)))
    r1 = max(r0 + 1, min(h, math.floor(cy + hh - 0.5) + 1))
    patch = np.asarray(depth_m[r0:r1, c0:c1], dtype=np.float64).ravel()
    valid = patch[np.isfinite(patch) & (patch > 0)]
    if valid.size < min_pixels:
        return None, int(valid.size)
    med = float(np.median(valid))
    near = valid[np.abs(valid - med) <= band_m]
    if near.size >= min_pixels:
        med = float(np.median(near))
        return med, int(near.size)
    return med, int(valid.size)


def choose_detection(
    detections: list[Detection],
    predicted_uv: tuple[float, float] | None,
    gate_px: float,
    gate_box_factor: float,
) -> tuple[Detection | None, str | None]:
    """The object among detections: the most confident inside the gate (if predicted).

    Returns:
        ``(detection, None)`` or ``(None, reason)`` with reason ``"no_detection"`` or
        ``"gated_out"``.
    """
    if not detections:
        return None, "no_detection"
    candidates = detections
    if predicted_uv is not None:
        pu, pv = predicted_uv
        candidates = []
        for d in detections:
            u, v = d.center_uv
            size = max(d.size_wh)
            if math.hypot(u - pu, v - pv) <= gate_px + gate_box_factor * size:
                candidates.append(d)
        if not candidates:
            return None, "gated_out"
    return max(candidates, key=lambda d: d.confidence), None


def crop_scale_for(box_side_px: float, crop_hw: tuple[int, int], max_fill: float) -> float:
    """The crop window's size in units of ``crop_hw`` for a box whose larger side is
    ``box_side_px``: 1 while the box is at most ``max_fill`` of the window's smaller side, else
    just large enough that it is (:meth:`YoloLocator.crop_scale`; ``detector eval`` grows its
    crop-mode window by the same rule)."""
    return max(1.0, box_side_px / (max_fill * min(crop_hw)))


class YoloLocator:
    """Frame → :class:`Measurement` with a YOLO detector, the frame's depth and its camera pose.

    Args:
        detector: a :class:`~quadcatch.perception.detector.Detector` (crop mode is used when it
            has ``supports_crop``; its ``detect`` then takes ``roi_center_uv`` and ``roi_scale``
            as :meth:`~quadcatch.perception.detector.OnnxYoloDetector.detect` does).
        sensor: the sensor model whose covariance the measurements carry.
        cfg: :class:`LocatorConfig`.
        predictor: optional trajectory predictor (``.ready``, ``.position(t_s)``) used for the
            crop window and the gate; settable later as the attribute ``predictor``.
        processing_time_s: what the pipeline charges per frame (the benchmark's mean, rounded
            up: :data:`YOLO_PROCESSING_TIME_S`).
    """

    name = "yolo"

    def __init__(
        self,
        detector: Detector,
        sensor: SensorModel,
        cfg: LocatorConfig | None = None,
        predictor: PositionPredictor | None = None,
        processing_time_s: float = YOLO_PROCESSING_TIME_S,
    ) -> None:
        self.detector = detector
        self.sensor = sensor
        self.cfg = cfg if cfg is not None else LocatorConfig()
        self.predictor = predictor
        self.processing_time_s = float(processing_time_s)
        self._track: list[tuple[int, float, float]] = []  # (frame index, u, v) of accepted ones
        self._last_size_px = 0.0  # larger side of the last accepted box
        self.motion = MotionProposer(self.cfg.motion)
        self._searches_since_whole = 0

    def reset(self) -> None:
        """Forget the pixel track and the last frame (a new throw)."""
        self._track.clear()
        self._last_size_px = 0.0
        self.motion.reset()
        self._searches_since_whole = 0

    # --- prediction --------------------------------------------------------------------------
    def predicted_pixel(self, frame: Frame) -> tuple[float, float] | None:
        """Where the object should appear in ``frame`` (continuous pixels), or ``None``."""
        K = frame.intrinsics
        pred = self.predictor
        if pred is not None and bool(getattr(pred, "ready", False)):
            try:
                p_C = np.asarray(pred.position(frame.t_capture_s), dtype=float)
                p_cam = CameraPose.from_T(frame.T_C_cam).to_cam(p_C)
                u, v = project(K, p_cam)
                if K.inside(u, v):
                    return (float(u) + 0.5, float(v) + 0.5)
            except (InvalidMeasurement, ValueError):
                pass
        track = [t for t in self._track if frame.index - t[0] <= self.cfg.track_max_gap_frames]
        if not track:
            return None
        if len(track) == 1:
            return (track[-1][1], track[-1][2])
        (i0, u0, v0), (i1, u1, v1) = track[-2], track[-1]
        k = (frame.index - i1) / max(i1 - i0, 1)
        u, v = u1 + k * (u1 - u0), v1 + k * (v1 - v0)
        if not (0 <= u <= K.width and 0 <= v <= K.height):
            return None
        return (u, v)

    # --- the locator -------------------------------------------------------------------------
    def detect(self, frame: Frame) -> tuple[list[Detection], tuple[float, float] | None, str]:
        """Run the detector on ``frame``: the crop around the predicted pixel first, else a
        search (module docstring, step 1). Returns the detections, the predicted pixel and how
        they were found: ``"crop"``, ``"motion"`` (a moved region), ``"whole"`` (the whole
        frame) or ``"still"`` (nothing moved and no whole-frame search was due: no detector
        run)."""
        if frame.rgb is None:
            raise InputError("the frame has no RGB image to detect in")
        cfg = self.cfg
        pred_uv = self.predicted_pixel(frame)
        crop_hw = getattr(self.detector, "crop_hw", None)
        can_crop = cfg.use_crop and getattr(self.detector, "supports_crop", False)
        use_motion = cfg.motion_search and can_crop
        if use_motion:  # every frame, so that a search can compare it with the one before
            self.motion.observe(frame.rgb, frame.T_C_cam)
        cropper = cast(CroppingDetector, self.detector)  # used only where it can crop
        if pred_uv is not None and can_crop:
            dets = cropper.detect(frame.rgb, roi_center_uv=pred_uv, roi_scale=self.crop_scale())
            if dets:
                return dets, pred_uv, "crop"
        self._searches_since_whole += 1
        proposals = self.motion.proposals() if use_motion else None
        if proposals is not None and self._searches_since_whole < cfg.whole_frame_every_n:
            for p in proposals:
                scale = 1.0
                if crop_hw is not None:  # the window covers the whole moved region
                    scale = max(1.0, p.size_wh[1] / crop_hw[0], p.size_wh[0] / crop_hw[1])
                dets = cropper.detect(frame.rgb, roi_center_uv=p.center_uv, roi_scale=scale)
                if dets:
                    return dets, pred_uv, "motion"
            return [], pred_uv, "motion" if proposals else "still"
        self._searches_since_whole = 0
        return self.detector.detect(frame.rgb), pred_uv, "whole"

    def crop_scale(self) -> float:
        """The crop window's size in units of the detector's ``crop_hw``: 1 (full resolution)
        while the last box's larger side is at most ``crop_max_fill`` of the window's smaller
        side, else grown (and down-scaled to the same input) so that it is — a close object is
        neither cut by the window nor searched at the whole frame's larger input."""
        crop_hw = getattr(self.detector, "crop_hw", None)
        if crop_hw is None:
            return 1.0
        return crop_scale_for(self._last_size_px, crop_hw, self.cfg.crop_max_fill)

    def face_offset(self, det: Detection, depth_m: float, K: Intrinsics) -> tuple[float, float]:
        """Front face → centre offset along the ray and its σ [m] (module docstring, step 5)."""
        cfg = self.cfg
        if cfg.face_offset == "constant":
            return cfg.face_to_center_m, cfg.face_offset_sigma_m
        w_px, h_px = det.size_wh
        size_m = math.sqrt(max(w_px, 0.0) * max(h_px, 0.0)) * depth_m / math.sqrt(K.fx * K.fy)
        kappa = cfg.face_offset_ratio
        if cfg.face_offset == "size-range":
            k0, k1 = cfg.face_offset_range_kappa
            kappa = max(0.0, k0 + k1 * depth_m)
        return kappa * size_m, cfg.face_offset_ratio_sigma * size_m

    def locate(self, frame: Frame) -> Measurement:
        """Locate the object in one frame; rejects (never raises) with a reason."""
        t_start = time.perf_counter()
        cfg = self.cfg
        tc, ta = frame.t_capture_s, frame.t_available_s

        def reject(reason: str) -> Measurement:
            return Measurement.rejected(tc, ta, reason, source=cfg.source)

        if frame.rgb is None:
            return reject("no_rgb")
        if frame.depth_m is None:
            return reject("no_depth_image")
        try:
            dets, pred_uv, how = self.detect(frame)
        except InputError:
            return reject("bad_frame")
        if how == "still":
            return reject("no_motion")
        det, why = choose_detection(dets, pred_uv, cfg.gate_px, cfg.gate_box_factor)
        if det is None:
            return reject(why or "no_detection")
        K: Intrinsics = frame.intrinsics
        depth, n_px = robust_depth(
            frame.depth_m, det.xyxy, cfg.central_fraction, cfg.min_depth_px, cfg.depth_band_m
        )
        if depth is None:
            return reject("no_depth")
        u, v = det.center_uv
        pose = CameraPose.from_T(frame.T_C_cam)
        try:
            p_face = pose.pixel_to_C(K, u - 0.5, v - 0.5, depth)
        except InvalidMeasurement as exc:
            return reject(exc.reason)
        ray = p_face - pose.p_C_cam
        ray /= np.linalg.norm(ray)
        offset_m, offset_sigma_m = self.face_offset(det, depth, K)
        p_C = p_face + offset_m * ray
        cov = self.sensor.covariance_C(p_C, pose, K)
        cov = cov + offset_sigma_m**2 * np.outer(ray, ray)
        self._track.append((frame.index, u, v))
        del self._track[:-2]
        self._last_size_px = float(max(det.size_wh))
        # the width calibrated (LocatorConfig.box_width_ratio)
        half = half_width_from_box(det.xyxy, float(depth), K.fx)
        return Measurement(
            tc,
            ta,
            p_C_m=p_C,
            cov_C_m2=cov,
            source=cfg.source,
            pixel_uv=(u - 0.5, v - 0.5),
            bbox_xyxy=det.xyxy,
            confidence=det.confidence,
            # the silhouette's lateral edges are the front face's: the face depth scales them
            half_width_m=None if half is None else half / cfg.box_width_ratio,
            extra={
                "depth_m": float(depth),
                "face_offset_m": float(offset_m),
                "n_depth_px": float(n_px),
                "n_detections": float(len(dets)),
                "crop": float(how == "crop"),
                "motion": float(how == "motion"),
                "locate_ms": 1000.0 * (time.perf_counter() - t_start),
            },
        )


def default_yolo_locator(
    sensor: SensorModel,
    predictor: PositionPredictor | None = None,
    face_offset: str = "size",
    box_width_ratio: float = 1.0,
) -> YoloLocator:
    """The shipped detector in its shipped configuration behind a :class:`YoloLocator`, with
    the front face → centre model ``face_offset`` (:data:`FACE_OFFSET_MODELS`) and the width
    calibration ``box_width_ratio`` (:class:`LocatorConfig`)."""
    from quadcatch.perception.detector import load_shipped_detector

    cfg = LocatorConfig(face_offset=face_offset, box_width_ratio=box_width_ratio)
    return YoloLocator(load_shipped_detector(), sensor, cfg, predictor=predictor)
