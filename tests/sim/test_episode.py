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
from quadcatch.sim.episode import EpisodeConfig
from quadcatch.sim.episode_world import physics_identity
from quadcatch.sim.perception import MiscalibratedCamera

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


def test_config_builds_the_parts_it_names():
    cfg = EpisodeConfig(method="plane", object_name="C", actuator_delay_s=0.004,
                        release_distance_m=2.5)  # fmt: skip
    assert cfg.throw_config().object == "C" and cfg.throw_config().release_distance_m == 2.5
    assert cfg.world_config().actuator.delay_s == 0.004
    assert cfg.pipeline_config().method == "plane"


# --- the success rule, anchored on the true arrival ------------------------------------------
def _ticks(t0: float, t1: float) -> np.ndarray:
    return np.round(np.arange(t0, t1 + 1e-9, 0.001), 6)


def test_an_early_close_does_not_shorten_the_hold_it_must_survive() -> None:
    from quadcatch.sim.episode_result import hold_verdict

    t = _ticks(0.0, 2.0)
    t_arrival = 0.8
    # held from 0.55 s (a close 0.25 s before the arrival) until 1.5 s, then lost: judged from a
    # close at 0.5 s the window [1.0, 1.5] would be all held; from the arrival it is not
    held = (t >= 0.55) & (t <= 1.5)
    ok, frac = hold_verdict(t, held, t_arrival, 1.0, False, None)
    assert not ok and frac == pytest.approx(0.2 / 0.5, abs=0.01)
    # the same hold lasting to the arrival + 1 s passes
    ok, frac = hold_verdict(t, (t >= 0.55), t_arrival, 1.0, False, None)
    assert ok and frac == 1.0


def test_hold_verdict_needs_the_whole_window_no_floor_and_the_last_tick() -> None:
    from quadcatch.sim.episode_result import hold_verdict

    t = _ticks(0.0, 1.7)
    held = t >= 0.9
    assert hold_verdict(t, held, 0.8, 1.0, False, None) == (False, pytest.approx(1.0))  # ran short
    t = _ticks(0.0, 2.0)
    held = t >= 0.9
    assert hold_verdict(t, held, 0.8, 1.0, False, None)[0]
    assert not hold_verdict(t, held, 0.8, 1.0, True, 1.7)[0]  # touched the floor in the window
    assert hold_verdict(t, held, 0.8, 1.0, True, 1.85)[0]  # after the window it does not count
    gap = held & ~((t > 1.3) & (t < 1.32))  # 19 of 501 window ticks lost: still ≥ 95 %
    assert hold_verdict(t, gap, 0.8, 1.0, False, None)[0]
    late = held & (t < 1.79)  # lost just before the end: not held at the last tick
    assert not hold_verdict(t, late, 0.8, 1.0, False, None)[0]


def test_a_users_locator_and_controller_preset_plug_in_by_import_path() -> None:
    from quadcatch.catching.presets import controller_config
    from quadcatch.sim.episode import run_episode
    from quadcatch.sim.perception import LOCATORS

    cfg = EpisodeConfig(
        perception="user_plugins:BlindLocator", controller="user_plugins:soft_preset"
    )
    assert cfg.controller_cfg().t_thresh_s == 0.05
    assert controller_config("user_plugins:soft_preset", t_thresh_s=0.07).t_thresh_s == 0.07
    assert "user_plugins:BlindLocator" in LOCATORS and LOCATORS.names == ("oracle", "yolo")
    r = run_episode(cfg, seed=1)
    assert r.reason == "never_closed" and r.n_frames > 0 and r.n_used == 0
    with pytest.raises(ConfigError, match="must return a CatchControllerConfig"):
        controller_config("user_plugins:BlindLocator")
    with pytest.raises(ConfigError, match="unknown perception"):
        EpisodeConfig(perception="radar")


def test_the_yolo_face_offset_model_is_an_episode_setting():
    from quadcatch.perception.sensor_model import SensorModel
    from quadcatch.sim.perception import LOCATORS

    assert EpisodeConfig().face_offset == "size-range"  # calibrated on the simulator's renders
    face_offset = EpisodeConfig(face_offset="size").face_offset
    loc = LOCATORS.create("yolo", sensor=SensorModel(), rng=None, face_offset=face_offset)
    assert loc.cfg.face_offset == "size"
    with pytest.raises(ConfigError, match="face_offset"):
        EpisodeConfig(face_offset="centre")
    # a YOLO campaign's id names the model (a resume never mixes the two); an oracle one does not
    yolo = [
        physics_identity(EpisodeConfig(perception="yolo", face_offset=f))
        for f in ("size", "size-range")
    ]
    assert yolo[0] != yolo[1]
    oracle = [physics_identity(EpisodeConfig(face_offset=f)) for f in ("size", "size-range")]
    assert oracle[0] == oracle[1] and "face_offset" not in oracle[0]


def test_the_yolo_width_calibration_is_an_episode_setting():
    from quadcatch.perception.sensor_model import SensorModel
    from quadcatch.sim.perception import LOCATORS

    assert EpisodeConfig().yolo_box_width_ratio == 1.0  # the boxes trusted unless calibrated
    loc = LOCATORS.create("yolo", sensor=SensorModel(), rng=None, box_width_ratio=1.12)
    assert loc.cfg.box_width_ratio == 1.12
    with pytest.raises(ConfigError, match="yolo_box_width_ratio"):
        EpisodeConfig(yolo_box_width_ratio=0.0)
    # a calibrated YOLO campaign's id names the ratio; an uncalibrated one keeps its old id
    base = physics_identity(EpisodeConfig(perception="yolo"))
    cal = physics_identity(EpisodeConfig(perception="yolo", yolo_box_width_ratio=1.12))
    assert "box_width_ratio" not in base and cal["box_width_ratio"] == 1.12


def test_the_no_slip_solver_is_an_episode_setting_in_the_campaign_id() -> None:
    import mujoco

    from quadcatch.sim.episode_world import get_world

    primal = EpisodeConfig(noslip_primal=True)
    assert physics_identity(primal)["model"]["noslip_primal"] is True
    assert physics_identity(primal) != physics_identity(EpisodeConfig())
    # off (the default) it is left out, so the campaigns from before the setting keep their ids
    assert "noslip_primal" not in physics_identity(EpisodeConfig())["model"]
    flag = int(mujoco.mjtEnableBit.mjENBL_PRIMALNOSLIP)
    assert get_world(primal).model.opt.enableflags & flag
    assert not get_world(EpisodeConfig()).model.opt.enableflags & flag
