"""Episode helpers that need no full episode: the miscalibrated camera, seeds, the result dict."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadcatch.errors import ConfigError
from quadcatch.perception.camera import CameraPose, Intrinsics
from quadcatch.perception.frame import Frame
from quadcatch.perception.oracle import OracleLocator
from quadcatch.perception.sensor_model import SensorConfig, SensorModel
from quadcatch.sim.episode import EpisodeConfig, MiscalibratedCamera, _jsonable, _seeds

K = Intrinsics.from_hfov(640, 480, 90.0)
POSE = CameraPose.from_tilt(0.0, (0.05, 0.0, 0.1))


class OneFrameCamera:
    intrinsics = K

    def __init__(self, p_C: np.ndarray) -> None:
        self.p = p_C

    def frames_until(self, t_s: float) -> list[Frame]:
        return [Frame(0, 0.0, 0.08, None, None, K, POSE.T, truth_p_C_m=self.p)]

    def capture_due(self, t_s=None) -> bool:
        return False

    def close(self) -> None: ...


def test_a_tilt_error_moves_the_measurement_by_the_angle_times_the_range():
    p = np.array([2.05, 0.0, 0.1])  # 2 m straight ahead of the camera
    loc = OracleLocator(SensorModel(SensorConfig(enabled=False)), np.random.default_rng(0))
    exact = loc.locate(OneFrameCamera(p).frames_until(1.0)[0])
    assert np.allclose(exact.p_C_m, p, atol=1e-9)
    err = math.radians(1.0)
    f = MiscalibratedCamera(OneFrameCamera(p), err).frames_until(1.0)[0]
    m = loc.locate(f)
    d = m.p_C_m - p
    # a pitch error about the optical x axis moves the point vertically by ≈ range × angle
    assert abs(d[2]) == pytest.approx(2.0 * math.tan(err), rel=1e-3)
    assert abs(d[1]) < 1e-9
    assert np.linalg.norm(m.p_C_m - POSE.p_C_cam) == pytest.approx(2.0, abs=1e-9)
    # the frame now carries the believed pose
    assert not np.allclose(f.T_C_cam, POSE.T)
    assert np.allclose(MiscalibratedCamera(OneFrameCamera(p), 0.0).frames_until(1.0)[0].T_C_cam,
                       POSE.T)  # fmt: skip


def test_seed_streams_are_deterministic_and_refuse_bad_seeds():
    a = _seeds(5)
    b = _seeds(5)
    assert a[2] == b[2] and a[0].random() == b[0].random()
    assert _seeds(6)[2] != a[2]
    for bad in (-1, 1.5, True):
        with pytest.raises(ConfigError, match="seed"):
            _seeds(bad)  # type: ignore[arg-type]


def test_result_values_become_plain_json():
    out = _jsonable({"a": np.float64(1.5), "b": np.array([1, 2]), "c": math.nan, "d": (1, 2.0)})
    assert out == {"a": 1.5, "b": [1, 2], "c": None, "d": [1, 2.0]}


def test_config_builds_the_parts_it_names():
    cfg = EpisodeConfig(method="plane", object_name="C", actuator_delay_s=0.004,
                        release_distance_m=2.5)  # fmt: skip
    assert cfg.throw_config().object == "C" and cfg.throw_config().release_distance_m == 2.5
    assert cfg.world_config().actuator.delay_s == 0.004
    assert cfg.pipeline_config().method == "plane"
