"""The one clock on hardware, and mapping a device's clock onto it.

CONTRACT "Time": one clock, seconds since the episode started; on hardware, the camera's
hardware timestamps mapped to the control clock. :class:`EpisodeClock` is the control clock (the
host's monotonic clock shifted to the episode start); :class:`ClockMapper` maps a device clock
(the D455's hardware timestamps, in ms) onto it.

Offset estimation (:class:`ClockMapper`): each frame gives one pair (device time ``d_i``, host
arrival time ``h_i``) with ``h_i = d_i + offset + latency_i``, where ``latency_i ≥ L_min`` (exposure
mid-point → USB → driver → us). The smallest ``h_i − d_i`` over a sliding window is the best
estimate of ``offset + L_min`` (a lower-envelope / minimum filter, as in NTP-style one-way clock
estimation): queueing only ever adds delay. With ``L_min`` known (``min_latency_s``, the
camera's fixed delivery latency), ``capture = d + offset``. A slow drift between the two crystals
(tens of ppm) is followed by keeping the window short (``window``, default 90 frames = 3 s): the
error it leaves is at most drift × window length (100 ppm × 3 s = 0.3 ms, 1 % of a frame period).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from quadcatch.config import require, require_non_negative


class EpisodeClock:
    """Seconds since the episode started, from a monotonic host clock.

    Args:
        source: the host clock [s] (``time.monotonic`` by default; tests pass a fake one).
    """

    def __init__(self, source: Callable[[], float] = time.monotonic) -> None:
        self._source = source
        self._t0 = float(source())

    def start(self) -> None:
        """Make now ``t = 0``."""
        self._t0 = float(self._source())

    def host_to_episode(self, host_s: float) -> float:
        return float(host_s) - self._t0

    def __call__(self) -> float:
        return float(self._source()) - self._t0


@dataclass(frozen=True)
class ClockMapperConfig:
    """Settings of :class:`ClockMapper`.

    Attributes:
        min_latency_s: the smallest possible delay from capture to arrival [s] (D455 over USB 3
            at 30 fps: about one readout, ≈ 10–20 ms; measure it with a blinking LED to do better).
        window: number of recent (device, arrival) pairs the offset is estimated over.
    """

    min_latency_s: float = 0.015
    window: int = 90

    def __post_init__(self) -> None:
        require_non_negative("min_latency_s", self.min_latency_s)
        require(self.window >= 2, f"window must be ≥ 2 samples, got {self.window}")


class ClockMapper:
    """Maps device timestamps [ms] to the episode clock [s] (see the module docstring)."""

    def __init__(self, cfg: ClockMapperConfig | None = None) -> None:
        self.cfg = cfg if cfg is not None else ClockMapperConfig()
        self._pairs: deque[tuple[float, float]] = deque(maxlen=self.cfg.window)
        self._offset_s: float | None = None

    @property
    def ready(self) -> bool:
        return self._offset_s is not None

    @property
    def offset_s(self) -> float:
        """Current estimate of ``episode_time − device_time`` [s]."""
        if self._offset_s is None:
            raise RuntimeError("ClockMapper has no sample yet; call observe() first")
        return self._offset_s

    def observe(self, device_ms: float, arrival_episode_s: float) -> None:
        """Add one (device timestamp, host arrival time on the episode clock) pair."""
        d = float(device_ms) * 1e-3
        self._pairs.append((d, float(arrival_episode_s)))
        gaps = np.array([p[1] - p[0] for p in self._pairs])
        self._offset_s = float(np.min(gaps)) - self.cfg.min_latency_s

    def to_episode_s(self, device_ms: float) -> float:
        """Capture time on the episode clock for a device timestamp [ms]."""
        d = float(device_ms) * 1e-3
        return d + self.offset_s
