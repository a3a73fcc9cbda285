"""The kneeling pose holds for 10 s of simulated time (issue 3 §2): trunk pitch drift < 2°, no
ground contact slipping more than 1 cm, torques within limits — with the default actuator model,
with ideal actuators, and after a push."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from quadcatch.robot import go1_constants as c
from quadcatch.sim.actuator import ActuatorConfig
from quadcatch.sim.kneel import contact_pose, hold_equilibrium, run_kneel_hold
from quadcatch.sim.world import World, WorldConfig

pytestmark = pytest.mark.integration


def _check(report) -> None:
    assert not report.fell
    assert report.trunk_pitch_drift_deg < 2.0
    assert report.max_slip_m < 0.01
    assert report.max_torque_ratio < 1.0
    # the weight rests on the rear knees / calves and rear feet only
    rear_calf_geoms = (
        {c.foot_geom(leg) for leg in c.REAR_LEGS}
        | {c.knee_geom(leg) for leg in c.REAR_LEGS}
        | {f"{leg}_calf_geom_{i}" for leg in c.REAR_LEGS for i in (0, 1)}
    )
    assert set(report.contact_loads_n) <= rear_calf_geoms
    assert sum(report.contact_loads_n.values()) == pytest.approx(c.TOTAL_MASS_KG * 9.81, rel=0.02)


def test_kneel_holds_10_s_default_actuators() -> None:
    report = run_kneel_hold(World(), 10.0)
    _check(report)
    assert abs(report.final_pitch_drift_deg) < 0.5


def test_kneel_holds_10_s_ideal_actuators() -> None:
    cfg = WorldConfig(actuator=ActuatorConfig(delay_s=0.0, lag_tau_s=0.0))
    _check(run_kneel_hold(World(cfg), 10.0))


def test_kneel_holds_with_kp_50() -> None:
    _check(run_kneel_hold(World(WorldConfig(hold_kp_nm_rad=50.0)), 10.0))


def test_kneel_survives_a_push() -> None:
    """SIM-NOTES: the prototype's hold survived a 2 N s push; here 2 N s forward on the trunk
    over 20 ms at t = 2 s."""
    world = World()
    body = world.model.body(c.TRUNK_BODY).id

    def push(w: World) -> None:
        if 2.0 <= w.t_s < 2.02:
            w.data.xfrc_applied[body, 0] = 100.0  # 100 N × 0.02 s = 2 N s
        else:
            w.data.xfrc_applied[body, 0] = 0.0

    report = run_kneel_hold(world, 6.0, on_tick=push)
    assert not report.fell
    assert abs(report.final_pitch_drift_deg) < 2.0
    assert report.max_torque_ratio < 1.0


def test_shipped_keyframe_is_the_hold_equilibrium() -> None:
    """One more fixed-point iteration from the shipped keyframe moves it by < 1 mm and < 0.2°."""
    z0 = c.KNEEL_TRUNK_POS_M[2]
    pitch0 = 2 * np.arctan2(c.KNEEL_TRUNK_QUAT[2], c.KNEEL_TRUNK_QUAT[0])
    ((z, q),) = hold_equilibrium(iterations=1, start=(z0, pitch0))
    assert z == pytest.approx(z0, abs=1e-3)
    assert np.degrees(2 * np.arctan2(q[2], q[0]) - pitch0) == pytest.approx(0.0, abs=0.2)


def test_contact_pose_touches_with_com_between_knee_and_foot() -> None:
    z, pitch = contact_pose()
    assert 0.35 < z < 0.45
    assert 75.0 < -np.degrees(pitch) < 90.0


def test_sim_hold_cli_10_s() -> None:
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    res = subprocess.run(
        [sys.executable, "-m", "quadcatch.cli.main", "sim", "hold", "--seconds", "10", "--json"],
        capture_output=True, text=True, env=env, timeout=300, check=False,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert data["trunk_pitch_drift_deg"] < 2.0
    assert data["max_slip_m"] < 0.01
    assert data["max_torque_ratio"] < 1.0


def test_world_config_override_of_the_kneel_pose_is_used() -> None:
    cfg = dataclasses.replace(WorldConfig(), kneel_trunk_pos_m=(0.5, 0.0, c.KNEEL_TRUNK_POS_M[2]))
    w = World(cfg)
    assert w.truth(contacts=False).T_world_trunk[0, 3] == pytest.approx(0.5)
    assert w.T_world_C[0, 3] > 0.5
