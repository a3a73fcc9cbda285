"""The catch frame C (CONTRACT definition, checked against MuJoCo) and the front feet's
workspace in C (checked against the kinematics it is built from)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.conventions import X_OFFSET_M, Y_CLOSED_M, Y_OPENED_M
from quadcatch.errors import ConfigError, ModelError
from quadcatch.robot import go1_constants as c
from quadcatch.robot.go1_model import compile_go1
from quadcatch.robot.kinematics import foot_position, inverse_kinematics
from quadcatch.robot.workspace import (
    BELLY_CLEARANCE_M,
    BELLY_X_EXTENT_M,
    CatchFrame,
    Workspace,
)


@pytest.fixture(scope="module")
def frame() -> CatchFrame:
    return CatchFrame.from_kneel_keyframe()


@pytest.fixture(scope="module")
def ws(frame: CatchFrame) -> Workspace:
    return Workspace(frame)


@pytest.fixture(scope="module")
def kneel_data() -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = compile_go1()
    d = mujoco.MjData(m)
    d.qpos[0:3] = c.KNEEL_TRUNK_POS_M
    d.qpos[3:7] = c.KNEEL_TRUNK_QUAT
    d.qpos[7:19] = c.kneel_q()
    mujoco.mj_kinematics(m, d)
    return m, d


def test_catch_frame_follows_the_contract(frame: CatchFrame, kneel_data) -> None:
    _, d = kneel_data
    T = frame.T_world_C
    R = T[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], (0, 0, 1), atol=1e-12)  # z against gravity
    hips = 0.5 * (d.body("FR_hip").xpos + d.body("FL_hip").xpos)
    np.testing.assert_allclose(T[:3, 3], hips, atol=1e-12)  # origin: front abduction joints
    belly = -d.body(c.TRUNK_BODY).xmat.reshape(3, 3)[:, 2]
    horiz = belly[:2] / np.linalg.norm(belly[:2])
    np.testing.assert_allclose(R[:2, 0], horiz, atol=1e-12)  # x: where the belly faces
    assert R[2, 0] == 0.0
    # y left: the FL hip has positive y in C
    assert frame.to_C(d.body("FL_hip").xpos)[1] > 0


def test_to_C_and_back(frame: CatchFrame) -> None:
    p = np.array([[0.3, -0.2, 0.5], [1.0, 2.0, 3.0]])
    np.testing.assert_allclose(frame.to_world(frame.to_C(p)), p, atol=1e-12)


def test_catch_frame_is_independent_of_world_position_and_yaw() -> None:
    base = CatchFrame.from_kneel_keyframe()
    yaw = 0.7
    q_yaw = np.array([np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)])
    q0 = np.array(c.KNEEL_TRUNK_QUAT)
    # quaternion product yaw ⊗ q0
    w1, x1, y1, z1 = q_yaw
    w2, x2, y2, z2 = q0
    q = np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )
    moved = CatchFrame.from_trunk_pose(np.array([1.0, -2.0, c.KNEEL_TRUNK_POS_M[2]]), q)
    np.testing.assert_allclose(moved.T_C_trunk, base.T_C_trunk, atol=1e-12)


def test_standing_trunk_has_no_catch_frame() -> None:
    with pytest.raises(ModelError, match="pitched-up"):
        CatchFrame.from_trunk_pose(np.array(c.HOME_TRUNK_POS_M), np.array(c.HOME_TRUNK_QUAT))


def test_nominal_centre_and_shoulder(ws: Workspace, frame: CatchFrame, kneel_data) -> None:
    _, d = kneel_data
    feet_C = [frame.to_C(d.site(c.foot_site(leg)).xpos) for leg in c.FRONT_LEGS]
    np.testing.assert_allclose(ws.nominal_center_C, 0.5 * (feet_C[0] + feet_C[1]), atol=1e-12)
    np.testing.assert_allclose(ws.shoulder_C, 0.0, atol=1e-12)
    # SIM-NOTES: a natural catch centre ≈ 0.22 m in front of and ≈ 0.05 m below the shoulder
    assert 0.18 < ws.nominal_center_C[0] < 0.26
    assert -0.09 < ws.nominal_center_C[2] < -0.03
    # the keyframe's front feet are open at ±y_opened about it
    assert abs(feet_C[1][1] - feet_C[0][1]) / 2 == pytest.approx(Y_OPENED_M, abs=1e-3)
    assert ws.reachable(ws.nominal_center_C, closed=False)
    assert ws.reachable(ws.nominal_center_C, closed=True)


def test_reachable_agrees_with_ik(ws: Workspace) -> None:
    """reachable(p) ⇔ both feet's IK succeed at p ± y (and they clear the belly)."""
    rng = np.random.default_rng(3)
    P = rng.uniform((-0.05, -0.35, -0.55), (0.55, 0.35, 0.45), size=(400, 3))
    for closed, y in ((False, Y_OPENED_M), (True, Y_CLOSED_M)):
        vec = ws.reachable_many(P, closed)
        for p, v in zip(P, vec, strict=True):
            off = np.array([0.0, y, 0.0])
            ok_l = inverse_kinematics("FL", ws.C_to_trunk(p + off))[1]
            ok_r = inverse_kinematics("FR", ws.C_to_trunk(p - off))[1]
            assert ws.reachable(p, closed) == v
            if v:
                assert ok_l and ok_r
            elif ok_l and ok_r:  # then only the belly clearance can refuse it
                feet = (ws.C_to_trunk(p + off), ws.C_to_trunk(p - off))
                assert any(
                    abs(f[0]) <= BELLY_X_EXTENT_M and f[2] > -BELLY_CLEARANCE_M for f in feet
                )


