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
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from quadcatch.catching.controller import CatchController
from quadcatch.catching.episode_log import EpisodeLog
from quadcatch.catching.selection import SELECTORS, Selector
from quadcatch.config import require, require_at_most, require_non_negative
from quadcatch.conventions import CATCH_METHODS, THROW_START_SPEED_M_S, X_OFFSET_M
from quadcatch.estimation.ballistic import PREDICTOR_KINDS
from quadcatch.estimation.ballistic import PREDICTORS as BALLISTIC_PREDICTORS
from quadcatch.estimation.protocols import Predictor, ThrowStart
from quadcatch.perception.frame import Camera
from quadcatch.perception.measurement import Locator, Measurement
from quadcatch.robot.interface import JointCommand, RobotState

METHODS: tuple[str, ...] = CATCH_METHODS
PREDICTORS: tuple[str, ...] = PREDICTOR_KINDS
DEFAULT_GMM_PATH: Path = Path(__file__).with_name("assets") / "reach_gmm.json"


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


def gmm_json(path: str | Path | None) -> dict[str, Any]:
    """The reach-GMM file's JSON (for embedding into an episode log), validated by loading it."""
    load_gmm(path)
    p = Path(path) if path is not None else DEFAULT_GMM_PATH
    data: dict[str, Any] = json.loads(p.read_text(encoding="utf-8"))
    return data


def load_gmm(path: str | Path | None) -> Any:
    """The reach mixture from ``path`` (``None`` = the shipped default).

    Raises:
        ArtifactError / DataError / ConfigError (all :class:`~quadcatch.errors.InputError`): a
            missing or malformed file, named with how to fix it.
    """
    from quadcatch.catching.reach_gmm import ReachGmm
    from quadcatch.errors import ArtifactError
    from quadcatch.fileio import input_problem

    p = Path(path) if path is not None else DEFAULT_GMM_PATH
    hint = (
        "run `quadcatch demos collect` then `quadcatch demos fit` to make one"
        if path is None
        else "give an existing file written by `quadcatch demos fit`"
    )
    problem = input_problem(p)  # a folder, a FIFO, a device, a link to one: named as what it is
    if problem is not None:
        raise ArtifactError(f"GMM file {p} {problem}; {hint}")
    try:
        return ReachGmm.load(p)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ArtifactError(
            f"GMM file {p} is not a valid reach-GMM JSON ({type(exc).__name__}: {exc}); "
            "regenerate it with `quadcatch demos fit`"
        ) from None


def build_throw_start(speed_m_s: float, confirm_pairs: int = 3) -> Any:
    """The release trigger (:class:`quadcatch.estimation.throw_start.ThrowStartDetector`)."""
    from quadcatch.estimation.throw_start import ThrowStartDetector

    return ThrowStartDetector(speed_threshold_m_s=speed_m_s, confirm_pairs=confirm_pairs)


@dataclass(frozen=True)
class FrameOutcome:
    """What the estimator made of one measurement."""

    measurement: Measurement
    t_processed_s: float
    throw_started: bool
    used: bool
    prediction: dict[str, Any] | None
    target_position_C_m: np.ndarray | None
    target_t_s: float | None
    target_reason: str | None

    def target_dict(self) -> dict[str, Any]:
        return {
            "position_m": None
            if self.target_position_C_m is None
            else [float(v) for v in self.target_position_C_m],
            "t_s": self.target_t_s,
            "reason": self.target_reason,
        }


