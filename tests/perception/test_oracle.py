"""The oracle locator: ground truth through the one sensor model, no rendering."""

from __future__ import annotations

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