def test_reachable_feet_really_get_there(ws: Workspace, frame: CatchFrame) -> None:
    """For a reachable closed catch point, the IK angles put the MuJoCo foot sites at p ± y."""
    p = np.array([X_OFFSET_M, 0.02, -0.03])
    assert ws.reachable(p, closed=True)
    m = compile_go1()
    d = mujoco.MjData(m)
    d.qpos[0:3] = c.KNEEL_TRUNK_POS_M
    d.qpos[3:7] = c.KNEEL_TRUNK_QUAT
    q = c.kneel_q()
    for leg, sign in (("FL", 1.0), ("FR", -1.0)):
        target = p + np.array([0.0, sign * Y_CLOSED_M, 0.0])
        ql, ok = inverse_kinematics(leg, ws.C_to_trunk(target))
        assert ok
        i = c.LEGS.index(leg)
        q[3 * i : 3 * i + 3] = ql
    d.qpos[7:19] = q
    mujoco.mj_kinematics(m, d)
    np.testing.assert_allclose(
        frame.to_C(d.site("FL_foot").xpos), p + np.array([0, Y_CLOSED_M, 0]), atol=1e-9
    )
    np.testing.assert_allclose(
        frame.to_C(d.site("FR_foot").xpos), p - np.array([0, Y_CLOSED_M, 0]), atol=1e-9
    )


def test_sim_notes_workspace_facts(ws: Workspace) -> None:
    """SIM-NOTES: closing to ±0.01 m is impossible closer than 0.12 m in front of the shoulder;
    both open and closed are possible 0.17–0.33 m in front of it at the centre height."""
    z = ws.nominal_center_C[2]
    assert not ws.reachable(np.array([0.10, 0.0, z]), closed=True)
    for x in (0.17, 0.25, 0.33):
        assert ws.reachable(np.array([x, 0.0, z]), closed=True)
        assert ws.reachable(np.array([x, 0.0, z]), closed=False)
    assert not ws.reachable(np.array([0.9, 0.0, 0.0]), closed=False)  # beyond leg length


def test_workspace_is_left_right_symmetric(ws: Workspace) -> None:
    rng = np.random.default_rng(5)
    P = rng.uniform((0.0, -0.3, -0.5), (0.5, 0.3, 0.4), size=(500, 3))
    M = P * np.array([1.0, -1.0, 1.0])
    for closed in (False, True):
        np.testing.assert_array_equal(ws.reachable_many(P, closed), ws.reachable_many(M, closed))
    lo, hi = ws.bounds.y_range_m
    assert lo == pytest.approx(-hi, abs=1e-3)


def test_bounds(ws: Workspace) -> None:
    b = ws.bounds
    assert b.catch_point_C[0] == X_OFFSET_M
    assert b.y_range_m[0] < 0 < b.y_range_m[1]
    assert b.z_range_m[0] < b.catch_point_C[2] < b.z_range_m[1]
    assert b.x_range_m[0] < X_OFFSET_M < b.x_range_m[1]
    for axis, (lo, hi) in enumerate((b.x_range_m, b.y_range_m, b.z_range_m)):
        inside = b.catch_point_C.copy()
        inside[axis] = hi - 1e-3
        outside = b.catch_point_C.copy()
        outside[axis] = hi + 1e-3
        assert ws.reachable(inside, closed=True)
        assert not ws.reachable(outside, closed=True)
        inside[axis] = lo + 1e-3
        outside[axis] = lo - 1e-3
        assert ws.reachable(inside, closed=True)
        assert not ws.reachable(outside, closed=True)
    assert np.all(b.box_min_C < b.catch_point_C) and np.all(b.catch_point_C < b.box_max_C)


@settings(max_examples=40, deadline=None)
@given(
    p=st.tuples(st.floats(-0.3, 0.8), st.floats(-0.5, 0.5), st.floats(-0.7, 0.6)),
    closed=st.booleans(),
)
def test_nearest_reachable_is_reachable_and_near(
    p: tuple[float, float, float], closed: bool
) -> None:
    ws = Workspace(CatchFrame.from_kneel_keyframe())  # cached grid: cheap
    pa = np.array(p)
    q = ws.nearest_reachable(pa, closed)
    assert ws.reachable(q, closed)
    if ws.reachable(pa, closed):
        np.testing.assert_array_equal(q, pa)
    else:
        # no reachable point of a random sample is meaningfully nearer (grid-step tolerance)
        rng = np.random.default_rng(0)
        S = rng.uniform((-0.05, -0.35, -0.55), (0.55, 0.35, 0.45), size=(3000, 3))
        S = S[ws.reachable_many(S, closed)]
        d_best = float(np.min(np.linalg.norm(S - pa, axis=1)))
        assert np.linalg.norm(q - pa) <= d_best + 0.005
        # and q is on the boundary: a step further towards p leaves the set
        step = (pa - q) / np.linalg.norm(pa - q)
        assert not ws.reachable(q + 1e-3 * step, closed)


def test_bad_workspace_config() -> None:
    frame = CatchFrame.from_kneel_keyframe()
    with pytest.raises(ConfigError, match="y_closed_m"):
        Workspace(frame, y_opened_m=0.05, y_closed_m=0.10)
    with pytest.raises(ConfigError, match="grid_step_m"):
        Workspace(frame, grid_step_m=0.0)


def test_kneel_feet_in_C_use_the_keyframe(ws: Workspace) -> None:
    kq = c.kneel_q()
    p = ws.trunk_to_C(foot_position("FL", kq[3:6]))
    np.testing.assert_allclose(ws.kneel_feet_C["FL"], p)
    # rear feet are on the ground: floor height in C is −(hip height above the floor)
    hip_height = ws.frame.T_world_C[2, 3]
    assert ws.kneel_feet_C["RR"][2] + hip_height == pytest.approx(c.FOOT_RADIUS_M, abs=0.01)
