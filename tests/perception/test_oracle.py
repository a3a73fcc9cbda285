"""The oracle locator: ground truth through the one sensor model, no rendering."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from quadcatch.perception.camera import CameraPose, Intrinsics
from quadcatch.perception.frame import Frame
from quadcatch.perception.measurement import Locator
from quadcatch.perception.oracle import ORACLE_PROCESSING_TIME_S, OracleLocator
from quadcatch.perception.sensor_model import SensorConfig, SensorModel

K = Intrinsics.from_hfov(640, 480, 90.0)
POSE = CameraPose.from_tilt(math.radians(10.0), (0.05, 0.0, 0.1))


def _frame(p_C, t=0.5, latency=0.08, pose=POSE) -> Frame:
    return Frame(0, t, t + latency, None, None, K, pose.T, truth_p_C_m=None if p_C is None
                 else np.asarray(p_C, dtype=float))  # fmt: skip


def test_is_a_locator_with_a_processing_time():
    loc = OracleLocator(SensorModel(), np.random.default_rng(0))
    assert isinstance(loc, Locator)
    assert loc.name == "oracle" and loc.processing_time_s == ORACLE_PROCESSING_TIME_S


def test_noise_off_returns_the_truth_exactly():
    loc = OracleLocator(SensorModel(SensorConfig(enabled=False)), np.random.default_rng(0))
    p = np.array([1.8, 0.1, 0.3])
    m = loc.locate(_frame(p))
    assert m.ok and m.source == "oracle"
    assert np.allclose(m.p_C_m, p, atol=1e-9)
    assert m.t_capture_s == 0.5 and m.t_available_s == pytest.approx(0.58)
    assert m.cov_C_m2 is not None and m.cov_C_m2.shape == (3, 3)


def test_noise_follows_the_sensor_model_along_the_ray():
    sensor = SensorModel()
    loc = OracleLocator(sensor, np.random.default_rng(1))
    p = np.array([2.0, 0.0, 0.3])
    ms = [loc.locate(_frame(p)) for _ in range(400)]
    pts = np.array([m.p_C_m for m in ms if m.ok])
    assert len(pts) > 350  # holes (1 %) reject a few
    ray = p - POSE.p_C_cam
    ray /= np.linalg.norm(ray)
    along = (pts - p) @ ray
    z_cam = float(POSE.to_cam(p)[2])
    sigma = float(sensor.depth_sigma_m(z_cam, K))
    # the range error along the ray has the model's σ (±25 % for 400 samples incl. quantisation)
    assert np.std(along) == pytest.approx(sigma * np.linalg.norm(p - POSE.p_C_cam) / z_cam,
                                          rel=0.25)  # fmt: skip
    assert abs(np.mean(along)) < 3 * sigma / math.sqrt(len(along)) + 1e-3


def test_same_seed_same_measurements():
    a = OracleLocator(SensorModel(), np.random.default_rng(7))
    b = OracleLocator(SensorModel(), np.random.default_rng(7))
    p = [1.5, -0.2, 0.2]
    for _ in range(5):
        ma, mb = a.locate(_frame(p)), b.locate(_frame(p))
        assert (ma.p_C_m is None and mb.p_C_m is None) or np.array_equal(ma.p_C_m, mb.p_C_m)


@pytest.mark.parametrize(
    "p, reason",
    [
        (None, "no_truth"),
        ([-1.0, 0.0, 0.0], "behind_camera"),
        ([0.3, 0.0, 0.1], "min_range"),
        ([1.0, 5.0, 0.0], "outside_image"),
    ],
)
def test_rejections_carry_a_reason(p, reason):
    loc = OracleLocator(SensorModel(), np.random.default_rng(0))
    m = loc.locate(_frame(p))
    assert not m.ok and m.reason == reason and m.p_C_m is None


def _reference_observe(sm, p_C_true, pose, K, rng, t_c, t_a, source="oracle"):
    """The sensor model's observe as it was before its float path (68709d8): CameraPose,
    project, pixel_to_C and covariance_C on numpy scalars."""
    from quadcatch.perception.camera import check_pixel_depth, project
    from quadcatch.perception.measurement import Measurement

    cfg = sm.cfg
    p_cam = pose.to_cam(np.asarray(p_C_true, dtype=float))
    z = float(p_cam[2])
    if not math.isfinite(z) or z <= 0:
        return Measurement.rejected(t_c, t_a, "behind_camera", source)
    u, v = project(K, p_cam)
    if not bool(K.inside(u, v)):
        return Measurement.rejected(t_c, t_a, "outside_image", source)
    on = cfg.enabled
    if on and cfg.min_range and z < sm.min_range_m(K):
        return Measurement.rejected(t_c, t_a, "min_range", source)
    if z > cfg.max_range_m:
        return Measurement.rejected(t_c, t_a, "out_of_range", source)
    if on and cfg.holes and rng.random() < cfg.hole_prob:
        return Measurement.rejected(t_c, t_a, "no_depth", source)
    s_px = sm._jitter_px()
    if s_px > 0:
        du, dv = rng.standard_normal(2)
        u, v = u + s_px * du, v + s_px * dv
        u = min(max(u, -0.5), K.width - 0.5 - 1e-9)
        v = min(max(v, -0.5), K.height - 0.5 - 1e-9)
    d = z + float(sm.depth_sigma_m(z, K)) * (float(rng.standard_normal()) if on else 0.0)
    if on and cfg.quantise:
        d = round(d / cfg.quantum_m) * cfg.quantum_m
    reason = check_pixel_depth(K, u, v, d, cfg.max_range_m)
    if reason is not None:
        return Measurement.rejected(t_c, t_a, reason, source)
    p_C = pose.pixel_to_C(K, u, v, d, max_range_m=cfg.max_range_m)
    cov = sm.covariance_C(p_C, pose, K)
    return Measurement(t_c, t_a, p_C_m=p_C, cov_C_m2=cov, source=source,
                       pixel_uv=(float(u), float(v)))  # fmt: skip


_K_DISTORTED = Intrinsics(380.0, 381.0, 321.5, 238.2, 640, 480, "inverse_brown_conrady",
                          (0.01, -0.02, 0.001, -0.0005, 0.003))  # fmt: skip


@pytest.mark.parametrize(
    ("cfg", "K"),
    [
        (SensorConfig(), K),
        (SensorConfig(enabled=False), K),
        (SensorConfig(noise_scale=3.0), K),
        (SensorConfig(), _K_DISTORTED),
    ],
)
def test_the_float_path_is_bit_for_bit_the_reference(cfg, K):
    """The oracle's per-frame path (floats, the pose checked without CameraPose) gives the same
    bits as the numpy path it replaced, rejections included, on random poses and points."""
    rng_case = np.random.default_rng(7)
    sm = SensorModel(cfg)
    n_ok = 0
    for i in range(400):
        pose = CameraPose.from_tilt(rng_case.uniform(-0.3, 0.5), rng_case.normal(0, 0.1, 3))
        a = rng_case.normal(0, 0.2, 3)
        Rx = np.array(
            [[1, 0, 0], [0, math.cos(a[0]), -math.sin(a[0])], [0, math.sin(a[0]), math.cos(a[0])]]
        )  # fmt: skip  (a roll too)
        pose = CameraPose(pose.R_C_cam @ Rx, pose.p_C_cam)
        lo, hi = (-0.5, -2.0, -1.0), (6.0, 2.0, 2.0)
        p = rng_case.uniform(lo, hi)
        frame = Frame(i, 0.5, 0.58, None, None, K, pose.T, truth_p_C_m=p)
        got = OracleLocator(sm, np.random.default_rng(i)).locate(frame)
        want = _reference_observe(
            sm, p, CameraPose.from_T(pose.T), K, np.random.default_rng(i), 0.5, 0.58
        )
        assert got.reason == want.reason
        if want.ok:
            n_ok += 1
            assert got.p_C_m.tobytes() == want.p_C_m.tobytes()
            assert got.cov_C_m2.tobytes() == want.cov_C_m2.tobytes()
            assert got.pixel_uv == want.pixel_uv
    assert n_ok > 100


def test_a_pose_that_is_no_rotation_is_refused():
    from quadcatch.errors import ConfigError

    for T in (np.diag([1.0, 1.0, 1.01, 1.0]), np.diag([1.0, 1.0, -1.0, 1.0]), np.eye(3)):
        with pytest.raises(ConfigError):
            OracleLocator(SensorModel(), np.random.default_rng(0)).locate(
                Frame(0, 0.5, 0.58, None, None, K, T, truth_p_C_m=np.array([2.0, 0, 0]))
            )
    T = np.eye(4)
    T[0, 3] = np.nan
    with pytest.raises(ConfigError):
        OracleLocator(SensorModel(), np.random.default_rng(0)).locate(
            Frame(0, 0.5, 0.58, None, None, K, T, truth_p_C_m=np.array([2.0, 0, 0]))
        )


def test_a_silhouette_box_gives_the_half_width_at_the_observed_depth():
    loc = OracleLocator(SensorModel(SensorConfig(enabled=False)), np.random.default_rng(0))
    p = np.array([1.8, 0.1, 0.3])
    z = float(POSE.to_cam(p)[2])
    box = (300.0, 200.0, 340.0, 230.0)  # 40 px wide
    m = loc.locate(dataclasses.replace(_frame(p), truth_bbox_xyxy=box))
    assert m.ok and m.bbox_xyxy == box
    assert m.half_width_m == pytest.approx(0.5 * 40.0 * z / K.fx, rel=1e-9)
    assert loc.locate(_frame(p)).half_width_m is None  # no box, no width
