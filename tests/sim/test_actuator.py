"""The actuator model: delay in physics steps, exact first-order lag, clamping, priming."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadcatch.errors import ConfigError
from quadcatch.robot.go1_constants import N_JOINTS, TORQUE_LIMITS_NM
from quadcatch.robot.interface import JointCommand
from quadcatch.sim.actuator import ActuatorConfig, ActuatorModel, delay_steps

Z = np.zeros(N_JOINTS)


def _ff(value: float) -> JointCommand:
    return JointCommand.torque(np.full(N_JOINTS, value))


def test_delay_then_exact_first_order_lag() -> None:
    dt, delay, tau = 0.001, 0.003, 0.004
    act = ActuatorModel(ActuatorConfig(delay_s=delay, lag_tau_s=tau), dt)
    assert act.delay_steps == 3
    act.send(_ff(2.0))
    out = [act.torque(Z, Z)[0] for _ in range(20)]
    assert out[:3] == [0.0, 0.0, 0.0]  # the command is still in flight
    for k in range(3, 20):  # step response of τ' = (u − τ)/T, sampled exactly
        expected = 2.0 * (1.0 - math.exp(-(k - 2) * dt / tau))
        assert out[k] == pytest.approx(expected, rel=1e-12)


def test_ideal_actuator_is_instant_pd() -> None:
    act = ActuatorModel(ActuatorConfig(delay_s=0.0, lag_tau_s=0.0), 0.001)
    q = np.linspace(-0.1, 0.1, N_JOINTS)
    dq = np.linspace(0.2, -0.2, N_JOINTS)
    cmd = JointCommand.pd(np.zeros(N_JOINTS), 30.0, 1.5, tau_ff_nm=np.full(N_JOINTS, 0.5))
    act.send(cmd)
    np.testing.assert_allclose(act.torque(q, dq), cmd.torque_at(q, dq))


def test_pd_uses_the_current_state_not_the_delayed_one() -> None:
    act = ActuatorModel(ActuatorConfig(delay_s=0.002, lag_tau_s=0.0), 0.001)
    act.send(JointCommand.pd(np.zeros(N_JOINTS), 10.0, 0.0))
    act.torque(Z, Z)
    act.torque(Z, Z)
    q = np.full(N_JOINTS, 0.1)
    np.testing.assert_allclose(act.torque(q, Z), -1.0)  # kp (0 − 0.1) with the fresh q


def test_torque_is_clamped_to_the_go1_limits() -> None:
    act = ActuatorModel(ActuatorConfig(delay_s=0.0, lag_tau_s=0.0), 0.001)
    act.send(_ff(100.0))
    np.testing.assert_allclose(act.torque(Z, Z), TORQUE_LIMITS_NM)
    act.send(_ff(-100.0))
    np.testing.assert_allclose(act.torque(Z, Z), -TORQUE_LIMITS_NM)
    derated = ActuatorModel(ActuatorConfig(delay_s=0.0, lag_tau_s=0.0, torque_scale=0.5), 0.001)
    derated.send(_ff(100.0))
    np.testing.assert_allclose(derated.torque(Z, Z), 0.5 * TORQUE_LIMITS_NM)


def test_lag_never_exceeds_limits() -> None:
    act = ActuatorModel(ActuatorConfig(delay_s=0.0, lag_tau_s=0.01), 0.001)
    act.send(_ff(1e6))
    for _ in range(200):
        t = act.torque(Z, Z)
        assert np.all(np.abs(t) <= TORQUE_LIMITS_NM + 1e-12)


def test_commands_apply_in_order_one_each_step() -> None:
    act = ActuatorModel(ActuatorConfig(delay_s=0.002, lag_tau_s=0.0), 0.001)
    seen = []
    for k in range(6):
        act.send(_ff(float(k)))
        seen.append(act.torque(Z, Z)[0])
    assert seen == [0.0, 0.0, 0.0, 1.0, 2.0, 3.0]


def test_reset_primes_with_a_steady_command() -> None:
    act = ActuatorModel(ActuatorConfig(delay_s=0.005, lag_tau_s=0.01), 0.001)
    cmd = _ff(3.0)
    act.reset(cmd, Z, Z)
    np.testing.assert_allclose(act.applied_nm, 3.0)
    np.testing.assert_allclose(act.torque(Z, Z), 3.0)  # no gap while the next is in flight
    act.reset()
    np.testing.assert_allclose(act.torque(Z, Z), 0.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"delay_s": -0.001}, "delay_s"),
        ({"lag_tau_s": -1.0}, "lag_tau_s"),
        ({"torque_scale": 0.0}, "torque_scale"),
        ({"delay_s": float("inf")}, "finite"),
    ],
)
def test_bad_config(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        ActuatorConfig(**kwargs)


def test_delay_must_be_whole_physics_steps() -> None:
    with pytest.raises(ConfigError, match="whole number of physics steps"):
        ActuatorModel(ActuatorConfig(delay_s=0.0015), 0.001)
    assert delay_steps(0.0015, 0.0005) == 3


def _reference_torque(active: np.ndarray, tau: np.ndarray, q, dq, limit, alpha) -> np.ndarray:
    """The numpy model as it was before the float path: the same operations on 12-vectors."""
    q_des, dq_des, kp, kd, tau_ff = active
    cmd = (q_des - q) * kp
    cmd += (dq_des - dq) * kd
    cmd += tau_ff
    cmd = np.maximum(np.minimum(cmd, limit), -limit)
    if alpha == 1.0:
        return cmd
    cmd -= tau
    cmd *= alpha
    return tau + cmd


@pytest.mark.parametrize("lag_tau_s", [0.003, 0.0])
def test_the_float_path_is_bit_for_bit_the_vector_model(lag_tau_s: float) -> None:
    """torque_floats (the world's call) gives numpy's bits, clamped and NaN alike, and the
    lag state that applied_nm and torque() report stays in step with it."""
    rng = np.random.default_rng(3)
    act = ActuatorModel(ActuatorConfig(delay_s=0.0, lag_tau_s=lag_tau_s), 0.00025)
    ref_tau = np.zeros(N_JOINTS)
    for k in range(200):
        if k % 7 == 0:
            qd = rng.normal(0, 1, N_JOINTS)
            act.send(
                JointCommand(
                    qd,
                    rng.normal(0, 3, N_JOINTS),
                    rng.uniform(0, 80, N_JOINTS),
                    rng.uniform(0, 3, N_JOINTS),
                    rng.normal(0, 10, N_JOINTS),
                )
            )
        q, dq = rng.normal(0, 1, N_JOINTS), rng.normal(0, 5, N_JOINTS)
        if k == 14:
            q[3] = np.nan  # NaN passes through the clamp as minimum/maximum pass it
        ref_tau = _reference_torque(act.active_command, ref_tau, q, dq, act.limit_nm, act.alpha)
        got = act.torque_floats(q, dq) if k % 2 else act.torque(q, dq).tolist()
        assert np.array(got).tobytes() == ref_tau.tobytes()
        assert act.applied_nm.tobytes() == ref_tau.tobytes()
        if k == 20:  # the NaN stays in the lag state until a reset
            act.reset()
            ref_tau = np.zeros(N_JOINTS)
