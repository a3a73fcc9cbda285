"""The D455 sensor model: the stereo noise law, correlation within a frame, dropouts,
quantisation, the oracle's observations and their covariance, determinism."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quadcatch.errors import ConfigError
from quadcatch.perception.camera import CameraPose, Intrinsics, project
from quadcatch.perception.sensor_model import SensorConfig, SensorModel

K = Intrinsics.from_hfov(640, 480, 90.0)
POSE = CameraPose.from_tilt(math.radians(10.0), (0.05, 0.0, 0.10))


def scene(z_back=3.0, z_obj=2.0):
    d = np.full((480, 640), z_back, dtype=np.float32)
    d[200:260, 290:350] = z_obj
    mask = np.zeros(d.shape, dtype=bool)
    mask[200:260, 290:350] = True
    return d, mask


def test_stereo_noise_law_matches_the_contract():
    sm = SensorModel(SensorConfig(depth_width_px=848))
    f = 424.0 / math.tan(math.radians(87.0 / 2))
    assert sm.depth_focal_px(K) == pytest.approx(f)
    s2 = sm.depth_sigma_m(2.0, K)
    assert s2 == pytest.approx(4.0 * 0.08 / (f * 0.095))
    assert 0.007 <= s2 <= 0.008  # CONTRACT: "about 7–8 mm at 2 m at 848 px wide"
    assert sm.depth_sigma_m(4.0, K) == pytest.approx(4 * s2)  # range squared
    scaled = SensorModel(SensorConfig(depth_width_px=848, noise_scale=0.5))
    assert scaled.depth_sigma_m(2.0, K) == pytest.approx(0.5 * s2)


def test_min_range_scales_with_resolution():
    assert SensorModel(SensorConfig(depth_width_px=1280)).min_range_m(K) == pytest.approx(0.52)
    assert SensorModel().min_range_m(K) == pytest.approx(0.26)  # 640 px wide


def test_disabled_is_an_exact_copy():
    d, _ = scene()
    d[0, 0] = np.nan
    d[0, 1] = -1.0
    out = SensorModel(SensorConfig(enabled=False)).corrupt_depth(d, K, np.random.default_rng(0))
    assert out.dtype == np.float32
    assert out[0, 0] == 0.0 and out[0, 1] == 0.0  # no data stays "no data" (0)
    np.testing.assert_array_equal(out[1:], d[1:])


def test_corrupt_depth_quantises_and_drops():
    d, mask = scene()
    d[:, :20] = 0.2  # closer than the minimum range
    sm = SensorModel()
    out = sm.corrupt_depth(d, K, np.random.default_rng(1), mask)
    assert out.shape == d.shape and out.dtype == np.float32
    valid = out > 0
    mm = out[valid].astype(np.float64) * 1000.0
    np.testing.assert_allclose(mm, np.round(mm), atol=1e-3)  # 1 mm quantisation
    assert not valid[:, :18].any()  # minimum range
    # the object's border loses pixels, its interior mostly keeps them
    border = np.zeros_like(mask)
    border[198:202, 290:350] = True
    assert (~valid[border]).mean() > 0.2
    assert (~valid[210:250, 300:340]).mean() < 0.05
    # holes elsewhere at roughly hole_prob
    far = (~valid[300:, 100:600]).mean()
    assert 0.002 < far < 0.03


def test_noise_is_range_squared_and_correlated_within_a_frame():
    d, mask = scene()
    cfg = SensorConfig(holes=False, edges=False)
    sm = SensorModel(cfg)
    rng = np.random.default_rng(2)
    pix, med, med_next = [], [], []
    for _ in range(300):
        out = sm.corrupt_depth(d, K, rng, mask)
        pix.append(out[230, 320])
        box = out[205:255, 295:345]
        med.append(np.median(box))
    sigma = sm.depth_sigma_m(2.0, K)
    assert np.std(pix) == pytest.approx(sigma, rel=0.15)
    # a median over the box keeps most of the error (CONTRACT: it does not average it away)
    assert np.std(med) > 0.8 * sigma
    # ...and frames are independent of each other
    med = np.array(med)
    med_next = med[1:]
    r = np.corrcoef(med[:-1], med_next)[0, 1]
    assert abs(r) < 0.2
    assert np.mean(med) == pytest.approx(2.0, abs=0.003)  # unbiased


def test_seeded_and_deterministic():
    d, mask = scene()
    sm = SensorModel()
    a = sm.corrupt_depth(d, K, np.random.default_rng(5), mask)
    b = sm.corrupt_depth(d, K, np.random.default_rng(5), mask)
    c = sm.corrupt_depth(d, K, np.random.default_rng(6), mask)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    p = [1.5, 0.1, 0.3]
    m1 = sm.observe(p, POSE, K, np.random.default_rng(9), 0.0, 0.03)
    m2 = sm.observe(p, POSE, K, np.random.default_rng(9), 0.0, 0.03)
    np.testing.assert_array_equal(m1.p_C_m, m2.p_C_m)


def test_corrupt_depth_shapes():
    sm = SensorModel()
    with pytest.raises(ValueError, match=r"\(H, W\)"):
        sm.corrupt_depth(np.ones(5), K, np.random.default_rng(0))
    with pytest.raises(ValueError, match="mask"):
        sm.corrupt_depth(np.ones((480, 640)), K, np.random.default_rng(0), np.ones((4, 4), bool))
    odd = sm.corrupt_depth(np.full((241, 321), 2.0), K, np.random.default_rng(0))
    assert odd.shape == (241, 321)


def test_observe_noise_lies_along_the_ray_with_the_stated_covariance():
    sm = SensorModel(SensorConfig(pixel_jitter=False, holes=False))
    p_true = np.array([1.6, 0.15, 0.35])
    rng = np.random.default_rng(3)
    ms = [sm.observe(p_true, POSE, K, rng, 0.1, 0.13) for _ in range(2000)]
    assert all(m.ok for m in ms)
    err = np.array([m.p_C_m for m in ms]) - p_true
    ray = (p_true - POSE.p_C_cam) / np.linalg.norm(p_true - POSE.p_C_cam)
    perp = err - np.outer(err @ ray, ray)
    assert np.abs(perp).max() < 1e-3 * np.abs(err).max() + 1e-6  # along the ray only
    z = float(POSE.to_cam(p_true)[2])
    assert np.std(err @ ray) * z / np.linalg.norm(POSE.to_cam(p_true)) == pytest.approx(
        sm.depth_sigma_m(z, K), rel=0.1
    )
    cov = sm.covariance_C(p_true, POSE, K)
    emp = np.cov(err.T)
    assert np.trace(emp) == pytest.approx(np.trace(cov), rel=0.12)


def test_observe_with_jitter_matches_covariance():
    sm = SensorModel(SensorConfig(holes=False, quantise=False))
    p_true = np.array([1.2, -0.1, 0.2])
    rng = np.random.default_rng(4)
    err = np.array([sm.observe(p_true, POSE, K, rng, 0, 0).p_C_m - p_true for _ in range(3000)])
    cov = sm.covariance_C(p_true, POSE, K)
    emp = np.cov(err.T)
    np.testing.assert_allclose(np.diag(emp), np.diag(cov), rtol=0.15)
    np.testing.assert_allclose(cov, cov.T)
    assert np.all(np.linalg.eigvalsh(cov) > 0)


def test_observe_rejections_have_reasons():
    sm = SensorModel()
    rng = np.random.default_rng(0)
    assert sm.observe([-1.0, 0.0, 0.0], POSE, K, rng, 0, 0).reason == "behind_camera"
    assert sm.observe([1.0, 3.0, 0.0], POSE, K, rng, 0, 0).reason == "outside_image"
    assert sm.observe([0.25, 0.0, 0.07], POSE, K, rng, 0, 0).reason == "min_range"
    assert sm.observe([7.0, 0.0, -0.5], POSE, K, rng, 0, 0).reason == "out_of_range"
    holes = SensorModel(SensorConfig(hole_prob=1.0))
    m = holes.observe([1.5, 0.0, 0.2], POSE, K, rng, 0.2, 0.25)
    assert m.reason == "no_depth" and not m.ok and m.t_capture_s == 0.2 and m.source == "oracle"


def test_noise_free_observation_is_exact():
    sm = SensorModel(SensorConfig(noise_scale=0.0, quantise=False, holes=False))
    p = np.array([1.5, 0.05, 0.3])
    m = sm.observe(p, POSE, K, np.random.default_rng(0), 0.0, 0.0)
    np.testing.assert_allclose(m.p_C_m, p, atol=1e-12)
    u, v = project(K, POSE.to_cam(p))
    assert m.pixel_uv == pytest.approx((u, v))
    assert np.all(np.linalg.eigvalsh(m.cov_C_m2) > 0)  # the floor keeps it invertible


@pytest.mark.parametrize(
    "kwargs",
    [
        {"noise_scale": -1.0},
        {"baseline_m": 0.0},
        {"correlated_fraction": 1.5},
        {"hole_prob": -0.1},
        {"edge_dropout_prob": 2.0},
        {"correlation_length_px": 1.0},
        {"depth_width_px": 0},
        {"depth_hfov_deg": 180.0},
    ],
)
def test_config_validation(kwargs):
    with pytest.raises(ConfigError):
        SensorConfig(**kwargs)


def test_config_is_frozen():
    cfg = SensorConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.noise_scale = 2.0  # type: ignore[misc]


def test_no_surface_pixels_read_zero_without_warnings():
    import warnings

    d, mask = scene()
    d[5, 5], d[6, 6], d[7, 7], d[8, 8] = np.nan, np.inf, -1.0, 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = SensorModel().corrupt_depth(d, K, np.random.default_rng(0), mask)
    assert out[5, 5] == out[6, 6] == out[7, 7] == out[8, 8] == 0.0
    assert np.all(np.isfinite(out))
