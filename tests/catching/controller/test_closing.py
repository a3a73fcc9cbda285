"""The closing rule: the paper's threshold on the time remaining, the time-to-contact rule and
the delay compensation, in closed form."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.catching.controller import CatchControllerConfig, TargetState
from quadcatch.catching.controller.closing import ClosingRule
from quadcatch.catching.controller.gaps import GapSchedule


def _rule(**kw: object) -> ClosingRule:
    cfg = CatchControllerConfig(**({"t_thresh_s": 0.1} | kw))  # type: ignore[arg-type]
    return ClosingRule(cfg, GapSchedule(cfg))


def _target(**kw: object) -> TargetState:
    return TargetState(center_C=np.zeros(3), gap_at_close=0.15, **kw)  # type: ignore[arg-type]


def test_no_catch_time_never_closes():
    assert not _rule().holds(_target(), 10.0)


def test_the_papers_rule_fires_once_the_time_remaining_is_below_the_threshold():
    r, tg = _rule(), _target(t_catch=0.5)
    assert not r.holds(tg, 0.4 - 1e-6) and r.holds(tg, 0.4 + 1e-6)
    comp = _rule(delay_compensation_s=0.02)
    assert not comp.holds(tg, 0.38 - 1e-6) and comp.holds(tg, 0.38 + 1e-6)  # 20 ms earlier


def test_the_time_to_contact_is_the_dead_time_plus_the_travel_at_the_closing_speed():
    r = _rule(close_dead_time_s=0.01, close_speed_m_s=2.0, foot_radius_m=0.02)
    assert r.time_to_contact_s(_target()) is None
    travel = 0.15 - (0.03 + 0.02)
    assert r.time_to_contact_s(_target(half_width=0.03)) == pytest.approx(0.01 + travel / 2.0)
    assert r.time_to_contact_s(_target(half_width=0.2)) == pytest.approx(0.01)  # wider: no travel


@given(st.floats(0.01, 0.12), st.floats(-0.02, 0.02))
@settings(max_examples=60, deadline=None)
def test_the_contact_lead_rule_puts_the_feet_at_the_faces_lead_after_the_arrival(hw, lead):
    """Whatever the width, the close fires when ``t + ttc = t_catch + lead``."""
    r = _rule(contact_lead_s=lead, foot_radius_m=0.02)
    tg = _target(t_catch=1.0, half_width=hw)
    ttc = r.time_to_contact_s(tg)
    assert ttc is not None
    t_star = 1.0 + lead - ttc
    assert r.holds(tg, t_star + 1e-9) and not r.holds(tg, t_star - 1e-6)


def test_without_a_width_the_contact_rule_falls_back_to_the_threshold():
    r, tg = _rule(contact_lead_s=0.0), _target(t_catch=0.5)
    assert not r.holds(tg, 0.4 - 1e-6) and r.holds(tg, 0.4 + 1e-6)
