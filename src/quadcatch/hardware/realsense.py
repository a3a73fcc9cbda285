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

:class:`SoftwareD455` is a librealsense ``software_device`` shaped like a D455 (a depth and a
colour sensor, depth units, extrinsics): frames pushed into it come out of librealsense's own
software sensors as real framesets and go through the very same processing (alignment,
intrinsics, units, timestamps). The tests feed it rendered simulator frames; with ``record_to``
librealsense's recorder writes what is pushed to a file.

:class:`RecordingSource` plays a RealSense recording (``rs.config.enable_device_from_file``, in
real time, once) through the same processing: its frames keep their recorded hardware
timestamps (mapped to the episode clock as a live camera's), its recorded intrinsics and depth
units. librealsense 2.59 reads ROS1 ``.bag`` files (the RealSense Viewer's and older SDKs'
recordings) and ROS2 ``.db3`` files, and records only ``.db3``.
"""

from __future__ import annotations

import contextlib
import importlib
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, Protocol

import numpy as np

from quadcatch.config import require, require_positive
from quadcatch.conventions import CAMERA_FPS, DEPTH_QUANTUM_M
from quadcatch.errors import HardwareError
from quadcatch.hardware.clock import ClockMapper, ClockMapperConfig, EpisodeClock
from quadcatch.perception.camera import CameraPose, Intrinsics
from quadcatch.perception.frame import Frame

log = logging.getLogger(__name__)

INSTALL_HINT = (
    "pyrealsense2 is not importable; install it with `pip install 'quadcatch[realsense]'` "
    "(wheels exist for x86-64 Linux/Windows; on the Jetson/ARM build librealsense with "
    "-DBUILD_PYTHON_BINDINGS=ON). On Linux the camera also needs libusb-1.0 and Intel's udev rules."
)


def import_realsense() -> ModuleType:
    """Import ``pyrealsense2`` or raise :class:`HardwareError` saying how to install it."""
    try:
        return importlib.import_module("pyrealsense2")
    except ImportError as exc:
        raise HardwareError(f"{INSTALL_HINT} (import error: {exc})") from None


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


class FramesetSource(Protocol):
    """Where framesets come from: a real device's pipeline or a :class:`SoftwareD455`."""

    @property
    def depth_scale_m(self) -> float:
        """The depth sensor's depth unit [m]."""
        ...

    def poll(self) -> list[Any]:
        """Every frameset available now, oldest first, without blocking."""
        ...

    @property
    def ended(self) -> bool:
        """No frameset will come any more (a recording played to its end; never for a live
        camera or a :class:`SoftwareD455`)."""
        ...

    def stop(self) -> None: ...


class PipelineSource:
    """A D455 through ``rs.pipeline`` (the hardware path)."""

    def __init__(self, cfg: RealSenseConfig) -> None:
        rs = import_realsense()
        conf = rs.config()
        if cfg.serial:
            conf.enable_device(cfg.serial)
        dw, dh = cfg.depth_size
        conf.enable_stream(rs.stream.depth, dw, dh, rs.format.z16, cfg.fps)
        conf.enable_stream(rs.stream.color, cfg.width, cfg.height, rs.format.rgb8, cfg.fps)
        dev = self._start(
            rs,
            conf,
            lambda exc: (
                f"could not start the RealSense streams (colour {cfg.width}×{cfg.height}, "
                f"depth {dw}×{dh}, {cfg.fps} fps): {exc}. Is a D455 connected over USB 3 "
                "(`rs-enumerate-devices`), and is the profile one it supports?"
            ),
        )
        for sensor in dev.query_sensors():
            # Raw hardware timestamps: quadcatch maps them itself (ClockMapper).
            if sensor.supports(rs.option.global_time_enabled):
                sensor.set_option(rs.option.global_time_enabled, 0.0)

    def _start(self, rs: ModuleType, conf: Any, failed: Callable[[RuntimeError], str]) -> Any:
        """Start the pipeline on ``conf``; its device (``failed`` words the HardwareError)."""
        self._rs = rs
        self._pipe = rs.pipeline()
        try:
            self._profile = self._pipe.start(conf)
        except RuntimeError as exc:
            raise HardwareError(failed(exc)) from None
        dev = self._profile.get_device()
        self._depth_scale = float(dev.first_depth_sensor().get_depth_scale())
        return dev

    @property
    def depth_scale_m(self) -> float:
        return self._depth_scale

    @property
    def ended(self) -> bool:
        return False

    def poll(self) -> list[Any]:
        out: list[Any] = []
        while True:
            fs = self._pipe.poll_for_frames()
            if not fs:
                return out
            out.append(fs)

    def stop(self) -> None:
        self._pipe.stop()


#: the files ``RecordingSource`` plays (``quadcatch run --camera bag:FILE``)
RECORDING_SUFFIXES: tuple[str, ...] = (".bag", ".db3")


class RecordingSource(PipelineSource):
    """A RealSense recording played back in real time, once (a :class:`FramesetSource`).

    Args:
        path: a ``.bag`` (ROS1) or ``.db3`` (ROS2) file recorded with colour and depth.

    Raises:
        HardwareError: librealsense cannot open or play it (the reason it gives is named).
    """

    def __init__(self, path: str) -> None:
        rs = import_realsense()
        self.path = str(path)
        conf = rs.config()
        conf.enable_device_from_file(self.path, repeat_playback=False)
        conf.enable_stream(rs.stream.depth)
        conf.enable_stream(rs.stream.color)
        dev = self._start(
            rs,
            conf,
            lambda exc: (
                f"could not play the RealSense recording {self.path}: {exc}. It needs a "
                "colour and a depth stream (record with the RealSense Viewer or rs.recorder)"
            ),
        )
        self._playback = dev.as_playback()
        self._playback.set_real_time(True)
        self._playback.pause()  # until the first poll: no frame is lost while the camera sets up
        self._resumed = False
        color = self._profile.get_stream(rs.stream.color).as_video_stream_profile()
        self.size = (int(color.width()), int(color.height()))
        self._ended = False
        self._played = False  # the status reads "stopped" before the first frame, too

    @property
    def ended(self) -> bool:
        """The recording has played to its end (and every frameset was polled)."""
        return self._ended

    def poll(self) -> list[Any]:
        if not self._resumed:
            self._playback.resume()
            self._resumed = True
        out = super().poll()
        self._played = self._played or bool(out)
        stopped = self._playback.current_status() == self._rs.playback_status.stopped
        if not out and self._played and stopped:
            self._ended = True
        return out

    def stop(self) -> None:
        with contextlib.suppress(RuntimeError):  # already stopped at the end of the file
            super().stop()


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


class SoftwareD455:
    """A librealsense ``software_device`` shaped like a D455, fed frame by frame.

    Args:
        color_K: colour intrinsics.
        depth_K: depth intrinsics (``None`` = the colour ones: depth already in colour pixels,
            which is what the simulator renders).
        depth_to_color_m: translation from the depth to the colour optical frame [m] (a D455's
            extrinsics: the colour imager sits beside the left IR imager); rotation identity.
        depth_units_m: the depth unit of the z16 data (1 mm, the D455 default).
        fps: stream rate announced to librealsense.
        record_to: also record every pushed frame to this ``.db3`` file (librealsense's
            ``rs.recorder``; the file is complete after :meth:`stop`).
    """

    def __init__(
        self,
        color_K: Intrinsics,
        depth_K: Intrinsics | None = None,
        *,
        depth_to_color_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
        depth_units_m: float = DEPTH_QUANTUM_M,
        fps: int = int(CAMERA_FPS),
        record_to: str | None = None,
    ) -> None:
        rs = import_realsense()
        self._rs = rs
        self.color_K = color_K
        self.depth_K = depth_K if depth_K is not None else color_K
        self._units = float(depth_units_m)
        dev = rs.software_device()
        self._dev = dev
        self._depth_sensor = dev.add_sensor("Stereo Module")
        self._color_sensor = dev.add_sensor("RGB Camera")
        self._depth_sensor.add_read_only_option(rs.option.depth_units, self._units)
        self._depth_profile = self._add_stream(
            self._depth_sensor, rs.stream.depth, rs.format.z16, 2, self.depth_K, 0, fps
        )
        self._color_profile = self._add_stream(
            self._color_sensor, rs.stream.color, rs.format.rgb8, 3, color_K, 1, fps
        )
        ext = rs.extrinsics()
        ext.rotation = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        ext.translation = [float(v) for v in depth_to_color_m]
        self._depth_profile.register_extrinsics_to(self._color_profile, ext)
        # Each sensor delivers into its own queue; push() pairs the two frames into one frameset
        # with a processing block (librealsense's syncer pairs by timestamp with a 1/fps
        # tolerance, which 1 ms-grid sim timestamps (33 or 34 ms apart) sometimes miss).
        self._depth_q = rs.frame_queue(4, True)
        self._color_q = rs.frame_queue(4, True)
        self._pair: list[Any] = []
        self._composer = rs.processing_block(self._compose)
        self._out_q = rs.frame_queue(64, True)
        self._composer.start(self._out_q)
        self._ready: list[Any] = []
        dev.register_info(rs.camera_info.name, "quadcatch SoftwareD455")
        dev.register_info(rs.camera_info.serial_number, "0")
        self._recorder: Any = None
        depth_s, color_s = self._depth_sensor, self._color_sensor
        if record_to is not None:
            self._recorder = rs.recorder(str(record_to), dev)
            depth_s, color_s = self._recorder.query_sensors()  # the same two, recorded
        self._streaming: tuple[Any, ...] = (depth_s, color_s)
        depth_s.open(self._depth_profile)
        color_s.open(self._color_profile)
        depth_s.start(self._depth_q)
        color_s.start(self._color_q)
        self._keep: list[np.ndarray] = []  # librealsense reads the pixels after push returns

    def _add_stream(
        self, sensor: Any, stream: Any, fmt: Any, bpp: int, K: Intrinsics, uid: int, fps: int
    ) -> Any:
        rs = self._rs
        intr = rs.intrinsics()
        intr.width, intr.height = K.width, K.height
        intr.fx, intr.fy, intr.ppx, intr.ppy = K.fx, K.fy, K.ppx, K.ppy
        intr.model = getattr(rs.distortion, K.model)
        intr.coeffs = list(K.coeffs)
        vs = rs.video_stream()
        vs.type, vs.index, vs.uid = stream, 0, uid
        vs.width, vs.height, vs.fps, vs.bpp, vs.fmt = K.width, K.height, fps, bpp, fmt
        vs.intrinsics = intr
        return sensor.add_video_stream(vs).as_video_stream_profile()

    def _compose(self, _frame: Any, source: Any) -> None:
        source.frame_ready(source.allocate_composite_frame(self._pair))

    @property
    def depth_scale_m(self) -> float:
        return float(self._depth_sensor.as_depth_sensor().get_depth_scale())

    def push(
        self, frame_number: int, timestamp_ms: float, rgb: np.ndarray, depth_m: np.ndarray
    ) -> None:
        """Feed one colour + depth pair, as the device would produce it (``hardware_clock``).

        ``depth_m`` [m] is quantised to the depth unit (z16, 0 = no data).
        """
        rs = self._rs
        K, Kd = self.color_K, self.depth_K
        if rgb.shape != (K.height, K.width, 3) or rgb.dtype != np.uint8:
            raise ValueError(
                f"rgb must be uint8 ({K.height}, {K.width}, 3), got {rgb.dtype} {rgb.shape}"
            )
        if depth_m.shape != (Kd.height, Kd.width):
            raise ValueError(f"depth must be ({Kd.height}, {Kd.width}), got {depth_m.shape}")
        z16 = np.clip(np.rint(np.nan_to_num(depth_m) / self._units), 0, 65535).astype(np.uint16)
        rgb_c = np.ascontiguousarray(rgb)
        self._keep = [z16, rgb_c]
        for sensor, profile, pixels, bpp, width in (
            (self._depth_sensor, self._depth_profile, z16, 2, Kd.width),
            (self._color_sensor, self._color_profile, rgb_c, 3, K.width),
        ):
            f = rs.software_video_frame()
            f.pixels = pixels
            f.bpp = bpp
            f.stride = width * bpp
            f.timestamp = float(timestamp_ms)
            f.domain = rs.timestamp_domain.hardware_clock
            f.frame_number = int(frame_number)
            f.profile = profile
            if bpp == 2:
                f.depth_units = self._units
            sensor.on_video_frame(f)
        depth = self._depth_q.wait_for_frame(1000)
        color = self._color_q.wait_for_frame(1000)
        self._pair = [depth, color]
        self._composer.invoke(depth)
        self._ready.append(self._out_q.wait_for_frame(1000).as_frameset())
        self._pair = []

    def poll(self) -> list[Any]:
        out, self._ready = self._ready, []
        return out

    @property
    def ended(self) -> bool:
        return False  # fed for as long as frames are pushed

    def stop(self) -> None:
        for s in self._streaming:
            s.stop()
            s.close()
        self._streaming = ()
        self._recorder = None  # librealsense finishes the file when the recorder goes
