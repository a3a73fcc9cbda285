"""The main job, ``quadcatch demo``: one full simulated episode — stand up, throw, catch with the
GMM method and the YOLO detector — with a video and a prediction plot.

1. **Parts.** The shipped stand-up artifact, reach GMM and ONNX detector must all exist; a
   missing one raises :class:`~quadcatch.errors.ArtifactError` naming the command that makes it.
   Nothing falls back silently (no oracle instead of YOLO, no kneeling start instead of the
   stand-up).
2. **Stand-up** (paper Sec. III-A): the shipped trajectory tracked at 1 kHz in the episode's own
   rendered world (:func:`quadcatch.sim.standup_run.run_standup`), from standing to kneeling on
   the rear legs, then held for ``standup_hold_s``.
3. **Throw and catch** (Sec. III-B–D): the same episode continues on the same world, without a
   reset: :func:`quadcatch.sim.episode.run_episode` with ``start="standup"`` stands the robot up,
   holds the kneel, then releases the throw; the catch starts from wherever the stand-up ended.
4. **Video** (MP4, H.264): the external view (MuJoCo's off-screen renderer, with the predicted
   trajectory as green dots and the current catch target as a red ball) beside the onboard view
   (the last frame the detector saw, with its detection box and the predicted trajectory
   projected into it), 30 fps of simulated time.
5. **Prediction plot**: the paper's Fig. 5 for this throw (first 3 vs all observations, the true
   path, the catch point the feet closed on, the labelled catch plane), from the episode log —
   the same plot as ``quadcatch predict --plot``
   (:func:`quadcatch.experiments.figures.plot_prediction`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.config import require
from quadcatch.conventions import OBJECTS, PERCEPTION_MODES, RELEASE_DISTANCE_M

__all__ = ["DemoConfig", "DemoResult", "DemoVideo", "check_parts", "run_demo"]


@dataclass(frozen=True)
class DemoConfig:
    """The demo episode.

    Attributes:
        seed: the throw's seed (``quadcatch catch --seed`` replays the catch part).
        method: catch-point method (the demo's is the paper's best, ``gmm``).
        perception: ``yolo`` (the demo's) or ``oracle``.
        object_name: thrown object (D, the test object, as in Table I).
        aim: aim preset or ``x,y,z``.
        standup: run the stand-up first.
        standup_hold_s: how long the kneeling pose is held after the stand-up [s].
        width, height: size of each of the two views [px].
        fps: video frame rate (simulated time) [Hz].
    """

    seed: int = 0
    method: str = "gmm"
    perception: str = "yolo"
    object_name: str = "D"
    aim: str = "center"
    standup: bool = True
    standup_hold_s: float = 0.5  # the episode's default, so `quadcatch catch` replays the demo
    width: int = 640
    height: int = 480
    fps: float = 30.0

    def __post_init__(self) -> None:
        require(self.seed >= 0, f"seed must be ≥ 0, got {self.seed}")
        require(
            self.object_name in OBJECTS,
            f"unknown object {self.object_name!r}; choose from {', '.join(OBJECTS)}",
        )
        require(
            self.perception in PERCEPTION_MODES,
            f"unknown perception {self.perception!r}; choose yolo or oracle",
        )
        require(self.standup_hold_s > 0, "standup_hold_s must be > 0")
        require(self.width >= 64 and self.height >= 64, "views must be at least 64×64 px")
        require(self.fps > 0, "fps must be > 0")


@dataclass
class DemoResult:
    """What the demo made."""

    episode: dict[str, Any]
    standup: dict[str, Any] | None
    video: Path
    plot: Path
    log: Path
    frames: int
    parts: dict[str, str] = field(default_factory=dict)


def check_parts(cfg: DemoConfig) -> dict[str, str]:
    """The files the demo needs, checked before anything runs.

    Raises:
        ArtifactError: a missing or unreadable part, with the command that makes it.
    """
    parts: dict[str, str] = {}
    if cfg.standup:
        from quadcatch.standup.artifact import default_artifact_path, load_artifact

        load_artifact()  # raises ArtifactError with the fix (quadcatch standup --optimize)
        parts["standup"] = str(default_artifact_path())
    if cfg.method == "gmm":
        from quadcatch.catching.reach_gmm import DEFAULT_GMM_PATH, load_gmm

        load_gmm(None)
        parts["gmm"] = str(DEFAULT_GMM_PATH)
    if cfg.perception == "yolo":
        from quadcatch.perception.detector import require_shipped_model

        p = require_shipped_model("run the demo with --perception oracle")
        parts["detector"] = str(p)
    return parts


# --- drawing ----------------------------------------------------------------------------------
def _add_sphere(scene: Any, p_world: np.ndarray, radius_m: float, rgba: tuple) -> None:
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        int(mujoco.mjtGeom.mjGEOM_SPHERE),
        np.array([radius_m, 0.0, 0.0]),
        np.asarray(p_world, float),
        np.eye(3).ravel(),
        np.asarray(rgba, np.float32),
    )
    scene.ngeom += 1


def _park_object_in_hand(world: Any) -> None:
    """During the stand-up the thrower holds the object: keep it at the hand, at rest (the
    episode's thrower takes over at its start)."""
    import mujoco

    from quadcatch.sim.objects import OBJECT_JOINT
    from quadcatch.sim.thrower import HAND_BODY

    m, d = world.model, world.data
    j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, OBJECT_JOINT)
    if j < 0:
        return
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, HAND_BODY)
    if b >= 0 and m.body_mocapid[b] >= 0:
        p_world = np.array(d.mocap_pos[m.body_mocapid[b]])
    else:  # no visible thrower (oracle world): hold it where throws start, 1.1 m up
        T = np.asarray(world.T_world_C, float)
        p_world = T[:3, :3] @ np.array([RELEASE_DISTANCE_M, 0.0, 1.1 - T[2, 3]]) + T[:3, 3]
    qa, va = int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
    d.qpos[qa : qa + 3] = p_world
    d.qpos[qa + 3 : qa + 7] = (1.0, 0.0, 0.0, 0.0)
    d.qvel[va : va + 6] = 0.0


