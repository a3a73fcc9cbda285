"""A librealsense ``software_device`` shaped like a D455 (a depth and a colour sensor, depth units,
extrinsics): frames pushed into it come out of librealsense's own software sensors as real
framesets and go through the very same processing as a live camera's (alignment, intrinsics,
units, timestamps). The tests feed it rendered simulator frames; with ``record_to`` librealsense's
recorder writes what is pushed to a file."""

from __future__ import annotations

from typing import Any

import numpy as np

from quadcatch.conventions import CAMERA_FPS, DEPTH_QUANTUM_M
from quadcatch.hardware.realsense_sources import import_realsense
from quadcatch.perception.camera import Intrinsics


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
