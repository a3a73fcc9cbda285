"""The staged close: its damping, the squeeze's start at a touch or the fallback, and touch
detection from the legs' own state."""

from __future__ import annotations

import numpy as np
import pytest

from quadcatch.catching.controller import CatchControllerConfig, TargetState
from quadcatch.catching.controller.gaps import GapSchedule
from quadcatch.catching.controller.staged import StagedClose
from quadcatch.catching.controller.target import FeetState

I3, O3 = np.eye(3), np.zeros(3)
R_FOOT = 0.023


def _staged(**kw: object) -> StagedClose:
    cfg = CatchControllerConfig(**({"stage_clearance_m": 0.004, "foot_radius_m": R_FOOT} | kw))  # type: ignore[arg-type]
    return StagedClose(cfg, GapSchedule(cfg), 8.0)


def _waiting(t_catch: float = 0.5) -> TargetState:
    tg = TargetState(center_C=np.zeros(3), gap_at_close=0.15, t_catch=t_catch, half_width=0.03)
    tg.closed, tg.t_close, tg.waiting = True, 0.4, True
    return tg


def _feet(gap: float) -> np.ndarray:
    return np.array([[0.0, -gap, 0.0], [0.0, gap, 0.0]])  # FR, FL in the trunk frame = C here


def test_the_stage_needs_a_clearance_and_a_width():
    with pytest.raises(ValueError, match="stage_clearance_m"):
        StagedClose(CatchControllerConfig(), GapSchedule(CatchControllerConfig()), 8.0)
    s = _staged()
    assert s.waits(_waiting()) and not s.waits(TargetState(np.zeros(3), 0.15))


def test_the_waiting_damping_replaces_only_the_lateral_axis():
    assert _staged().kd_waiting is None
    np.testing.assert_array_equal(_staged(stage_kd_lateral_n_s_m=3.0).kd_waiting, [8.0, 3.0, 8.0])


def test_the_squeeze_starts_at_the_fallback_without_a_touch():
    s, tg = _staged(squeeze_fallback_s=0.01), _waiting()
    g = s.gaps.stage_gap_m(tg)
    assert s.squeeze_on_touch(tg, 0.509, O3, g, FeetState(_feet(g), np.zeros((2, 3)), I3, O3)) == g
    assert tg.waiting
    got = s.squeeze_on_touch(tg, 0.510, O3, g, FeetState(_feet(g), np.zeros((2, 3)), I3, O3))
    assert not tg.waiting and tg.t_squeeze == 0.510 and got == s.gaps.closed_gap_m(tg)


def test_a_slow_push_outward_is_a_touch_and_the_squeeze_follows_after_the_delay():
    s, tg = _staged(squeeze_after_touch_s=0.002, contact_detect_m=0.003), _waiting()
    g, still = s.gaps.stage_gap_m(tg), np.zeros((2, 3))
    s.squeeze_on_touch(tg, 0.47, O3, g, FeetState(_feet(g), still, I3, O3))  # within: armed
    assert s.t_touch_s is None
    pushed = _feet(g) + np.array([[0.0, 0.0, 0.0], [0.0, 0.004, 0.0]])  # FL 4 mm outward
    s.squeeze_on_touch(tg, 0.471, O3, g, FeetState(pushed, still, I3, O3))
    assert s.t_touch_s == 0.471 and tg.waiting
    s.squeeze_on_touch(tg, 0.473, O3, g, FeetState(pushed, still, I3, O3))
    assert not tg.waiting and tg.t_squeeze == 0.473
    s.reset()
    assert s.t_touch_s is None


def test_an_outward_jump_of_the_lateral_acceleration_is_a_touch():
    s, tg = _staged(contact_detect_jump_m_s2=50.0), _waiting()
    g = s.gaps.stage_gap_m(tg)
    P = _feet(g + 0.01)  # never armed: only the jump can tell
    v = np.zeros((2, 3))
    for k, vy in enumerate([0.0, 0.0, 0.0]):
        v[1, 1] = vy
        assert not s.contact_detected(tg, 0.47 + 1e-3 * k, O3, g, FeetState(P, v, I3, O3))
    v[1, 1] = 0.1  # FL: +100 m/s² outward in one tick
    assert s.contact_detected(tg, 0.473, O3, g, FeetState(P, v, I3, O3))


def test_touches_before_the_window_are_ignored():
    s = _staged(squeeze_after_touch_s=0.0, contact_window_s=0.02, contact_detect_m=0.003)
    tg, still = _waiting(), np.zeros((2, 3))
    g = s.gaps.stage_gap_m(tg)
    s.squeeze_on_touch(tg, 0.40, O3, g, FeetState(_feet(g), still, I3, O3))
    s.squeeze_on_touch(tg, 0.401, O3, g, FeetState(_feet(g + 0.004), still, I3, O3))
    assert s.t_touch_s is None and tg.waiting  # 99 ms early: the feet settling, not the box
