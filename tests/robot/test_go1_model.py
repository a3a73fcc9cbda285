"""The generated Go1 model: masses and inertias from the constants, joints, actuators, contact
settings as compiled (data.contact.dim), validation of required names, the home pose."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from quadcatch.errors import ConfigError, ModelError
from quadcatch.robot import go1_constants as c
from quadcatch.robot.go1_model import (
    CAMERA_MOUNT_SITE,
    FLOOR_GEOM,
    ContactConfig,
    Go1ModelConfig,
    build_go1_spec,
    compile_go1,
    validate_model,
)


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return compile_go1()


def test_total_mass_matches_the_menagerie(model: mujoco.MjModel) -> None:
    total = float(np.sum(model.body_mass))
    assert abs(total - 12.743) / 12.743 < 1e-3
    assert total == pytest.approx(c.TOTAL_MASS_KG, abs=1e-9)


def _full_inertia(model: mujoco.MjModel, body: str) -> np.ndarray:
    b = model.body(body)
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, b.iquat)
    R = R.reshape(3, 3)
    return R @ np.diag(b.inertia) @ R.T


@pytest.mark.parametrize("leg", c.LEGS)
def test_body_inertials_are_the_constants(model: mujoco.MjModel, leg: str) -> None:
    for kind, inertial in (
        ("hip", c.hip_inertial(leg)),
        ("thigh", c.thigh_inertial(leg)),
        ("calf", c.calf_inertial(leg)),
    ):
        name = c.body_name(leg, kind)
        assert model.body(name).mass[0] == pytest.approx(inertial.mass_kg)
        np.testing.assert_allclose(model.body(name).ipos, inertial.com_m, atol=1e-12)
        np.testing.assert_allclose(_full_inertia(model, name), inertial.matrix(), atol=1e-10)
    np.testing.assert_allclose(
        _full_inertia(model, c.TRUNK_BODY), c.TRUNK_INERTIAL.matrix(), atol=1e-10
    )


def test_joints_and_actuators_match_the_constants(model: mujoco.MjModel) -> None:
    for i, (jname, aname) in enumerate(zip(c.JOINT_NAMES, c.ACTUATOR_NAMES, strict=True)):
        kind = jname.split("_")[1]
        j = model.joint(jname)
        np.testing.assert_allclose(j.range, c.JOINT_RANGE_RAD[kind])
        dof = int(j.dofadr[0])
        assert model.dof_damping[dof] == c.JOINT_DAMPING_NMS_RAD[kind]
        assert model.dof_armature[dof] == c.JOINT_ARMATURE_KGM2[kind]
        assert model.dof_frictionloss[dof] == c.JOINT_FRICTIONLOSS_NM[kind]
        a = model.actuator(aname)
        lim = c.TORQUE_LIMITS_NM[i]
        np.testing.assert_allclose(a.ctrlrange, (-lim, lim))
        np.testing.assert_allclose(a.forcerange, (-lim, lim))
        assert a.gear[0] == 1.0
        assert int(a.trnid[0]) == int(j.id)
        assert int(a.gaintype[0]) == int(mujoco.mjtGain.mjGAIN_FIXED)
        assert int(a.biastype[0]) == int(mujoco.mjtBias.mjBIAS_NONE)  # a pure motor


def test_joint_axes_and_geometry(model: mujoco.MjModel) -> None:
    for leg in c.LEGS:
        np.testing.assert_allclose(model.joint(c.joint_name(leg, "hip")).axis, (1, 0, 0))
        np.testing.assert_allclose(model.joint(c.joint_name(leg, "thigh")).axis, (0, 1, 0))
        np.testing.assert_allclose(model.joint(c.joint_name(leg, "calf")).axis, (0, 1, 0))
        np.testing.assert_allclose(
            model.body(c.body_name(leg, "hip")).pos, c.hip_position_in_trunk(leg)
        )
        assert model.geom(c.foot_geom(leg)).size[0] == c.FOOT_RADIUS_M
    cam = model.site(CAMERA_MOUNT_SITE)
    assert cam.pos[0] > 0.25  # on the head, in front of the trunk


def _contact_dims(m: mujoco.MjModel, d: mujoco.MjData) -> dict[frozenset[str], int]:
    out = {}
    for i in range(d.ncon):
        con = d.contact[i]
        names = frozenset((m.geom(int(con.geom1)).name, m.geom(int(con.geom2)).name))
        out[names] = int(con.dim)
    return out


def _kneeling(contact: ContactConfig | None = None) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The kneeling robot (its rear feet and knees on the floor), forward-evaluated."""
    m = build_go1_spec(Go1ModelConfig(contact=contact or ContactConfig())).compile()
    d = mujoco.MjData(m)
    d.qpos[0:3] = c.KNEEL_TRUNK_POS_M
    d.qpos[3:7] = c.KNEEL_TRUNK_QUAT
    d.qpos[7:19] = c.kneel_q()
    mujoco.mj_forward(m, d)
    return m, d


