"""The onboard D455-like RGB-D camera (external views and MP4 writing: :mod:`quadcatch.sim.video`).

:class:`OnboardCamera` implements :class:`quadcatch.perception.frame.Camera` on the simulated
world, so that the pipeline reads it exactly as it would read the RealSense adapter:

* **Mount** — :func:`camera_extra` adds a MuJoCo camera to the trunk at the robot model's
  ``camera_mount`` site, oriented so that in the kneeling keyframe its optical axis looks along C's
  +x, pitched down by the seed paper's θ (``CameraConfig.tilt_deg``; Sec. III-B2). It moves with
  the trunk: a pitching, swaying robot sees a moving world, and ``Frame.T_C_cam`` is the camera's
  actual pose at capture.
* **Intrinsics** — the MuJoCo camera gets the pipeline's :class:`Intrinsics` exactly
  (``resolution``, ``sensor_size``, ``focal_pixel``, ``principal_pixel``; MuJoCo's principal
  offset is measured from the image centre ``((W−1)/2, (H−1)/2)`` in librealsense's pixel-centre
  convention, with the opposite sign). ``tests/sim/test_render.py`` projects the object's true
  centre and finds it ≤ 2 px from the rendered object's pixel centroid.
* **Images** — one lit pass gives RGB (uint8) and the depth buffer, linearised to the optical z
  in metres (MuJoCo 4 renders with a reversed float depth buffer); a second, flat
  "segmentation" pass gives the geom id of every pixel (only when ``segmentation`` is on, or
  for depth without RGB). The true depth then goes through the one sensor model,
  :meth:`quadcatch.perception.sensor_model.SensorModel.corrupt_depth` (with the object mask, for
  its edge dropout); a ``SensorModel(SensorConfig(enabled=False))`` gives the exact depth.
* **Timing** — captures every 1/fps of simulation time (:class:`FrameClock`, on the physics
  step grid); each frame carries ``t_capture_s`` = the world time of the rendered state and
  ``t_available_s = t_capture_s + latency_s``, and :meth:`OnboardCamera.frames_until` releases
  frames only once available. Default latency 80 ms: librealsense's developers measured 60–70 ms
  capture-to-delivery for the D400 depth/IR streams and 100–140 ms for RGB on Windows, less on
  Linux (librealsense issue #1242); the latency tool gives ≈ 90 ms at 424×240 and ≈ 125 ms at
  640×480 at 30 fps on a D415 *including the monitor's display lag* (issue #4955). Depth-to-colour
  alignment adds a few ms on the host. 80 ms is inside all of these.

Render cost (``benchmarks/bench_render.py``, ``docs/world.md``): on Mesa's llvmpipe a
shadow-casting light costs 3–6× an unshadowed frame at any shadow-map size, so the default scene
(:class:`quadcatch.sim.scene.SceneConfig`) casts no shadows and uses no MSAA (aliased edges); the
segmentation pass is a second render, so switch it off where no labels are needed.
"""

from __future__ import annotations

import math
import os
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Final

import mujoco
import numpy as np

from quadcatch.config import require, require_non_negative, require_positive
from quadcatch.conventions import CAMERA_FPS, CAMERA_LATENCY_S, COLOR_HFOV_DEG
from quadcatch.errors import ConfigError, ModelError
from quadcatch.geometry import OPTICAL_TO_MUJOCO_CAMERA
from quadcatch.perception.camera import CameraPose, Intrinsics
from quadcatch.perception.frame import Frame
from quadcatch.perception.sensor_model import SensorModel
from quadcatch.robot.go1_constants import KNEEL_TRUNK_QUAT
from quadcatch.robot.go1_model import CAMERA_MOUNT_SITE
from quadcatch.sim.objects import OBJECT_BODY, OBJECT_GEOM

ONBOARD_CAMERA: Final[str] = "onboard_rgbd"
DEFAULT_LATENCY_S: Final[float] = CAMERA_LATENCY_S


