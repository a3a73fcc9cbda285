"""The thrower: aims from the workspace, the drag-aware release velocity, scatter statistics,
the hand arc, release in a world, arrival point, determinism and bad configurations."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from c_world_helpers import BareWorld, BoxWorkspace
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.conventions import (
    AIM_INSET_M,
    GRAVITY_M_S2,
    LOW_AIM_BELOW_SHOULDER_M,
    X_OFFSET_M,
)
from quadcatch.errors import ConfigError
from quadcatch.sim.objects import ObjectConfig
from quadcatch.sim.thrower import (
    FlightModel,
    HandArc,
    ThrowConfig,
    Thrower,
    aim_point,
    plan_throw,
    plane_crossing,
)

WS = BoxWorkspace()
GROUND_Z = -0.6


def flight(obj: str = "B", drag: bool = True) -> FlightModel:
    return FlightModel(ObjectConfig(obj, drag=drag), ground_z_C_m=GROUND_Z)


# --- aims ------------------------------------------------------------------------------------
def test_aim_presets_come_from_the_workspace():
    assert np.array_equal(aim_point(WS, "center")[1], WS.nominal_center_C)
    _, left = aim_point(WS, "left")
    _, right = aim_point(WS, "right")
    _, up = aim_point(WS, "up")
    _, low = aim_point(WS, "low")
    np.testing.assert_allclose(left, [X_OFFSET_M, WS.hi[1] - AIM_INSET_M, WS.nominal_center_C[2]])
    np.testing.assert_allclose(right, [X_OFFSET_M, WS.lo[1] + AIM_INSET_M, WS.nominal_center_C[2]])
    np.testing.assert_allclose(up, [X_OFFSET_M, 0.0, WS.hi[2] - AIM_INSET_M])
    np.testing.assert_allclose(low, [X_OFFSET_M, 0.0, WS.shoulder_C[2] - LOW_AIM_BELOW_SHOULDER_M])
    # a different workspace moves the presets with it (never typed in)
    ws2 = BoxWorkspace(lo=(0.1, -0.2, -0.3), hi=(0.4, 0.05, 0.1))
    assert aim_point(ws2, "left")[1][1] == pytest.approx(0.05 - AIM_INSET_M)


def test_explicit_aims():
    name, p = aim_point(WS, "0.25, -0.03, 0.02")
    assert name == "explicit"
    np.testing.assert_allclose(p, [0.25, -0.03, 0.02])
    assert aim_point(WS, [0.2, 0.0, 0.0])[0] == "explicit"


@pytest.mark.parametrize("bad", ["middle", "CENTER", "1,2", "a,b,c", "1,2,nan", ""])
def test_unknown_or_malformed_aims_fail_clearly(bad):
    with pytest.raises(ConfigError, match="aim"):
        aim_point(WS, bad)


# --- configuration ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kw, match",
    [
        ({"flight_time_s": 0.0}, "positive flight time"),
        ({"flight_time_s": -0.4}, "positive flight time"),
        ({"flight_time_s": 0.05, "flight_time_half_width_s": 0.05}, "half_width"),
        ({"object": "E"}, "unknown object"),
        ({"aim_scatter_sigma_m": -0.01}, "aim_scatter"),
        ({"release_height_range_m": (1.2, 1.0)}, "release_height_range"),
        ({"release_time_s": 0.1}, "room for the hand phase"),
    ],
)
def test_bad_throw_configs_fail_clearly(kw, match):
    with pytest.raises(ConfigError, match=match):
        ThrowConfig(**kw)


def test_flight_model_must_match_the_throw():
    with pytest.raises(ConfigError, match="flight model simulates object"):
        plan_throw(ThrowConfig(object="A"), np.random.default_rng(0), WS, flight=flight("B"))


# --- the release velocity ----------------------------------------------------------------------
@pytest.mark.parametrize("aim", ["center", "low", "left", "right", "up", "0.3,0.05,0.1"])
def test_scatter_off_with_drag_lands_exactly_on_the_aim(aim):
    cfg = ThrowConfig().exact()
    fm = flight()
    plan = plan_throw(cfg, np.random.default_rng(0), WS, aim, flight=fm)
    np.testing.assert_array_equal(plan.target_C, plan.aim_C)
    p = fm.position_at(
        plan.release_pos_C,
        plan.release_vel_C,
        plan.release_quat_C,
        plan.spin_C_rad_s,
        plan.flight_time_s,
    )
    assert np.linalg.norm(p - plan.aim_C) < 1e-8
    # the simulated path crosses the aim's x plane at the aim point itself
    n = int(plan.flight_time_s / fm.timestep_s) + 5
    ps, _ = fm.simulate(
        plan.release_pos_C, plan.release_vel_C, plan.release_quat_C, plan.spin_C_rad_s, n
    )
    cross = plane_crossing(np.arange(n + 1) * fm.timestep_s, ps, plan.aim_C[0])
    assert cross is not None
    assert cross[0] == pytest.approx(plan.flight_time_s, abs=1e-6)
    np.testing.assert_allclose(cross[1], plan.aim_C, atol=1e-5)


def test_drag_needs_the_shooting():
    """With drag the vacuum ballistic velocity misses by centimetres; the solve does not."""
    cfg = ThrowConfig(object="A").exact()
    fm = flight("A")
    plan = plan_throw(cfg, np.random.default_rng(0), WS, "center", flight=fm)
    T = plan.flight_time_s
    g = np.array([0, 0, -GRAVITY_M_S2])
    v_vac = (plan.aim_C - plan.release_pos_C - 0.5 * g * T * T) / T
    miss = fm.position_at(plan.release_pos_C, v_vac, plan.release_quat_C, plan.spin_C_rad_s, T)
    assert np.linalg.norm(miss - plan.aim_C) > 0.02
    assert np.linalg.norm(plan.release_vel_C) > np.linalg.norm(v_vac)  # throws harder


def test_spin_and_orientation_are_included_in_the_solve():
    cfg = ThrowConfig(object="C", aim_scatter_sigma_m=0.0)  # spin, jitter, orientation on
    fm = flight("C")
    for seed in range(3):
        plan = plan_throw(cfg, np.random.default_rng(seed), WS, "center", flight=fm)
        assert np.linalg.norm(plan.spin_C_rad_s) > 0
        p = fm.position_at(
            plan.release_pos_C,
            plan.release_vel_C,
            plan.release_quat_C,
            plan.spin_C_rad_s,
            plan.flight_time_s,
        )
        assert np.linalg.norm(p - plan.aim_C) < 1e-8
        assert plan.residual_m < 1e-8


def test_scatter_statistics_match_the_contract():
    cfg = ThrowConfig()
    fm = flight()
    plans = [plan_throw(cfg, np.random.default_rng(s), WS, "center", flight=fm) for s in range(100)]
    err = np.array([p.target_C - p.aim_C for p in plans])
    sd = err.std(axis=0, ddof=1)
    assert np.all(np.abs(sd - cfg.aim_scatter_sigma_m) < 0.3 * cfg.aim_scatter_sigma_m)
    assert np.all(
        np.abs(err.mean(axis=0)) < 3 * cfg.aim_scatter_sigma_m / np.sqrt(len(plans)) + 1e-3
    )
    T = np.array([p.flight_time_s for p in plans])
    assert (
        T.min() >= 0.40
        and T.max() <= 0.50
        and T.std() == pytest.approx(0.1 / np.sqrt(12), rel=0.25)
    )
    h = np.array([p.release_pos_C[2] for p in plans]) - GROUND_Z
    assert h.min() > 1.0 - 0.1 and h.max() < 1.2 + 0.1  # range ± 5σ of the 2 cm jitter
    x = np.array([p.release_pos_C[0] for p in plans])
    assert np.std(x, ddof=1) == pytest.approx(cfg.release_jitter_pos_sigma_m, rel=0.3)
    rel = np.array([p.release_t_s for p in plans])
    assert np.std(rel, ddof=1) == pytest.approx(cfg.release_jitter_t_sigma_s, rel=0.3)
    assert np.allclose(np.round(rel / fm.release_grid_s) * fm.release_grid_s, rel)
    # the default style's backspin: ω_y ~ N(0.5, 0.25²) rev/s (tests/sim/test_throw_style.py
    # checks every style's statistics on 1000 draws)
    wy = np.array([p.spin_C_rad_s[1] for p in plans]) / (2 * np.pi)
    assert wy.mean() == pytest.approx(cfg.style.backspin_rev_s, abs=3 * 0.25 / np.sqrt(len(plans)))
    # every plan puts the simulated object on its target after its flight time
    assert max(p.residual_m for p in plans) < 1e-8


def test_same_seed_same_plan_bit_for_bit():
    a = plan_throw(ThrowConfig(), np.random.default_rng(42), WS, "left", flight=flight())
    b = plan_throw(ThrowConfig(), np.random.default_rng(42), WS, "left", flight=flight())
    for k, v in a.__dict__.items():
        w = b.__dict__[k]
        if isinstance(v, np.ndarray):
            assert np.array_equal(v, w), k
        else:
            assert v == w, k
    c = plan_throw(ThrowConfig(), np.random.default_rng(43), WS, "left", flight=flight())
    assert not np.array_equal(a.target_C, c.target_C)


# --- the hand arc --------------------------------------------------------------------------------
@settings(max_examples=30, deadline=None)
@given(
    vx=st.floats(-6.0, -2.0),
    vy=st.floats(-1.0, 1.0),
    vz=st.floats(-1.0, 3.0),
    k=st.floats(1.0, 4.0),
    tau=st.floats(0.0, 1.0),
)
def test_hand_arc_properties(vx, vy, vz, k, tau):
    cfg = dataclasses.replace(ThrowConfig(), hand_speed_exponent=k)
    plan = plan_throw(cfg.exact(), np.random.default_rng(0), WS, flight=flight())
    plan = dataclasses.replace(plan, release_vel_C=np.array([vx, vy, vz]))
    arc = HandArc(plan, cfg)
    v = np.array([vx, vy, vz])
    rel = arc.pose(plan.release_t_s - 1e-9)
    np.testing.assert_allclose(rel.p_C, plan.release_pos_C, atol=1e-6)
    np.testing.assert_allclose(rel.v_C, v, atol=1e-5 * np.linalg.norm(v) + 1e-6)
    t = plan.hand_start_t_s + tau * cfg.hand_phase_s
    hp = arc.pose(t)
    assert np.linalg.norm(hp.p_C - arc.center) == pytest.approx(cfg.arm_radius_m)
    assert hp.shoulder_C[2] > plan.release_pos_C[2]  # an underarm swing below the shoulder
    assert np.linalg.norm(hp.v_C) <= np.linalg.norm(v) * (1 + 1e-9)
    # the arc is as long as the speed profile travels: |v| T_h / (k + 1)
    start = arc.pose(plan.hand_start_t_s)
    chord = np.linalg.norm(start.p_C - plan.release_pos_C)
    angle = 2 * np.arcsin(min(1.0, chord / (2 * cfg.arm_radius_m)))
    assert angle * cfg.arm_radius_m == pytest.approx(
        np.linalg.norm(v) * cfg.hand_phase_s / (k + 1), rel=1e-6
    )
    assert np.linalg.norm(start.v_C) == 0.0


def test_hand_phase_is_slow_until_late():
    """The hand stays below the throw-start speed (1.5 m/s) for most of its phase."""
    cfg = ThrowConfig().exact()
    plan = plan_throw(cfg, np.random.default_rng(0), WS, flight=flight())
    arc = HandArc(plan, cfg)
    ts = np.linspace(plan.hand_start_t_s, plan.release_t_s - 1e-6, 200)
    speeds = np.array([np.linalg.norm(arc.pose(t).v_C) for t in ts])
    assert np.all(np.diff(speeds) >= -1e-12)
    slow = ts[speeds < 1.5]
    assert slow[-1] - plan.hand_start_t_s > 0.6 * cfg.hand_phase_s


# --- in a world ---------------------------------------------------------------------------
def _play(world: BareWorld, thrower: Thrower, until_s: float) -> list[np.ndarray]:
    hand_err = []
    while world.t_s < until_s:
        thrower.before_step(world)
        if not thrower.released:
            hp = thrower.arc.pose(world.t_s)
            hand_err.append(np.linalg.norm(thrower.object_C(world.data) - hp.p_C))
        world.step()
        thrower.after_step(world)
    return hand_err


def test_thrower_carries_releases_and_arrives_as_planned():
    world = BareWorld(ObjectConfig("B"), scene=True, origin_z_m=-GROUND_Z)
    cfg = ThrowConfig()
    plan = plan_throw(
        cfg,
        np.random.default_rng(5),
        WS,
        "center",
        flight=FlightModel.from_world(world, ObjectConfig("B")),
    )
    th = Thrower(world, plan, cfg)
    th.reset(world)
    errs = _play(world, th, plan.predicted_arrival_t_s + 0.05)
    assert th.released
    assert max(errs) < 1e-9  # the object rides exactly in the hand
    t, p = th.path_C
    assert t[0] == pytest.approx(plan.release_t_s, abs=1e-9)
    np.testing.assert_allclose(p[0], plan.release_pos_C)
    arrival = th.arrival()
    assert arrival is not None
    assert arrival[0] == pytest.approx(plan.predicted_arrival_t_s, abs=1e-9)
    np.testing.assert_allclose(th.arrival_point, plan.predicted_arrival_C, atol=1e-9)
    assert th.arrival_point[0] == pytest.approx(X_OFFSET_M)
    # the hand's mocap body followed the arc (visual bodies exist with the scene)
    assert th._mocap


def test_no_arrival_before_the_plane():
    world = BareWorld(ObjectConfig("A"))
    cfg = ThrowConfig(object="A").exact()
    plan = plan_throw(
        cfg, np.random.default_rng(0), WS, flight=FlightModel.from_world(world, ObjectConfig("A"))
    )
    th = Thrower(world, plan, cfg)
    th.reset(world)
    _play(world, th, plan.release_t_s + 0.1)
    assert th.arrival_point is None


def test_plane_crossing_closed_form():
    t = np.array([0.0, 1.0, 2.0])
    p = np.array([[1.0, 0, 0], [0.5, 1.0, 0], [0.0, 2.0, 0]])
    tc, pc = plane_crossing(t, p, 0.25)
    assert tc == pytest.approx(1.5)
    np.testing.assert_allclose(pc, [0.25, 1.5, 0])
    assert plane_crossing(t, p[::-1], 0.25) is None  # moving away (+x) is not an arrival


def test_the_simulated_flight_is_mj_step_by_step_bit_for_bit():
    """:meth:`FlightModel.simulate` runs MuJoCo's C rollout: the same states as stepping the
    flight model one ``mj_step`` at a time (drag and spin on: object A)."""
    import mujoco

    from quadcatch.sim.thrower.flight import set_free_state

    fm = flight("A")
    plan = plan_throw(ThrowConfig(object="A").exact(), np.random.default_rng(1), WS, "center",
                      flight=fm)  # fmt: skip
    args = (plan.release_pos_C, plan.release_vel_C, plan.release_quat_C, plan.spin_C_rad_s)
    ps, vs = fm.simulate(*args, 300)
    m, d = fm._sim()
    mujoco.mj_resetData(m, d)
    set_free_state(d, 0, 0, args[0], args[2], args[1], args[3])
    for k in range(1, 301):
        mujoco.mj_step(m, d)
        assert ps[k].tobytes() == d.qpos[:3].tobytes() and vs[k].tobytes() == d.qvel[:3].tobytes()
    assert fm.simulate(*args, 0)[0].shape == (1, 3)
