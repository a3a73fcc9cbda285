"""The release trigger: fires once, on speed (so a dropped frame does not fake a throw)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadcatch.conventions import THROW_START_SPEED_M_S
from quadcatch.errors import ConfigError
from quadcatch.estimation.throw_start import ThrowStartDetector

DT = 1 / 30


def test_fires_once_when_the_object_flies():
    det = ThrowStartDetector()
    assert det.speed_threshold_m_s == THROW_START_SPEED_M_S
    fired = []
    for k in range(12):
        t = k * DT
        # held still for 5 frames, then flying at 4.4 m/s
        x = 2.0 if k < 5 else 2.0 - 4.4 * (t - 4 * DT)
        fired.append(det.update(t, [x, 0.0, 0.5]))
    assert fired.index(True) == 5 and sum(fired) == 1
    assert det.fired and det.t_fired_s == pytest.approx(5 * DT)
    assert det.last_speed_m_s == pytest.approx(4.4)


def test_a_dropped_frame_does_not_fire_a_slow_object():
    # 1.0 m/s hand motion: per-frame displacement 3.3 cm; a dropped frame doubles it to 6.7 cm
    # (which a displacement threshold of 5 cm would take for a throw) but the speed stays 1 m/s
    det = ThrowStartDetector()
    times = [0, 1, 2, 4, 5, 7, 8]  # frames 3 and 6 dropped
    for k in times:
        assert det.update(k * DT, [2.0 - 1.0 * k * DT, 0.0, 0.5]) is False
    assert not det.fired


def test_noise_of_a_still_object_rarely_fires():
    rng = np.random.default_rng(0)
    fires = 0
    for _ in range(200):
        det = ThrowStartDetector()
        for k in range(10):
            p = np.array([2.0, 0.0, 0.5]) + rng.normal(0, [0.01, 0.006, 0.006])
            fires += det.update(k * DT, p)
    assert fires <= 4  # ≤ 2 % of 10-frame hand phases


def test_confirm_pairs_delays_by_one_frame():
    det = ThrowStartDetector(confirm_pairs=2)
    fired = [
        det.update(k * DT, [2.0 - (4.4 * k * DT if k >= 3 else 0.0), 0, 0.5]) for k in range(8)
    ]
    assert fired.index(True) == 4


def test_long_gaps_and_non_finite_points():
    det = ThrowStartDetector(max_gap_s=0.1)
    assert det.update(0.0, [2.0, 0, 0.5]) is False
    assert det.update(0.5, [0.5, 0, 0.5]) is False  # 3 m/s but over a 0.5 s gap: restart
    assert det.update(0.52, [math.nan, 0, 0.5]) is False
    assert det.update(0.5 + DT, [0.5 - 4.4 * DT, 0, 0.5]) is True
    assert det.update(0.6, [0.0, 0, 0.5]) is False  # once only
    det.reset()
    assert not det.fired
    with pytest.raises(ValueError, match="3-vector"):
        det.update(1.0, [1.0])


@pytest.mark.parametrize(
    "kwargs", [{"speed_threshold_m_s": 0.0}, {"confirm_pairs": 0}, {"max_gap_s": -1.0}]
)
def test_validation(kwargs):
    with pytest.raises(ConfigError):
        ThrowStartDetector(**kwargs)
