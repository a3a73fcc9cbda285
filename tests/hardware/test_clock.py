"""Device clock → episode clock: the minimum-delay offset estimate, with and without drift."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadcatch.errors import ConfigError
from quadcatch.hardware.clock import ClockMapper, ClockMapperConfig, EpisodeClock


@settings(max_examples=50, deadline=None)
@given(
    epoch_ms=st.floats(min_value=0.0, max_value=1e9),
    latency_s=st.floats(min_value=0.0, max_value=0.2),
)
def test_constant_latency_maps_exactly(epoch_ms, latency_s):
    m = ClockMapper(ClockMapperConfig(min_latency_s=latency_s))
    for k in range(10):
        t = k / 30.0
        m.observe(epoch_ms + 1000.0 * t, t + latency_s)
        assert m.to_episode_s(epoch_ms + 1000.0 * t) == pytest.approx(t, abs=1e-6)


def test_queueing_delay_never_biases_the_estimate_early():
    """Arrivals only ever come later than capture + min latency; the mapped capture time is
    never later than the truth and is exact once one undelayed frame was seen."""
    rng = np.random.default_rng(0)
    m = ClockMapper(ClockMapperConfig(min_latency_s=0.02, window=30))
    errs = []
    for k in range(200):
        t = k / 30.0
        delay = 0.0 if k % 10 == 0 else rng.exponential(0.005)
        m.observe(5e5 + 1000.0 * t, t + 0.02 + delay)
        errs.append(m.to_episode_s(5e5 + 1000.0 * t) - t)
    errs = np.array(errs)
    assert np.all(errs >= -1e-6)
    assert np.abs(errs[::10]).max() < 1e-6


def test_drift_error_is_bounded_by_the_window():
    """A device crystal 100 ppm fast over 60 s (6 ms of drift in all): with a 3 s window the
    mapping stays within drift × window (0.3 ms) of the truth once the window is full,
    never accumulating."""
    ppm = 100e-6
    rng = np.random.default_rng(1)
    m = ClockMapper(ClockMapperConfig(min_latency_s=0.0, window=90))
    errs = []
    for k in range(1800):
        t = k / 30.0
        dev_ms = 1000.0 * t * (1 + ppm)
        m.observe(dev_ms, t + rng.exponential(0.002))
        errs.append(m.to_episode_s(dev_ms) - t)
    settled = np.abs(np.array(errs[90:]))  # once the window is full
    assert settled.max() < ppm * 3.0 + 1e-4


def test_episode_clock_and_config():
    t = [10.0]
    c = EpisodeClock(lambda: t[0])
    t[0] = 10.5
    assert c() == pytest.approx(0.5)
    c.start()
    assert c() == 0.0
    with pytest.raises(ConfigError, match="window"):
        ClockMapperConfig(window=1)
    with pytest.raises(RuntimeError, match="observe"):
        _ = ClockMapper().offset_s
