"""Headless external-view videos: an off-screen MuJoCo renderer and an MP4 writer.

* :class:`ExternalView` renders the world from a named model camera (e.g. the scene's
  ``external_side``) or from a free camera looking at the robot, with MuJoCo's
  :class:`mujoco.Renderer`. Headless machines need ``MUJOCO_GL=egl`` (Mesa/EGL works here) set
  *before* ``mujoco`` is first imported; :func:`require_headless_gl` says so clearly instead of
  failing inside OpenGL.
* :class:`Mp4Writer` encodes RGB frames to H.264 MP4 with imageio-ffmpeg's bundled ffmpeg (a fresh
  machine has no system ffmpeg).
* :class:`VideoRecorder` ties the two to the simulation clock: called after every control tick,
  it renders a frame whenever simulated time passes the next frame time (``fps`` of simulated
  time, so the video plays in real time).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

import mujoco
import numpy as np

from quadcatch.config import require, require_positive
from quadcatch.errors import ConfigError, HardwareError


def require_headless_gl() -> None:
    """Raise :class:`HardwareError` if no OpenGL backend can work: no display and MUJOCO_GL
    unset (MuJoCo would try GLFW and fail)."""
    if (
        os.environ.get("MUJOCO_GL")
        or os.environ.get("DISPLAY")
        or os.environ.get("WAYLAND_DISPLAY")
    ):
        return
    raise HardwareError(
        "no display and MUJOCO_GL is not set: run with MUJOCO_GL=egl (headless Mesa/EGL) or "
        "MUJOCO_GL=osmesa to render videos"
    )


@dataclass(frozen=True)
class ExternalViewConfig:
    """An external (not onboard) view for videos.

    Attributes:
        width: image width [px].
        height: image height [px].
        fps: frames per second of simulated time.
        camera: name of a camera in the model to render from; None = the free camera below.
        lookat_world_m: free camera target point in the world [m].
        distance_m: free camera distance from the target [m].
        azimuth_deg: free camera azimuth [deg] (MuJoCo convention, about world z).
        elevation_deg: free camera elevation [deg] (negative looks down).
    """

    width: int = 640
    height: int = 480
    fps: float = 30.0
    camera: str | None = None
    lookat_world_m: tuple[float, float, float] = (0.15, 0.0, 0.35)
    distance_m: float = 1.7
    azimuth_deg: float = 50.0
    elevation_deg: float = -12.0

    def __post_init__(self) -> None:
        require(self.width > 0 and self.height > 0, "ExternalViewConfig width/height must be > 0")
        require_positive("ExternalViewConfig.fps", self.fps)
        require_positive("ExternalViewConfig.distance_m", self.distance_m)


class ExternalView:
    """Off-screen renderer of the whole scene from an external viewpoint."""

    def __init__(self, model: mujoco.MjModel, cfg: ExternalViewConfig | None = None):
        require_headless_gl()
        self.cfg = cfg or ExternalViewConfig()
        off_w, off_h = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
        if self.cfg.width > off_w or self.cfg.height > off_h:
            raise ConfigError(
                f"video size {self.cfg.width}×{self.cfg.height} exceeds the model's off-screen "
                f"buffer {off_w}×{off_h}; lower it or raise spec.visual.global_.offwidth/offheight"
            )
        self._renderer = mujoco.Renderer(model, height=self.cfg.height, width=self.cfg.width)
        self._camera: int | mujoco.MjvCamera
        if self.cfg.camera is not None:
            cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, self.cfg.camera)
            if cam_id < 0:
                names = [model.camera(i).name for i in range(model.ncam)]
                raise ConfigError(
                    f"no camera {self.cfg.camera!r} in the model; cameras: {names or 'none'}"
                )
            self._camera = cam_id
        else:
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.lookat[:] = self.cfg.lookat_world_m
            cam.distance = self.cfg.distance_m
            cam.azimuth = self.cfg.azimuth_deg
            cam.elevation = self.cfg.elevation_deg
            self._camera = cam

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """The current scene as RGB uint8 (height, width, 3)."""
        self._renderer.update_scene(data, camera=self._camera)
        return self._renderer.render()

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self) -> ExternalView:
        return self

    def __exit__(
        self, et: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class Mp4Writer:
    """H.264 MP4 writer over imageio-ffmpeg (frames: RGB uint8, all the same size).

    Args:
        path: output file (parent folders are created).
        fps: playback frame rate.
        quality: imageio-ffmpeg quality 0–10 (10 best).
    """

    def __init__(self, path: str | Path, fps: float, quality: float = 7.0):
        import imageio.v2 as imageio

        require_positive("Mp4Writer.fps", fps)
        self.path = Path(path)
        if self.path.suffix.lower() != ".mp4":
            raise ConfigError(f"video file must end in .mp4, got {self.path}")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = imageio.get_writer(
            str(self.path), fps=fps, codec="libx264", quality=quality, macro_block_size=8
        )
        self.frames_written = 0

    def append(self, frame: np.ndarray) -> None:
        if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(f"frames must be RGB uint8 (H, W, 3), got {frame.dtype} {frame.shape}")
        self._writer.append_data(frame)
        self.frames_written += 1

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> Mp4Writer:
        return self

    def __exit__(
        self, et: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class VideoRecorder:
    """Renders a frame every 1/fps of simulated time; use as an ``on_tick(world)`` callback.

    Args:
        model: the compiled model.
        path: MP4 file.
        cfg: the view.
    """

    def __init__(
        self, model: mujoco.MjModel, path: str | Path, cfg: ExternalViewConfig | None = None
    ):
        self.view = ExternalView(model, cfg)
        self.writer = Mp4Writer(path, self.view.cfg.fps)
        self._period = 1.0 / self.view.cfg.fps
        self._next_t = 0.0

    def __call__(self, world: object) -> None:
        data: mujoco.MjData = world.data  # type: ignore[attr-defined]
        if data.time + 1e-12 >= self._next_t:
            self.writer.append(self.view.render(data))
            self._next_t += self._period

    def close(self) -> None:
        self.view.close()
        self.writer.close()
