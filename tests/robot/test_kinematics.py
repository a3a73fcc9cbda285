"""Analytic leg kinematics vs MuJoCo (site positions, mj_jacSite), finite differences, IK."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from quadcatch.robot import go1_constants as c
from quadcatch.robot.go1_model import compile_go1
from quadcatch.robot.kinematics import (
    foot_jacobian,
    foot_position,
    foot_position_and_jacobian,
    inverse_kinematics,
)

LO = np.array([c.JOINT_RANGE_RAD[k][0] for k in c.JOINT_KINDS])
HI = np.array([c.JOINT_RANGE_RAD[k][1] for k in c.JOINT_KINDS])


@pytest.fixture(scope="module")
def sim() -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = compile_go1()
    d = mujoco.MjData(m)
    d.qpos[0:3] = 0.0
    d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)  # trunk frame = world frame
    return m, d


def _random_configs(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(c.JOINT_LOWER_RAD, c.JOINT_UPPER_RAD, size=(n, 12))


def test_zero_angles_hang_straight_down() -> None:
    p = foot_position("FL", np.zeros(3))
    np.testing.assert_allclose(
        p, (c.HIP_X_M, c.HIP_Y_M + c.THIGH_OFFSET_Y_M, -c.THIGH_LENGTH_M - c.CALF_LENGTH_M)
    )
    # positive thigh angle swings the foot backwards (PARAMETERS.md §2 sign check)
    assert foot_position("FR", np.array([0.0, 0.3, 0.0]))[0] < c.HIP_X_M


def test_fk_matches_mujoco_sites(sim: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    m, d = sim
    for q in _random_configs(100, 0):
        d.qpos[7:19] = q
        mujoco.mj_kinematics(m, d)
        for i, leg in enumerate(c.LEGS):
            p = foot_position(leg, q[3 * i : 3 * i + 3])
            np.testing.assert_allclose(p, d.site(c.foot_site(leg)).xpos, atol=1e-9, rtol=0)


def test_jacobian_matches_mj_jacsite(sim: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    m, d = sim
    jacp = np.zeros((3, m.nv))
    for q in _random_configs(50, 1):
        d.qpos[7:19] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        for i, leg in enumerate(c.LEGS):
            mujoco.mj_jacSite(m, d, jacp, None, m.site(c.foot_site(leg)).id)
            dof = int(m.joint(c.joint_name(leg, "hip")).dofadr[0])
            J = foot_jacobian(leg, q[3 * i : 3 * i + 3])
            np.testing.assert_allclose(J, jacp[:, dof : dof + 3], atol=1e-9, rtol=0)


@settings(max_examples=60, deadline=None)
@given(
    leg=st.sampled_from(c.LEGS),
    q=st.tuples(*(st.floats(float(lo), float(hi)) for lo, hi in zip(LO, HI, strict=True))),
)
def test_jacobian_matches_finite_differences(leg: str, q: tuple[float, float, float]) -> None:
    qa = np.array(q)
    J = foot_jacobian(leg, qa)
    h = 1e-6
    for k in range(3):
        dq = np.zeros(3)
        dq[k] = h
        fd = (foot_position(leg, qa + dq) - foot_position(leg, qa - dq)) / (2 * h)
        np.testing.assert_allclose(J[:, k], fd, atol=1e-8)


def test_one_pass_equals_separate_calls() -> None:
    for q in _random_configs(20, 2):
        for i, leg in enumerate(c.LEGS):
            p, J = foot_position_and_jacobian(leg, q[3 * i : 3 * i + 3])
            np.testing.assert_allclose(p, foot_position(leg, q[3 * i : 3 * i + 3]), atol=1e-15)
            np.testing.assert_array_equal(J, foot_jacobian(leg, q[3 * i : 3 * i + 3]))


@settings(max_examples=200, deadline=None)
@given(
    leg=st.sampled_from(c.LEGS),
    q=st.tuples(*(st.floats(float(lo), float(hi)) for lo, hi in zip(LO, HI, strict=True))),
)
# found by hypothesis: angles exactly on a limit once picked the other branch or wrapped by 2π
@example(leg="FL", q=(0.863, 0.3385453890782243, -2.818))
@example(leg="FR", q=(0.0, -0.686, -2.25))
@example(leg="FR", q=(0.0, -0.686, -2.0))
def test_ik_round_trip(leg: str, q: tuple[float, float, float]) -> None:
    """Any foot position produced inside the joint ranges is reachable and IK reproduces it;
    seeded with the true angles it returns them."""
    qa = np.array(q)
    p = foot_position(leg, qa)
    q_ik, ok = inverse_kinematics(leg, p, q_init=qa)
    assert ok
    np.testing.assert_allclose(foot_position(leg, q_ik), p, atol=1e-9)
    assert np.all(q_ik >= LO - 1e-12) and np.all(q_ik <= HI + 1e-12)
    np.testing.assert_allclose(q_ik, qa, atol=1e-6)  # the branch nearest q_init


def test_ik_of_kneel_feet_recovers_the_keyframe() -> None:
    kq = c.kneel_q()
    for i, leg in enumerate(c.LEGS):
        p = foot_position(leg, kq[3 * i : 3 * i + 3])
        q, ok = inverse_kinematics(leg, p)
        assert ok
        np.testing.assert_allclose(q, kq[3 * i : 3 * i + 3], atol=1e-9)


def test_ik_out_of_reach_is_flagged() -> None:
    hip = c.hip_position_in_trunk("FR")
    far = hip + np.array([0.0, -0.08, -0.6])  # beyond 0.426 m
    q, ok = inverse_kinematics("FR", far)
    assert not ok
    assert np.all(q >= LO) and np.all(q <= HI)
    # clamped solution: the leg as stretched as the knee range allows, pointing at the target
    l1, l2, k = c.THIGH_LENGTH_M, c.CALF_LENGTH_M, c.JOINT_RANGE_RAD["calf"][1]
    max_reach = np.sqrt(l1**2 + l2**2 + 2 * l1 * l2 * np.cos(k))
    thigh_joint = hip + np.array([0.0, -c.THIGH_OFFSET_Y_M, 0.0])
    assert q[2] == pytest.approx(k)
    assert np.linalg.norm(foot_position("FR", q) - far) == pytest.approx(
        np.linalg.norm(far - thigh_joint) - max_reach, abs=1e-9
    )
    inside = hip + np.array([0.0, -0.01, 0.0])  # inside the abduction-offset cylinder
    assert not inverse_kinematics("FR", inside)[1]


def test_ik_outside_joint_limits_is_flagged() -> None:
    # a fully extended knee (q2 = 0) is outside the knee range (−2.818, −0.888)
    p = foot_position("FL", np.array([0.0, 0.5, 0.0]))
    q, ok = inverse_kinematics("FL", p)
    assert not ok
    assert q[2] == pytest.approx(HI[2])


def test_unknown_leg_raises() -> None:
    with pytest.raises(ValueError, match="valid legs"):
        foot_position("XX", np.zeros(3))
    with pytest.raises(ValueError, match="3 angles"):
        foot_position("FR", np.zeros(2))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gravity_torque_is_mujocos_bias_at_rest(seed: int) -> None:
    """The legs' own weight, from go1_constants, equals MuJoCo's qfrc_bias of the leg joints at
    rest for any trunk orientation (the floating base does not enter a leg's own joints)."""
    from quadcatch.robot.kinematics import gravity_torque

    m = compile_go1()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=4)
    d.qpos[3:7] = quat / np.linalg.norm(quat)
    d.qpos[7:19] = rng.uniform(c.JOINT_LOWER_RAD, c.JOINT_UPPER_RAD)
    mujoco.mj_forward(m, d)
    R = d.xmat[m.body(c.TRUNK_BODY).id].reshape(3, 3)
    g_trunk = R.T @ m.opt.gravity
    for i, leg in enumerate(c.LEGS):
        dofs = [int(m.joint(c.joint_name(leg, k)).dofadr[0]) for k in c.JOINT_KINDS]
        got = gravity_torque(leg, d.qpos[7 + 3 * i : 10 + 3 * i], g_trunk)
        np.testing.assert_allclose(got, d.qfrc_bias[dofs], atol=1e-10)