def _predicted_path_C(predictor: Any, t_from_s: float, n: int = 40) -> np.ndarray | None:
    """Points of the current prediction from ``t_from_s`` until it passes behind the body."""
    if predictor is None or not getattr(predictor, "ready", False):
        return None
    pts = []
    for t in np.linspace(t_from_s, t_from_s + 0.6, n):
        p = np.asarray(predictor.position(float(t)), float)
        pts.append(p)
        if p[0] < 0.0 or p[2] < -0.7:
            break
    return np.array(pts)


class DemoVideo:
    """A :class:`~quadcatch.sim.episode.TickObserver` (and stand-up ``on_tick``) that writes the
    side-by-side video (module docstring, item 4)."""

    def __init__(self, path: Path, cfg: DemoConfig):
        from quadcatch.sim.video import Mp4Writer, require_headless_gl

        require_headless_gl()
        self.cfg = cfg
        self.writer = Mp4Writer(path, cfg.fps)
        self._period = 1.0 / cfg.fps
        self._t_video = 0.0  # video clock across stand-up and episode
        self._next = 0.0
        self._model: Any = None
        self._ext: Any = None
        self._onb: Any = None
        self._cam: Any = None
        self._onb_id = -1
        self.pipeline: Any = None
        self.last_frame: Any = None
        self.last_measurement: Any = None
        self.caption = ""
        self.frames = 0

    # -- set-up ----------------------------------------------------------------------------------
    def _renderers(self, world: Any) -> None:
        import mujoco

        from quadcatch.sim.render import ONBOARD_CAMERA

        if self._model is world.model:
            return
        m = world.model
        w = min(self.cfg.width, int(m.vis.global_.offwidth))
        h = min(self.cfg.height, int(m.vis.global_.offheight))
        self._ext = mujoco.Renderer(m, height=h, width=w)
        self._onb = mujoco.Renderer(m, height=h, width=w)
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        T = np.asarray(world.T_world_C, float)
        cam.lookat[:] = T[:3, :3] @ np.array([0.9, 0.0, 0.0]) + T[:3, 3]
        heading = math.degrees(math.atan2(T[1, 0], T[0, 0]))  # C's x (robot → thrower)
        cam.distance, cam.azimuth, cam.elevation = 2.8, heading + 115.0, -10.0
        self._cam = cam
        self._onb_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, ONBOARD_CAMERA)
        self._model = m

    def on_start(self, world: Any, pipeline: Any, thrower: Any) -> None:
        self._renderers(world)
        self.pipeline = pipeline
        self.last_frame = self.last_measurement = None
        inner = pipeline.locator
        video = self

        class _Seen:
            def locate(self, frame: Any) -> Any:
                m = inner.locate(frame)
                video.last_frame, video.last_measurement = frame, m
                return m

            def __getattr__(self, name: str) -> Any:
                return getattr(inner, name)

        pipeline.locator = _Seen()
        self.caption = "catch: throw, detect, predict, close"
        self._t0 = float(world.t_s)
        self._offset = self._t_video - self._t0

    def on_tick(self, world: Any, pipeline: Any) -> None:
        self._tick(world, pipeline)

    def standup_tick(self, world: Any) -> None:
        if self._model is not world.model:
            self._renderers(world)
            self._offset = self._t_video - float(world.t_s)
        _park_object_in_hand(world)
        self._tick(world, None)

    def _tick(self, world: Any, pipeline: Any) -> None:
        t_v = float(world.t_s) + self._offset
        self._t_video = t_v
        if t_v + 1e-9 < self._next:
            return
        self._next += self._period
        self.writer.append(self._compose(world, pipeline))
        self.frames += 1

    # -- one video frame ---------------------------------------------------------------------------
    def _compose(self, world: Any, pipeline: Any) -> np.ndarray:
        from PIL import Image, ImageDraw

        d = world.data
        T = np.asarray(world.T_world_C, float)
        path = target = None
        if pipeline is not None:
            path = _predicted_path_C(pipeline.estimator.predictor, float(world.t_s))
            ctl = pipeline.controller
            if ctl.raw_target_C_m is not None:
                target = np.asarray(ctl.center_C_m, float)  # the catch point after clipping
        self._ext.update_scene(d, camera=self._cam)
        if path is not None:
            for p in path[::2]:
                _add_sphere(self._ext.scene, T[:3, :3] @ p + T[:3, 3], 0.012, (0.1, 0.9, 0.2, 0.8))
        if target is not None:
            _add_sphere(self._ext.scene, T[:3, :3] @ target + T[:3, 3], 0.025, (0.9, 0.1, 0.1, 0.9))
        ext = Image.fromarray(self._ext.render())
        if pipeline is not None and self.last_frame is not None and self.last_frame.rgb is not None:
            onb = Image.fromarray(np.ascontiguousarray(self.last_frame.rgb)).resize(ext.size)
            self._draw_onboard(ImageDraw.Draw(onb), onb.size, path)
            onb_note = f"onboard (frame {self.last_frame.index}, captured "
            onb_note += f"{self.last_frame.t_capture_s:.2f} s, seen after latency)"
        else:
            self._onb.update_scene(d, camera=self._onb_id if self._onb_id >= 0 else self._cam)
            onb = Image.fromarray(self._onb.render())
            onb_note = "onboard camera"
        canvas = Image.new("RGB", (ext.width + onb.width, ext.height + 24), (20, 20, 20))
        canvas.paste(ext, (0, 24))
        canvas.paste(onb, (ext.width, 24))
        draw = ImageDraw.Draw(canvas)
        state = ""
        if pipeline is not None:
            state = " | feet CLOSED" if pipeline.controller.closed else " | feet open"
        draw.text((6, 5), f"t = {world.t_s:5.2f} s  {self.caption}{state}", fill=(255, 255, 255))
        draw.text((ext.width + 6, 28), onb_note, fill=(255, 255, 0))
        draw.text(
            (6, 28), "external view: green = predicted path, red = catch target", fill=(255, 255, 0)
        )
        return np.asarray(canvas, dtype=np.uint8)

    def _draw_onboard(self, draw: Any, size: tuple[int, int], path: np.ndarray | None) -> None:
        from quadcatch.perception.camera import project

        f, m = self.last_frame, self.last_measurement
        K = f.intrinsics
        sx, sy = size[0] / K.width, size[1] / K.height
        if m is not None and getattr(m, "bbox_xyxy", None) is not None:
            x0, y0, x1, y1 = (float(v) for v in m.bbox_xyxy)
            draw.rectangle([x0 * sx, y0 * sy, x1 * sx, y1 * sy], outline=(255, 40, 40), width=3)
            conf = getattr(m, "confidence", None)
            label = "box" if conf is None else f"box {conf:.2f}"
            draw.text((x0 * sx, max(0.0, y0 * sy - 12)), label, fill=(255, 40, 40))
        elif m is not None and not m.ok:
            draw.text((6, size[1] - 16), f"no detection: {m.reason}", fill=(255, 80, 80))
        if path is None or len(path) < 2:
            return
        Tc = np.asarray(f.T_C_cam, float)
        p_cam = (path - Tc[:3, 3]) @ Tc[:3, :3]  # R^T (p − t) row-wise
        pts = []
        for pc in p_cam:
            if pc[2] <= 0.05:
                continue
            u, v = project(K, pc)
            if math.isfinite(u) and math.isfinite(v):
                pts.append((float(u) * sx, float(v) * sy))
        if len(pts) >= 2:
            draw.line(pts, fill=(40, 230, 60), width=3)

    def close(self) -> None:
        self.writer.close()
        for r in (self._ext, self._onb):
            if r is not None:
                r.close()


