"""The actuator-latency identification: the response model in closed form, the fit on synthetic
responses, and the probe on the simulated Go1 against the actuator it was built with."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from quadcatch.errors import DataError
from quadcatch.robot.delay_id import (
    REFERENCE_LATENCY_S,
    DelayFit,
    DelayProbeConfig,
    DelayProbeRecord,
    delay_compensation_s,
    fit_step_response,
    identify_delay,
    run_delay_probe,
    step_response,
)

T = np.arange(1, 61) * 1e-3  # one pulse: the samples after the command, 1 kHz


def test_response_matches_the_ode() -> None:
    """ẏ = g u − y/T_m with u = 1 − e^{−s/τ}, integrated numerically."""
    d, lag, g, tm = 0.004, 0.002, 150.0, 0.025

    def rhs(t: float, x: np.ndarray) -> list[float]:
        s = max(t - d, 0.0)
        u = 1.0 - math.exp(-s / lag) if s > 0 else 0.0
        return [g * u - x[0] / tm]

    sol = solve_ivp(rhs, (0.0, T[-1]), [0.0], t_eval=T, rtol=1e-10, atol=1e-12, max_step=1e-4)
    np.testing.assert_allclose(step_response(T, d, lag, g, tm), sol.y[0], atol=1e-7)


def test_response_limits() -> None:
    """T_m = ∞: the ramp minus the lag; τ = 0: the leg's own first-order rise; τ = T_m: the
    double root, continuous with its neighbours; nothing before the dead time."""
    s = T - 0.003
    np.testing.assert_allclose(
        step_response(T, 0.003, 0.002, 2.0),
        2.0 * np.maximum(s, 0) - 2.0 * 0.002 * -np.expm1(-np.maximum(s, 0) / 0.002),
    )
    np.testing.assert_allclose(
        step_response(T, 0.003, 0.0, 2.0, 0.02), 2.0 * 0.02 * -np.expm1(-np.maximum(s, 0) / 0.02)
    )
    near = step_response(T, 0.003, 0.01 * (1 + 1e-4), 2.0, 0.01)
    np.testing.assert_allclose(step_response(T, 0.003, 0.01, 2.0, 0.01), near, rtol=1e-3)
    assert np.all(step_response(T[:3], 0.003, 0.002, 2.0, 0.02) == 0.0)


def test_response_symmetric_in_the_two_time_constants() -> None:
    """y / (g T_m) is the same with τ and T_m swapped: the fit must choose (the smaller is the
    motor's)."""
    a = step_response(T, 0.002, 0.003, 100.0, 0.02)
    b = step_response(T, 0.002, 0.02, 100.0 * 0.02 / 0.003, 0.003)
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    y = a + 1e-4 * np.random.default_rng(0).standard_normal(T.size)
    fit = fit_step_response(T, y)
    assert fit.lag_tau_s < fit.mech_tau_s
    assert fit.lag_tau_s == pytest.approx(0.003, abs=3e-4)


@settings(max_examples=25, deadline=None)
@given(
    d=st.floats(0.0, 0.03),
    lag=st.floats(0.0005, 0.008),
    tm=st.sampled_from([0.015, 0.03, 0.1, math.inf]),
    g=st.floats(30.0, 400.0),
)
def test_fit_recovers_a_synthetic_response(d: float, lag: float, tm: float, g: float) -> None:
    y = step_response(T, d, lag, g, tm)
    fit = fit_step_response(T, y + 0.002 * g * 1e-2 * np.sin(7.0 * np.arange(T.size)))
    assert fit.delay_s == pytest.approx(d, abs=5e-4)
    assert fit.latency_s == pytest.approx(d + lag, abs=6e-4)


def test_no_response_is_an_error_that_says_why() -> None:
    with pytest.raises(DataError, match="no response"):
        fit_step_response(T, np.zeros_like(T))
    with pytest.raises(DataError, match="not above the noise"):
        rng = np.random.default_rng(1)
        fit_step_response(T, 0.5 + rng.standard_normal(T.size))
    with pytest.raises(DataError, match="≥ 6 finite"):
        fit_step_response(T[:3], T[:3])
    with pytest.raises(DataError, match="finite"):
        fit_step_response(T, np.full_like(T, np.nan))


def test_probe_config_checks() -> None:
    with pytest.raises(ValueError, match="front joint"):
        DelayProbeConfig(joint="RR_hip_joint")
    with pytest.raises(ValueError, match="half the joint's limit"):
        DelayProbeConfig(torque_step_nm=20.0)
    with pytest.raises(ValueError, match="fit_window_s"):
        DelayProbeConfig(fit_window_s=0.1, pulse_s=0.05)


def test_compensation_is_latency_minus_reference() -> None:
    fit = DelayFit(0.010, 0.002, 150.0, 0.0, 60)
    assert delay_compensation_s(fit) == pytest.approx(0.012 - REFERENCE_LATENCY_S)


class _Silent:
    """A robot whose joints never move (a dry run): the probe must say so, not fit noise."""

    control_dt_s = 0.001

    def __init__(self) -> None:
        self.t = 0.0

    def state(self):
        from quadcatch.robot.interface import RobotState

        z = np.zeros(12)
        return RobotState(self.t, z, z, z, np.array([1.0, 0, 0, 0]), np.zeros(3), np.zeros(3))

    def command(self, cmd) -> None:
        pass

    def step(self):
        self.t += self.control_dt_s
        return self.state()


def test_probe_on_a_robot_that_does_not_move() -> None:
    from quadcatch.robot.interface import JointCommand

    rec = run_delay_probe(
        _Silent(), lambda s: JointCommand.torque(np.zeros(12)), DelayProbeConfig(pulses=2)
    )
    assert isinstance(rec, DelayProbeRecord) and len(rec.t_s) == 2
    with pytest.raises(DataError, match="no response"):
        identify_delay(rec)


@pytest.mark.parametrize(("delay_s", "lag_s"), [(0.002, 0.003), (0.010, 0.003), (0.0, 0.003)])
def test_probe_identifies_the_simulated_actuator(delay_s: float, lag_s: float) -> None:
    """The simulated Go1, kneeling: the dead time within 0.2 ms of the actuator's; the latency's
    change from the modelled actuator within 0.3 ms of the delay's change (the reference value
    is this probe's own answer on the modelled actuator)."""
    from quadcatch.sim.actuator import ActuatorConfig
    from quadcatch.sim.world import World, WorldConfig

    world = World(WorldConfig(actuator=ActuatorConfig(delay_s=delay_s, lag_tau_s=lag_s), seed=0))
    world.reset(keyframe="kneel")
    cfg = DelayProbeConfig(pulses=2)
    fit = identify_delay(run_delay_probe(world.robot, world.kneel_hold_command, cfg), cfg)
    assert fit.delay_s == pytest.approx(delay_s, abs=2e-4)
    assert delay_compensation_s(fit) == pytest.approx(delay_s - 0.002, abs=3e-4)
    assert 0.01 < fit.mech_tau_s < 0.05  # the leg's own decay, ≈ 23 ms
