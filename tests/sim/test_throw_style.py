"""Throw styles against the CONTRACT: 1000 draws per style, their spin and pinch-face statistics
against closed forms or an independent 10⁵-draw Monte Carlo of the CONTRACT's definition, the
aligned orientation, the overrides, and ``tumbling`` as the earlier draw, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from quadcatch.conventions import OBJECTS, THROW_STYLES
from quadcatch.errors import ConfigError
from quadcatch.geometry import quat_to_matrix
from quadcatch.sim.episode import EpisodeConfig
from quadcatch.sim.thrower import (
    aligned_rotation,
    attitude_statistics,
    draw_release_attitude,
    pinch_face_angle_deg,
    pinch_face_angles_deg,
    resolve_throw_style,
)

N_DRAWS = 1000
N_MC = 100_000


def _hat(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _contract_monte_carlo(name: str, rng: np.random.Generator) -> dict[str, float]:
    """The CONTRACT's definition of a style, written out independently of the library: |ω| and
    the angle between C's y and the nearest face normal, over N_MC draws."""
    if name == "tumbling":
        rate = 2.0 * rng.standard_normal(N_MC)  # rev/s about a random axis
        w = np.abs(rate)
        u = rng.standard_normal((N_MC, 3))  # C's y seen from a uniformly random box
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        a = np.degrees(np.arccos(np.max(np.abs(u), axis=1)))
    else:
        sigma_deg, mean, sig = {"lab": (10.0, 0.5, (0.1, 0.25, 0.1)),
                                "casual": (30.0, 0.5, (0.5, 0.5, 0.5))}[name]  # fmt: skip
        omega = rng.standard_normal((N_MC, 3)) * np.array(sig) + np.array([0.0, mean, 0.0])
        w = np.linalg.norm(omega, axis=1)
        r = math.radians(sigma_deg) * rng.standard_normal((N_MC // 10, 3))  # expm is slow
        # aligned: the box's axes are C's; a face normal along ±e_i of the box is R e_i in C
        a = np.array(
            [math.degrees(math.acos(min(1.0, np.max(np.abs(expm(_hat(v))[1, :]))))) for v in r]
        )
    return {
        "spin_mean_rev_s": float(w.mean()),
        "spin_rms_rev_s": float(np.sqrt(np.mean(w**2))),
        "face_angle_mean_deg": float(a.mean()),
        "face_angle_rms_deg": float(np.sqrt(np.mean(a**2))),
    }


@pytest.mark.parametrize("name", sorted(THROW_STYLES))
def test_style_statistics_match_the_contract(name: str) -> None:
    rng = np.random.default_rng(2026)
    draws = [draw_release_attitude(THROW_STYLES[name], OBJECTS["B"].size_m, rng)
             for _ in range(N_DRAWS)]  # fmt: skip
    got = attitude_statistics(np.array([q for q, _ in draws]), np.array([w for _, w in draws]))
    want = _contract_monte_carlo(name, np.random.default_rng(7))
    for k, v in want.items():
        assert got[k] == pytest.approx(v, rel=0.05), (k, got[k], v)


def test_closed_forms_the_monte_carlo_agrees_with() -> None:
    mc = _contract_monte_carlo("tumbling", np.random.default_rng(3))
    # |N(0, σ²)|: mean σ √(2/π), RMS σ
    assert mc["spin_mean_rev_s"] == pytest.approx(2.0 * math.sqrt(2 / math.pi), rel=0.01)
    assert mc["spin_rms_rev_s"] == pytest.approx(2.0, rel=0.01)
    lab = _contract_monte_carlo("lab", np.random.default_rng(3))
    # E|ω|² = Σ (m_i² + σ_i²); a small scatter tilts C's y by √(r_x² + r_z²): Rayleigh(σ)
    assert lab["spin_rms_rev_s"] == pytest.approx(math.sqrt(0.25 + 0.01 + 0.0625 + 0.01), rel=0.01)
    assert lab["face_angle_mean_deg"] == pytest.approx(10.0 * math.sqrt(math.pi / 2), rel=0.03)
    assert lab["face_angle_rms_deg"] == pytest.approx(10.0 * math.sqrt(2), rel=0.03)


def test_backspin_is_positive_omega_y_top_towards_the_thrower() -> None:
    style = resolve_throw_style("lab", spin_sigma_rev_s=0.0, orientation_sigma_deg=0.0)
    q, w = draw_release_attitude(style, OBJECTS["A"].size_m, np.random.default_rng(0))
    assert np.allclose(w, [0.0, 2 * math.pi * 0.5, 0.0])
    # the top of the box (+z) moves towards +x, where the thrower stands
    assert np.cross(w, [0.0, 0.0, 1.0])[0] > 0
    assert np.allclose(q, [1.0, 0.0, 0.0, 0.0])  # A's sizes are already longest-x, shortest-z
    assert pinch_face_angle_deg(q) == pytest.approx(0.0, abs=1e-6)


def test_pinch_face_angle_batch_equals_one_at_a_time_and_scipy() -> None:
    q = np.random.default_rng(11).standard_normal((2000, 4))
    one = np.array([pinch_face_angle_deg(x) for x in q])
    assert np.array_equal(pinch_face_angles_deg(quat_to_matrix(q)), one)
    R = Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()  # scipy: scalar last
    ref = np.degrees(np.arccos(np.minimum(1.0, np.max(np.abs(R[:, 1, :]), axis=1))))
    np.testing.assert_allclose(one, ref, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", sorted(OBJECTS))
@pytest.mark.parametrize("long_axis", ["x", "y"])
def test_aligned_rotation_puts_the_sizes_where_the_contract_says(name: str, long_axis: str) -> None:
    size = np.array(OBJECTS[name].size_m)
    R = aligned_rotation(size, long_axis)
    assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
    extent_C = np.abs(R) @ size  # the box's extent along C's x, y, z
    axis = {"x": 0, "y": 1}[long_axis]
    assert extent_C[axis] == pytest.approx(size.max())
    assert extent_C[2] == pytest.approx(size.min())  # the largest face horizontal


def test_tumbling_is_the_earlier_draw_bit_for_bit() -> None:
    def earlier(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        # the draw before throw styles (plan.py at 11b446a): axis, rate, quaternion
        v = rng.standard_normal(3)
        axis = v / float(np.linalg.norm(v))
        rate = 2 * math.pi * 2.0 * float(rng.standard_normal())
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        return (q if q[0] >= 0 else -q), rate * axis

    for seed in range(50):
        q0, w0 = earlier(np.random.default_rng(seed))
        q1, w1 = draw_release_attitude(
            THROW_STYLES["tumbling"], OBJECTS["D"].size_m, np.random.default_rng(seed)
        )
        assert np.array_equal(q0, q1) and np.array_equal(w0, w1)


@given(
    sigma=st.floats(0.0, 90.0),
    backspin=st.floats(-5.0, 5.0),
    spin_sigma=st.floats(0.0, 5.0),
    seed=st.integers(0, 2**32 - 1),
)
@settings(max_examples=60, deadline=None)
def test_any_aligned_style_draws_a_unit_quaternion(
    sigma: float, backspin: float, spin_sigma: float, seed: int
) -> None:
    style = resolve_throw_style(
        "casual", orientation_sigma_deg=sigma, backspin_rev_s=backspin, spin_sigma_rev_s=spin_sigma
    )
    q, w = draw_release_attitude(style, OBJECTS["C"].size_m, np.random.default_rng(seed))
    assert np.linalg.norm(q) == pytest.approx(1.0) and q[0] >= 0
    assert np.all(np.isfinite(w))
    assert 0.0 <= pinch_face_angle_deg(q) <= math.degrees(math.acos(1 / math.sqrt(3))) + 1e-9


def test_overrides_replace_the_styles_fields_and_bad_ones_are_named() -> None:
    s = resolve_throw_style("lab", backspin_rev_s=1.0, long_axis="y", spin_sigma_rev_s=[0, 0, 0])
    assert (s.backspin_rev_s, s.long_axis, s.spin_sigma_rev_s) == (1.0, "y", (0.0, 0.0, 0.0))
    assert s.orientation_sigma_deg == THROW_STYLES["lab"].orientation_sigma_deg
    cfg = EpisodeConfig(throw_style="tumbling", random_orientation=False)
    assert cfg.throw_style_value().random_orientation is False
    assert cfg.throw_config().style == cfg.throw_style_value()
    for kwargs, match in [
        ({"throw_style": "wild"}, "unknown throw style 'wild'"),
        ({"long_axis": "z"}, "long_axis"),
        ({"orientation_sigma_deg": -1.0}, "orientation_sigma_deg"),
        ({"spin_sigma_rev_s": (1.0, 2.0)}, "spin_sigma_rev_s"),
        ({"throw_style": "tumbling", "spin_sigma_rev_s": (1.0, 2.0, 1.0)}, "random axis"),
        ({"backspin_rev_s": float("nan")}, "backspin_rev_s"),
    ]:
        with pytest.raises(ConfigError, match=match):
            EpisodeConfig(**kwargs)


def test_the_style_enters_the_physics_identity_and_the_record() -> None:
    from quadcatch.sim.episode_world import physics_identity

    ids = {k: physics_identity(EpisodeConfig(throw_style=k))["throw_style"] for k in THROW_STYLES}
    assert {v["name"] for v in ids.values()} == set(THROW_STYLES)
    assert ids["lab"] != ids["casual"]
    assert physics_identity(EpisodeConfig(backspin_rev_s=1.0)) != physics_identity(EpisodeConfig())


def test_a_random_orientation_with_per_axis_spin_keeps_the_per_axis_sigmas() -> None:
    # tumbling with spin_axis_random off: ω_i = 2π σ_i n_i (3 normals), then the orientation
    style = resolve_throw_style("tumbling", spin_axis_random=False, spin_sigma_rev_s=[0.5, 0, 0])
    for seed in range(20):
        q, w = draw_release_attitude(style, OBJECTS["B"].size_m, np.random.default_rng(seed))
        rng = np.random.default_rng(seed)
        w0 = 2 * math.pi * (np.array([0.5, 0.0, 0.0]) * rng.standard_normal(3))
        q0 = rng.standard_normal(4)
        q0 /= np.linalg.norm(q0)
        assert np.array_equal(w, w0) and w[1] == w[2] == 0.0
        assert np.array_equal(q, q0 if q0[0] >= 0 else -q0)
