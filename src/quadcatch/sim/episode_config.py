"""One episode's settings (:class:`EpisodeConfig`) and the names of its outcomes; the run
loop is :mod:`quadcatch.sim.episode`, the result :mod:`quadcatch.sim.episode_result`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from quadcatch.catching.controller_config import CatchControllerConfig
from quadcatch.catching.pipeline import PipelineConfig
from quadcatch.catching.presets import DEFAULT_CONTROLLER
from quadcatch.catching.settings import CatchSettings
from quadcatch.config import (
    coerce_kwargs,
    from_mapping,
    require,
    require_at_most,
    require_in_range,
    require_non_negative,
    require_positive,
)
from quadcatch.conventions import (
    CAMERA_LATENCY_S,
    CATCH_IMPRATIO,
    CATCH_INTEGRATOR,
    CATCH_NOSLIP_ITERATIONS,
    CATCH_NOSLIP_PRIMAL,
    CATCH_SIM_DT_S,
    DEFAULT_THROW_STYLE,
    EPISODE_STARTS,
    FLIGHT_TIME_RANGE_S,
    FLIGHT_TIME_S,
    OBJECTS,
    PERCEPTION_MODES,
    RELEASE_DISTANCE_M,
    ThrowStyle,
)
from quadcatch.perception.locate import FACE_OFFSET_MODELS
from quadcatch.registry import is_import_path
from quadcatch.robot.aim import check_aim
from quadcatch.robot.go1_model import Go1ModelConfig
from quadcatch.sim.actuator import DEFAULT_DELAY_S, DEFAULT_LAG_TAU_S, ActuatorConfig
from quadcatch.sim.contact import (
    CONTACT_MODELS,
    DEFAULT_FRICTION_RESPONSE,
    FRICTION_RESPONSES,
    ContactRanges,
    contact_ranges,
)
from quadcatch.sim.contact_pairs import check_resolvable
from quadcatch.sim.faults import FaultConfig
from quadcatch.sim.thrower import ThrowConfig, resolve_throw_style
from quadcatch.sim.world import WorldConfig

#: the :class:`~quadcatch.catching.settings.CatchSettings` fields an episode config has (the
#: release trigger and the catch plane keep the settings' defaults)
CATCH_FIELDS: tuple[str, ...] = (
    "method", "predictor", "controller", "t_thresh_s", "controller_overrides", "gmm_path",
    "processing_time_s", "arrival_offset_s",
)  # fmt: skip
PERCEPTIONS: tuple[str, ...] = PERCEPTION_MODES
STARTS: tuple[str, ...] = EPISODE_STARTS
REASONS: tuple[str, ...] = (
    "never_closed",
    "out_of_reach",
    "dropped",
    "knocked_away",
    "closed_too_early",
    "closed_too_late",
    "standup_failed",
)
TIMING_TOLERANCE_S = 0.015  # SIM-NOTES: the catch tolerates about ±15 ms
OUT_OF_REACH_CLIP_M = 0.02
HELD_FRACTION_MIN = 0.95
DROPPED_MIN_HELD_TICKS = 20


#: upper bounds of the delays an episode accepts: beyond them the object has landed before the
#: robot could see or act (a throw's flight is ≈ 0.5 s)
MAX_LATENCY_S = 0.5
MAX_ACTUATOR_S = 0.2
MIN_FLIGHT_S, MAX_FLIGHT_S = FLIGHT_TIME_RANGE_S
_FLIGHT = "longer than a useful part of the ≈ 0.5 s flight"


@dataclass(frozen=True)
class EpisodeConfig:
    """One episode's settings (defaults: CONTRACT throws, the default ``catch`` controller, oracle).

    Attributes:
        method: catch-point method (``plane``, ``min-distance``, ``gmm`` or ``pkg.mod:Class``).
        predictor: trajectory predictor (``paper``, ``ols``, ``known-g``, ``weighted`` or
            ``pkg.mod:Class``).
        aim: aim preset (``center``, ``low``, ``left``, ``right``, ``up``) or ``"x,y,z"`` in C.
        object_name: thrown object A–D.
        perception: ``oracle`` (truth through the sensor model) or ``yolo``.
        face_offset: the YOLO locator's front face → centre model (``size-range``, the default:
            κ(z)·s calibrated on the simulator's renders of lab throws of A–C
            with the shipped detector, ``scripts/face_offset_calibration.py``; ``size``: κ·s
            from the geometry alone, the live path's default until calibrated on a real camera;
            ``constant``; :class:`~quadcatch.perception.locate.LocatorConfig`).
        yolo_box_width_ratio: the YOLO locator's width calibration (the detector's half-width
            over the true one; ``LocatorConfig.box_width_ratio``; 1: the boxes trusted).
        t_thresh_s: closing threshold [s], or ``"published"`` / ``"tuned"`` (parsed to seconds
            when the config is made); ``None`` = the one tuned for ``controller`` (the paper's
            own value is 0.15 s).
        controller: named catching-controller configuration (``CONTROLLER_PRESETS`` in
            ``catching/presets.py``: ``width``, the default; ``catch``; ``squeeze``; ``paper`` =
            the seed paper's PD with a step close) or a user's preset factory.
        processing_time_s: perception processing time [s]; ``None`` = the locator's median.
        arrival_offset_s: a sensitivity knob: every predicted arrival time is handed to the
            controller this much late (< 0: early) [s] (:class:`~quadcatch.catching.pipeline.
            PipelineConfig`); 0 in every real use.
        camera_latency_s: camera delivery latency [s]; ``None`` = the camera model's default.
        depth_noise_scale: multiplies the sensor model's noise (0 = noise-free depth and pixels).
        camera_tilt_error_deg: the camera's true tilt differs from the calibrated one by this
            (the pipeline keeps using the calibrated pose) [deg].
        actuator_delay_s: command transport delay of the actuator model [s].
        actuator_lag_tau_s: torque-response time constant of the actuator model [s].
        drag: air drag on the object.
        release_distance_m: release point along C's x [m].
        flight_time_s: mean flight time to the aim point [s].
        release_time_s: nominal release time after the episode start [s].
        throw_style: how the box leaves the hand: ``lab`` (default), ``casual`` or ``tumbling``
            (CONTRACT "Throws"; :data:`~quadcatch.conventions.THROW_STYLES`).
        random_orientation, orientation_sigma_deg, long_axis, spin_axis_random,
        backspin_rev_s, spin_sigma_rev_s: override the style's field of that name
            (:class:`~quadcatch.conventions.ThrowStyle`; ``None`` keeps the style's value;
            ``spin_sigma_rev_s`` is one σ or three, along C's x, y, z, in rev/s).
        hold_s: how long the object must stay held after closing [s].
        max_time_s: hard end of the episode [s].
        gmm_path: reach mixture for ``gmm``; ``None`` = the shipped default.
        safety: pass every command through the safety layer.
        start: ``kneel`` (start in the kneeling keyframe) or ``standup`` (stand up from four
            legs first with the shipped stand-up trajectory, then throw; the episode clock then
            starts at the stand-up and the throw is released ``release_time_s`` after it).
        standup_hold_s: with ``start="standup"``, how long the kneel must hold before the throw.
        contact: robot–object contact model: ``ensemble`` (default: each throw draws its
            materials from :data:`quadcatch.sim.contact.DEFAULT_RANGES`), ``nominal`` (the middle
            of the ranges for every throw) or ``legacy`` (the project's earlier, non-physical
            soft contact; comparisons only).
        contact_ranges: fields of :class:`~quadcatch.sim.contact.ContactRanges` replacing the
            sourced ranges (sensitivity studies; a campaign's ``[episode.contact_ranges]``
            table), e.g. ``{"restitution": [0.2, 0.2]}`` pins it while the draw order stays.
        friction_response: how the contacts' friction rows respond
            (:data:`~quadcatch.sim.contact.FRICTION_RESPONSES`): ``mindlin`` (the default: their
            own time constant from the patch's tangential stiffness, Coulomb's μN while sliding;
            :func:`quadcatch.sim.contact_pairs.friction_time_s`) or ``normal`` (MuJoCo's default:
            the normal solref's time constant — a lively contact then slides with as little as a
            quarter of μN; docs/world.md).
        friction_time_scale: with ``mindlin``, the friction rows' time constant × this
            (sensitivity studies: a longer one asks the solver for less friction at once).
        sim_dt_s: physics step [s] (control stays at 1 kHz); must resolve the stiffest contact
            of the ranges (MuJoCo would otherwise clamp it; refused).
        integrator: MuJoCo integrator (:data:`~quadcatch.conventions.CATCH_INTEGRATOR`,
            ``euler``; ``implicitfast`` for comparisons, docs/world.md).
        joint_armature_kgm2: (hip, thigh, calf) armature of every leg's joints replacing the
            menagerie's 0.01 kg m² (sensitivity studies; ``None`` = the robot constants').
        joint_damping_nms_rad: (hip, thigh, calf) joint damping replacing the menagerie's
            1 / 2 / 2 N m s/rad (``None`` = the robot constants').
        noslip_iterations: MuJoCo's no-slip post-solver iterations
            (:data:`~quadcatch.conventions.CATCH_NOSLIP_ITERATIONS`; 0 = off) — for comparisons
            of the solver's cost (``benchmarks/bench_mj_step.py``, docs/architecture.md).
        noslip_primal: the no-slip remedy inside MuJoCo's Newton solver (its ``primalnoslip``
            flag; :data:`~quadcatch.conventions.CATCH_NOSLIP_PRIMAL`) instead of the PGS sweeps
            after it — for the same comparisons.
        impratio: MuJoCo's friction-to-normal impedance ratio of the elliptic cones
            (:data:`~quadcatch.conventions.CATCH_IMPRATIO`; larger makes the friction rows
            harder, MuJoCo's other remedy for creep) — for the same comparisons.
        controller_overrides: fields of :class:`~quadcatch.catching.controller.
            CatchControllerConfig` set on top of the ``controller`` preset (strategy searches,
            ablations; a campaign's ``[episode.controller_overrides]`` table).
        faults: camera, perception and command-loop faults (:class:`~quadcatch.sim.faults.
            FaultConfig`, all off by default; a campaign's ``[episode.faults]`` table).
        tick_path: ``compiled`` (default: each tick's physics steps and actuator model in one
            compiled call, :mod:`quadcatch.sim.compiled_tick`; the reference where numba is
            missing) or ``reference`` (the Python loop). The same bits; the path that ran is in
            the campaign id and each result's ``extra["tick_path"]``.
    """

    method: str = "gmm"
    predictor: str = "paper"
    aim: str = "center"
    object_name: str = "B"
    perception: str = "oracle"
    face_offset: str = "size-range"
    yolo_box_width_ratio: float = 1.0
    t_thresh_s: float | str | None = None
    controller: str = DEFAULT_CONTROLLER
    processing_time_s: float | None = None
    arrival_offset_s: float = 0.0
    camera_latency_s: float | None = None
    depth_noise_scale: float = 1.0
    camera_tilt_error_deg: float = 0.0
    actuator_delay_s: float = DEFAULT_DELAY_S
    actuator_lag_tau_s: float = DEFAULT_LAG_TAU_S
    drag: bool = True
    release_distance_m: float = RELEASE_DISTANCE_M
    flight_time_s: float = FLIGHT_TIME_S
    release_time_s: float = 0.4
    throw_style: str = DEFAULT_THROW_STYLE
    random_orientation: bool | None = None
    orientation_sigma_deg: float | None = None
    long_axis: str | None = None
    spin_axis_random: bool | None = None
    backspin_rev_s: float | None = None
    spin_sigma_rev_s: float | tuple[float, float, float] | None = None
    hold_s: float = 1.0
    max_time_s: float = 4.0
    gmm_path: str | None = None
    safety: bool = True
    start: str = "kneel"
    standup_hold_s: float = 0.5
    contact: str = "ensemble"
    contact_ranges: dict[str, Any] = field(default_factory=dict)
    friction_response: str = DEFAULT_FRICTION_RESPONSE
    friction_time_scale: float = 1.0
    sim_dt_s: float = CATCH_SIM_DT_S
    integrator: str = CATCH_INTEGRATOR
    joint_armature_kgm2: tuple[float, float, float] | None = None
    joint_damping_nms_rad: tuple[float, float, float] | None = None
    noslip_iterations: int = CATCH_NOSLIP_ITERATIONS
    noslip_primal: bool = CATCH_NOSLIP_PRIMAL
    impratio: float = CATCH_IMPRATIO
    controller_overrides: dict[str, Any] = field(default_factory=dict)
    faults: FaultConfig = field(default_factory=FaultConfig)
    tick_path: str = "compiled"

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> EpisodeConfig:
        """The config from a mapping of its fields (a campaign's ``[episode]`` table, a
        manifest's): unknown keys and wrong types raise :class:`~quadcatch.errors.ConfigError`
        naming them and the valid ones."""
        return cls(**coerce_kwargs(cls, data))

    def __post_init__(self) -> None:
        require(
            isinstance(self.controller_overrides, dict),
            f"controller_overrides must be a table of controller settings, got "
            f"{self.controller_overrides!r}",
        )
        # method, predictor, processing time, arrival offset, threshold, controller, overrides:
        # the fields of the catching settings that an episode names (its flat TOML names)
        catch = CatchSettings(**{name: getattr(self, name) for name in CATCH_FIELDS})
        object.__setattr__(self, "t_thresh_s", catch.t_thresh_s)  # "published" → 0.15
        object.__setattr__(self, "_catch", catch)
        check_aim(self.aim)  # a preset or x,y,z near the robot (mm typed for m named)
        self._check_perception()
        self._check_throw_and_robot()
        self._check_world()
        self._check_faults()

    def _check_perception(self) -> None:
        """The locator's models, the object, the perception mode, the camera model's settings."""
        require(
            self.face_offset in FACE_OFFSET_MODELS,
            f"unknown face_offset {self.face_offset!r}; choose one of "
            f"{', '.join(FACE_OFFSET_MODELS)}",
        )
        require(
            math.isfinite(self.yolo_box_width_ratio) and 0.5 <= self.yolo_box_width_ratio <= 2.0,
            f"yolo_box_width_ratio must be in [0.5, 2] (the detector's half-width over the true "
            f"one), got {self.yolo_box_width_ratio!r}",
        )
        require(
            self.object_name in OBJECTS,
            f"unknown object {self.object_name!r}; choose one of {', '.join(OBJECTS)}",
        )
        require(
            self.perception in PERCEPTIONS or is_import_path(self.perception),
            f"unknown perception {self.perception!r}; choose one of {', '.join(PERCEPTIONS)} or "
            "a locator class as pkg.module:MyLocator",
        )
        if self.camera_latency_s is not None:
            require_non_negative("camera_latency_s", self.camera_latency_s)
            require_at_most("camera_latency_s", self.camera_latency_s, MAX_LATENCY_S, _FLIGHT)
        require_non_negative("depth_noise_scale", self.depth_noise_scale)
        require_at_most("depth_noise_scale", self.depth_noise_scale, 100.0, "× the D455's noise")
        require_in_range("camera_tilt_error_deg", self.camera_tilt_error_deg, -45.0, 45.0,
                         "a camera mounted that far off sees no throw")  # fmt: skip

    def _check_throw_and_robot(self) -> None:
        """The actuator model, the throw, the hold and the episode's length, the start."""
        require_non_negative("actuator_delay_s", self.actuator_delay_s)
        require_at_most("actuator_delay_s", self.actuator_delay_s, MAX_ACTUATOR_S, _FLIGHT)
        require_non_negative("actuator_lag_tau_s", self.actuator_lag_tau_s)
        require_at_most("actuator_lag_tau_s", self.actuator_lag_tau_s, MAX_ACTUATOR_S, _FLIGHT)
        require_positive("release_distance_m", self.release_distance_m)
        require_at_most("release_distance_m", self.release_distance_m, 10.0, "a throw, not a shot")
        require_in_range("flight_time_s", self.flight_time_s, MIN_FLIGHT_S, MAX_FLIGHT_S,
                         "a throw at the robot")  # fmt: skip
        require_in_range("release_time_s", self.release_time_s, 0.0, 10.0, "a pause, not a run")
        self.throw_style_value()  # validates the style and its overrides (spin σ ≤ 20 rev/s)
        require_positive("hold_s", self.hold_s)
        require_at_most("hold_s", self.hold_s, 60.0, "a hold check, not a long run")
        require(self.max_time_s > self.release_time_s, "max_time_s must exceed release_time_s")
        require_at_most("max_time_s", self.max_time_s, 60.0, "an episode, not a long run")
        require(
            self.start in STARTS, f"start must be one of {', '.join(STARTS)}, got {self.start!r}"
        )
        require_positive("standup_hold_s", self.standup_hold_s)
        require_at_most("standup_hold_s", self.standup_hold_s, 60.0, "a pause, not a long run")

    def _check_world(self) -> None:
        """The contact model and its ranges against the physics step, the world's settings."""
        require(
            self.contact in CONTACT_MODELS,
            f"unknown contact model {self.contact!r}; choose one of {', '.join(CONTACT_MODELS)}",
        )
        require(
            self.friction_response in FRICTION_RESPONSES,
            f"unknown friction_response {self.friction_response!r}; choose one of "
            f"{', '.join(FRICTION_RESPONSES)}",
        )
        require_positive("friction_time_scale", self.friction_time_scale)
        require_positive("sim_dt_s", self.sim_dt_s)
        ranges = self.contact_ranges_value()
        if self.contact != "legacy":
            check_resolvable(ranges, (OBJECTS[self.object_name].mass_kg,), self.sim_dt_s)
        self.world_config()  # validates sim_dt_s against the 1 kHz control period, the joints

    def _check_faults(self) -> None:
        """The fault table (a mapping becomes a :class:`FaultConfig`) against the latency."""
        if isinstance(self.faults, Mapping):
            faults = from_mapping(FaultConfig, self.faults, prefix="faults.")
            object.__setattr__(self, "faults", faults)
        require(
            isinstance(self.faults, FaultConfig),
            f"faults must be a table of fault settings, got {self.faults!r}",
        )
        if self.faults.jitter_s:
            latency = CAMERA_LATENCY_S if self.camera_latency_s is None else self.camera_latency_s
            require(
                self.faults.jitter_s <= latency,
                f"faults.jitter_s ({self.faults.jitter_s}) must not exceed the camera latency "
                f"({latency} s): a frame cannot arrive before it is captured",
            )

    @property
    def catch_settings(self) -> CatchSettings:
        """How the pipeline catches (:class:`~quadcatch.catching.settings.CatchSettings`), made
        once from this config's fields."""
        return self._catch  # type: ignore[attr-defined]

    def controller_cfg(self) -> CatchControllerConfig:
        """The controller's configuration: the preset, the threshold in effect, the overrides."""
        return self.catch_settings.controller_config

    @property
    def t_thresh_value_s(self) -> float:
        """The closing threshold in effect [s]: ``t_thresh_s``, or the controller's tuned one."""
        return self.catch_settings.t_thresh_value_s

    def throw_style_value(self) -> ThrowStyle:
        """The throw style in effect: ``throw_style`` with the fields set here replacing its."""
        return resolve_throw_style(
            self.throw_style,
            random_orientation=self.random_orientation,
            orientation_sigma_deg=self.orientation_sigma_deg,
            long_axis=self.long_axis,
            spin_axis_random=self.spin_axis_random,
            backspin_rev_s=self.backspin_rev_s,
            spin_sigma_rev_s=self.spin_sigma_rev_s,
        )

    def contact_ranges_value(self) -> ContactRanges:
        """The contact ranges in effect: the sourced ones with ``contact_ranges`` replacing
        fields (:func:`quadcatch.sim.contact.contact_ranges`)."""
        require(
            isinstance(self.contact_ranges, Mapping),
            f"contact_ranges must be a table of ContactRanges fields, got {self.contact_ranges!r}",
        )
        return contact_ranges(self.contact_ranges)

    def pipeline_config(self) -> PipelineConfig:
        """The pipeline's configuration (:attr:`catch_settings`')."""
        return self.catch_settings.pipeline

    def throw_config(self) -> ThrowConfig:
        return ThrowConfig(
            object=self.object_name,
            drag=self.drag,
            release_distance_m=self.release_distance_m,
            flight_time_s=self.flight_time_s,
            release_time_s=self.release_time_s,
            style=self.throw_style_value(),
        )

    def world_config(self) -> WorldConfig:
        return WorldConfig(
            sim_dt_s=self.sim_dt_s,
            model=Go1ModelConfig(
                integrator=self.integrator,
                noslip_iterations=self.noslip_iterations,
                noslip_primal=self.noslip_primal,
                impratio=self.impratio,
                joint_armature_kgm2=self.joint_armature_kgm2,
                joint_damping_nms_rad=self.joint_damping_nms_rad,
            ),
            actuator=ActuatorConfig(
                delay_s=self.actuator_delay_s, lag_tau_s=self.actuator_lag_tau_s
            ),
            tick_path=self.tick_path,
        )
