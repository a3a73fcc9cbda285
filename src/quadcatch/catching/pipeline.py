"""The catching pipeline: one object, used unchanged by the simulator and the hardware.

Per camera frame (30 fps), seed paper Fig. 2 B → C → D1::

    Frame → Locator → Measurement → throw-start trigger → predictor → selector → target

and per 1 kHz control tick (paper Sec. III-D2)::

    target → CatchController → JointCommand

**Honest timing** (CONTRACT "Time"). A frame is located when the camera delivers it
(``t_available_s`` = capture + delivery latency); its measurement becomes *usable* only at
``frame.t_available_s + processing_time_s`` and nothing acts on it earlier. The processing time is
configurable and defaults to the median the perception in use reports
(``locator.processing_time_s``, measured by the benchmarks). The predictor works in capture
time; the selector is asked at the tick at which the measurement became usable, and looks only
into the future from there.

**Episode log.** With a :class:`EpisodeLog`, every frame's measurement, the prediction and the
target, and every tick's command are written as JSON lines (:mod:`quadcatch.catching.episode_log`
reads them back; ``quadcatch replay`` re-runs estimation and selection on them through the very
same :class:`CatchEstimator`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from quadcatch.catching.controller import CatchController
from quadcatch.catching.episode_log import EpisodeLog
from quadcatch.catching.estimator import Estimator, FrameOutcome
from quadcatch.catching.selection import SELECTORS
from quadcatch.config import require, require_at_most, require_non_negative
from quadcatch.conventions import CATCH_METHODS, THROW_START_SPEED_M_S, X_OFFSET_M
from quadcatch.estimation.ballistic import PREDICTOR_KINDS
from quadcatch.estimation.ballistic import PREDICTORS as BALLISTIC_PREDICTORS
from quadcatch.perception.frame import Camera
from quadcatch.perception.measurement import Locator, Measurement
from quadcatch.robot.interface import JointCommand, RobotState

METHODS: tuple[str, ...] = CATCH_METHODS
PREDICTORS: tuple[str, ...] = PREDICTOR_KINDS


@dataclass(frozen=True)
class PipelineConfig:
    """How the pipeline turns frames into targets.

    Attributes:
        method: catch-point method, one of :data:`METHODS` (paper Sec. III-D1).
        predictor: trajectory predictor, one of :data:`PREDICTORS` (paper Sec. III-C is
            ``"paper"``).
        processing_time_s: time from a frame's delivery until its measurement is usable [s];
            ``None`` = the locator's own measured median (``locator.processing_time_s``).
        throw_start_speed_m_s: speed between detections above which the object has left the
            hand (paper Sec. III-C; :mod:`quadcatch.estimation.throw_start`).
        throw_start_confirm_pairs: consecutive frame pairs that must exceed that speed. The
            paper's rule is 1; we use 3 because the D455's depth noise alone makes a still
            object "move" faster than 1.5 m/s between two frames often enough at the release
            distance (σ_z ≈ 1.4 cm at 2.3 m and 640 px, so √2 σ_z / 33 ms ≈ 0.6 m/s per axis
            of noise) that single-pair triggers fired during the hand phase in our episodes
            and poisoned the fit; and one bad point spoils *two* pairs (before and after it),
            so 2 pairs still fired on single outliers. Three pairs need two bad points in a
            row; the confirming points are fed to the predictor when it fires (no data lost).
        x_offset_m: the plane-intersection method's catch plane along C's x [m].
        gmm_path: the reach mixture for ``method="gmm"``; ``None`` = the shipped default.
        arrival_offset_s: hand the controller every predicted arrival time this much late
            (< 0: early) [s] — a sensitivity knob for how much a closing strategy hangs on the
            predicted time (0 in every real use).
    """

    method: str = "gmm"
    predictor: str = "paper"
    processing_time_s: float | None = None
    throw_start_speed_m_s: float = THROW_START_SPEED_M_S
    throw_start_confirm_pairs: int = 3
    x_offset_m: float = X_OFFSET_M
    gmm_path: str | None = None
    arrival_offset_s: float = 0.0

    def __post_init__(self) -> None:
        SELECTORS.check(self.method)
        BALLISTIC_PREDICTORS.check(self.predictor)
        if self.processing_time_s is not None:
            require(
                math.isfinite(self.processing_time_s),
                f"processing_time_s must be finite, got {self.processing_time_s}",
            )
            require_non_negative("processing_time_s", self.processing_time_s)
            require_at_most(
                "processing_time_s", self.processing_time_s, 0.5,
                "longer than a useful part of the ≈ 0.5 s flight",
            )  # fmt: skip
        require(
            math.isfinite(self.arrival_offset_s) and abs(self.arrival_offset_s) <= 0.1,
            f"arrival_offset_s must be within ±0.1 s, got {self.arrival_offset_s!r}",
        )
        require(self.throw_start_speed_m_s > 0, "throw_start_speed_m_s must be > 0")
        require(
            self.throw_start_confirm_pairs >= 1,
            f"throw_start_confirm_pairs must be ≥ 1, got {self.throw_start_confirm_pairs}",
        )


class CatchPipeline:
    """Camera + locator + estimator + controller, ticked at 1 kHz by its owner.

    Args:
        camera: the frame source (simulated onboard camera, oracle frames, or a RealSense).
        locator: frame → :class:`Measurement`.
        estimator: the frame-rate logic (:class:`CatchEstimator`).
        controller: the 1 kHz catching PD.
        cfg: the pipeline's configuration (processing time...).
        log: optional episode log.
        on_outcome: optional callback for every processed measurement (videos, plots).
    """

    def __init__(
        self,
        camera: Camera,
        locator: Locator,
        estimator: Estimator,
        controller: CatchController,
        cfg: PipelineConfig,
        log: EpisodeLog | None = None,
        on_outcome: Callable[[FrameOutcome], None] | None = None,
    ) -> None:
        self.camera = camera
        self.locator = locator
        self.estimator = estimator
        self.controller = controller
        self.cfg = cfg
        self.log = log
        self.on_outcome = on_outcome
        proc = cfg.processing_time_s
        if proc is None:
            proc = float(getattr(locator, "processing_time_s", 0.0))
        self.processing_time_s = float(proc)
        self._pending: list[Measurement] = []
        self.outcomes: list[FrameOutcome] = []
        self.first_target_t_s: float | None = None

    def reset(self, state: RobotState, T_C_trunk0: np.ndarray) -> None:
        self.controller.reset(state, T_C_trunk0)
        self._pending = []
        self.outcomes = []
        self.first_target_t_s = None

    def _ingest(self, t_s: float) -> None:
        for frame in self.camera.frames_until(t_s):
            m = self.locator.locate(frame)
            t_use = max(m.t_available_s, frame.t_available_s + self.processing_time_s)
            if t_use != m.t_available_s:
                m = dataclasses.replace(m, t_available_s=t_use)
            self._pending.append(m)
        if len(self._pending) > 1:
            self._pending.sort(key=lambda mm: mm.t_available_s)

    def _velocity_at(self, t_s: float) -> np.ndarray | None:
        """The predicted object velocity at the catch time, handed to the controller with every
        target (``None`` when the estimator has no ready predictor)."""
        pred = getattr(self.estimator, "predictor", None)
        velocity = getattr(pred, "velocity", None)
        if not callable(velocity) or not getattr(pred, "ready", False):
            return None
        return np.asarray(velocity(t_s), dtype=float)

    def tick(self, state: RobotState) -> JointCommand:
        """One control tick at ``state.t_s``: take in delivered frames, act on the measurements
        that have become usable, then run the controller (:meth:`perceive`, then
        :meth:`control`)."""
        self.perceive(float(state.t_s))
        return self.control(state)

    def perceive(self, t: float) -> None:
        """The first half of a tick at ``t`` [s]: take in delivered frames and act on the
        measurements usable by then (estimator → the controller's target). Between this and
        :meth:`control`, what the pipeline holds is what the robot knows at ``t``."""
        self._ingest(t)
        while self._pending and self._pending[0].t_available_s <= t:
            m = self._pending.pop(0)
            out = self.estimator.process(m, t)
            self.outcomes.append(out)
            if out.target_position_C_m is not None and out.target_t_s is not None:
                taken = self.controller.set_target(
                    out.target_position_C_m,
                    out.target_t_s + self.cfg.arrival_offset_s,
                    self._velocity_at(out.target_t_s),
                    getattr(self.estimator, "half_width_m", None),
                )
                if taken and self.first_target_t_s is None:
                    self.first_target_t_s = t
            if self.log is not None:
                self.log.frame(out)
            if self.on_outcome is not None:
                self.on_outcome(out)

    def control(self, state: RobotState) -> JointCommand:
        """The second half of a tick: the controller's command at ``state`` (logged)."""
        t = float(state.t_s)
        cmd = self.controller.step(state)
        if self.log is not None:
            self.log.tick(t, self.controller, cmd)
        return cmd