class CatchEstimator:
    """The frame-rate half of the pipeline: throw start → predictor → selector.

    Pure (no clock, no IO): fed measurements in the order they became usable, with the time at
    which each did, it gives the same targets bit for bit — which is how ``quadcatch replay``
    reproduces a logged episode.

    When the trigger needs several fast frame pairs in a row (``confirm_pairs`` of the
    detector), the points that confirmed it — all of them already moving faster than the
    threshold, the paper's criterion — are fed to the predictor too when it fires, oldest first,
    so the confirmation costs no data.

    The object's half-width (:attr:`half_width_m`) is the median of the last ``width_frames``
    measured widths (a detector's box at the object's depth) since the throw started; ``None``
    when the locator measures none.
    """

    def __init__(
        self,
        predictor: Predictor,
        selector: Selector,
        throw_start: ThrowStart,
        width_frames: int = 3,
    ) -> None:
        if width_frames < 1:
            raise ValueError(f"width_frames must be ≥ 1, got {width_frames}")
        self.predictor = predictor
        self.selector = selector
        self.throw_start = throw_start
        self.started = False
        self._recent: list[Measurement] = []
        self._width_frames = int(width_frames)
        self._widths: list[float] = []
        self.half_width_m: float | None = None

    def _note_width(self, m: Measurement) -> None:
        if m.half_width_m is None:
            return
        self._widths = [*self._widths[1 - self._width_frames :], m.half_width_m]
        w = sorted(self._widths)
        n = len(w)
        self.half_width_m = w[n // 2] if n % 2 else 0.5 * (w[n // 2 - 1] + w[n // 2])

    def process(self, m: Measurement, t_now_s: float) -> FrameOutcome:
        used = False
        if m.ok and m.p_C_m is not None:
            if not self.started and self.throw_start.update(m.t_capture_s, m.p_C_m):
                self.started = True
                extra = int(getattr(self.throw_start, "confirm_pairs", 1)) - 1
                for old in self._recent[len(self._recent) - extra :] if extra > 0 else []:
                    self.predictor.update(old.t_capture_s, old.p_C_m, old.cov_C_m2)
                self._recent = []
            if self.started:
                used = bool(self.predictor.update(m.t_capture_s, m.p_C_m, m.cov_C_m2))
                self._note_width(m)
            else:
                self._recent = [*self._recent[-8:], m]
        prediction: dict[str, Any] | None = None
        pos: np.ndarray | None = None
        t_catch: float | None = None
        reason: str | None = "no_prediction"
        if self.started and self.predictor.ready:
            prediction = {
                "t0": float(self.predictor.t0),
                "n_used": int(self.predictor.n_used),
                "coefficients": {
                    k: [float(c) for c in v] for k, v in self.predictor.coefficients().items()
                },
            }
            target = self.selector.select(self.predictor, t_now_s)
            if target:
                pos = np.asarray(target.position_m, dtype=float).copy()
                t_catch = float(target.t_s)  # type: ignore[arg-type]  # set when truthy
                reason = None
            else:
                reason = str(getattr(target, "reason", None) or "no_target")
        return FrameOutcome(m, t_now_s, self.started, used, prediction, pos, t_catch, reason)


def measurement_dict(m: Measurement) -> dict[str, Any]:
    """A measurement as a JSON-able dict (exact floats)."""
    return {
        "t_capture_s": float(m.t_capture_s),
        "t_available_s": float(m.t_available_s),
        "p_C_m": None if m.p_C_m is None else [float(v) for v in m.p_C_m],
        "cov_C_m2": None if m.cov_C_m2 is None else [[float(v) for v in r] for r in m.cov_C_m2],
        "reason": m.reason,
        "source": m.source,
        "pixel_uv": None if m.pixel_uv is None else [float(v) for v in m.pixel_uv],
        "confidence": None if m.confidence is None else float(m.confidence),
        "half_width_m": None if m.half_width_m is None else float(m.half_width_m),
    }


def measurement_from_dict(d: dict[str, Any]) -> Measurement:
    """Inverse of :func:`measurement_dict` (raises KeyError/TypeError/ValueError if malformed)."""
    return Measurement(
        t_capture_s=float(d["t_capture_s"]),
        t_available_s=float(d["t_available_s"]),
        p_C_m=None if d["p_C_m"] is None else np.asarray(d["p_C_m"], dtype=float),
        cov_C_m2=None if d["cov_C_m2"] is None else np.asarray(d["cov_C_m2"], dtype=float),
        reason=d["reason"],
        source=str(d.get("source", "log")),
        half_width_m=None if d.get("half_width_m") is None else float(d["half_width_m"]),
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
        estimator: CatchEstimator,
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
        target (``None`` when the estimator has no ready predictor). Until 2026-12-23 only a
        controller with a follow phase (``follow_s > 0``) got it; a strategy that needs it got
        none, silently."""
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
