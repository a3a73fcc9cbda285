"""An Intel RealSense D455 behind the :class:`~quadcatch.perception.frame.Camera` protocol.

The paper's camera (Sec. III-B): colour + depth at 30 fps. What this adapter does with
librealsense (``pyrealsense2``, imported only when a camera is opened):

* **Streams**: colour ``rgb8`` and depth ``z16`` at the chosen resolution and 30 fps.
* **Alignment**: every frameset goes through ``rs.align(rs.stream.color)``; the intrinsics the
  pipeline gets are the *colour* stream's, read from the aligned frames' profile (depth shares
  them after alignment) — using the depth intrinsics with aligned depth is the classic mistake
  (librealsense issues #2445, #3735, ...).
* **Depth units** from the device: each depth frame's ``get_units()`` (the depth sensor's
  ``depth_units`` option, 1 mm on a D455 by default) converts z16 to metres; 0 stays "no data".
* **Time**: the colour frame's hardware timestamp (ms, ``hardware_clock`` domain, or whatever
  the device reports) is mapped to the episode clock by a
  :class:`~quadcatch.hardware.clock.ClockMapper` (minimum-delay offset estimation);
  ``t_available_s`` is when the frameset reached us.
* **Pairing**: a frameset whose depth is more than half a frame period from its colour (a
  syncer's partial pairing, seen in recordings) is skipped and counted as incomplete.
* **Health**: frame-number gaps are counted as dropped frames and keep their gap in
  :attr:`Frame.index`; a stream that delivers nothing for ``stall_timeout_s`` is reported as
  stalled (log + :meth:`RealSenseCamera.health`), and after ``stall_error_s`` raises
  :class:`~quadcatch.errors.HardwareError`.
* **Pose**: the mount in C from a calibration file
  (:class:`~quadcatch.hardware.calibration.CameraMount`), or a callable giving ``T_C_cam`` at a
  capture time (the trunk's estimated pose × the mount).

:class:`~quadcatch.hardware.software_d455.SoftwareD455` is a librealsense ``software_device``
shaped like a D455: frames pushed into it go through the very same processing (the tests feed it
rendered simulator frames).

:class:`~quadcatch.hardware.realsense_sources.RecordingSource` plays a RealSense recording
(``rs.config.enable_device_from_file``, in real time, once) through the same processing: its
frames keep their recorded hardware timestamps (mapped to the episode clock as a live camera's),
its recorded intrinsics and depth units.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from quadcatch.config import require, require_positive
from quadcatch.conventions import CAMERA_FPS
from quadcatch.errors import HardwareError
from quadcatch.hardware.clock import ClockMapper, ClockMapperConfig, EpisodeClock
from quadcatch.hardware.realsense_sources import FramesetSource, PipelineSource, import_realsense
from quadcatch.perception.camera import CameraPose, Intrinsics
from quadcatch.perception.frame import Frame

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RealSenseConfig:
    """The D455 profile.

    Attributes:
        width, height: colour resolution [px]; depth is aligned to it.
        depth_width, depth_height: depth resolution [px] (``None`` = the colour one).
        fps: frame rate of both streams (30, paper Sec. III-B).
        serial: a camera's serial number, when several are attached.
        clock: how device timestamps are mapped to the episode clock.
        stall_timeout_s: no frame for this long → the stream is reported stalled [s].
        stall_error_s: no frame for this long → :class:`HardwareError` [s]; ``None`` = never.
        startup_timeout_s: allowance for the first frame after start [s].
        align: ``"auto"`` runs ``rs.align`` unless depth already has the colour geometry (same
            intrinsics, identity extrinsics — recorded or simulated streams; alignment is then
            the identity, and librealsense's resampling would only add boundary artefacts);
            ``"always"`` runs it on every frameset.
    """

    width: int = 848
    height: int = 480
    depth_width: int | None = None
    depth_height: int | None = None
    fps: int = int(CAMERA_FPS)
    serial: str | None = None
    clock: ClockMapperConfig = field(default_factory=ClockMapperConfig)
    stall_timeout_s: float = 0.25
    stall_error_s: float | None = 2.0
    startup_timeout_s: float = 5.0
    align: str = "auto"

    def __post_init__(self) -> None:
        require(
            self.align in ("auto", "always"),
            f"align must be 'auto' or 'always', got {self.align!r}",
        )
        for name in ("width", "height", "fps"):
            v = getattr(self, name)
            require(
                isinstance(v, int) and v > 0,
                f"RealSenseConfig.{name} must be a positive integer, got {v!r}",
            )
        require(
            (self.depth_width is None) == (self.depth_height is None),
            "give both depth_width and depth_height, or neither",
        )
        require_positive("stall_timeout_s", self.stall_timeout_s)
        if self.stall_error_s is not None:
            require(
                self.stall_error_s >= self.stall_timeout_s,
                f"stall_error_s ({self.stall_error_s}) must be ≥ stall_timeout_s "
                f"({self.stall_timeout_s})",
            )
        require_positive("startup_timeout_s", self.startup_timeout_s)

    @property
    def depth_size(self) -> tuple[int, int]:
        if self.depth_width is None or self.depth_height is None:
            return self.width, self.height
        return self.depth_width, self.depth_height


@dataclass(frozen=True)
class CameraHealth:
    """What the stream did so far.

    Attributes:
        frames: framesets delivered as frames.
        dropped: frames missing from the frame-number sequence.
        incomplete: framesets without colour or depth (skipped).
        stalls: times the stream stopped for longer than ``stall_timeout_s``.
        stalled: the stream is stalled now.
        longest_gap_s: longest time between two delivered frames [s].
        timestamp_domain: the device's timestamp domain (``hardware_clock`` expected).
        depth_units_m: the depth unit the frames carry [m].
    """

    frames: int
    dropped: int
    incomplete: int
    stalls: int
    stalled: bool
    longest_gap_s: float
    timestamp_domain: str | None
    depth_units_m: float | None


class RealSenseCamera:
    """A D455 as a :class:`~quadcatch.perception.frame.Camera`.

    Args:
        cfg: the stream profile and timing settings.
        mount: the camera's pose in C (a :class:`CameraPose`, or anything with ``.pose()``
            such as :class:`~quadcatch.hardware.calibration.CameraMount`).
        clock: the episode clock [s] (shared with the robot); a fresh one when None.
        source: where framesets come from; the real device (:class:`PipelineSource`) when None.
        pose_at: optional ``t_capture_s → T_C_cam (4×4)`` (e.g. IMU-corrected); overrides mount.
    """

    def __init__(
        self,
        cfg: RealSenseConfig | None = None,
        mount: Any = None,
        *,
        clock: Callable[[], float] | None = None,
        source: FramesetSource | None = None,
        pose_at: Callable[[float], np.ndarray] | None = None,
    ) -> None:
        self.cfg = cfg if cfg is not None else RealSenseConfig()
        if mount is None:
            raise HardwareError(
                "RealSenseCamera needs the camera's mounting pose in C: pass a CameraPose or a "
                "CameraMount (quadcatch run --calibration FILE); see docs/hardware.md"
            )
        pose = mount if isinstance(mount, CameraPose) else mount.pose()
        self._T_C_cam = pose.T
        self._pose_at = pose_at
        self._clock: Callable[[], float] = clock if clock is not None else EpisodeClock()
        self._rs = import_realsense()
        self._source: FramesetSource = source if source is not None else PipelineSource(self.cfg)
        self._align = self._rs.align(self._rs.stream.color)
        self._needs_align: bool | None = None if self.cfg.align == "auto" else True
        self.mapper = ClockMapper(self.cfg.clock)
        self._intrinsics: Intrinsics | None = None
        self._pending: list[Frame] = []
        self._first_number: int | None = None
        self._last_number: int | None = None
        self._t_start = float(self._clock())
        self._last_arrival: float | None = None
        self._stalled = False
        self._frames = 0
        self._dropped = 0
        self._incomplete = 0
        self._stalls = 0
        self._longest_gap = 0.0
        self._domain: str | None = None
        self._units: float | None = None
        self._closed = False

    # -- Camera protocol ----------------------------------------------------------------------
    @property
    def intrinsics(self) -> Intrinsics:
        """Colour intrinsics after alignment (known once the first frame arrived)."""
        if self._intrinsics is None:
            self._ingest()
        if self._intrinsics is None:
            raise HardwareError("no frame from the RealSense yet, so its intrinsics are unknown")
        return self._intrinsics

    def frames_until(self, t_s: float) -> list[Frame]:
        """Frames delivered by ``t_s`` (episode clock) since the previous call, oldest first."""
        self._ingest()
        out = [f for f in self._pending if f.t_available_s <= t_s]
        self._pending = [f for f in self._pending if f.t_available_s > t_s]
        return out

    def close(self) -> None:
        if not self._closed:
            self._source.stop()
            self._closed = True

    @property
    def ended(self) -> bool:
        """A recording (:class:`RecordingSource`) has played to its end; a live camera never
        ends."""
        return self._source.ended and not self._pending

    # -- extras -------------------------------------------------------------------------------
    def health(self) -> CameraHealth:
        return CameraHealth(
            self._frames,
            self._dropped,
            self._incomplete,
            self._stalls,
            self._stalled,
            self._longest_gap,
            self._domain,
            self._units,
        )

    @property
    def depth_scale_m(self) -> float:
        """The device's depth unit [m]."""
        return self._source.depth_scale_m

    def _ingest(self) -> None:
        framesets = self._source.poll()
        now = float(self._clock())
        for fs in framesets:
            frame = self._convert(fs, now)
            if frame is not None:
                self._pending.append(frame)
        self._watch_stall(now)

    def _watch_stall(self, now: float) -> None:
        if self._source.ended:
            return  # the end of a recording is no stall
        if self._last_arrival is None:
            silent = now - self._t_start
            limit_report = self.cfg.startup_timeout_s
            limit_error = self.cfg.startup_timeout_s + (self.cfg.stall_error_s or math.inf)
        else:
            silent = now - self._last_arrival
            limit_report = self.cfg.stall_timeout_s
            limit_error = self.cfg.stall_error_s if self.cfg.stall_error_s is not None else math.inf
        if silent > limit_report and not self._stalled:
            self._stalled = True
            self._stalls += 1
            log.warning("RealSense stream stalled: no frame for %.0f ms", silent * 1e3)
        if silent > limit_error:
            raise HardwareError(
                f"RealSense stream stalled: no frame for {silent:.2f} s (limit "
                f"{limit_error:.2f} s); check the USB 3 cable/port and `dmesg`"
            )

    def _convert(self, fs: Any, arrival_s: float) -> Frame | None:
        fs = fs.as_frameset() if hasattr(fs, "as_frameset") else fs
        color = fs.get_color_frame()
        depth = fs.get_depth_frame()
        if not color or not depth:
            self._incomplete += 1
            return None
        if self._needs_align is None:
            self._needs_align = not _same_geometry(depth.get_profile(), color.get_profile())
            if not self._needs_align:
                log.info("depth already has the colour geometry: alignment is the identity")
        if self._needs_align:
            aligned = self._align.process(fs)
            color = aligned.get_color_frame()
            depth = aligned.get_depth_frame()
        number = int(color.get_frame_number())
        if abs(float(depth.get_timestamp()) - float(color.get_timestamp())) > 500.0 / self.cfg.fps:
            self._incomplete += 1  # depth of another frame (a syncer's partial pairing)
            return None
        if self._last_number is not None and number <= self._last_number:
            self._incomplete += 1  # a repeated or out-of-order frameset
            return None
        if self._last_number is not None and number > self._last_number + 1:
            gap = number - self._last_number - 1
            self._dropped += gap
            log.warning("RealSense dropped %d frame(s) before frame %d", gap, number)
        if self._first_number is None:
            self._first_number = number
        self._last_number = number

        if self._intrinsics is None:
            vsp = color.get_profile().as_video_stream_profile()
            self._intrinsics = Intrinsics.from_rs(vsp.get_intrinsics())
        K = self._intrinsics
        rgb = np.asanyarray(color.get_data())
        fmt = color.get_profile().format()
        if fmt == self._rs.format.bgr8:  # the RealSense Viewer records bgr8 by default
            rgb = rgb[..., ::-1]
        elif fmt != self._rs.format.rgb8:
            raise HardwareError(f"colour stream format {fmt}: quadcatch reads rgb8 or bgr8")
        if rgb.shape != (K.height, K.width, 3):
            raise HardwareError(
                f"colour frame has shape {rgb.shape}, expected ({K.height}, {K.width}, 3) rgb8"
            )
        raw = np.asanyarray(depth.get_data())
        if raw.shape != (K.height, K.width):
            raise HardwareError(
                f"aligned depth has shape {raw.shape}, expected the colour size "
                f"({K.height}, {K.width})"
            )
        units = float(depth.as_depth_frame().get_units())
        if not (units > 0 and math.isfinite(units)):
            units = self._source.depth_scale_m
        self._units = units
        depth_m = raw.astype(np.float32) * np.float32(units)

        ts_ms = float(color.get_timestamp())
        self._domain = str(color.get_frame_timestamp_domain()).split(".")[-1]
        self.mapper.observe(ts_ms, arrival_s)
        t_capture = min(self.mapper.to_episode_s(ts_ms), arrival_s)
        if self._last_arrival is not None:
            self._longest_gap = max(self._longest_gap, arrival_s - self._last_arrival)
        self._last_arrival = arrival_s
        self._stalled = False
        self._frames += 1
        T = self._pose_at(t_capture) if self._pose_at is not None else self._T_C_cam
        return Frame(
            index=number - self._first_number,
            t_capture_s=t_capture,
            t_available_s=arrival_s,
            rgb=np.array(rgb, dtype=np.uint8, copy=True),
            depth_m=depth_m,
            intrinsics=K,
            T_C_cam=np.array(T, dtype=float),
        )


def _same_geometry(depth_profile: Any, color_profile: Any) -> bool:
    """Depth is already in colour pixels: same intrinsics and an identity depth → colour pose."""
    di = depth_profile.as_video_stream_profile().get_intrinsics()
    ci = color_profile.as_video_stream_profile().get_intrinsics()
    same_K = Intrinsics.from_rs(di) == Intrinsics.from_rs(ci)
    try:
        ext = depth_profile.get_extrinsics_to(color_profile)
    except RuntimeError:
        return False
    identity = np.allclose(np.asarray(ext.rotation), np.eye(3).ravel(), atol=1e-9) and np.allclose(
        np.asarray(ext.translation), 0.0, atol=1e-9
    )
    return bool(same_K and identity)
