"""The episode video: the external view beside the onboard view, with the latest measurement and
the predicted path drawn in (what ``quadcatch catch --video`` and the demo write).

Each video frame (30 fps of simulated time) renders

* left: the scene's ``external_side`` camera — the robot, the thrower, the object;
* right: the onboard camera (the same MuJoCo camera the pipeline's frames come from);

and draws into both, by projecting points in C through each camera's pose and intrinsics:

* the predicted path from the latest prediction (cyan dots, 10 ms apart, from now on, as the
  Rerun recording draws it: :func:`~quadcatch.catching.recording.predicted_path`),
* the latest catch target (yellow cross) and, once frozen, the closed-feet target (red cross),
* on the onboard view the latest measurement's pixel (green circle; "×" for a rejected one) and
  the detector's box when there is one.

Drawing uses Pillow (a matplotlib dependency); encoding uses the robot's :class:`Mp4Writer`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from quadcatch.catching.pipeline import CatchPipeline
from quadcatch.catching.recording import predicted_path
from quadcatch.geometry import OPTICAL_TO_MUJOCO_CAMERA
from quadcatch.sim.episode import TickObserver
from quadcatch.sim.render import ONBOARD_CAMERA
from quadcatch.sim.thrower import Thrower
from quadcatch.sim.world import World


class EpisodeVideo(TickObserver):
    """Writes the side-by-side video of an episode (see the module docstring).

    Args:
        path: MP4 file.
        width, height: size of each of the two panels [px].
        fps: frames per second of simulated time.
        external_camera: the scene camera of the left panel.
    """

    def __init__(
        self,
        path: str | Path,
        width: int = 640,
        height: int = 480,
        fps: float = 30.0,
        external_camera: str = "external_side",
    ) -> None:
        self.path = Path(path)
        self.width, self.height, self.fps = int(width), int(height), float(fps)
        self.external_camera = external_camera
        self.frames_written = 0
        self._writer: Any = None
        self._renderer: Any = None
        self._K: Any = None

    def on_start(self, world: World, pipeline: CatchPipeline, thrower: Thrower) -> None:
        from quadcatch.sim.video import Mp4Writer, require_headless_gl

        require_headless_gl()
        m = world.model
        self._ext_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, self.external_camera)
        self._onb_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, ONBOARD_CAMERA)
        if self._ext_id < 0 or self._onb_id < 0:
            from quadcatch.errors import ModelError

            raise ModelError(
                f"the world lacks the cameras {self.external_camera!r} / {ONBOARD_CAMERA!r} "
                "needed for the video (a rendered world with the scene)"
            )
        self._renderer = mujoco.Renderer(m, height=self.height, width=self.width)
        self._writer = Mp4Writer(self.path, self.fps)
        self._next_t = float(world.data.time)  # from now (after a stand-up: not from 0)
        self._T_WC = world.catch_frame.T_world_C
        K = pipeline.camera.intrinsics
        self._K = K if (K.width, K.height) == (self.width, self.height) else None

    def on_tick(self, world: World, pipeline: CatchPipeline) -> None:
        d = world.data
        if d.time + 1e-9 < self._next_t or self._renderer is None:
            return
        self._next_t += 1.0 / self.fps
        mujoco.mj_kinematics(world.model, d)
        mujoco.mj_camlight(world.model, d)
        panels = []
        for cam_id, onboard in ((self._ext_id, False), (self._onb_id, True)):
            self._renderer.update_scene(d, camera=cam_id)
            img = self._renderer.render().copy()
            panels.append(self._overlay(img, world, pipeline, cam_id, onboard))
        self._writer.append(np.concatenate(panels, axis=1))
        self.frames_written += 1

    # ------------------------------------------------------------------ drawing
    def _project(self, world: World, cam_id: int, p_C: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) of points in C for a MuJoCo camera (NaN behind the camera)."""
        m, d = world.model, world.data
        P_W = np.atleast_2d(p_C) @ self._T_WC[:3, :3].T + self._T_WC[:3, 3]
        R_W_mj = np.asarray(d.cam_xmat[cam_id]).reshape(3, 3)
        R_W_opt = R_W_mj @ OPTICAL_TO_MUJOCO_CAMERA
        p_opt = (P_W - np.asarray(d.cam_xpos[cam_id])) @ R_W_opt
        if cam_id == self._onb_id and self._K is not None:
            fx, fy, cx, cy = self._K.fx, self._K.fy, self._K.ppx, self._K.ppy
        else:  # a plain MuJoCo camera: square pixels from the vertical field of view
            fy = 0.5 * self.height / math.tan(math.radians(float(m.cam_fovy[cam_id])) / 2.0)
            fx = fy
            cx, cy = (self.width - 1) / 2.0, (self.height - 1) / 2.0
        z = p_opt[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.where(z > 0.05, fx * p_opt[:, 0] / z + cx, np.nan)
            v = np.where(z > 0.05, fy * p_opt[:, 1] / z + cy, np.nan)
        return np.stack([u, v], axis=1)

    def _overlay(
        self, img: np.ndarray, world: World, pipeline: CatchPipeline, cam_id: int, onboard: bool
    ) -> np.ndarray:
        from PIL import Image, ImageDraw

        im = Image.fromarray(img)
        dr = ImageDraw.Draw(im)
        t = float(world.data.time)
        out = pipeline.outcomes[-1] if pipeline.outcomes else None
        if out is not None and out.prediction is not None:
            P = predicted_path(out.prediction, t)  # the recording's path: one definition
            for u, v in self._project(world, cam_id, P):
                if np.isfinite(u) and np.isfinite(v):
                    dr.ellipse([u - 2, v - 2, u + 2, v + 2], fill=(0, 220, 255))
        ctl = pipeline.controller
        if ctl.t_catch_s is not None:
            colour = (255, 40, 40) if ctl.closed else (255, 230, 0)
            ((u, v),) = self._project(world, cam_id, ctl.center_C_m)
            if np.isfinite(u) and np.isfinite(v):
                dr.line([u - 8, v - 8, u + 8, v + 8], fill=colour, width=3)
                dr.line([u - 8, v + 8, u + 8, v - 8], fill=colour, width=3)
        if onboard and out is not None:
            m = out.measurement
            if m.bbox_xyxy is not None:
                dr.rectangle(list(m.bbox_xyxy), outline=(0, 255, 0), width=2)
            if m.pixel_uv is not None:
                u, v = m.pixel_uv
                dr.ellipse([u - 6, v - 6, u + 6, v + 6], outline=(0, 255, 0), width=2)
            label = f"{m.source}: " + ("ok" if m.ok else str(m.reason))
            dr.text((8, self.height - 18), label, fill=(255, 255, 255))
        title = "onboard camera" if onboard else "external view"
        status = "CLOSED" if ctl.closed else "open"
        dr.text((8, 6), f"{title}  t={t:.3f} s  feet {status}", fill=(255, 255, 255))
        return np.asarray(im)

    def close(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
