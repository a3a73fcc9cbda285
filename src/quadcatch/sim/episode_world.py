"""The simulated episode's world: the compiled worlds and free-flight models, cached per process
and configuration (compiled once, reset for each episode — ``mj_resetData`` clears all state, so
a reused world runs bit for bit as a fresh one), the onboard camera's settings, each throw's
robot–object contact (:func:`set_contact`) and the physics identity a campaign hashes into its id
(:func:`physics_identity`)."""

from __future__ import annotations

import dataclasses
import weakref
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from quadcatch.conventions import OBJECTS
from quadcatch.robot.go1_constants import LEGS, foot_geom
from quadcatch.robot.go1_model import FLOOR_GEOM
from quadcatch.sim.compiled_tick import resolve_tick_path
from quadcatch.sim.contact import CONDIM, IMPEDANCE, LEGACY_FRICTION, LEGACY_SOLIMP, LEGACY_SOLREF
from quadcatch.sim.contact_pairs import ObjectPairs
from quadcatch.sim.episode_config import EpisodeConfig
from quadcatch.sim.episode_result import finite_json
from quadcatch.sim.objects import OBJECT_GEOM, ObjectConfig, add_object
from quadcatch.sim.render import CameraConfig, camera_extra
from quadcatch.sim.thrower import FlightModel
from quadcatch.sim.thrower.style import style_to_dict
from quadcatch.sim.world import World

# --------------------------------------------------------------------------------------------
# Cached worlds and flight models (compile once per process and configuration)
# --------------------------------------------------------------------------------------------
_WORLDS: dict[tuple[Any, ...], World] = {}
#: each cached world's robot–object contact pairs (dropped with the world)
_PAIRS: weakref.WeakKeyDictionary[World, ObjectPairs] = weakref.WeakKeyDictionary()
_FLIGHTS: dict[tuple[Any, ...], FlightModel] = {}


def camera_config(cfg: EpisodeConfig, rendered: bool) -> CameraConfig:
    """The onboard camera of an episode: the camera model's defaults (640×480, 30 fps, 80 ms
    latency, 10° tilt); without rendering (oracle) no image is drawn, only pose and truth."""
    base = CameraConfig()
    latency = base.latency_s if cfg.camera_latency_s is None else cfg.camera_latency_s
    return dataclasses.replace(
        base, latency_s=latency, rgb=rendered, depth=rendered, segmentation=rendered
    )


def _world_key(cfg: EpisodeConfig, rendered: bool) -> tuple[Any, ...]:
    return (
        cfg.object_name, cfg.drag, cfg.actuator_delay_s, cfg.actuator_lag_tau_s, cfg.sim_dt_s,
        cfg.integrator, cfg.joint_armature_kgm2, cfg.joint_damping_nms_rad, rendered, cfg.tick_path,
        cfg.noslip_iterations, cfg.noslip_primal, cfg.impratio,
    )  # fmt: skip


def get_world(cfg: EpisodeConfig, rendered: bool = False) -> World:
    """The (cached) world for this configuration: the Go1, the object, the onboard camera, and
    for rendered runs the scene (textures, lights, the thrower's body, external cameras)."""
    key = _world_key(cfg, rendered)
    w = _WORLDS.get(key)
    if w is None:
        obj = ObjectConfig(name=cfg.object_name, drag=cfg.drag)
        extras: list[Callable[[mujoco.MjSpec], None]] = [
            lambda s: add_object(s, obj),
            camera_extra(camera_config(cfg, rendered)),
        ]
        if rendered:
            from quadcatch.sim.scene import add_scene

            extras.append(lambda s: add_scene(s))
        w = World(cfg.world_config(), extras=extras)
        if len(_WORLDS) > 8:
            _WORLDS.clear()
            _PAIRS.clear()
        _WORLDS[key] = w
        _PAIRS[w] = _object_pairs(w)
    return w


def _object_pairs(world: World) -> ObjectPairs:
    """The object's contact pairs with the robot's feet and the floor in ``world``'s model."""
    return ObjectPairs.from_model(
        world.model, OBJECT_GEOM, FLOOR_GEOM, tuple(foot_geom(leg) for leg in LEGS)
    )