@dataclass(frozen=True)
class CameraConfig:
    """The onboard camera.

    Attributes:
        width: image width [px] (640×480 and 424×240 are the D455 modes used here).
        height: image height [px].
        fps: frame rate in simulation time [1/s] (D455: 30, paper Sec. III-B).
        latency_s: capture → delivery latency [s] (module docstring for the default).
        tilt_deg: θ, the optical axis' pitch below horizontal in the kneeling keyframe [deg].
            The camera sits ≈ 0.69 m above the floor; a throw's track spans from ≈ 24° above the
            horizontal (the apex of a high throw, 1.6 m away) to ≈ 29° below it (the catch point,
            0.3 m away). 640×480 sees ±36.9° vertically: the default 10° keeps both in view
            (+26.9° / −46.9°). 424×240 sees only ±29.5°: use a tilt of 0–3° there.
        hfov_deg: horizontal field of view when ``intrinsics`` is None [deg] (D455 colour: 90°).
        intrinsics: explicit pinhole intrinsics (model ``"none"``); overrides width, height
            and hfov_deg.
        phase_s: time of the first capture [s].
        rgb: render the colour image.
        depth: render the depth image.
        segmentation: deliver the geom-id image (the depth pass renders it anyway).
    """

    width: int = 640
    height: int = 480
    fps: float = CAMERA_FPS
    latency_s: float = DEFAULT_LATENCY_S
    tilt_deg: float = 10.0
    hfov_deg: float = COLOR_HFOV_DEG
    intrinsics: Intrinsics | None = None
    phase_s: float = 0.0
    rgb: bool = True
    depth: bool = True
    segmentation: bool = True

    def __post_init__(self) -> None:
        require(
            self.width > 0 and self.height > 0,
            f"CameraConfig: image size must be > 0, got {self.width}×{self.height}",
        )
        require_positive("CameraConfig.fps", self.fps)
        require_non_negative("CameraConfig.latency_s", self.latency_s)
        require(
            -89.0 < self.tilt_deg < 89.0,
            f"CameraConfig.tilt_deg must be in (−89, 89), got {self.tilt_deg}",
        )
        require(
            0 < self.hfov_deg < 170,
            f"CameraConfig.hfov_deg must be in (0, 170), got {self.hfov_deg}",
        )
        require_non_negative("CameraConfig.phase_s", self.phase_s)
        if self.intrinsics is not None:
            require(
                self.intrinsics.model == "none" or not any(self.intrinsics.coeffs),
                "CameraConfig.intrinsics: MuJoCo renders an ideal pinhole; give distortion model "
                f"'none' (got {self.intrinsics.model!r} with coeffs {self.intrinsics.coeffs})",
            )

    @property
    def K(self) -> Intrinsics:
        """The intrinsics of the delivered images (and of the MuJoCo camera)."""
        if self.intrinsics is not None:
            return self.intrinsics
        return Intrinsics.from_hfov(self.width, self.height, self.hfov_deg)

    @property
    def tilt_rad(self) -> float:
        return math.radians(self.tilt_deg)


def camera_orientation_in_parent(
    tilt_rad: float, parent_quat_wxyz: tuple[float, ...]
) -> np.ndarray:
    """MuJoCo camera quaternion in its parent body for the given tilt in the reference pose.

    In the reference pose (the parent's world orientation ``parent_quat_wxyz``) the optical frame
    equals :meth:`CameraPose.from_tilt` (C and world share their axes up to a translation).
    """
    R_W_opt = CameraPose.from_tilt(tilt_rad).R_C_cam
    R_W_mj = R_W_opt @ OPTICAL_TO_MUJOCO_CAMERA
    R_W_parent = np.empty(9)
    mujoco.mju_quat2Mat(R_W_parent, np.asarray(parent_quat_wxyz, dtype=float))
    R_parent_mj = R_W_parent.reshape(3, 3).T @ R_W_mj
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, R_parent_mj.ravel())
    return q


