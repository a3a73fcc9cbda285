"""Shared fixtures of engineer C's world tests: a closed-form workspace and small worlds."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from quadcatch.conventions import X_OFFSET_M
from quadcatch.sim.objects import ObjectConfig, add_object
from quadcatch.sim.scene import SceneConfig, add_scene


@dataclass(frozen=True)
class BoxBounds:
    catch_point_C: np.ndarray
    y_range_m: tuple[float, float]
    z_range_m: tuple[float, float]


class BoxWorkspace:
    """A closed-feet workspace that is an axis-aligned box in C (closed-form edges)."""

    def __init__(self, lo=(0.17, -0.12, -0.25), hi=(0.33, 0.13, 0.15), center=(0.22, 0.0, -0.05)):
        self.lo, self.hi = np.array(lo), np.array(hi)
        self.nominal_center_C = np.array(center)
        self.shoulder_C = np.zeros(3)
        cp = np.array([X_OFFSET_M, center[1], center[2]])
        self.bounds = BoxBounds(cp, (lo[1], hi[1]), (lo[2], hi[2]))


class BareWorld:
    """The object (and optionally the scene) with no robot: ``model``, ``data``, ``t_s``,
    ``T_world_C`` and a one-step :meth:`step` — what the thrower and camera need of a world."""

    def __init__(self, obj: ObjectConfig, scene: bool = False, origin_z_m: float = 0.6):
        spec = mujoco.MjSpec()
        spec.option.timestep = 0.001
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
        add_object(spec, obj)
        if scene:
            add_scene(spec, SceneConfig())
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.T_world_C = np.eye(4)
        self.T_world_C[2, 3] = origin_z_m

    @property
    def t_s(self) -> float:
        return float(self.data.time)

    def step(self) -> None:
        mujoco.mj_step(self.model, self.data)


@lru_cache(maxsize=4)
def world_with_camera(width: int, height: int, scene: bool = True):
    """B's World (robot in the kneeling keyframe) + object B + scene + onboard camera."""
    from quadcatch.sim.render import CameraConfig, camera_extra
    from quadcatch.sim.world import World, WorldConfig

    cc = CameraConfig(width=width, height=height)
    extras = [lambda s: add_object(s, ObjectConfig("B"))]
    if scene:
        extras.append(lambda s: add_scene(s, SceneConfig()))
    extras.append(camera_extra(cc))
    return World(WorldConfig(), extras=extras), cc
