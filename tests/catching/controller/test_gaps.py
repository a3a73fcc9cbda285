"""The feet's half-gap schedule: open (width-aware), staged (with its glide), closed (step or
smoothstep), in closed form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.catching.controller import CatchControllerConfig, TargetState
from quadcatch.catching.controller.gaps import GapSchedule

R_FOOT = 0.023


def _target(**kw: object) -> TargetState:
    return TargetState(**({"center_C": np.zeros(3), "gap_at_close": 0.15} | kw))  # type: ignore[arg-type]


def _gaps(**kw: object) -> GapSchedule:
    return GapSchedule(CatchControllerConfig(**({"foot_radius_m": R_FOOT} | kw)))  # type: ignore[arg-type]


def test_the_papers_gaps_ignore_the_width():
    g = _gaps()
    for hw in (None, 0.03):
        tg = _target(half_width=hw)
        assert g.open_gap_m(tg) == 0.15 and g.closed_gap_m(tg) == 0.01
        assert g.stage_gap_m(tg, 0.1) == 0.01  # no stage: the closed gap
    assert g.contact_gap_m(_target()) is None
    assert g.contact_gap_m(_target(half_width=0.03)) == pytest.approx(0.03 + R_FOOT)


@given(st.floats(0.005, 0.2))
@settings(max_examples=50, deadline=None)
def test_the_open_gap_waits_a_margin_outside_the_faces_within_the_papers(hw):
    g = _gaps(open_margin_m=0.02)
    got = g.open_gap_m(_target(half_width=hw))
    assert got == pytest.approx(min(0.15, max(hw + R_FOOT + 0.02, 0.01 + 1e-3)))
    assert 0.01 < got <= 0.15


def test_the_closed_gap_squeezes_a_depth_inside_the_faces_never_past_y_closed():
    g = _gaps(squeeze_depth_m=0.02)
    assert g.closed_gap_m(_target(half_width=0.035)) == pytest.approx(0.035 + R_FOOT - 0.02)
    assert g.closed_gap_m(_target(half_width=0.001)) == 0.01
    assert g.closed_gap_m(_target()) == 0.01


def test_the_stage_gap_glides_onto_the_faces_and_stops_before_the_arrival():
    g = _gaps(stage_clearance_m=0.004, stage_glide_m_s=0.4, stage_glide_end_s=0.01)
    tg = _target(half_width=0.03, t_catch=0.5)
    contact = 0.03 + R_FOOT
    assert g.stage_gap_m(tg) == pytest.approx(contact + 0.004)  # no time: no glide term
    assert g.stage_gap_m(tg, 0.45) == pytest.approx(contact + 0.004 + 0.4 * 0.04)
    assert g.glide_rate_m_s(tg, 0.45) == 0.4
    assert g.stage_gap_m(tg, 0.495) == pytest.approx(contact + 0.004)  # past the glide's end
    assert g.glide_rate_m_s(tg, 0.495) == 0.0
    assert g.stage_gap_m(tg, 0.0) == 0.15  # clamped to the open gap: no glide either
    assert g.glide_rate_m_s(tg, 0.0) == 0.0


@given(st.floats(0.0, 1.0))
@settings(max_examples=60, deadline=None)
def test_the_smoothstep_close_goes_monotonically_from_the_gap_at_close(s):
    T = 0.02
    g = _gaps(close_duration_s=T)
    tg = _target(closed=True, t_close=0.3, gap_at_close=0.12)
    y = g.gap_m(tg, 0.3 + s * T)
    assert y == pytest.approx(0.12 + (0.01 - 0.12) * (3 * s * s - 2 * s**3))
    assert 0.01 - 1e-12 <= y <= 0.12 + 1e-12
    assert g.gap_m(tg, 0.3 + T / 2) == pytest.approx(0.5 * (0.12 + 0.01))


def test_the_gap_follows_the_close():
    g = _gaps(stage_clearance_m=0.004)
    tg = _target(half_width=0.03)
    assert g.gap_m(tg, 0.1) == g.open_gap_m(tg)
    tg.closed, tg.t_close, tg.waiting = True, 0.1, True
    assert g.gap_m(tg, 0.1) == g.stage_gap_m(tg, 0.1)
    tg.waiting = False
    assert g.gap_m(tg, 0.1) == g.closed_gap_m(tg) == 0.01  # a step: the paper's rule