def physics_identity(cfg: EpisodeConfig) -> dict[str, Any]:
    """Everything about an episode's physics and controller that its own settings only name:
    the physics step, the contact model and its ranges, the model's solver and robot contact
    options, the actuator model and the *contents* of the controller preset. A campaign hashes
    this into its id, so a resume can never mix old and new physics."""
    contact: dict[str, Any] = {"model": cfg.contact, "impedance": IMPEDANCE, "condim": CONDIM}
    if cfg.contact == "legacy":
        contact.update(solref=LEGACY_SOLREF, solimp=LEGACY_SOLIMP, friction=LEGACY_FRICTION)
    else:
        contact["ranges"] = dataclasses.asdict(cfg.contact_ranges_value())
        contact.update(_friction_settings(cfg))
    wcfg = cfg.world_config()
    model = dataclasses.asdict(wcfg.model_config())
    if not model["noslip_primal"]:  # added 2026-12-24; off, the campaigns keep their ids
        del model["noslip_primal"]
    return finite_json(
        {
            "sim_dt_s": wcfg.sim_dt_s,
            "control_dt_s": wcfg.control_dt_s,
            "contact": contact,
            "model": model,
            "actuator": dataclasses.asdict(wcfg.actuator),
            "hold_gains": [wcfg.hold_kp_nm_rad, wcfg.hold_kd_nms_rad],
            # the tick path that runs here (the same bits; recorded so that a replay can say)
            "tick_path": resolve_tick_path(wcfg.tick_path),
            "controller": dataclasses.asdict(cfg.controller_cfg()),
            "throw_style": style_to_dict(cfg.throw_style_value()),
            # the YOLO locator's face → centre model (its default changed on 2026-12-24; the
            # oracle has none, so its campaigns keep their ids)
            **({"face_offset": cfg.face_offset} if cfg.perception == "yolo" else {}),
            # ... and its width calibration (since 2026-12-24; 1 = the boxes trusted, as before)
            **(
                {"box_width_ratio": cfg.yolo_box_width_ratio}
                if cfg.perception == "yolo" and cfg.yolo_box_width_ratio != 1.0
                else {}
            ),
        }
    )


def set_contact(world: World, cfg: EpisodeConfig, rng: np.random.Generator) -> dict[str, Any]:
    """Set this throw's robot–object contact on the (cached) world's model; returns what was set
    (stored in the result, so the throw replays). ``rng`` is the throw's contact stream: the
    ensemble draws from it; ``nominal`` and ``legacy`` ignore it."""
    pairs = _PAIRS.get(world)
    if pairs is None:
        pairs = _PAIRS[world] = _object_pairs(world)
    if cfg.contact == "legacy":
        pairs.apply_legacy(world.model)
        return {"model": "legacy"}
    ranges = cfg.contact_ranges_value()
    sample = ranges.draw(rng) if cfg.contact == "ensemble" else ranges.nominal()
    mass = OBJECTS[cfg.object_name].mass_kg
    pairs.apply(world.model, sample, mass, cfg.friction_response, cfg.friction_time_scale)
    return {"model": cfg.contact, "materials": sample.to_dict(), **_friction_settings(cfg)}


def _friction_settings(cfg: EpisodeConfig) -> dict[str, Any]:
    """The friction rows' settings where they are not MuJoCo's own (absent for ``normal``, so
    that the campaign ids and records of the episodes before 2026-12-24, all ``normal``, keep
    meaning that world, and the ``mindlin`` default's differ from them)."""
    if cfg.friction_response == "normal":
        return {}
    out: dict[str, Any] = {"friction_response": cfg.friction_response}
    if cfg.friction_time_scale != 1.0:
        out["friction_time_scale"] = cfg.friction_time_scale
    return out


def get_flight(world: World, cfg: EpisodeConfig) -> FlightModel:
    opt = world.model.opt
    key = (cfg.object_name, cfg.drag, float(world.T_world_C[2, 3]), float(opt.timestep),
           int(opt.integrator))  # fmt: skip
    f = _FLIGHTS.get(key)
    if f is None:
        f = FlightModel.from_world(world, ObjectConfig(name=cfg.object_name, drag=cfg.drag))
        _FLIGHTS[key] = f
    return f
