"""Where a RealSense camera's framesets come from: a live device through ``rs.pipeline``
(:class:`PipelineSource`) or a recording played back in real time, once
(:class:`RecordingSource`: librealsense 2.59 reads ROS1 ``.bag`` and ROS2 ``.db3`` files and
records ``.db3``), behind :class:`FramesetSource`; and the lazy import of ``pyrealsense2``."""

from __future__ import annotations

import contextlib
import importlib
from collections.abc import Callable
from types import ModuleType
from typing import TYPE_CHECKING, Any, Protocol

from quadcatch.errors import HardwareError

if TYPE_CHECKING:
    from quadcatch.hardware.realsense import RealSenseConfig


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
