"""Which parts a configuration switches on, and a part of one's own in the core."""

from __future__ import annotations

import dataclasses

import numpy as np

from quadcatch.catching.controller import (
    CatchController,
    CatchControllerConfig,
    ControllerParts,
    TargetState,
)
from quadcatch.catching.controller.closing import ClosingRule
from quadcatch.catching.presets import controller_config
from quadcatch.robot.go1_constants import KNEEL_TRUNK_QUAT, kneel_q
from quadcatch.robot.interface import JointCommand, RobotState


class _Box:
    nominal_center_C = np.array([0.25, 0.0, -0.05])

    def nearest_reachable(self, p_C: np.ndarray, closed: bool) -> np.ndarray:
        return np.asarray(p_C, dtype=float)


def _state(t: float) -> RobotState:
    z = np.zeros(12)
    return RobotState(t, kneel_q(), z, z, np.array(KNEEL_TRUNK_QUAT, float), np.zeros(3),
                      np.zeros(3))  # fmt: skip


def test_the_papers_configuration_has_no_optional_part():
    parts = ControllerParts.from_config(controller_config("paper"))
    assert (parts.approach, parts.fall, parts.staged, parts.hold_relax) == (None,) * 4


def test_each_option_switches_on_its_part():
    cfg = CatchControllerConfig(approach_speed_m_s=1.0, match_fall_s=0.05,
                                stage_clearance_m=0.0, hold_squeeze_n=10.0)  # fmt: skip
    parts = ControllerParts.from_config(cfg)
    assert None not in (parts.approach, parts.fall, parts.staged, parts.hold_relax)
    assert parts.closing.gaps is parts.gaps  # one gap schedule shared


class _NeverClose(ClosingRule):
    def holds(self, target: TargetState, t_s: float) -> bool:
        return False


def test_a_part_of_ones_own_replaces_the_configured_one():
    cfg = CatchControllerConfig(t_thresh_s=0.1)
    default = ControllerParts.from_config(cfg)
    parts = dataclasses.replace(default, closing=_NeverClose(cfg, default.gaps))
    hold = JointCommand.pd(kneel_q(), 50.0, 1.0)
    mine = CatchController(cfg, _Box(), lambda s: hold, parts=parts)
    paper = CatchController(cfg, _Box(), lambda s: hold)
    T = np.eye(4)
    for c in (mine, paper):
        c.reset(_state(0.0), T)
        c.set_target(np.array([0.25, 0.0, -0.05]), 0.2)
        for k in range(200):
            c.step(_state(0.001 * k))
    assert paper.closed and not mine.closed


def test_the_compiled_gravity_compensation_matches_numpys_to_rounding():
    """``compiled = True``: the controller's commands within 1e-9 N m of numpy's over a close."""
    hold = JointCommand.pd(kneel_q(), 50.0, 1.0)
    cfgs = [CatchControllerConfig(t_thresh_s=0.1, gravity_compensation=True, compiled=c)
            for c in (False, True)]  # fmt: skip
    ctls = [CatchController(cfg, _Box(), lambda s: hold) for cfg in cfgs]
    rng = np.random.default_rng(2)
    for c in ctls:
        c.reset(_state(0.0), np.eye(4))
        c.set_target(np.array([0.25, 0.0, -0.05]), 0.15)
    for k in range(200):
        q = kneel_q() + rng.normal(0.0, 0.05, 12)
        st = dataclasses.replace(_state(0.001 * k), q_rad=q)
        a, b = (c.step(st).tau_ff_nm for c in ctls)
        np.testing.assert_allclose(b, a, rtol=0.0, atol=1e-9)