def test_compiled_contact_dims() -> None:
    # the robot's own contacts with the floor (the thrown object's are explicit pairs:
    # tests/sim/test_contact.py)
    m, d = _kneeling()
    dims = _contact_dims(m, d)
    cc = ContactConfig()
    for leg in c.REAR_LEGS:
        assert dims[frozenset((c.foot_geom(leg), FLOOR_GEOM))] == cc.foot_condim == 6
        assert dims[frozenset((c.knee_geom(leg), FLOOR_GEOM))] == cc.knee_condim


def test_robot_self_contacts_are_frictionless_and_floor_contacts_have_friction() -> None:
    m = compile_go1()
    trunk = m.geom("trunk_box")
    assert int(trunk.condim[0]) == 1
    assert int(m.geom(FLOOR_GEOM).condim[0]) == 3


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"foot_condim": 5}, "foot_condim"),
        ({"foot_friction": (-0.1, 0.02, 0.01)}, "foot_friction"),
        ({"foot_solref": (-0.02, 1.0)}, "foot_solref"),
        ({"margin_m": -0.001}, "margin_m"),
        ({"self_collision": "some"}, "self_collision"),
    ],
)
def test_bad_contact_config_fails_clearly(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        ContactConfig(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mass_scale": -1.0}, "mass"),
        ({"mass_scale": 0.0}, "mass"),
        ({"timestep_s": 0.0}, "timestep_s"),
        ({"integrator": "verlet"}, "integrator"),
        ({"cone": "round"}, "cone"),
        ({"iterations": 0}, "iterations"),
    ],
)
def test_bad_model_config_fails_clearly(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        Go1ModelConfig(**kwargs)


def test_the_no_slip_solver_options_reach_the_compiled_model() -> None:
    primal = int(mujoco.mjtEnableBit.mjENBL_PRIMALNOSLIP)
    m = compile_go1(Go1ModelConfig(noslip_iterations=2, noslip_primal=True, impratio=100.0))
    assert m.opt.noslip_iterations == 2 and m.opt.enableflags & primal and m.opt.impratio == 100.0
    assert not compile_go1(Go1ModelConfig(noslip_iterations=2)).opt.enableflags & primal


def test_mass_scale_scales_total_mass() -> None:
    m = compile_go1(Go1ModelConfig(mass_scale=1.1))
    assert float(np.sum(m.body_mass)) == pytest.approx(1.1 * c.TOTAL_MASS_KG)


def test_validate_lists_every_missing_name() -> None:
    spec = build_go1_spec()
    spec.delete(spec.actuator("FL_calf_motor"))
    spec.delete(spec.site(c.foot_site("RR")))
    spec.delete(spec.sensor("imu_gyro"))
    m = spec.compile()
    with pytest.raises(ModelError) as err:
        validate_model(m)
    text = str(err.value)
    for name in ("actuator:FL_calf_motor", "site:RR_foot", "sensor:imu_gyro"):
        assert name in text
    assert "3 required element(s)" in text


def test_validate_refuses_wrong_torque_limits() -> None:
    spec = build_go1_spec()
    spec.actuator("FR_hip_motor").forcerange = [-50.0, 50.0]
    with pytest.raises(ModelError, match="FR_hip_motor forcerange"):
        validate_model(spec.compile())


def test_validate_accepts_the_generated_model(model: mujoco.MjModel) -> None:
    validate_model(model)


def test_home_pose_settles_near_026(model: mujoco.MjModel) -> None:
    """The menagerie's home keyframe under its position servos (kp 100 [M]) settles at a trunk
    height of ≈ 0.261 m (PARAMETERS.md §9, primitive rebuild)."""
    m = compile_go1(dataclasses.replace(Go1ModelConfig(), timestep_s=0.002))
    d = mujoco.MjData(m)
    d.qpos[0:3] = c.HOME_TRUNK_POS_M
    d.qpos[3:7] = c.HOME_TRUNK_QUAT
    d.qpos[7:19] = c.home_q()
    q_des = c.home_q()
    for _ in range(1500):  # 3 s
        tau = 100.0 * (q_des - d.qpos[7:19])
        d.ctrl[:] = np.clip(tau, -c.TORQUE_LIMITS_NM, c.TORQUE_LIMITS_NM)
        mujoco.mj_step(m, d)
    assert d.qpos[2] == pytest.approx(c.HOME_SETTLED_TRUNK_Z_M, abs=0.01)
    assert abs(d.qpos[4]) < 0.02 and abs(d.qpos[5]) < 0.02  # level


def _front_feet_touching(mode: str) -> set[frozenset[str]]:
    """Contacts with the FL foot placed 3 cm from the FR foot (spheres of 2.3 cm overlap) and
    the FR foot pushed into the chest."""
    from quadcatch.robot.kinematics import foot_position, inverse_kinematics

    m = compile_go1(Go1ModelConfig(contact=ContactConfig(self_collision=mode)))
    d = mujoco.MjData(m)
    d.qpos[0:3] = (0.0, 0.0, 1.0)  # in the air: only self-contacts
    d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
    q = c.home_q()
    fr = foot_position("FR", q[0:3])
    q_fl, ok = inverse_kinematics("FL", fr + np.array([0.0, 0.03, 0.0]))
    assert ok
    q[3:6] = q_fl
    d.qpos[7:19] = q
    mujoco.mj_forward(m, d)
    return {
        frozenset((m.geom(int(con.geom1)).name, m.geom(int(con.geom2)).name))
        for con in d.contact[: d.ncon]
    }


@pytest.mark.parametrize(("mode", "feet_touch"), [("feet", True), ("all", True), ("none", False)])
def test_self_collision_modes(mode: str, feet_touch: bool) -> None:
    pairs = _front_feet_touching(mode)
    assert (frozenset((c.foot_geom("FR"), c.foot_geom("FL"))) in pairs) == feet_touch
    # under "feet" no two links ever collide
    if mode != "all":
        feet = {c.foot_geom(leg) for leg in c.LEGS}
        assert all(pair & feet for pair in pairs)


def test_links_collide_with_the_floor_in_every_mode() -> None:
    for mode in ("feet", "all", "none"):
        m = compile_go1(Go1ModelConfig(contact=ContactConfig(self_collision=mode)))
        d = mujoco.MjData(m)
        d.qpos[0:3] = (0.0, 0.0, 0.03)  # trunk lying on the floor
        d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        mujoco.mj_forward(m, d)
        names = {m.geom(int(g)).name for con in d.contact[: d.ncon] for g in (con.geom1, con.geom2)}
        assert "trunk_box" in names or "trunk_cylinder_left" in names
