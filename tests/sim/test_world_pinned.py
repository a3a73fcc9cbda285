"""The world outside the robot–object contact, pinned: the throw distribution of the CONTRACT
(spin included), the actuator model, the camera's latency, the charged processing times, the
sensor noise, the joint and torque limits and the objects.

A change to any of these is a change to every success rate the project reports, so it must be a
deliberate one (the throw styles and the 0.2 ms step of 2026-12-23 were: the earlier default
stays pinned as ``tumbling`` at 0.25 ms): edit the value here in the same commit, with the reason
in its message. The world
is calibrated to physics and to the CONTRACT, never towards a success rate (the contact is pinned
by its own sources and bench, tests/sim/test_contact.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from quadcatch import conventions as cv
from quadcatch.perception.locate import YOLO_PROCESSING_TIME_S
from quadcatch.perception.oracle import ORACLE_PROCESSING_TIME_S
from quadcatch.perception.sensor_model import SensorConfig
from quadcatch.robot import go1_constants as c
from quadcatch.seeds import episode_streams
from quadcatch.sim.actuator import ActuatorConfig
from quadcatch.sim.episode import EpisodeConfig, get_world
from quadcatch.sim.episode_world import get_flight
from quadcatch.sim.render import CameraConfig
from quadcatch.sim.thrower import ThrowConfig, plan_throw


def test_throw_distribution_constants() -> None:
    assert cv.RELEASE_DISTANCE_M == 2.0
    assert cv.RELEASE_HEIGHT_RANGE_M == (1.0, 1.2)
    assert (cv.FLIGHT_TIME_S, cv.FLIGHT_TIME_HALF_WIDTH_S) == (0.45, 0.05)
    assert cv.AIM_SCATTER_SIGMA_M == 0.04
    assert (cv.RELEASE_JITTER_T_SIGMA_S, cv.RELEASE_JITTER_POS_SIGMA_M) == (0.010, 0.02)
    assert cv.HAND_PHASE_S == 0.3
    assert (cv.AIR_DENSITY_KG_M3, cv.AIR_VISCOSITY_PA_S) == (1.2, 1.8e-5)
    assert cv.LOW_AIM_BELOW_SHOULDER_M == 0.18 and cv.AIM_INSET_M == 0.02
    ep, tc = EpisodeConfig(), ThrowConfig()
    assert (ep.release_distance_m, ep.flight_time_s) == (2.0, 0.45)
    assert (tc.release_distance_m, tc.flight_time_s) == (2.0, 0.45)
    assert ep.drag and tc.drag
    assert cv.DEFAULT_THROW_STYLE == ep.throw_style == "lab"
    assert ep.throw_style_value() == tc.style == cv.THROW_STYLES["lab"]


def test_throw_styles_are_the_contracts() -> None:
    lab, casual, tumbling = (cv.THROW_STYLES[k] for k in ("lab", "casual", "tumbling"))
    assert (lab.random_orientation, lab.orientation_sigma_deg, lab.long_axis) == (False, 10.0, "x")
    assert (lab.spin_axis_random, lab.backspin_rev_s, lab.spin_sigma_rev_s) == (
        False, 0.5, (0.1, 0.25, 0.1))  # fmt: skip
    assert (casual.random_orientation, casual.orientation_sigma_deg) == (False, 30.0)
    assert (casual.backspin_rev_s, casual.spin_sigma_rev_s) == (0.5, (0.5, 0.5, 0.5))
    assert (tumbling.random_orientation, tumbling.spin_axis_random) == (True, True)
    assert (tumbling.backspin_rev_s, tumbling.spin_sigma_rev_s) == (0.0, (2.0, 2.0, 2.0))
    assert cv.CATCH_SIM_DT_S == 0.0002 and cv.CATCH_INTEGRATOR == "euler"


# (release time, flight time, release position, release velocity, spin, orientation) of the
# throws of seeds 0-2 at object B, centre aim, ``tumbling`` at the 0.25 ms physics step with the
# implicitfast integrator: the project's default throws before the throw styles (2026-12-23),
# unchanged to the last digits
PINNED_TUMBLING_THROWS = {
    0: (0.402, 0.49429375528828795, [2.0163862938011423, 0.016113113651810226, 0.4778317606544058],
        [-3.6406824793045294, -0.04099629412985687, 1.3914735158567124],
        [-6.430539567210745, 4.899494807770995, -3.9340963717417936],
        [0.4705732644161752, -0.8202371435413708, 0.04277633085870731, -0.3224003980922847]),
    1: (0.389, 0.46990345474368356, [1.9939768840925665, 0.02463230883520975, 0.46557918225562095],
        [-3.8829310004012547, 0.04385026357818287, 0.9148198564394725],
        [1.4890117363050939, -0.7885134632298115, -1.997383869352326],
        [0.22743706770436217, 0.49090654682081347, -0.4721543466097744, 0.6959550384184332]),
    2: (0.394, 0.493578879145162, [1.9845169183420759, -0.013542104217055536, 0.458610904341784],
        [-3.699558326020906, 0.18136650824708056, 1.3165842514272776],
        [4.610332350751509, 7.1441184277023995, -0.44169608909913305],
        [0.9668528850099146, 0.04446774392274453, 0.17680713272358156, 0.1787662057450787]),
}  # fmt: skip

# the same seeds with the default ``lab`` style at the 0.2 ms physics step (Euler): the same release
# time, flight time and point (the style is the plan's last draw), another orientation and spin
PINNED_THROWS = {
    0: (0.402, 0.49429375528828795, [2.0163862938011423, 0.016113113651810226, 0.4778317606544058],
        [-3.6465882715290308, -0.04046691345620308, 1.373330905633559],
        [-0.44953866006993726, 1.9577504334461944, 0.8254029155345125],
        [0.9930036598314393, 0.08445782227333098, -0.06434929096988937, 0.0516698806838763]),
    1: (0.389, 0.46990345474368356, [1.9939768840925665, 0.02463230883520975, 0.46557918225562095],
        [-3.885921113021496, 0.05560198238118015, 0.9192794241166656],
        [0.13065653211854597, 2.5848797251575135, -0.48064992048251104],
        [0.9878508735318985, 0.08855262204048557, -0.04689347503498584, -0.11878588632982966]),
    2: (0.394, 0.493578879145162, [1.9845169183420759, -0.013542104217055536, 0.458610904341784],
        [-3.6852695667228024, 0.1836052200543485, 1.319689907675638],
        [0.42570144446709485, 0.2274262148922639, -0.053611633766983816],
        [0.9915191041424973, 0.07037367291158338, 0.10905024089874815, -0.006742198552241282]),
}  # fmt: skip


@pytest.mark.parametrize(
    ("seed", "cfg", "pinned"),
    [(s, EpisodeConfig(object_name="B"), PINNED_THROWS[s]) for s in sorted(PINNED_THROWS)]
    + [
        (s, EpisodeConfig(object_name="B", throw_style="tumbling", sim_dt_s=0.00025,
                          integrator="implicitfast"), PINNED_TUMBLING_THROWS[s])
        for s in sorted(PINNED_TUMBLING_THROWS)
    ],
)  # fmt: skip
def test_throws_are_pinned(seed: int, cfg: EpisodeConfig, pinned: tuple) -> None:
    world = get_world(cfg)
    world.reset(0)
    plan = plan_throw(cfg.throw_config(), episode_streams(seed)[0], world.workspace, "center",
                      flight=get_flight(world, cfg))  # fmt: skip
    t_rel, t_flight, pos, vel, spin, quat = pinned
    assert plan.release_t_s == pytest.approx(t_rel, abs=1e-12)
    assert plan.flight_time_s == pytest.approx(t_flight, rel=1e-9)
    np.testing.assert_allclose(plan.release_pos_C, pos, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(plan.release_vel_C, vel, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(plan.spin_C_rad_s, spin, rtol=1e-9)
    np.testing.assert_allclose(plan.release_quat_C, quat, rtol=1e-9, atol=1e-12)


def test_actuator_camera_and_processing_times() -> None:
    a = ActuatorConfig()
    assert (a.delay_s, a.lag_tau_s, a.torque_scale) == (0.002, 0.003, 1.0)
    ep = EpisodeConfig()
    assert (ep.actuator_delay_s, ep.actuator_lag_tau_s) == (0.002, 0.003)
    cam = CameraConfig()
    assert (cam.width, cam.height, cam.fps, cam.latency_s, cam.tilt_deg) == (
        640, 480, 30.0, 0.08, 10.0)  # fmt: skip
    assert ep.camera_latency_s is None and ep.processing_time_s is None  # the models' own
    assert YOLO_PROCESSING_TIME_S == 0.015
    assert ORACLE_PROCESSING_TIME_S == 1e-4
    assert cv.CONTROL_DT_S == 0.001


def test_sensor_model() -> None:
    s = SensorConfig()
    assert (s.baseline_m, s.subpixel_px, s.quantum_m) == (0.095, 0.08, 0.001)
    assert (s.noise_scale, s.correlated_fraction, s.pixel_jitter_px) == (1.0, 0.9, 1.0)
    assert (s.hole_prob, s.edge_dropout_prob, s.max_range_m) == (0.01, 0.5, 6.0)
    assert cv.DEPTH_MIN_RANGE_1280_M == 0.52
    assert EpisodeConfig().depth_noise_scale == 1.0


def test_joint_and_torque_limits() -> None:
    assert c.TORQUE_LIMITS_NM.tolist() == [23.7, 23.7, 35.55] * 4
    assert dict(c.JOINT_RANGE_RAD) == {
        "hip": pytest.approx((-0.863, 0.863)),
        "thigh": pytest.approx((-0.686, 4.501)),
        "calf": pytest.approx((-2.818, -0.888)),
    }
    assert c.FOOT_RADIUS_M == 0.023


def test_objects() -> None:
    got = {k: (v.size_m, v.mass_kg, v.test_only) for k, v in cv.OBJECTS.items()}
    assert got == {
        "A": ((0.15, 0.10, 0.07), 0.20, False),
        "B": ((0.12, 0.09, 0.06), 0.17, False),
        "C": ((0.14, 0.08, 0.08), 0.19, False),
        "D": ((0.10, 0.07, 0.05), 0.15, True),
    }
    assert cv.TRAINING_OBJECTS == ("A", "B", "C") and cv.TEST_OBJECT == "D"
