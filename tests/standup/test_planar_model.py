"""The planar model against MuJoCo: mass matrix, bias forces, contact Jacobians (1e-6 relative),
on a planar MuJoCo model built from the same constants and on the robot's 3-D model with the
left and right legs mirrored."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.errors import ModelError
from quadcatch.robot import go1_constants as g1
from quadcatch.robot.go1_model import build_go1_spec
from quadcatch.standup.planar_model import (
    ITH,
    IZ,
    NQ,
    PlanarModel,
    PlanarParams,
    constants_hash,
    planar_mujoco_spec,
)

MODEL = PlanarModel()


def _random_state(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = MODEL.joint_ranges()
    q = np.concatenate([rng.uniform(-0.5, 0.5, 2), rng.uniform(-1.6, 0.3, 1), rng.uniform(lo, hi)])
    v = rng.normal(0.0, 2.0, NQ)
    return q, v


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-12))


@pytest.fixture(scope="module")
def planar_mj() -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = planar_mujoco_spec().compile()
    return m, mujoco.MjData(m)


def test_params_come_from_constants() -> None:
    p = PlanarParams.from_constants()
    total = p.trunk_mass_kg + 2 * (p.thigh_mass_kg + p.calf_mass_kg)
    assert total == pytest.approx(g1.TOTAL_MASS_KG, rel=1e-12)
    assert MODEL.total_mass_kg == pytest.approx(g1.TOTAL_MASS_KG, rel=1e-12)
    assert p.torque_limit_nm == (2 * g1.TORQUE_LIMIT_NM["thigh"], 2 * g1.TORQUE_LIMIT_NM["calf"])
    assert p.thigh_length_m == g1.THIGH_LENGTH_M


@pytest.mark.parametrize("seed", range(6))
def test_mass_matrix_and_bias_match_planar_mujoco(seed: int, planar_mj) -> None:
    m, d = planar_mj
    q, v = _random_state(np.random.default_rng(seed))
    d.qpos[:], d.qvel[:] = q, v
    mujoco.mj_forward(m, d)
    M = np.zeros((NQ, NQ))
    mujoco.mj_fullM(m, d, M)
    assert _rel(MODEL.mass_matrix(q), M) < 1e-6
    assert _rel(MODEL.bias_forces(q, v), d.qfrc_bias) < 1e-6


def test_gravity_alone_matches_mujoco(planar_mj) -> None:
    m, d = planar_mj
    q, _ = _random_state(np.random.default_rng(11))
    d.qpos[:], d.qvel[:] = q, 0.0
    mujoco.mj_forward(m, d)
    assert _rel(np.asarray(MODEL.g(q)).ravel(), d.qfrc_bias) < 1e-6


@pytest.mark.parametrize("seed", range(4))
def test_foot_jacobians_match_mujoco_sites(seed: int, planar_mj) -> None:
    m, d = planar_mj
    q, _ = _random_state(np.random.default_rng(100 + seed))
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    for name, site, r in (
        ("front_foot", "F_foot", MODEL.params.foot_radius_m),
        ("rear_foot", "R_foot", MODEL.params.foot_radius_m),
        ("rear_knee", "R_knee", MODEL.params.knee_radius_m),
    ):
        sid = m.site(site).id
        jacp, jacr = np.zeros((3, NQ)), np.zeros((3, NQ))
        mujoco.mj_jacSite(m, d, jacp, jacr, sid)
        # Rolling contact point: centre velocity minus r × body angular rate in x.
        expected = np.vstack([jacp[0] - r * jacr[1], jacp[2]])
        assert _rel(MODEL.contact_jacobian(name, q), expected) < 1e-6
        centre = np.asarray(MODEL.contact_centre[name](q)).ravel()
        np.testing.assert_allclose(centre, d.site_xpos[sid][[0, 2]], atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_contact_jacobian_is_the_derivative_of_the_contact_point(seed: int) -> None:
    q, dq = _random_state(np.random.default_rng(seed))
    eps = 1e-6
    for name in ("front_foot", "rear_foot", "rear_knee"):
        fd = (MODEL.contact_point(name, q + eps * dq) - MODEL.contact_point(name, q - eps * dq)) / (
            2 * eps
        )
        np.testing.assert_allclose(MODEL.contact_jacobian(name, q) @ dq, fd, rtol=1e-6, atol=1e-8)


def test_mass_matrix_is_symmetric_positive_definite() -> None:
    q, _ = _random_state(np.random.default_rng(5))
    M = MODEL.mass_matrix(q)
    np.testing.assert_allclose(M, M.T, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(M) > 0)


def _mirrored_3d_state(model: mujoco.MjModel, q: np.ndarray, v: np.ndarray):
    """3-D qpos/qvel for a planar (q, v) with mirrored legs and abduction 0, and the 18×7 map P
    from planar velocities to 3-D ones."""
    qpos = np.zeros(model.nq)
    qvel = np.zeros(model.nv)
    P = np.zeros((model.nv, NQ))
    root = model.joint(g1.ROOT_JOINT)
    ra, rv = int(root.qposadr[0]), int(root.dofadr[0])
    qpos[ra : ra + 3] = (q[0], 0.0, q[1])
    qpos[ra + 3 : ra + 7] = (np.cos(q[ITH] / 2), 0.0, np.sin(q[ITH] / 2), 0.0)
    P[rv + 0, 0] = 1.0
    P[rv + 2, 1] = 1.0
    P[rv + 4, ITH] = 1.0  # free-joint angular velocity is in the body frame; body y = world y
    for leg in g1.LEGS:
        for kind, (pf, pr) in (("thigh", (3, 5)), ("calf", (4, 6))):
            j = model.joint(g1.joint_name(leg, kind))
            i = pf if leg[0] == "F" else pr
            qpos[int(j.qposadr[0])] = q[i]
            P[int(j.dofadr[0]), i] = 1.0
    qvel[:] = P @ v
    return qpos, qvel, P


@pytest.mark.parametrize("seed", range(4))
def test_matches_the_3d_robot_model_with_mirrored_legs(seed: int) -> None:
    """Pᵀ M₃ P and Pᵀ bias₃ of the robot's own MJCF (mirrored legs, abduction at 0) equal the
    planar M and C q̇ + g, and the lumped joint armature matches."""
    m = build_go1_spec().compile()
    d = mujoco.MjData(m)
    q, v = _random_state(np.random.default_rng(200 + seed))
    d.qpos[:], d.qvel[:], P = _mirrored_3d_state(m, q, v)
    mujoco.mj_forward(m, d)
    M3 = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M3)
    assert _rel(MODEL.mass_matrix(q), P.T @ M3 @ P) < 1e-6
    assert _rel(MODEL.bias_forces(q, v), P.T @ d.qfrc_bias) < 1e-6


def test_home_and_kneel_poses_touch_the_ground() -> None:
    q0 = MODEL.home_pose()
    for name in ("front_foot", "rear_foot"):
        assert MODEL.contact_point(name, q0)[1] == pytest.approx(0.0, abs=1e-12)
    qk = MODEL.kneel_pose(0.1)
    for name in ("rear_foot", "rear_knee"):
        assert MODEL.contact_point(name, qk)[1] == pytest.approx(0.0, abs=1e-10)
    assert MODEL.contact_point("rear_foot", qk)[0] == pytest.approx(0.1, abs=1e-12)
    key = MODEL.kneel_keyframe()
    assert key[IZ] == g1.KNEEL_TRUNK_POS_M[2]
    assert abs(qk[ITH] - key[ITH]) < np.radians(5)  # rigid contact vs soft equilibrium


def test_unknown_contact_is_named() -> None:
    with pytest.raises(ModelError, match="front_foot"):
        MODEL.contact_point("nose", MODEL.home_pose())


def test_constants_hash_is_stable() -> None:
    assert constants_hash() == constants_hash()
    assert len(constants_hash()) == 16


def test_joint_damping_matches_mujoco_passive_forces(planar_mj) -> None:
    """The viscous part of S_f τ_f equals MuJoCo's joint damping (frictionloss is a MuJoCo
    constraint, smoothed here as frictionloss · tanh(q̇/ε))."""
    m, d = planar_mj
    q, v = _random_state(np.random.default_rng(21))
    d.qpos[:], d.qvel[:] = q, v
    mujoco.mj_forward(m, d)
    smooth = PlanarModel(friction_smoothing_rad_s=0.1)
    fl = np.zeros(NQ)
    fl[3:] = [MODEL.params.frictionloss_nm[i % 2] for i in range(4)]
    viscous = np.asarray(smooth.tau_f(v)).ravel() + fl * np.tanh(v / 0.1)
    np.testing.assert_allclose(viscous, d.qfrc_passive, rtol=1e-9, atol=1e-12)