def run_demo(out: str | Path, cfg: DemoConfig | None = None, observer: Any = None) -> DemoResult:
    """Run the demo into ``out`` (``demo.mp4``, ``prediction.png``, ``episode.jsonl``,
    ``result.json``); ``observer`` (a :class:`~quadcatch.sim.episode.TickObserver`, e.g. a
    Rerun recording or a viewer) sees the episode too, the stand-up included.

    Raises:
        ArtifactError: a part is missing (:func:`check_parts`).
    """
    from quadcatch.experiments.paper_figures import plot_episode_prediction
    from quadcatch.sim.episode import EpisodeConfig, run_episode

    cfg = cfg if cfg is not None else DemoConfig()
    parts = check_parts(cfg)
    # one continuous episode: stand up from four legs, hold, then the throw and the catch, on the
    # same world without a reset in between (EpisodeConfig.start = "standup"); its settings are
    # checked before the folder is made
    ecfg = EpisodeConfig(
        method=cfg.method,
        aim=cfg.aim,
        object_name=cfg.object_name,
        perception=cfg.perception,
        start="standup" if cfg.standup else "kneel",
        standup_hold_s=cfg.standup_hold_s,
    )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    video = DemoVideo(out / "demo.mp4", cfg)
    truth = _truth_recorder(video, observer)
    try:
        if cfg.standup:
            video.caption = "stand-up onto the rear legs (shipped trajectory, 1 kHz PD + ff)"
        log_path = out / "episode.jsonl"
        result = run_episode(
            ecfg, cfg.seed, log_path=str(log_path), log_ticks=False, observer=truth
        )
    finally:
        video.close()
    standup: dict[str, Any] | None = result.extra.get("standup")
    episode = result.to_dict()
    plot = plot_episode_prediction(
        log_path,
        truth.t,
        truth.p,
        out / "prediction.png",
        title=f"demo throw (seed {cfg.seed}, {cfg.method}, {cfg.perception}): "
        f"{'caught' if result.success else 'missed: ' + str(result.reason)}",
        t_end_s=result.t_arrival_s,
    )
    (out / "result.json").write_text(
        json.dumps(
            {"episode": episode, "standup": standup, "parts": parts}, indent=2, allow_nan=False
        )
        + "\n"
    )
    return DemoResult(
        episode=episode,
        standup=standup,
        video=out / "demo.mp4",
        plot=plot,
        log=log_path,
        frames=video.frames,
        parts=parts,
    )


