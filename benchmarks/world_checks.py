"""The world's numbers in one place: drag force vs weight, arrival accuracy, projection error.

* drag: MuJoCo's fluid force on each object (and on the issue's 180 g 0.12×0.08×0.06 box, by
  the inertia-box closed form MuJoCo matches) at 5 m/s per leading face, as % of its weight;
* arrival accuracy: ``quadcatch sim throw``'s library side in the full world — with drag and
  every scatter off, |arrival − aim| on the catch plane; with the defaults, the per-axis spread
  of the arrival around the aim over N seeds (CONTRACT: σ = 4 cm);
* projection: the object's true centre projected with the pipeline's intrinsics vs the pixel
  centroid of its rendered mask, at 5 image positions 1.0–2.5 m away, both resolutions.

Run: ``MUJOCO_GL=egl OMP_NUM_THREADS=1 .venv/bin/python benchmarks/world_checks.py [--n 40]``.
"""

from __future__ import annotations

import argparse
import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from quadcatch.conventions import AIR_DENSITY_KG_M3, AIR_VISCOSITY_PA_S, GRAVITY_M_S2, OBJECTS
from quadcatch.perception.camera import CameraPose, project
from quadcatch.perception.sensor_model import SensorConfig, SensorModel
from quadcatch.sim.objects import OBJECT_JOINT, ObjectConfig, add_object, drag_force_n
from quadcatch.sim.render import CameraConfig, OnboardCamera, camera_extra
from quadcatch.sim.throw_run import ThrowRunConfig, run_throw
from quadcatch.sim.thrower import FlightModel, ThrowConfig, plan_throw
from quadcatch.sim.world import World, WorldConfig


def drag() -> None:
    print("drag at 5 m/s as % of weight, leading face along the object's x / y / z:")
    for name, obj in sorted(OBJECTS.items()):
        shares = [
            abs(drag_force_n(name, 5.0 * np.eye(3)[i])[i]) / (obj.mass_kg * GRAVITY_M_S2)
            for i in range(3)
        ]
        print(
            f"  {name} {obj.size_m} {obj.mass_kg} kg: "
            + " / ".join(f"{100 * s:.1f}" for s in shares)
        )
    size, mass = (0.12, 0.08, 0.06), 0.18
    shares = []
    for i in range(3):
        a = [s for j, s in enumerate(size) if j != i]
        f = (
            0.5 * AIR_DENSITY_KG_M3 * a[0] * a[1] * 25
            + 3 * math.pi * AIR_VISCOSITY_PA_S * sum(size) / 3 * 5
        )
        shares.append(f / (mass * GRAVITY_M_S2))
    print("  180 g 0.12×0.08×0.06 box: " + " / ".join(f"{100 * s:.1f}" for s in shares))


def arrivals(n: int) -> None:
    errs = []
    for obj in "ABCD":
        r = run_throw(
            ThrowRunConfig(
                throw=ThrowConfig(object=obj).exact(), aim="0.25,0.0,0.1", after_arrival_s=0.0
            )
        )
        errs.append(np.linalg.norm(r.arrival_point - np.array([0.25, 0.0, 0.1])))
    print(f"drag on, scatter off, objects A–D: max |arrival − aim| = {max(errs):.2e} m")
    e = []
    for seed in range(n):
        r = run_throw(ThrowRunConfig(aim="0.25,0.0,0.0", seed=seed, after_arrival_s=0.0))
        e.append(r.arrival_point[1:])
    e = np.array(e)
    print(
        f"defaults, {n} seeds, aim (0.25, 0, 0): arrival − aim mean (y, z) = "
        f"{np.round(e.mean(0) * 100, 2).tolist()} cm, "
        f"sd = {np.round(e.std(0, ddof=1) * 100, 2).tolist()} cm"
    )


def projection() -> None:
    for w, h in ((640, 480), (424, 240)):
        cc = CameraConfig(width=w, height=h)
        world = World(WorldConfig(), extras=[lambda s: add_object(s, "B"), camera_extra(cc)])
        cam = OnboardCamera(world, cc, SensorModel(SensorConfig(enabled=False)))
        mujoco.mj_kinematics(world.model, world.data)
        mujoco.mj_camlight(world.model, world.data)
        pose = CameraPose.from_T(cam.T_C_cam_now())
        K = cam.intrinsics
        j = world.model.joint(OBJECT_JOINT)
        a = int(j.qposadr[0])
        worst = 0.0
        for fu, fv, z in (
            (0.5, 0.5, 2.0),
            (0.2, 0.3, 1.5),
            (0.8, 0.25, 2.5),
            (0.3, 0.7, 1.2),
            (0.75, 0.6, 1.0),
        ):
            u0, v0 = fu * (w - 1), fv * (h - 1)
            p_C = pose.to_C(np.array([(u0 - K.ppx) / K.fx * z, (v0 - K.ppy) / K.fy * z, z]))
            world.data.qpos[a : a + 3] = world.T_world_C[:3, :3] @ p_C + world.T_world_C[:3, 3]
            f = cam.capture()
            vs, us = np.nonzero(cam.object_mask(f))
            u, v = project(K, CameraPose.from_T(f.T_C_cam).to_cam(f.truth_p_C_m))
            worst = max(worst, float(np.hypot(us.mean() - u, vs.mean() - v)))
        cam.close()
        print(f"projection vs rendered centroid {w}x{h}: max {worst:.2f} px over 5 positions")


def view_angles(n: int = 30) -> None:
    """Elevation of the object seen from the onboard camera (kneeling keyframe) along its path,
    while it is > 0.4 m from the camera: what the camera's vertical field of view must span."""
    cc = CameraConfig(tilt_deg=0.0, rgb=False, depth=False, segmentation=False)
    obj = ObjectConfig("B")
    world = World(WorldConfig(), extras=[lambda s: add_object(s, obj), camera_extra(cc)])
    cam = OnboardCamera(world, cc)
    mujoco.mj_kinematics(world.model, world.data)
    mujoco.mj_camlight(world.model, world.data)
    p_cam = cam.T_C_cam_now()[:3, 3]
    fm = FlightModel.from_world(world, obj)
    print(
        f"elevation of the object from the camera at {np.round(p_cam, 3).tolist()} in C, "
        f"{n} seeds, while > 0.4 m away (deg): preset  max-up  p90-up  p10-down  min-down"
    )
    for aim in ("center", "low", "left", "right", "up"):
        ups, downs = [], []
        for s in range(n):
            p = plan_throw(ThrowConfig(), np.random.default_rng(s), world.workspace, aim, flight=fm)
            ps, _ = fm.simulate(
                p.release_pos_C,
                p.release_vel_C,
                p.release_quat_C,
                p.spin_C_rad_s,
                int(p.flight_time_s / fm.timestep_s),
            )
            rel = ps - p_cam
            far = np.linalg.norm(rel, axis=1) > 0.4
            el = np.degrees(np.arctan2(rel[:, 2], np.hypot(rel[:, 0], rel[:, 1])))[far]
            ups.append(el.max())
            downs.append(el.min())
        print(
            f"  {aim:6s} {max(ups):6.1f} {np.percentile(ups, 90):6.1f} "
            f"{np.percentile(downs, 10):6.1f} {min(downs):6.1f}"
        )
    cam.close()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=40, help="seeds for the arrival spread")
    args = ap.parse_args()
    drag()
    arrivals(args.n)
    projection()
    view_angles()


if __name__ == "__main__":
    main()
