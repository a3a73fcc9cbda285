"""The compiled control law (``compiled = True``) against the numpy reference: every preset and
the configurations with every optional part on (``scripts/controller_fingerprint.py``), driven
side by side over the same 600 synthetic ticks — the commands to rounding, the decisions (close,
touch, squeeze) at the same ticks; and the clear errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quadcatch.catching.controller import CatchController, CatchControllerConfig
from quadcatch.robot.go1_constants import kneel_q
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.sim.world import World
from script_loading import load_script

FP = load_script("controller_fingerprint")
CONFIGS = FP.configurations()


@pytest.fixture(scope="module")
def world() -> World:
    return World()


@pytest.mark.parametrize("external", [False, True], ids=["rule", "external"])
@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_the_compiled_law_is_the_reference_to_rounding(world, name, external):
    cfg = CONFIGS[name]
    ref = FP.drive(dataclasses.replace(cfg, compiled=False), world, external)
    got = FP.drive(dataclasses.replace(cfg, compiled=True), world, external)
    worst = 0.0
    for k, ((a_ref, f_ref), (a_got, f_got)) in enumerate(zip(ref, got, strict=True)):
        assert f_got == f_ref, (k, f_got, f_ref)  # closed, times, gap: the same decisions
        for x, y in zip(a_ref, a_got, strict=True):
            np.testing.assert_allclose(y, x, rtol=0.0, atol=1e-9, err_msg=f"tick {k}")
            worst = max(worst, float(np.max(np.abs(y - x))))
    assert worst < 1e-9


def _state(quat: tuple[float, float, float, float]) -> RobotState:
    z = np.zeros(12)
    return RobotState(0.0, kneel_q(), z, z, np.array(quat, dtype=float), np.zeros(3), np.zeros(3))


def test_a_zero_quaternion_is_refused_as_the_reference_refuses_it(world):
    hold = JointCommand.pd(kneel_q(), 50.0, 1.0)
    for compiled in (False, True):
        ctl = CatchController(
            CatchControllerConfig(compiled=compiled), world.workspace, lambda s: hold
        )
        ctl.reset(_state((1.0, 0.0, 0.0, 0.0)), np.eye(4))
        with pytest.raises(ValueError, match="quaternion"):
            ctl.step(_state((0.0, 0.0, 0.0, 0.0)))


def test_other_kinematics_run_the_numpy_law(world):
    """The compiled law computes the project's own kinematics; a controller given other
    kinematics (a user's robot) runs them on the numpy path, and says so."""
    from quadcatch.robot import kinematics

    calls = []

    class Mine:
        def foot_position(self, leg: str, q_leg: np.ndarray) -> np.ndarray:
            calls.append(leg)
            return kinematics.foot_position(leg, q_leg)

        def foot_jacobian(self, leg: str, q_leg: np.ndarray) -> np.ndarray:
            return kinematics.foot_jacobian(leg, q_leg)

    hold = JointCommand.pd(kneel_q(), 50.0, 1.0)
    mine = CatchController(
        CatchControllerConfig(), world.workspace, lambda s: hold, kinematics=Mine()
    )
    own = CatchController(CatchControllerConfig(), world.workspace, lambda s: hold)
    assert CatchControllerConfig().compiled and own.compiled and not mine.compiled
    s0 = _state((1.0, 0.0, 0.0, 0.0))
    mine.reset(s0, np.eye(4))
    calls.clear()
    mine.step(s0)
    assert calls  # the user's kinematics ran