def _gravity_torque_reference(leg: str, q_leg: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The leg's gravity torques the straightforward way (link frames, np.cross per joint)."""
    from quadcatch.robot import kinematics as kin

    q0, q1, q2 = (float(v) for v in q_leg)

    def rx(a: float) -> np.ndarray:
        return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])

    def ry(a: float) -> np.ndarray:
        return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])

    h = np.asarray(c.hip_position_in_trunk(leg), dtype=float)
    R0 = rx(q0)
    R1 = R0 @ ry(q1)
    R2 = R1 @ ry(q2)
    p1 = h + R0 @ np.array([0.0, c.leg_signs(leg)[1] * kin.D, 0.0])
    p2 = p1 + R1 @ np.array([0.0, 0.0, -kin.L1])
    joints = ((np.array([1.0, 0.0, 0.0]), h), (R0[:, 1], p1), (R0[:, 1], p2))
    tau = np.zeros(3)
    for i, ((m_i, com_local), (origin, R)) in enumerate(
        zip(kin._LINKS[leg], ((h, R0), (p1, R1), (p2, R2)), strict=True)
    ):
        com = origin + R @ com_local
        for k in range(i + 1):
            axis, p_k = joints[k]
            tau[k] -= float(np.dot(np.cross(axis, com - p_k), m_i * g))
    return tau


def test_batched_gravity_and_feet_equal_one_leg_at_a_time() -> None:
    """The controller's batched gravity torques and FK + Jacobians are the per-leg functions'
    numbers exactly (the same products), and the reference formula's to rounding."""
    from quadcatch.robot.kinematics import (
        feet_position_and_jacobian,
        gravity_torque,
        gravity_torques,
    )

    rng = np.random.default_rng(7)
    legs = ("FR", "FL")
    for _ in range(200):
        q = rng.uniform(LO, HI, size=(2, 3))
        g = rng.normal(size=3) * 9.81
        both = gravity_torques(legs, q.tolist(), g)
        for i, leg in enumerate(legs):
            np.testing.assert_array_equal(both[i], gravity_torque(leg, q[i], g))
            np.testing.assert_allclose(
                both[i], _gravity_torque_reference(leg, q[i], g), rtol=0, atol=1e-12
            )
        P, J = feet_position_and_jacobian(legs, q.tolist())
        for i, leg in enumerate(legs):
            p1, J1 = foot_position_and_jacobian(leg, q[i])
            np.testing.assert_array_equal(P[i], p1)
            np.testing.assert_array_equal(J[i], J1)
