"""The frame-rate half of the catching pipeline — throw start → predictor → catch-point
selector (seed paper Fig. 2 C → D1) — and the one builder of it that the pipeline, ``quadcatch
replay``, ``quadcatch predict`` and the live path share (:func:`build_estimator`), so the same
measurements give the same targets on every path."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from quadcatch.catching.reach_gmm import ReachGmm, load_gmm
from quadcatch.catching.selection import Selector, make_selector, search_horizon
from quadcatch.estimation.ballistic import make_predictor
from quadcatch.estimation.protocols import Predictor, ThrowStart
from quadcatch.estimation.throw_start import ThrowStartDetector
from quadcatch.perception.measurement import Measurement

if TYPE_CHECKING:
    from quadcatch.catching.pipeline import PipelineConfig


class Estimator(Protocol):
    """The frame-rate half the pipeline runs (:class:`CatchEstimator`, or a stand-in such as
    the demonstrations' operator): a measurement and the time it became usable in, what it made
    of it out."""

    def process(self, m: Measurement, t_now_s: float) -> FrameOutcome: ...


def build_throw_start(speed_m_s: float, confirm_pairs: int = 3) -> ThrowStartDetector:
    """The release trigger (:class:`quadcatch.estimation.throw_start.ThrowStartDetector`)."""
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
                    assert old.p_C_m is not None  # only valid measurements are kept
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


def build_estimator(
    pcfg: PipelineConfig,
    center_C_m: Sequence[float] | np.ndarray,
    ground_z_C_m: float | None,
    *,
    gmm: ReachGmm | None = None,
    max_stored_points: int | None = None,
) -> CatchEstimator:
    """The :class:`CatchEstimator` of a :class:`~quadcatch.catching.pipeline.PipelineConfig`:
    its predictor, its catch-point method on a workspace of nominal centre ``center_C_m`` [m, C]
    above a floor at ``ground_z_C_m`` [m, C] (``None``: no floor, the default search horizon),
    and its release trigger (speed, confirming pairs).

    Args:
        gmm: the reach mixture for ``method="gmm"`` (default: loaded from ``pcfg.gmm_path``).
        max_stored_points: the predictor's point store (default its own; a long CSV track
            replayed by ``quadcatch predict`` needs more).
    """
    if pcfg.method == "gmm" and gmm is None:
        gmm = load_gmm(pcfg.gmm_path)
    selector = make_selector(
        pcfg.method,
        x_offset_m=pcfg.x_offset_m,
        center_m=tuple(float(v) for v in center_C_m),
        gmm=gmm if pcfg.method == "gmm" else None,
        horizon=search_horizon(ground_z_C_m),
    )
    kw = {} if max_stored_points is None else {"max_stored_points": int(max_stored_points)}
    return CatchEstimator(
        make_predictor(pcfg.predictor, **kw),
        selector,
        build_throw_start(pcfg.throw_start_speed_m_s, pcfg.throw_start_confirm_pairs),
    )
