"""One throw at the kneeling robot, nobody catching it: the library side of ``sim throw``.

The robot holds the kneeling pose (:meth:`quadcatch.sim.world.World.kneel_hold_command`) while
the :class:`~quadcatch.sim.thrower.Thrower` plays a planned throw; the onboard camera's clock
(30 fps of simulation time) samples the object's true position in C — the track that
``quadcatch predict`` reads — and, when asked, renders the onboard RGB-D frames and an external
view for videos. Seeds: ``numpy.random.SeedSequence(seed)`` spawns the throw's and the depth
noise's generators, so the same seed gives the same throw bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.config import require
from quadcatch.errors import ConfigError
from quadcatch.sim.objects import ObjectConfig, add_object
from quadcatch.sim.render import CameraConfig, OnboardCamera, camera_extra, colorize_depth
from quadcatch.sim.scene import SceneConfig, add_scene
from quadcatch.sim.thrower import FlightModel, ThrowConfig, Thrower, plan_throw


@dataclass(frozen=True)
class ThrowRunConfig:
    """A ``sim throw`` run.

    Attributes:
        throw: the throw's distributions (object, drag, scatter...).
        aim: aim preset or ``"x,y,z"`` in C.
        seed: the run's seed.
        camera: the onboard camera (its clock sets the track's sample times).
        scene: the scene's look.
        after_arrival_s: simulated time after the (predicted) arrival [s].
        render_onboard: render onboard RGB-D frames (needed for ``onboard_video``).
        external_video: MP4 path of the external view, or None.
        onboard_video: MP4 path of RGB beside colourised depth, or None.
        external_camera: the scene camera the external video uses.
    """

    throw: ThrowConfig = field(default_factory=ThrowConfig)
    aim: str = "center"
    seed: int = 0
    camera: CameraConfig = field(default_factory=CameraConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)
    after_arrival_s: float = 0.5
    render_onboard: bool = False
    external_video: str | None = None
    onboard_video: str | None = None
    external_camera: str = "external_side"

    def __post_init__(self) -> None:
        require(
            0 <= self.after_arrival_s <= 30,
            f"ThrowRunConfig.after_arrival_s must be in [0, 30] s, got {self.after_arrival_s}",
        )
        require(self.seed >= 0, f"the seed must be ≥ 0, got {self.seed}")
        for p in (self.external_video, self.onboard_video):
            if p is not None and Path(p).suffix.lower() != ".mp4":
                raise ConfigError(f"video files must end in .mp4, got {p}")


@dataclass
class ThrowRunResult:
    """What a throw did.

    Attributes:
        plan: the throw plan (:meth:`ThrowPlan.to_dict`).
        track: (N, 4) rows ``t, x, y, z`` — the object's true centre in C at the camera's
            frame times, hand phase included.
        arrival_point: where the true path crossed ``x = x_offset`` (None: it did not).
        arrival_t_s: when.
        trunk_pitch_drift_deg: max |pitch(t) − pitch(0)| of the trunk over the run [deg].
        frames: onboard frames captured (rendered or not).
        sim_s: simulated duration [s].
        wall_s: wall-clock duration, world building included [s].
        loop_s: wall-clock duration of the simulation loop alone (physics, hold, thrower,
            captures, videos) [s]; ``sim_s / loop_s`` is the real-time factor.
    """

    plan: dict[str, Any]
    track: np.ndarray
    arrival_point: np.ndarray | None
    arrival_t_s: float | None
    trunk_pitch_drift_deg: float
    frames: int
    sim_s: float
    wall_s: float
    loop_s: float

    def to_dict(self) -> dict[str, Any]:
        p = self.plan
        return {
            "object": p["object"],
            "aim": p["aim_name"],
            "aim_C": p["aim_C"],
            "target_C": p["target_C"],
            "release_t": p["release_t_s"],
            "hand_start_t": p["hand_start_t_s"],
            "flight_time_s": p["flight_time_s"],
            "release_pos_C": p["release_pos_C"],
            "release_vel_C": p["release_vel_C"],
            "spin_C_rad_s": p["spin_C_rad_s"],
            "arrival_point": None if self.arrival_point is None else self.arrival_point.tolist(),
            "arrival_t": self.arrival_t_s,
            "trunk_pitch_drift_deg": self.trunk_pitch_drift_deg,
            "frames": self.frames,
            "sim_s": self.sim_s,
            "wall_s": self.wall_s,
            "loop_s": self.loop_s,
            "realtime_factor": self.sim_s / self.loop_s if self.loop_s > 0 else None,
        }


def write_track_csv(path: str | Path, track: np.ndarray) -> None:
    """Write rows ``t,x,y,z`` (header line, absolute seconds, metres in C)."""
    p = Path(path)
    if not p.parent.exists():
        raise ConfigError(f"cannot write {p}: folder {p.parent} does not exist")
    with p.open("w", encoding="utf-8") as fh:
        fh.write("t,x,y,z\n")
        for t, x, y, z in track:
            fh.write(f"{t:.6f},{x:.6f},{y:.6f},{z:.6f}\n")


def run_throw(cfg: ThrowRunConfig, on_tick: Callable[[Any], None] | None = None) -> ThrowRunResult:
    """Throw once at the kneeling robot (module docstring) and report what happened;
    ``on_tick(world)`` after every control tick (e.g. a viewer)."""
    from quadcatch.sim.world import World, WorldConfig

    t_wall = time.perf_counter()
    tc = cfg.throw
    obj = ObjectConfig(name=tc.object, drag=tc.drag)
    videos = cfg.external_video is not None or cfg.onboard_video is not None
    rendered = cfg.render_onboard or cfg.onboard_video is not None
    cam_cfg = dataclasses.replace(
        cfg.camera,
        rgb=rendered,
        depth=rendered,
        segmentation=rendered and cfg.camera.segmentation,
    )
    extras = [lambda s: add_object(s, obj), camera_extra(cam_cfg)]
    if videos or rendered:
        extras.insert(1, lambda s: add_scene(s, cfg.scene))
    world = World(WorldConfig(seed=cfg.seed), extras=extras)
    world.reset(cfg.seed)
    rng_throw, rng_sensor = (
        np.random.default_rng(s) for s in np.random.SeedSequence(cfg.seed).spawn(2)
    )
    flight = FlightModel.from_world(world, obj)
    plan = plan_throw(tc, rng_throw, world.workspace, cfg.aim, flight=flight)
    thrower = Thrower(world, plan, tc)
    thrower.reset(world)
    camera = OnboardCamera(world, cam_cfg, seed=rng_sensor)
    ext = ext_writer = onb_writer = None
    try:
        if cfg.external_video is not None:
            from quadcatch.sim.video import ExternalView, ExternalViewConfig, Mp4Writer

            ext = ExternalView(world.model, ExternalViewConfig(camera=cfg.external_camera))
            ext_writer = Mp4Writer(cfg.external_video, cam_cfg.fps)
        if cfg.onboard_video is not None:
            from quadcatch.sim.video import Mp4Writer

            onb_writer = Mp4Writer(cfg.onboard_video, cam_cfg.fps)
        t_arr = plan.predicted_arrival_t_s
        t_end = t_arr if t_arr is not None else plan.release_t_s + plan.flight_time_s
        t_end += cfg.after_arrival_s + 2 * world.cfg.control_dt_s  # the crossing's next sample
        hold = world.kneel_hold_command()
        pitch0 = world.trunk_pitch_rad()
        drift = 0.0
        track: list[tuple[float, float, float, float]] = []
        t_loop = time.perf_counter()
        while world.t_s < t_end - 1e-9:
            thrower.before_step(world)
            if camera.capture_due():
                frame = camera.capture()
                p = frame.truth_p_C_m
                assert p is not None  # the world has an object (add_object above)
                track.append((frame.t_capture_s, float(p[0]), float(p[1]), float(p[2])))
                if onb_writer is not None and frame.rgb is not None and frame.depth_m is not None:
                    onb_writer.append(np.concatenate([frame.rgb, colorize_depth(frame.depth_m)], 1))
                if ext is not None and ext_writer is not None:
                    ext_writer.append(ext.render(world.data))
            world.robot.command(hold)
            world.step_control()
            thrower.after_step(world)
            drift = max(drift, abs(world.trunk_pitch_rad() - pitch0))
            camera.frames_until(world.t_s)  # nobody consumes them here
            if on_tick is not None:
                on_tick(world)
        loop_s = time.perf_counter() - t_loop
    finally:
        camera.close()
        for closer in (ext, ext_writer, onb_writer):
            if closer is not None:
                closer.close()
    arrival = thrower.arrival()
    return ThrowRunResult(
        plan=plan.to_dict(),
        track=np.asarray(track, dtype=float).reshape(-1, 4),
        arrival_point=None if arrival is None else arrival[1],
        arrival_t_s=None if arrival is None else arrival[0],
        trunk_pitch_drift_deg=math.degrees(drift),
        frames=camera.clock.index,
        sim_s=world.t_s,
        wall_s=time.perf_counter() - t_wall,
        loop_s=loop_s,
    )
