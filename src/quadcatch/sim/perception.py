"""The simulated episode's perception: the onboard camera (rendering only for ``yolo``), a camera
whose calibrated tilt is wrong (sensitivity studies), and the locators by name (:data:`LOCATORS`:
``oracle``, ``yolo`` or a user's by import path), all on one sensor model."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from quadcatch.errors import ConfigError
from quadcatch.perception.frame import Camera, Frame
from quadcatch.perception.measurement import Locator
from quadcatch.perception.sensor_model import SensorConfig, SensorModel
from quadcatch.registry import Registry
from quadcatch.sim.episode_config import EpisodeConfig
from quadcatch.sim.episode_world import camera_config
from quadcatch.sim.faults import CameraWrapper
from quadcatch.sim.render import OnboardCamera
from quadcatch.sim.world import World


class MiscalibratedCamera(CameraWrapper):
    """Wraps a camera so that the pipeline believes a tilt ``error_rad`` off the true one.

    Each frame's ``T_C_cam`` becomes the believed pose ``T_b = T_true · R_x(error)`` (a rotation
    about the optical x axis, i.e. a pitch error of the mount). ``truth_p_C_m`` becomes the point
    that a camera believed at ``T_b`` would report for the true object, ``T_b T_true⁻¹ p``, so that
    the oracle locator sees the same pixel and depth as the true camera and deprojects them with
    the wrong pose — exactly what a rendered frame + the detector does with ``T_b``.
    """

    def __init__(self, camera: Camera, error_rad: float) -> None:
        super().__init__(camera)
        c, s_ = math.cos(error_rad), math.sin(error_rad)
        self._E = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, c, -s_, 0.0], [0.0, s_, c, 0.0],
                            [0.0, 0.0, 0.0, 1.0]])  # fmt: skip

    def frames_until(self, t_s: float) -> list[Frame]:
        out = []
        for f in self.camera.frames_until(t_s):
            T_true = np.asarray(f.T_C_cam, dtype=float)
            T_b = T_true @ self._E
            truth = f.truth_p_C_m
            if truth is not None:
                p = np.append(np.asarray(truth, dtype=float), 1.0)
                truth = (T_b @ np.linalg.solve(T_true, p))[:3]
            out.append(dataclasses.replace(f, T_C_cam=T_b, truth_p_C_m=truth))
        return out


def make_perception(
    cfg: EpisodeConfig,
    world: World,
    rng_sensor: np.random.Generator,
    rendered: bool,
    t_start_s: float = 0.0,
) -> tuple[Camera, Locator]:
    """(camera, locator) for the episode's perception mode: the onboard camera (rendering only
    for ``yolo``) and the oracle or YOLO locator, both on the one sensor model."""
    sensor = SensorModel(SensorConfig(noise_scale=cfg.depth_noise_scale))
    cam_cfg = dataclasses.replace(camera_config(cfg, rendered), phase_s=t_start_s)
    camera: OnboardCamera | MiscalibratedCamera = OnboardCamera(
        world, cam_cfg, sensor, seed=rng_sensor
    )
    if cfg.camera_tilt_error_deg != 0.0:
        camera = MiscalibratedCamera(camera, math.radians(cfg.camera_tilt_error_deg))
    locator = LOCATORS.create(
        cfg.perception, sensor=sensor, rng=rng_sensor, face_offset=cfg.face_offset,
        box_width_ratio=cfg.yolo_box_width_ratio,
    )  # fmt: skip
    return camera, locator


def _oracle_locator(
    sensor: SensorModel,
    rng: np.random.Generator,
    face_offset: str = "size",
    box_width_ratio: float = 1.0,
) -> Locator:
    """The oracle observes the true centre: it has no face → centre model and measures the
    true silhouette (``face_offset`` and ``box_width_ratio`` are the YOLO locator's settings,
    accepted and unused)."""
    from quadcatch.perception.oracle import OracleLocator

    return OracleLocator(sensor, rng)


#: The perception modes by name — ``oracle`` (the sensor model on the truth, no rendering),
#: ``yolo`` (the shipped detector on rendered frames) — and a user's locator by import path
#: (``pkg.module:MyLocator``, instantiated without arguments, fed rendered frames; see
#: :class:`~quadcatch.perception.measurement.Locator`).
LOCATORS: Registry[Locator] = Registry(
    "perception mode",
    {
        "oracle": _oracle_locator,
        "yolo": lambda sensor, rng, face_offset="size", box_width_ratio=1.0: _yolo_locator(
            sensor, face_offset, box_width_ratio
        ),
    },
    required=("locate",),
)


def _yolo_locator(
    sensor: SensorModel, face_offset: str = "size", box_width_ratio: float = 1.0
) -> Locator:
    try:
        from quadcatch.perception.locate import default_yolo_locator
    except ImportError as exc:
        raise ConfigError(
            f"perception 'yolo' needs the detector's locator (quadcatch.perception.locate): "
            f"{exc}; use --perception oracle"
        ) from None
    return default_yolo_locator(sensor, face_offset=face_offset, box_width_ratio=box_width_ratio)
