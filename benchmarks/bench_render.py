"""Onboard RGB-D frame cost and a throw with onboard rendering vs real time.

Prints medians over repeated frames, per resolution (640×480, 424×240) and render setting
(default scene: 1024 px shadow map; no shadows; RGB + depth only vs + segmentation):

* ``render_ms`` — the MuJoCo passes (RGB + depth; + the flat segmentation pass),
* ``sensor_ms`` — :meth:`SensorModel.corrupt_depth` on that frame,
* ``frame_ms`` — a whole :meth:`OnboardCamera.capture`,

then one throw with onboard rendering at 30 fps (physics + hold + thrower + capture) and its
real-time factor (simulated seconds per wall second; ≥ 1 = at least real time).

Run: ``MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_render.py [--quick]``.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from quadcatch.perception.sensor_model import SensorModel
from quadcatch.sim.objects import add_object
from quadcatch.sim.render import CameraConfig, OnboardCamera, camera_extra
from quadcatch.sim.scene import SceneConfig, add_scene
from quadcatch.sim.throw_run import ThrowRunConfig, run_throw
from quadcatch.sim.world import World, WorldConfig


def bench_frames(w: int, h: int, scene: SceneConfig, seg: bool, n: int) -> dict[str, float]:
    cc = CameraConfig(width=w, height=h, segmentation=seg, tilt_deg=10.0 if h >= 480 else 0.0)
    world = World(
        WorldConfig(),
        extras=[lambda s: add_object(s, "B"), lambda s: add_scene(s, scene), camera_extra(cc)],
    )
    cam = OnboardCamera(world, cc, SensorModel(), seed=0)
    gl = cam._gl
    assert gl is not None
    render, sensor, frame = [], [], []
    cam.capture()  # warm-up (texture upload, shader compile)
    for _ in range(n):
        t0 = time.perf_counter()
        gl.update(world.data, cam.cam_id)
        _, depth = gl.rgb_depth(True)
        mask = None
        if seg:
            s, _ = gl.seg_depth(False)
            mask = s == cam.object_geom_id
        t1 = time.perf_counter()
        cam.sensor.corrupt_depth(depth, cam.intrinsics, cam.rng, mask=mask)
        t2 = time.perf_counter()
        cam.capture()
        t3 = time.perf_counter()
        render.append(t1 - t0)
        sensor.append(t2 - t1)
        frame.append(t3 - t2)
    cam.close()
    out = {}
    for k, v in (("render_ms", render), ("sensor_ms", sensor), ("frame_ms", frame)):
        out[k] = 1000 * float(np.median(v))
        out[k + "_min"] = 1000 * float(np.min(v))  # the least contended frame
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer frames")
    args = ap.parse_args()
    n = 5 if args.quick else 15
    print(f"load average: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores (shared machine)")
    scenes = {"shadow1024": SceneConfig(shadows=True), "no_shadows": SceneConfig()}
    for w, h in ((640, 480), (424, 240)):
        for sname, sc in scenes.items():
            for seg in (False, True):
                r = bench_frames(w, h, sc, seg, n)
                print(
                    f"{w}x{h} {sname:10s} seg={'on ' if seg else 'off'}"
                    f"  render {r['render_ms']:6.1f} ms (min {r['render_ms_min']:5.1f})"
                    f"  sensor {r['sensor_ms']:5.1f} ms (min {r['sensor_ms_min']:5.1f})"
                    f"  capture {r['frame_ms']:6.1f} ms (min {r['frame_ms_min']:5.1f})"
                )
    for (w, h), sname in (((424, 240), "no_shadows"), ((640, 480), "no_shadows")):
        cc = CameraConfig(width=w, height=h, segmentation=False, tilt_deg=10.0 if h >= 480 else 0.0)
        rtf = []
        for _ in range(3):
            res = run_throw(
                ThrowRunConfig(
                    seed=0, camera=cc, scene=scenes[sname], render_onboard=True, after_arrival_s=0.2
                )
            )
            rtf.append(res.to_dict()["realtime_factor"])
        print(
            f"throw with onboard rendering {w}x{h} {sname}, seg off, {res.frames} frames in "
            f"{res.sim_s:.2f} s: real-time factor median {np.median(rtf):.2f}, best {max(rtf):.2f}"
            " (3 runs, loop only)"
        )
    plain = run_throw(ThrowRunConfig(seed=0, after_arrival_s=0.2))
    print(f"throw without rendering: real-time factor {plain.to_dict()['realtime_factor']:.2f}")


if __name__ == "__main__":
    main()
