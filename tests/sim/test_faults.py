"""The injected faults (quadcatch.sim.faults): configuration, each fault's effect on the frames
and measurements, seeding, and the safety layer never having to intervene."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quadcatch.errors import ConfigError
from quadcatch.perception.camera import Intrinsics
from quadcatch.perception.frame import Frame
from quadcatch.perception.measurement import Measurement
from quadcatch.sim.episode import EpisodeConfig, run_episode
from quadcatch.sim.faults import FaultConfig, FaultyCamera, FaultyLocator, MissedCycles

K = Intrinsics(fx=400.0, fy=400.0, ppx=320.0, ppy=240.0, width=640, height=480)


def _frame(i: int, latency: float = 0.08) -> Frame:
    t = i / 30.0
    return Frame(i, t, t + latency, None, None, K, np.eye(4), truth_p_C_m=np.array([1.0, 0, 0]))


class _Camera:
    def __init__(self, n: int) -> None:
        self.frames = [_frame(i) for i in range(n)]

    intrinsics = K

    def capture_due(self, t_s: float | None = None) -> bool:
        return False

    def capture(self) -> Frame:
        raise AssertionError

    def frames_until(self, t_s: float) -> list[Frame]:
        out = [f for f in self.frames if f.t_available_s <= t_s]
        self.frames = [f for f in self.frames if f.t_available_s > t_s]
        return out

    def close(self) -> None:
        pass


def _delivered(cfg: FaultConfig, n: int = 300, seed: int = 0) -> list[Frame]:
    cam = FaultyCamera(_Camera(n), cfg, np.random.default_rng(seed), release_t_s=1.0)
    out: list[Frame] = []
    for k in range(int((n / 30.0 + 1) * 1000)):
        out += cam.frames_until(k / 1000.0)
    return out


@pytest.mark.parametrize(
    "bad",
    [
        {"drop_prob": 1.5},
        {"drop_prob": float("nan")},
        {"jitter_s": -0.01},
        {"clock_offset_s": 1.0},
        {"burst_mean_frames": 0.5},
        {"stall_s": 10.0},
    ],
)
def test_bad_fault_settings_are_refused(bad: dict[str, float]) -> None:
    with pytest.raises(ConfigError, match=next(iter(bad))):
        FaultConfig(**bad)


def test_jitter_larger_than_the_latency_is_refused() -> None:
    with pytest.raises(ConfigError, match="jitter_s"):
        EpisodeConfig(camera_latency_s=0.005, faults={"jitter_s": 0.01})


def test_drops_lose_about_their_share_and_bursts_come_in_runs() -> None:
    n = 3000
    kept = _delivered(FaultConfig(drop_prob=0.2), n)
    assert 0.75 * n < len(kept) < 0.85 * n
    burst = _delivered(FaultConfig(burst_prob=0.05, burst_mean_frames=5.0), n)
    idx = {f.index for f in burst}
    lost = [i not in idx for i in range(n)]
    runs = [
        k for k in range(1, n) if lost[k] and not lost[k - 1]
    ]  # burst starts; mean run ≈ 5 frames
    mean_run = sum(lost) / max(len(runs), 1)
    assert 3.5 < mean_run < 6.5


def test_jitter_moves_delivery_within_its_bound_and_never_before_capture() -> None:
    frames = _delivered(FaultConfig(jitter_s=0.01), 600)
    d = np.array([f.t_available_s - f.t_capture_s for f in frames])
    assert len(frames) == 600
    assert d.min() >= 0.08 - 0.01 - 1e-9 and d.max() <= 0.08 + 0.01 + 1e-9
    assert d.std() > 0.003


def test_clock_offset_and_stall() -> None:
    off = _delivered(FaultConfig(clock_offset_s=0.01), 30)
    assert all(abs(f.t_capture_s - f.index / 30.0 - 0.01) < 1e-12 for f in off)
    stalled = _delivered(FaultConfig(stall_at_s=0.1, stall_s=0.2), 90)
    late = [f for f in stalled if 1.1 <= f.index / 30.0 < 1.3]
    assert late and all(f.t_available_s >= 1.3 - 1e-12 for f in late)


def test_false_positives_and_depth_holes_replace_the_measurement() -> None:
    class Inner:
        processing_time_s = 1e-4
        name = "oracle"

        def locate(self, frame: Frame) -> Measurement:
            return Measurement(frame.t_capture_s, frame.t_available_s, p_C_m=np.zeros(3))

    class Sensor:
        def observe(self, p, pose, K, rng, t_c, t_a, source="x"):
            return Measurement(t_c, t_a, p_C_m=np.asarray(p, dtype=float), source=source)

    loc = FaultyLocator(
        Inner(), Sensor(), FaultConfig(false_positive_prob=0.3, depth_hole_prob=0.2),
        np.random.default_rng(1), hand_C_m=np.array([2.0, 0.0, 0.4]),
    )  # fmt: skip
    out = [loc.locate(_frame(i)) for i in range(2000)]
    fp = sum(m.source == "false_positive" for m in out)
    holes = sum(m.reason == "no_depth" for m in out)
    assert 500 < fp < 700 and 320 < holes < 480
    assert loc.counts == {"false_positive": fp, "depth_hole": holes}


def test_missed_cycles_count() -> None:
    m = MissedCycles(FaultConfig(missed_cycle_prob=0.1), np.random.default_rng(0))
    n = sum(m.miss() for _ in range(5000))
    assert 400 < n < 600 and m.count == n


def test_faults_are_seeded_and_leave_the_throw_alone() -> None:
    cfg = EpisodeConfig(object_name="A", faults={"drop_prob": 0.3, "false_positive_prob": 0.1})
    a, b = run_episode(cfg, 5), run_episode(cfg, 5)
    assert a.to_dict() | {"timings": None} == b.to_dict() | {"timings": None}
    assert a.extra["faults"]["dropped"] > 0
    clean = run_episode(dataclasses.replace(cfg, faults=FaultConfig()), 5)
    assert clean.to_dict()["throw"] == a.to_dict()["throw"]
    assert "faults" not in clean.extra


def test_the_safety_layer_never_has_to_intervene_beyond_torque_clamps() -> None:
    # a throw whose knocked-away box let the squeeze pull a front hip past its soft limit, and
    # whose first tick stepped the rear targets faster than the rate limit, before the
    # controller kept to the limits itself
    r = run_episode(EpisodeConfig(object_name="D"), 883122876)
    counts = r.extra["safety"]["counts"]
    assert {k: v for k, v in counts.items() if v and k != "torque"} == {}
    assert r.extra["safety"]["stop_reason"] is None