def camera_extra(
    cfg: CameraConfig | None = None,
    *,
    name: str = ONBOARD_CAMERA,
    mount_site: str = CAMERA_MOUNT_SITE,
    reference_quat_wxyz: tuple[float, ...] = KNEEL_TRUNK_QUAT,
) -> Callable[[mujoco.MjSpec], None]:
    """A world extra that adds the onboard camera at ``mount_site`` (module docstring).

    Args:
        cfg: the camera.
        name: MuJoCo camera name.
        mount_site: the site on the trunk (the robot model's ``camera_mount``).
        reference_quat_wxyz: the mount body's world orientation in which the tilt is defined
            (the kneeling keyframe's trunk quaternion).
    """
    cfg = cfg or CameraConfig()
    K = cfg.K

    def add(spec: mujoco.MjSpec) -> None:
        site = spec.site(mount_site)
        if site is None:
            raise ModelError(
                f"the model has no site {mount_site!r} to mount the onboard camera on; build the "
                "robot with quadcatch.robot.go1_model.build_go1_spec()"
            )
        parent = site.parent
        cam = parent.add_camera(name=name, pos=list(site.pos))
        q_site = np.asarray(site.quat, dtype=float)
        q = camera_orientation_in_parent(cfg.tilt_rad, reference_quat_wxyz)
        if not np.allclose(q_site, (1.0, 0.0, 0.0, 0.0)):
            raise ModelError(f"site {mount_site!r} must be aligned with its body (quat 1 0 0 0)")
        cam.quat = list(q)
        set_intrinsics(cam, K)
        spec.visual.global_.offwidth = max(K.width, int(spec.visual.global_.offwidth))
        spec.visual.global_.offheight = max(K.height, int(spec.visual.global_.offheight))

    return add


def set_intrinsics(cam: mujoco.MjsCamera, K: Intrinsics) -> None:
    """Give a MuJoCo camera exactly the pinhole intrinsics ``K`` (see module docstring)."""
    cam.resolution = [K.width, K.height]
    cam.sensor_size = [K.width * 1e-3, K.height * 1e-3]  # any length unit: 1 mm per pixel
    cam.focal_pixel = [K.fx, K.fy]
    cam.principal_pixel = [(K.width - 1) / 2.0 - K.ppx, (K.height - 1) / 2.0 - K.ppy]


