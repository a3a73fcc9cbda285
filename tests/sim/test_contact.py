"""The robot–object contact: the spring–damper algebra against integration, the ranges and their
draws, MuJoCo's parameters (refsafe refused), the pairs on the compiled world, and the contact
bench at the ends of the ranges (the full table: benchmarks/bench_contact.py)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from quadcatch.conventions import CATCH_SIM_DT_S, OBJECTS
from quadcatch.errors import ConfigError
from quadcatch.robot import go1_constants as c
from quadcatch.robot.go1_model import FLOOR_GEOM, build_go1_spec
from quadcatch.sim import contact_bench as bench
from quadcatch.sim.contact import (
    DEFAULT_RANGES,
    IMPEDANCE,
    LEGACY_SOLREF,
    RESTITUTION_MIN,
    ZETA_MAX,
    ContactMaterial,
    ContactRanges,
    ContactSample,
    _impact_unit,
    damping_ratio_for_restitution,
    predict_impact,
    smallest_restitution,
)
from quadcatch.sim.contact_pairs import (
    ObjectPairs,
    check_resolvable,
    friction_time_s,
    solref_for,
    solreffriction_for,
    tangential_stiffness_n_m,
)
from quadcatch.sim.objects import OBJECT_GEOM, add_object

FEET = tuple(c.foot_geom(leg) for leg in c.LEGS)


def _integrate(zeta: float) -> tuple[float, float, float]:
    """(restitution, contact time, max penetration) of x'' = -x - 2ζx' while x + 2ζx' > 0."""

    def off(_t: float, y: np.ndarray) -> float:
        return y[0] + 2 * zeta * y[1]

    off.terminal, off.direction = True, -1  # type: ignore[attr-defined]
    s = solve_ivp(lambda _t, y: [y[1], -y[0] - 2 * zeta * y[1]], (0, 10), [0.0, 1.0],
                  events=off, rtol=1e-11, atol=1e-13, max_step=1e-3)  # fmt: skip
    return -float(s.y_events[0][0][1]), float(s.t_events[0][0]), float(s.y[0].max())


@pytest.mark.parametrize("zeta", [0.02, 0.18, 0.35, 0.6, 0.73, 0.95, 1.0, 1.2, 1.5, 2.0, 3.0, 8.0])
def test_unilateral_impact_closed_form_matches_integration(zeta: float) -> None:
    e, t_end, x_max, _ = _impact_unit(zeta)
    ei, ti, xi = _integrate(zeta)
    assert e == pytest.approx(ei, rel=1e-6)
    assert t_end == pytest.approx(ti, rel=1e-6)
    assert x_max == pytest.approx(xi, rel=1e-5)


def test_undamped_limit_is_the_elastic_half_period() -> None:
    e, t_end, x_max, f_max = _impact_unit(1e-6)
    assert (e, t_end, x_max, f_max) == pytest.approx((1.0, math.pi, 1.0, 1.0), rel=1e-4)


@pytest.mark.parametrize(("zeta", "e"), [(1.5, 0.076), (2.0, 0.048), (3.0, 0.024)])
def test_overdamped_restitution_values(zeta: float, e: float) -> None:
    # an overdamped unilateral contact still rebounds: it ends at zero force, before rest
    assert _impact_unit(zeta)[0] == pytest.approx(e, abs=5e-4)


def test_restitution_is_continuous_and_falling_through_critical_damping() -> None:
    zs = np.linspace(0.5, 4.0, 200)
    es = np.array([_impact_unit(z)[0] for z in zs])
    assert np.all(np.diff(es) < 0)
    assert _impact_unit(1.0)[0] == pytest.approx(math.exp(-2.0), rel=1e-12)
    assert _impact_unit(1.0 - 1e-6)[0] == pytest.approx(math.exp(-2.0), rel=1e-5)
    assert _impact_unit(1.0 + 1e-6)[0] == pytest.approx(math.exp(-2.0), rel=1e-5)


def test_smallest_restitution_is_the_two_step_bound() -> None:
    # τ = 1/(ζω) = 2 Δt at the bound: one step finer than that and MuJoCo would clamp
    k, m, dt = 5.0e4, 0.15, 0.0002
    e_min = smallest_restitution(k, m, dt)
    solref_for(ContactMaterial(k, e_min * 1.01, 0.5, 0.005), m, dt)
    with pytest.raises(ConfigError, match="physics step"):
        solref_for(ContactMaterial(k, e_min * 0.95, 0.5, 0.005), m, dt)
    # every corner of the shipped ranges is representable at the episode's step
    for mass in (0.15, 0.17, 0.19, 0.2):
        assert DEFAULT_RANGES.restitution[0] > smallest_restitution(k, mass, CATCH_SIM_DT_S)


@given(st.floats(min_value=RESTITUTION_MIN * 1.5, max_value=0.98))
@settings(max_examples=40, deadline=None)
def test_damping_ratio_inverts_restitution(e: float) -> None:
    z = damping_ratio_for_restitution(e)
    assert 0 < z < ZETA_MAX
    assert (z < 1) == (e > math.exp(-2.0))
    assert _impact_unit(z)[0] == pytest.approx(e, abs=1e-9)
    # a damper that never pulls dissipates less than a bilateral one: ζ above the bilateral value
    assert z > -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)


def test_predict_impact_scales() -> None:
    mat = ContactMaterial(2.0e4, 0.4, 0.8, 0.005)
    p1, p2 = predict_impact(mat, 0.15, 4.0), predict_impact(mat, 0.15, 2.0)
    assert p1.contact_time_s == pytest.approx(p2.contact_time_s)  # linear: speed-independent
    assert p1.max_penetration_m == pytest.approx(2 * p2.max_penetration_m)
    assert p1.restitution == pytest.approx(0.4)
    # momentum: the impulse m (1 + e) v is the integral of the force ≤ peak × time
    assert p1.peak_force_n * p1.contact_time_s > 0.15 * 1.4 * 4.0


@given(st.integers(min_value=0, max_value=2**32 - 1))
@settings(max_examples=50, deadline=None)
def test_draws_stay_in_their_ranges_and_replay(seed: int) -> None:
    r = DEFAULT_RANGES
    s = r.draw(np.random.default_rng(seed))
    assert s == r.draw(np.random.default_rng(seed))
    for name, mat in (("foot", s.foot), ("link", s.link), ("floor", s.floor)):
        assert r.stiffness_n_m[0] <= mat.stiffness_n_m <= r.stiffness_n_m[1]
        assert r.restitution[0] <= mat.restitution <= r.restitution[1]
        lo, hi = getattr(r, f"{name}_friction")
        assert lo <= mat.friction <= hi
        assert r.patch_radius_m[0] <= mat.patch_radius_m <= r.patch_radius_m[1]
        # torsional friction of a Hertzian patch, (3π/16) μ a
        assert mat.torsional_m == pytest.approx(
            3 * math.pi / 16 * mat.friction * mat.patch_radius_m
        )
    assert ContactSample.from_dict(s.to_dict()) == s


def test_ranges_are_the_sourced_ones() -> None:
    r = ContactRanges()
    assert r.stiffness_n_m == (5.0e3, 5.0e4) and r.restitution == (0.07, 0.6)
    assert r.foot_friction == (0.5, 0.9) and r.patch_radius_m == (0.003, 0.008)
    assert r.link_friction == (0.25, 0.65) and r.floor_friction == (0.25, 0.65)
    n = r.nominal()
    assert n.foot.stiffness_n_m == pytest.approx(math.sqrt(5.0e3 * 5.0e4))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"stiffness_n_m": (5e4, 5e3)}, "stiffness_n_m"),
        ({"restitution": (0.00005, 0.5)}, "restitution"),
        ({"restitution": (0.3, 0.995)}, "restitution"),
        ({"foot_friction": (-0.1, 0.5)}, "foot_friction"),
        ({"patch_radius_m": (0.003, 0.2)}, "patch_radius_m"),
    ],
)
def test_bad_ranges_fail_clearly(kwargs: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        ContactRanges(**kwargs)


def test_bad_material_fails_clearly() -> None:
    with pytest.raises(ConfigError, match="stiffness_n_m"):
        ContactMaterial(float("nan"), 0.4, 0.8, 0.005)
    with pytest.raises(ConfigError, match="overdamped"):
        ContactMaterial(1e4, 1e-5, 0.8, 0.005)


def test_solref_realises_the_spring_damper() -> None:
    mat = ContactMaterial(2.0e4, 0.4, 0.8, 0.005)
    tau, zeta = solref_for(mat, 0.15, CATCH_SIM_DT_S)
    omega = math.sqrt(2.0e4 / 0.15)
    # MuJoCo's standard solref at impedance d: ω = 1/(τ ζ), damping 2/τ = 2 ζ ω
    assert 1.0 / (tau * zeta) == pytest.approx(omega)
    assert zeta == pytest.approx(damping_ratio_for_restitution(0.4))


def test_a_contact_mujoco_would_clamp_is_refused() -> None:
    stiff = ContactMaterial(5.0e5, 0.2, 0.8, 0.005)
    with pytest.raises(ConfigError, match=r"physics step ≤ .* ms"):
        solref_for(stiff, 0.15, 0.001)
    solref_for(stiff, 0.15, 0.0002)
    with pytest.raises(ConfigError, match="refsafe|clamp"):
        check_resolvable(ContactRanges(stiffness_n_m=(5e3, 5e5)), (0.15,), 0.001)
    check_resolvable(DEFAULT_RANGES, tuple(o.mass_kg for o in OBJECTS.values()), CATCH_SIM_DT_S)


def _world_with_object(name: str = "D") -> mujoco.MjModel:
    spec = build_go1_spec()
    spec.option.timestep = CATCH_SIM_DT_S
    add_object(spec, name)
    return spec.compile()


def test_pairs_cover_every_robot_geom_and_the_floor() -> None:
    m = _world_with_object()
    pairs = ObjectPairs.from_model(m, OBJECT_GEOM, FLOOR_GEOM, FEET)
    assert len(pairs.ids["foot"]) == 4 and len(pairs.ids["floor"]) == 1
    colliding = {g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]}
    assert sum(len(v) for v in pairs.ids.values()) == len(colliding) == m.npair


def test_apply_sets_each_material() -> None:
    m = _world_with_object("A")
    pairs = ObjectPairs.from_model(m, OBJECT_GEOM, FLOOR_GEOM, FEET)
    s = DEFAULT_RANGES.corner("hi", "lo", "lo", "hi")
    pairs.apply(m, s, OBJECTS["A"].mass_kg)
    for name in ("foot", "link", "floor"):
        mat = getattr(s, name)
        idx = pairs.ids[name]
        np.testing.assert_allclose(
            m.pair_solref[idx], [solref_for(mat, 0.2, CATCH_SIM_DT_S)] * len(idx)
        )
        np.testing.assert_allclose(
            m.pair_friction[idx, :3], [[mat.friction, mat.friction, mat.torsional_m]] * len(idx)
        )
        np.testing.assert_allclose(m.pair_solimp[idx, :2], IMPEDANCE)
        assert np.all(m.pair_margin[idx] == 0.0)
    pairs.apply_legacy(m)
    np.testing.assert_allclose(m.pair_solref, [LEGACY_SOLREF] * m.npair)


def test_mindlin_friction_time_from_the_patch() -> None:
    # k_t = 8 G* a, G* = G / (2 − ν) = (6.5 MPa / 3) / 1.5; τ_f = √(m / k_t)
    mat = ContactMaterial(2e4, 0.3, 0.7, 0.005)
    k_t = 8.0 * (6.5e6 / 3.0 / 1.5) * 0.005
    assert tangential_stiffness_n_m(mat) == pytest.approx(k_t)
    assert friction_time_s(mat, 0.17) == pytest.approx(math.sqrt(0.17 / k_t))
    for a in DEFAULT_RANGES.patch_radius_m:  # 1.3–2.4 ms over the objects and the ranges
        for m in (0.15, 0.2):
            tau = friction_time_s(ContactMaterial(2e4, 0.3, 0.7, a), m)
            assert 1.2e-3 < tau < 2.5e-3
    # the response: MuJoCo's default (use solref) or the Mindlin time; refused below 2 steps
    assert solreffriction_for(mat, 0.17, CATCH_SIM_DT_S, "normal") == (0.0, 0.0)
    tau, zeta = solreffriction_for(mat, 0.17, CATCH_SIM_DT_S, "mindlin")
    assert tau == friction_time_s(mat, 0.17) and zeta == 1.0
    with pytest.raises(ConfigError, match="friction response"):
        solreffriction_for(mat, 0.17, CATCH_SIM_DT_S, "coulomb")
    with pytest.raises(ConfigError, match="physics step"):
        solreffriction_for(mat, 0.17, 2e-3, "mindlin")
    # a sensitivity study's scale multiplies the time constant (and must be positive)
    scaled, _ = solreffriction_for(mat, 0.17, CATCH_SIM_DT_S, "mindlin", 3.0)
    assert scaled == pytest.approx(3 * tau)
    with pytest.raises(ConfigError, match="time scale"):
        solreffriction_for(mat, 0.17, CATCH_SIM_DT_S, "mindlin", 0.0)


def test_apply_sets_the_friction_response() -> None:
    m = _world_with_object("B")
    pairs = ObjectPairs.from_model(m, OBJECT_GEOM, FLOOR_GEOM, FEET)
    s = DEFAULT_RANGES.nominal()
    pairs.apply(m, s, OBJECTS["B"].mass_kg, "mindlin")
    for name in ("foot", "link", "floor"):
        idx = pairs.ids[name]
        want = friction_time_s(getattr(s, name), OBJECTS["B"].mass_kg)
        np.testing.assert_allclose(m.pair_solreffriction[idx], [[want, 1.0]] * len(idx))
    pairs.apply(m, s, OBJECTS["B"].mass_kg, "normal")  # MuJoCo's own: the normal solref
    assert np.all(m.pair_solreffriction == 0.0)
    pairs.apply(m, s, OBJECTS["B"].mass_kg)  # the default is the episodes' (mindlin)
    idx = pairs.ids["foot"]
    want = friction_time_s(s.foot, OBJECTS["B"].mass_kg)
    np.testing.assert_allclose(m.pair_solreffriction[idx], [[want, 1.0]] * len(idx))


@pytest.mark.parametrize("k", [5e3, 5e4])
def test_bench_slide_friction_follows_coulomb_only_with_its_own_time_constant(k: float) -> None:
    # a lively contact (e = 0.6): with the normal's time constant the sliding box feels a
    # fraction of μN; with the Mindlin time constant Coulomb's μN of the realised normal force
    lively = ContactMaterial(k, 0.6, 0.7, 0.005)
    own = bench.slide("B", lively, CATCH_SIM_DT_S, 100.0, friction_response="mindlin")
    assert own.ratio_actual == pytest.approx(1.0, abs=0.08)
    mixed = bench.slide("B", lively, CATCH_SIM_DT_S, 100.0, friction_response="normal")
    assert mixed.ratio_actual < 0.85
    # a dead contact (e = 0.07, the stiff end) slides at μN either way
    dead = ContactMaterial(5e4, 0.07, 0.7, 0.005)
    for resp in ("normal", "mindlin"):
        r = bench.slide("B", dead, CATCH_SIM_DT_S, 100.0, friction_response=resp)
        assert r.ratio_actual == pytest.approx(1.0, abs=0.08)


def test_the_box_lands_on_a_foot_through_its_pair() -> None:
    # a box dropped onto the kneeling robot's left front foot touches it (dim 4), not the floor
    spec = build_go1_spec()
    spec.option.timestep = CATCH_SIM_DT_S
    add_object(spec, "D")
    m = spec.compile()
    d = mujoco.MjData(m)
    d.qpos[0:3], d.qpos[3:7], d.qpos[7:19] = c.KNEEL_TRUNK_POS_M, c.KNEEL_TRUNK_QUAT, c.kneel_q()
    mujoco.mj_kinematics(m, d)
    foot = d.geom(c.foot_geom("FL")).xpos.copy()
    j = m.joint("object_free")
    a = int(j.qposadr[0])
    d.qpos[a : a + 3] = foot + np.array([0, 0, c.FOOT_RADIUS_M + 0.025 - 0.001])
    d.qpos[a + 3 : a + 7] = (1, 0, 0, 0)
    mujoco.mj_forward(m, d)
    n = d.ncon
    geoms, dims = d.contact.geom[:n], d.contact.dim[:n]
    names = {
        frozenset((m.geom(int(g[0])).name, m.geom(int(g[1])).name)): int(dim)
        for g, dim in zip(geoms, dims, strict=True)
    }
    assert names.get(frozenset((OBJECT_GEOM, c.foot_geom("FL")))) == 4


# --- the bench, at both ends of the stiffness and restitution ranges ---------------------------
CORNERS = [("lo", "lo"), ("lo", "hi"), ("hi", "lo"), ("hi", "hi")]


@pytest.mark.parametrize(("k", "e"), CORNERS)
@pytest.mark.parametrize("name", ["B", "D"])
def test_bench_impacts_agree_with_the_spring_damper(name: str, k: str, e: str) -> None:
    mat = DEFAULT_RANGES.corner(k, e, "lo", "lo").foot
    for meas in (bench.drop(name, mat, CATCH_SIM_DT_S), bench.strike(name, mat, CATCH_SIM_DT_S)):
        assert meas.agrees(), meas.to_dict()


@pytest.mark.parametrize("name", ["A", "D"])
def test_bench_pinch_holds_against_gravity_and_a_2g_shake(name: str) -> None:
    mat = DEFAULT_RANGES.corner("lo", "lo", "lo", "lo").foot  # least friction, softest
    force = bench.squeeze_force_n(name)
    meas = bench.pinch(name, mat, CATCH_SIM_DT_S, force)
    assert meas.held
    assert meas.penetration_m == pytest.approx(meas.expected_penetration_mujoco_m, rel=0.2)
