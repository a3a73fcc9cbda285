"""The feet's centre: the open feet's glide, the closed centre's offset, give-way and hold move,
the fall matched to the object's, in closed form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.catching.controller import CatchControllerConfig, TargetState
from quadcatch.catching.controller.centre import ApproachGlide, ClosedCentre, FallMatch


def _cfg(**kw: object) -> CatchControllerConfig:
    return CatchControllerConfig(**kw)  # type: ignore[arg-type]


def _target(c=(0.25, 0.0, -0.05), **kw: object) -> TargetState:
    return TargetState(center_C=np.array(c, float), gap_at_close=0.15, **kw)  # type: ignore[arg-type]


def test_the_glide_needs_a_speed():
    with pytest.raises(ValueError, match="approach_speed_m_s"):
        ApproachGlide(_cfg())


@given(st.floats(0.0, 0.2), st.integers(1, 60))
@settings(max_examples=50, deadline=None)
def test_the_glide_moves_at_most_its_speed_and_arrives(d, ticks):
    glide = ApproachGlide(_cfg(approach_speed_m_s=1.0))
    start = np.array([0.25, 0.0, -0.05])
    glide.reset(start)
    tg = _target(c=start + np.array([0.0, 0.0, d]))
    for k in range(ticks + 1):
        m = glide.centre(tg, 0.001 * k)
    moved = float(np.linalg.norm(m - start))
    assert moved == pytest.approx(min(d, 0.001 * ticks), abs=1e-12)


def test_the_deadline_glide_speeds_up_to_arrive_in_time():
    glide = ApproachGlide(_cfg(approach_speed_m_s=0.5, approach_deadline_s=0.05,
                               approach_speed_max_m_s=3.0))  # fmt: skip
    assert glide.deadline_speed_m_s(0.1, 0.5, 0.2) == pytest.approx(2.0)  # 0.2 m in 0.1 s
    assert glide.deadline_speed_m_s(0.1, 0.5, 0.01) == 0.5  # the slow speed is enough
    assert glide.deadline_speed_m_s(0.01, 0.5, 0.2) == 3.0  # capped
    assert glide.deadline_speed_m_s(0.0, 0.5, 0.2) == 3.0  # late: the cap
    assert glide.deadline_speed_m_s(0.0, 0.5, 0.0) == 0.5  # there already


def test_the_closed_centre_is_the_frozen_catch_point_plus_the_offset():
    cc = ClosedCentre(_cfg())
    tg = _target()
    assert cc.centre(tg, 1.0) is tg.center_C  # open: the catch point itself
    tg.closed, tg.center_closed_C = True, tg.center_C + np.array([0.01, 0.0, 0.0])
    np.testing.assert_array_equal(cc.centre(tg, 1.0), [0.26, 0.0, -0.05])


def test_the_give_way_decelerates_to_rest_along_the_velocity_and_is_capped():
    T = 0.04
    cc = ClosedCentre(_cfg(follow_s=T, follow_distance_max_m=1.0))
    v = np.array([-2.0, 0.0, -1.0])
    tg = _target(closed=True, t_catch=0.5, velocity_C=v)
    tg.center_closed_C = tg.center_C.copy()
    np.testing.assert_allclose(cc.centre(tg, 0.5 + T) - tg.center_C, v * T / 2)
    np.testing.assert_allclose(cc.centre(tg, 0.9) - tg.center_C, v * T / 2)  # at rest after
    np.testing.assert_array_equal(cc.centre(tg, 0.45), tg.center_C)  # nothing before arrival
    capped = ClosedCentre(_cfg(follow_s=T, follow_distance_max_m=0.01))
    assert float(np.linalg.norm(capped.centre(tg, 0.6) - tg.center_C)) == pytest.approx(0.01)


def test_the_hold_move_is_a_smoothstep_to_the_offset():
    cc = ClosedCentre(_cfg(hold_offset_C_m=(0.0, 0.0, 0.1), hold_move_s=0.2))
    tg = _target(closed=True, t_catch=0.5)
    tg.center_closed_C = tg.center_C.copy()
    np.testing.assert_allclose(cc.centre(tg, 0.6) - tg.center_C, [0.0, 0.0, 0.05])  # s = 0.5
    np.testing.assert_allclose(cc.centre(tg, 0.8) - tg.center_C, [0.0, 0.0, 0.1])


def test_the_fall_is_continuous_and_meets_the_object_at_its_speed():
    T, Ta, vz = 0.05, 0.03, -2.0
    fall = FallMatch(_cfg(match_fall_s=T, match_fall_after_s=Ta))
    tg = _target(t_catch=1.0, velocity_C=np.array([-3.0, 0.0, vz]))
    h0, r0 = fall.offset(tg, 1.0 - T)
    assert (h0, r0) == (pytest.approx(-0.5 * vz * T), 0.0)  # at rest, above the catch point
    assert fall.offset(tg, 1.0 - T + 1e-9)[0] == pytest.approx(h0)
    h1, r1 = fall.offset(tg, 1.0)
    assert (h1, r1) == (pytest.approx(0.0), pytest.approx(vz))  # at the catch point, at v_z
    assert fall.offset(tg, 1.0 + 1e-9)[1] == pytest.approx(vz)
    assert fall.offset(tg, 1.0 + Ta) == (pytest.approx(vz * Ta / 2), pytest.approx(0.0))
    assert FallMatch(_cfg()).offset(tg, 1.0) == (0.0, 0.0)  # off
    assert fall.offset(_target(t_catch=1.0), 1.0) == (0.0, 0.0)  # no velocity