# --------------------------------------------------------------------------------------------
# Rendering
# --------------------------------------------------------------------------------------------
class _Gl:
    """An off-screen OpenGL context + MuJoCo render context for one model."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int):
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ConfigError(
                f"image {width}×{height} exceeds the model's off-screen buffer "
                f"{model.vis.global_.offwidth}×{model.vis.global_.offheight}; add the scene or "
                "camera extra, which enlarge it"
            )
        os.environ.setdefault("MUJOCO_GL", "egl")
        self.model = model
        self.width, self.height = width, height
        self.gl = mujoco.GLContext(width, height)
        self.gl.make_current()
        self.ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self.ctx)
        self.ctx.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self.scene = mujoco.MjvScene(model, maxgeom=2000)
        self.option = mujoco.MjvOption()
        self.option.geomgroup[:] = 1  # the robot's geoms live in group 3 (menagerie convention)
        self.option.sitegroup[:] = 0  # sites are markers, not things a camera sees
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self.cam = mujoco.MjvCamera()
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)
        self._depth = np.empty((height, width), dtype=np.float32)
        self._closed = False

    def update(self, data: mujoco.MjData, cam_id: int) -> None:
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.cam.fixedcamid = cam_id
        mujoco.mjv_updateScene(
            self.model,
            data,
            self.option,
            None,
            self.cam,
            mujoco.mjtCatBit.mjCAT_ALL.value,
            self.scene,
        )

    def rgb_depth(self, want_depth: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """The lit render: RGB uint8, and the linear depth [m] read from the same pass."""
        self.gl.make_current()
        mujoco.mjr_render(self.rect, self.scene, self.ctx)
        mujoco.mjr_readPixels(self._rgb, self._depth if want_depth else None, self.rect, self.ctx)
        rgb = np.flipud(self._rgb).copy()
        if not want_depth:
            return rgb, None
        return rgb, np.flipud(self._linear_depth(self._depth)).copy()

    def seg_depth(self, want_depth: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """The flat segmentation render: geom id per pixel (−1 where no geom), and the linear
        depth [m] of the same pass."""
        self.gl.make_current()
        flags = self.scene.flags
        old = flags.copy()
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 1
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
        try:
            mujoco.mjr_render(self.rect, self.scene, self.ctx)
            mujoco.mjr_readPixels(
                self._rgb, self._depth if want_depth else None, self.rect, self.ctx
            )
        finally:
            np.copyto(flags, old)
        img = self._rgb.astype(np.int32)
        segid = img[..., 0] + (img[..., 1] << 8) + (img[..., 2] << 16)
        n = self.scene.ngeom
        lut = np.full(n + 2, -1, dtype=np.int32)
        for g in self.scene.geoms[:n]:
            if g.segid >= 0 and g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                lut[g.segid + 1] = g.objid
        seg = np.flipud(lut[np.clip(segid, 0, n + 1)]).copy()
        if not want_depth:
            return seg, None
        return seg, np.flipud(self._linear_depth(self._depth)).copy()

    def _linear_depth(self, buf: np.ndarray) -> np.ndarray:
        """Reverse-Z float depth buffer → distance along the optical axis [m] (as MuJoCo's own
        Python renderer converts it)."""
        extent = self.model.stat.extent
        znear = np.float32(self.model.vis.map.znear * extent)
        zfar = np.float32(self.model.vis.map.zfar * extent)
        c = -(zfar + znear) / (zfar - znear)
        d = -(np.float32(2) * zfar * znear) / (zfar - znear)
        c = np.float32(-0.5) * c - np.float32(0.5)
        d = np.float32(-0.5) * d
        return np.asarray(d / (buf.astype(np.float64) + c), dtype=np.float32)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self.gl.make_current()
            self.ctx.free()
        finally:
            self.gl.free()


def _refresh_kinematics(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Positions of bodies/cameras for the *current* ``qpos``/mocap (after ``mj_step`` they are
    one step old). Touches only position-derived fields, which the next step recomputes."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)


class FrameClock:
    """Capture times ``phase + k / fps`` on the physics step grid: frame k is taken at the first
    step whose time is ≥ its nominal time (within half a step)."""

    def __init__(self, fps: float, phase_s: float = 0.0, step_s: float = 0.001):
        require_positive("fps", fps)
        self.period_s = 1.0 / fps
        self.phase_s = phase_s
        self.half_step = 0.5 * step_s
        self.index = 0

    @property
    def next_t_s(self) -> float:
        return self.phase_s + self.index * self.period_s

    def due(self, t_s: float) -> bool:
        return t_s >= self.next_t_s - self.half_step

    def tick(self) -> int:
        """Consume the due capture; returns its frame index."""
        k = self.index
        self.index += 1
        return k

    def reset(self) -> None:
        self.index = 0


class OnboardCamera:
    """The simulated D455 on the trunk (module docstring); implements ``Camera``.

    Args:
        world: the world (``model``, ``data``, ``t_s``, ``T_world_C``) built with
            :func:`camera_extra` among its extras.
        cfg: the camera (must be the one given to :func:`camera_extra`).
        sensor: the one depth sensor model; ``None`` → ``SensorModel()`` (noise on).
        seed: seed or generator for the depth noise.
        name: the MuJoCo camera name.
    """

    def __init__(
        self,
        world: Any,
        cfg: CameraConfig | None = None,
        sensor: SensorModel | None = None,
        seed: int | np.random.Generator = 0,
        name: str = ONBOARD_CAMERA,
    ):
        self.world = world
        self.cfg = cfg or CameraConfig()
        self.sensor = sensor if sensor is not None else SensorModel()
        self.rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        m = world.model
        self.cam_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, name)
        if self.cam_id < 0:
            raise ModelError(
                f"the world has no camera {name!r}; add quadcatch.sim.render.camera_extra(cfg) to "
                "its extras"
            )
        self._K = self.cfg.K
        res = tuple(int(v) for v in m.cam_resolution[self.cam_id])
        if res != (self._K.width, self._K.height):
            raise ConfigError(
                f"camera {name!r} was built for {res[0]}×{res[1]} but the CameraConfig asks for "
                f"{self._K.width}×{self._K.height}; pass the same CameraConfig to camera_extra"
            )
        self.object_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
        self.object_geom_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, OBJECT_GEOM)
        T = np.asarray(world.T_world_C, dtype=float)
        self._R_CW = T[:3, :3].T.copy()
        self._p_WC = T[:3, 3].copy()
        # captures happen between control ticks: the clock's grid is the control period
        tick = float(getattr(getattr(world, "cfg", None), "control_dt_s", m.opt.timestep))
        self.clock = FrameClock(self.cfg.fps, self.cfg.phase_s, tick)
        self._queue: deque[Frame] = deque()
        need_gl = self.cfg.rgb or self.cfg.depth or self.cfg.segmentation
        self._gl = _Gl(m, self._K.width, self._K.height) if need_gl else None

    # --- Camera protocol ---------------------------------------------------------------------
    @property
    def intrinsics(self) -> Intrinsics:
        return self._K

    def frames_until(self, t_s: float) -> list[Frame]:
        out = []
        while self._queue and self._queue[0].t_available_s <= t_s + 1e-12:
            out.append(self._queue.popleft())
        return out

    def close(self) -> None:
        if self._gl is not None:
            self._gl.close()
            self._gl = None

    def reset(self, seed: int | np.random.Generator | None = None) -> None:
        """Start a new episode on the same world without a new GL context (≈ 0.2 s saved):
        frame counter and queue cleared, C re-read from the world, noise re-seeded if given."""
        self.clock.reset()
        self._queue.clear()
        T = np.asarray(self.world.T_world_C, dtype=float)
        self._R_CW = T[:3, :3].T.copy()
        self._p_WC = T[:3, 3].copy()
        if seed is not None:
            self.rng = (
                seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
            )

    # --- capturing ------------------------------------------------------------------------------
    def capture_due(self, t_s: float | None = None) -> bool:
        """Whether a frame should be captured at ``t_s`` (default: the world's time)."""
        return self.clock.due(float(self.world.t_s) if t_s is None else t_s)

    def T_C_cam_now(self) -> np.ndarray:
        """The optical frame's pose in C for the world's current state (after kinematics)."""
        d = self.world.data
        R_W_mj = np.asarray(d.cam_xmat[self.cam_id]).reshape(3, 3)
        T = np.eye(4)
        T[:3, :3] = self._R_CW @ R_W_mj @ OPTICAL_TO_MUJOCO_CAMERA
        T[:3, 3] = self._R_CW @ (np.asarray(d.cam_xpos[self.cam_id]) - self._p_WC)
        return T

    def object_C_now(self) -> np.ndarray | None:
        if self.object_body < 0:
            return None
        p_W = np.asarray(self.world.data.xpos[self.object_body])
        return np.asarray(self._R_CW @ (p_W - self._p_WC))

    def object_silhouette_px_now(self) -> float:
        """Area [px²] of the object's whole silhouette in the image for the world's current state:
        unoccluded and not clipped by the border (0 without an object or when it is not fully in
        front of the camera).

        With :meth:`object_mask` of the frame captured in this state it gives the dataset's
        visible fraction, so that :func:`quadcatch.detector_tools.labels.label_from_mask` labels an
        episode's frames exactly as ``quadcatch dataset make`` labels its own (a sliver of the
        object behind the robot's leg is *ambiguous*, not a box).
        """
        from quadcatch.perception.camera import silhouette_area_px

        _refresh_kinematics(self.world.model, self.world.data)
        box = self._object_in_camera()
        return 0.0 if box is None else silhouette_area_px(*box, self._K)

    def object_box_px_now(self) -> tuple[float, float, float, float] | None:
        """The box [px] around the object's whole silhouette for the world's current state
        (:func:`~quadcatch.perception.camera.silhouette_box_px`: a perfect detector's box;
        ``None`` without an object or when it is not fully in front of the camera). The world's
        kinematics must be current."""
        from quadcatch.perception.camera import silhouette_box_px

        box = self._object_in_camera()
        return None if box is None else silhouette_box_px(*box, self._K)

    def _object_in_camera(
        self,
    ) -> tuple[tuple[float, float, float], np.ndarray, np.ndarray] | None:
        """The object box's full sizes [m], centre [m] and orientation in the camera's optical
        frame now (``None`` without an object)."""
        g = self.object_geom_id
        if g < 0:
            return None
        m, d = self.world.model, self.world.data
        T = self.T_C_cam_now()
        R_cam_C = T[:3, :3].T
        p_C = self._R_CW @ (np.asarray(d.geom_xpos[g]) - self._p_WC)
        p_cam = R_cam_C @ (p_C - T[:3, 3])
        R_cam_obj = R_cam_C @ self._R_CW @ np.asarray(d.geom_xmat[g]).reshape(3, 3)
        sx, sy, sz = (2.0 * float(v) for v in m.geom_size[g])  # a box's half sizes
        return (sx, sy, sz), p_cam, R_cam_obj

    def capture(self) -> Frame:
        """Render the world's current state as the next frame, queue it and return it."""
        m, d = self.world.model, self.world.data
        _refresh_kinematics(m, d)
        t = float(self.world.t_s)
        k = self.clock.tick()
        rgb = seg = depth = depth_true = None
        cfg = self.cfg
        if self._gl is not None:
            self._gl.update(d, self.cam_id)
            if cfg.rgb:
                rgb, depth_true = self._gl.rgb_depth(cfg.depth)
            if cfg.segmentation or (cfg.depth and depth_true is None):
                seg, depth_seg = self._gl.seg_depth(depth_true is None and cfg.depth)
                depth_true = depth_true if depth_true is not None else depth_seg
            if depth_true is not None:
                mask = None
                if seg is not None and self.object_geom_id >= 0:
                    mask = seg == self.object_geom_id
                depth = self.sensor.corrupt_depth(depth_true, self._K, self.rng, mask=mask)
            if not cfg.segmentation:
                seg = None
        frame = Frame(
            index=k,
            t_capture_s=t,
            t_available_s=t + self.cfg.latency_s,
            rgb=rgb,
            depth_m=depth,
            intrinsics=self._K,
            T_C_cam=self.T_C_cam_now(),
            segmentation=seg,
            truth_p_C_m=self.object_C_now(),
            truth_bbox_xyxy=self.object_box_px_now(),
        )
        self._queue.append(frame)
        return frame

    def maybe_capture(self) -> Frame | None:
        """:meth:`capture` if a frame is due at the world's time, else ``None``."""
        return self.capture() if self.capture_due() else None

    def object_mask(self, frame: Frame) -> np.ndarray:
        """(H, W) bool: the pixels where the object is visible in ``frame``."""
        if frame.segmentation is None:
            raise ConfigError("the frame has no segmentation (CameraConfig.segmentation=False)")
        return np.asarray(frame.segmentation == self.object_geom_id)

    def __enter__(self) -> OnboardCamera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --------------------------------------------------------------------------------------------
# Video
# --------------------------------------------------------------------------------------------
def colorize_depth(depth_m: np.ndarray, max_m: float = 6.0) -> np.ndarray:
    """(H, W) depth → (H, W, 3) uint8 (near = warm, far = cold, no data = black)."""
    d = np.asarray(depth_m, dtype=np.float32)
    x = np.clip(d / max_m, 0.0, 1.0)
    r = np.clip(1.5 - np.abs(4 * x - 1), 0, 1)
    g = np.clip(1.5 - np.abs(4 * x - 2), 0, 1)
    b = np.clip(1.5 - np.abs(4 * x - 3), 0, 1)
    img = np.stack([r, g, b], axis=-1)
    img[d <= 0] = 0.0
    return np.asarray(img * 255 + 0.5, dtype=np.uint8)