def _truth_recorder(video: DemoVideo, observer: Any = None) -> Any:
    """A :class:`~quadcatch.sim.episode.TickObserver` that forwards to ``video`` (and
    ``observer``) and records the object's true path after release."""
    from quadcatch.sim.episode import TickObserver

    class Recorder(_TruthRecorder, TickObserver):
        pass

    return Recorder(video, observer)


class _TruthRecorder:
    """Forwards the episode's observer calls to the video and records the object's true path
    after release (for the prediction plot)."""

    def __init__(self, video: DemoVideo, observer: Any = None):
        self.video = video
        self.observer = observer
        self.t: list[float] = []
        self.p: list[np.ndarray] = []
        self._thrower: Any = None

    def on_start(self, world: Any, pipeline: Any, thrower: Any) -> None:
        self._thrower = thrower
        self.video.on_start(world, pipeline, thrower)
        if self.observer is not None:
            self.observer.on_start(world, pipeline, thrower)

    def standup_tick(self, world: Any) -> None:
        self.video.standup_tick(world)
        if self.observer is not None and hasattr(self.observer, "standup_tick"):
            self.observer.standup_tick(world)

    def on_tick(self, world: Any, pipeline: Any) -> None:
        if self._thrower is not None and self._thrower.released:
            self.t.append(float(world.t_s))
            self.p.append(np.array(self._thrower.object_C(world.data), dtype=float))
        self.video.on_tick(world, pipeline)
        if self.observer is not None:
            self.observer.on_tick(world, pipeline)
