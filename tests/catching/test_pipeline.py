"""The pipeline's frame-rate logic and timing rules, with a scripted camera and locator (no
simulator): a measurement acts only once usable, rejected ones never feed the predictor, the
throw-start gate, exact targets on a noiseless parabola, the log and its errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.catching.controller import CatchController
from quadcatch.catching.controller_config import CatchControllerConfig
from quadcatch.catching.episode_log import EpisodeLog, read_log
from quadcatch.catching.estimator import CatchEstimator, build_throw_start
from quadcatch.catching.pipeline import CatchPipeline, PipelineConfig
from quadcatch.catching.replay import replay
from quadcatch.catching.selection import make_selector
from quadcatch.conventions import GRAVITY_M_S2
from quadcatch.errors import ConfigError, InputError
from quadcatch.estimation.ballistic import make_predictor
from quadcatch.perception.camera import Intrinsics
from quadcatch.perception.frame import Frame
from quadcatch.perception.measurement import Measurement
from quadcatch.robot.go1_constants import KNEEL_TRUNK_QUAT, kneel_q
from quadcatch.robot.interface import JointCommand, RobotState

K = Intrinsics.from_hfov(640, 480, 90.0)
P0 = np.array([2.0, 0.05, 0.45])
V0 = np.array([-4.0, -0.1, 1.0])
T_RELEASE = 0.2


def truth(t: float) -> np.ndarray:
    """At rest in the hand until T_RELEASE, then a noiseless parabola (paper Sec. III-C)."""
    if t < T_RELEASE:
        return P0.copy()
    tau = t - T_RELEASE
    return P0 + V0 * tau + np.array([0.0, 0.0, -0.5 * GRAVITY_M_S2 * tau * tau])


class ScriptedCamera:
    """Frames every 1/30 s with the truth, delivered ``latency_s`` after capture."""

    def __init__(self, latency_s: float) -> None:
        self.latency_s = latency_s
        self.k = 0
        self.intrinsics = K

    def frames_until(self, t_s: float) -> list[Frame]:
        out = []
        while self.k / 30.0 + self.latency_s <= t_s + 1e-12:
            tc = self.k / 30.0
            out.append(Frame(self.k, tc, tc + self.latency_s, None, None, K, np.eye(4),
                             truth_p_C_m=truth(tc)))  # fmt: skip
            self.k += 1
        return out

    def close(self) -> None: ...


class TruthLocator:
    """Exact truth; every ``reject_every``-th frame rejected (no depth)."""

    name = "truth"

    def __init__(self, processing_time_s: float = 0.0, reject_every: int = 0) -> None:
        self.processing_time_s = processing_time_s
        self.reject_every = reject_every

    def locate(self, frame: Frame) -> Measurement:
        if self.reject_every and frame.index % self.reject_every == 0:
            return Measurement.rejected(frame.t_capture_s, frame.t_available_s, "no_depth")
        return Measurement(frame.t_capture_s, frame.t_available_s, p_C_m=frame.truth_p_C_m,
                           source=self.name)  # fmt: skip


class BoxWorkspace:
    nominal_center_C = np.array([0.22, 0.0, -0.07])

    def nearest_reachable(self, p: np.ndarray, closed: bool) -> np.ndarray:
        return np.clip(p, [0.12, -0.15, -0.3], [0.38, 0.15, 0.3])


def _state(t: float) -> RobotState:
    z = np.zeros(12)
    return RobotState(t, kneel_q(), z, z, np.array(KNEEL_TRUNK_QUAT), np.zeros(3), np.zeros(3))


def _T0() -> np.ndarray:
    from quadcatch.geometry import quat_to_matrix as quat_wxyz_to_matrix

    T = np.eye(4)
    T[:3, :3] = quat_wxyz_to_matrix(np.array(KNEEL_TRUNK_QUAT))
    T[:3, 3] = -T[:3, :3] @ np.array([0.1881, 0.0, 0.0])
    return T


def _pipeline(method="plane", latency=0.05, processing=None, locator=None, log=None):
    cfg = PipelineConfig(method=method, processing_time_s=processing)
    est = CatchEstimator(
        make_predictor("paper"),
        make_selector(method, x_offset_m=0.25, center_m=tuple(BoxWorkspace.nominal_center_C)),
        build_throw_start(cfg.throw_start_speed_m_s, cfg.throw_start_confirm_pairs),
    )
    ctl = CatchController(CatchControllerConfig(t_thresh_s=0.1), BoxWorkspace(),
                          lambda s: JointCommand.pd(kneel_q(), 60.0, 2.0))  # fmt: skip
    pipe = CatchPipeline(ScriptedCamera(latency), locator or TruthLocator(0.012), est, ctl, cfg,
                         log=log)  # fmt: skip
    pipe.reset(_state(0.0), _T0())
    return pipe


def _run(pipe: CatchPipeline, t_end: float = 0.9) -> None:
    for i in range(round(t_end * 1000)):
        pipe.tick(_state(i * 1e-3))


def test_a_measurement_acts_only_once_usable():
    pipe = _pipeline(latency=0.05, processing=0.02)
    _run(pipe)
    assert pipe.outcomes
    for o in pipe.outcomes:
        m = o.measurement
        assert m.t_available_s == pytest.approx(m.t_capture_s + 0.05 + 0.02)
        assert o.t_processed_s >= m.t_available_s - 1e-12
        assert o.t_processed_s < m.t_available_s + 1e-3  # at the first tick it is allowed
    # no target before the first capture + latency + processing
    assert pipe.first_target_t_s is not None
    assert pipe.first_target_t_s >= 0.0 + 0.05 + 0.02


def test_processing_time_defaults_to_the_locators_median():
    pipe = _pipeline(latency=0.0, processing=None, locator=TruthLocator(0.012))
    assert pipe.processing_time_s == 0.012
    _run(pipe, 0.2)
    o = pipe.outcomes[0]
    assert o.measurement.t_available_s == pytest.approx(o.measurement.t_capture_s + 0.012)


def test_throw_start_gate_and_rejections():
    pipe = _pipeline(locator=TruthLocator(0.0, reject_every=4))
    _run(pipe)
    still = [o for o in pipe.outcomes if o.measurement.t_capture_s < T_RELEASE - 1e-9]
    assert still and not any(o.used for o in still)  # at rest in the hand: never used
    rejected = [o for o in pipe.outcomes if not o.measurement.ok]
    assert rejected and not any(o.used for o in rejected)
    assert any(o.used for o in pipe.outcomes)


def test_noiseless_parabola_gives_the_exact_plane_target():
    pipe = _pipeline(method="plane", latency=0.05, processing=0.0)
    _run(pipe)
    last = [o for o in pipe.outcomes if o.target_position_C_m is not None][-1]
    t_hit = T_RELEASE + (0.25 - P0[0]) / V0[0]
    assert last.target_t_s == pytest.approx(t_hit, abs=1e-6)
    assert np.allclose(last.target_position_C_m, truth(t_hit), atol=2e-3)
    assert pipe.controller.closed
    assert pipe.controller.t_close_s == pytest.approx(t_hit - 0.1, abs=1.01e-3)


def test_the_predicted_velocity_reaches_every_controller():
    # a controller without a follow phase gets the object's predicted velocity at the catch
    # time too (until 2026-12-23 only one with follow_s > 0 did, and others got None silently)
    pipe = _pipeline(method="plane", latency=0.05, processing=0.0)
    assert pipe.controller.cfg.follow_s == 0.0
    _run(pipe)
    t_hit = T_RELEASE + (0.25 - P0[0]) / V0[0]
    v_true = V0 + np.array([0.0, 0.0, -GRAVITY_M_S2 * (t_hit - T_RELEASE)])
    v = pipe.controller.velocity_C_m_s
    assert v is not None and np.allclose(v, v_true, atol=0.05)


def test_log_round_trip_and_exact_replay(tmp_path):
    header = {"pipeline": {"method": "plane", "predictor": "paper", "x_offset_m": 0.25,
                           "throw_start_speed_m_s": 1.5, "throw_start_confirm_pairs": 2},
              "center_C_m": BoxWorkspace.nominal_center_C.tolist(), "gmm": None}  # fmt: skip
    path = tmp_path / "log.jsonl"
    log = EpisodeLog(path, header)
    pipe = _pipeline(log=log)
    _run(pipe, 0.7)
    log.result({"t_close_s": pipe.controller.t_close_s})
    log.close()
    back = read_log(path)
    assert len(back.frames) == len(pipe.outcomes) and len(back.ticks) == 700
    assert replay(back).exact
    assert not replay(back, method="min-distance").exact


def test_bad_pipeline_settings():
    with pytest.raises(ConfigError, match="unknown catch method"):
        PipelineConfig(method="nearest")
    with pytest.raises(ConfigError, match="unknown predictor"):
        PipelineConfig(predictor="kalman")
    with pytest.raises(ConfigError):
        PipelineConfig(processing_time_s=-0.01)
    with pytest.raises(InputError, match="cannot import"):
        make_selector("nosuchpkg.mod:Cls")
    with pytest.raises(ConfigError, match="gmm needs a fitted ReachGmm"):
        make_selector("gmm")
    with pytest.raises(InputError, match="without select"):
        make_selector("quadcatch.catching.selection:SearchHorizon")


def test_user_method_by_import_path():
    sel = make_selector("quadcatch.catching.selection:PlaneIntersection")
    assert hasattr(sel, "select")
    assert PipelineConfig(method="quadcatch.catching.selection:PlaneIntersection")


def test_the_confirming_points_feed_the_predictor_when_the_trigger_fires():
    """With 3 confirming pairs the trigger fires at the 3rd fast pair; the two points before
    the firing one (already moving) are fed too, so the predictor is ready at once."""
    pipe = _pipeline(latency=0.0, processing=0.0)
    _run(pipe, 0.5)
    first = next(o for o in pipe.outcomes if o.throw_started)
    assert first.used and first.prediction is not None
    assert first.prediction["n_used"] == 3
    # and it fires only once three consecutive pairs were fast: no still point is in the fit
    assert first.prediction["t0"] >= T_RELEASE - 1e-9


def test_one_outlier_does_not_start_the_throw():
    """A single bad point makes the two pairs around it fast; three pairs are needed."""

    class OneOutlier(TruthLocator):
        def locate(self, frame: Frame) -> Measurement:
            m = super().locate(frame)
            if frame.index == 2 and m.p_C_m is not None:
                bad = m.p_C_m + np.array([0.2, 0.0, 0.0])
                return Measurement(m.t_capture_s, m.t_available_s, p_C_m=bad)
            return m

    pipe = _pipeline(latency=0.0, processing=0.0, locator=OneOutlier())
    _run(pipe, T_RELEASE - 0.01)
    assert not any(o.throw_started for o in pipe.outcomes)


@settings(max_examples=15, deadline=None)
@given(latency=st.floats(0.0, 0.15), processing=st.floats(0.0, 0.05))
def test_latency_rule_property(latency, processing):
    """Whatever the latency and processing time, every measurement is acted on at the first
    tick at or after capture + latency + processing, never before."""
    pipe = _pipeline(latency=latency, processing=processing)
    _run(pipe, 0.35)
    assert pipe.outcomes
    for o in pipe.outcomes:
        usable = o.measurement.t_capture_s + latency + processing
        assert usable - 1e-9 <= o.t_processed_s < usable + 1e-3 + 1e-9


class WidthLocator(TruthLocator):
    """Exact truth with a measured half-width per frame: ``widths[frame.index % len]``."""

    def __init__(self, widths: list[float | None]) -> None:
        super().__init__()
        self.widths = widths

    def locate(self, frame: Frame) -> Measurement:
        w = self.widths[frame.index % len(self.widths)]
        return dataclasses.replace(super().locate(frame), half_width_m=w)


def test_the_median_of_the_last_three_widths_reaches_the_controller():
    # one wild width in three (a box cut by the image border, say) never reaches the feet
    pipe = _pipeline(locator=WidthLocator([0.04, 0.09, 0.041]))
    seen: list[float | None] = []
    set_target = pipe.controller.set_target

    def spy(p, t, v=None, w=None):
        seen.append(w)
        return set_target(p, t, v, w)

    pipe.controller.set_target = spy  # type: ignore[method-assign]
    _run(pipe)
    assert pipe.estimator.started and seen
    assert all(w is not None and 0.04 <= w <= 0.041 for w in seen[2:]), seen
    assert pipe.controller.half_width_m is not None
    assert 0.04 <= pipe.controller.half_width_m <= 0.041


def test_no_measured_width_leaves_the_controller_without_one():
    pipe = _pipeline(locator=WidthLocator([None]))
    _run(pipe)
    assert pipe.estimator.half_width_m is None and pipe.controller.half_width_m is None


def test_the_arrival_offset_shifts_every_time_the_controller_is_told():
    plain, late = _pipeline(), _pipeline()
    late.cfg = PipelineConfig(method="plane", arrival_offset_s=0.01)
    _run(plain), _run(late)
    assert plain.controller.t_catch_s is not None and late.controller.t_catch_s is not None
    assert late.controller.t_catch_s == pytest.approx(plain.controller.t_catch_s + 0.01)
    with pytest.raises(ConfigError, match="arrival_offset_s"):
        PipelineConfig(arrival_offset_s=0.5)
