"""One simulated catch episode end to end (oracle perception): every method, determinism, the
latency rule, the log and its exact replay."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from quadcatch.catching.episode_log import read_log
from quadcatch.catching.reach_gmm import ReachGmm
from quadcatch.catching.replay import replay
from quadcatch.errors import ConfigError
from quadcatch.sim.episode import REASONS, EpisodeConfig, get_world, run_episode
from quadcatch.sim.render import DEFAULT_LATENCY_S

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def gmm_file(tmp_path_factory):
    """A one-component reach mixture around the nominal centre (a stand-in fitted here from
    points scattered about the centre; the shipped default comes from `quadcatch demos fit`)."""
    world = get_world(EpisodeConfig(method="plane"))
    c = world.workspace.nominal_center_C
    pts = c + np.random.default_rng(0).normal(0.0, [0.03, 0.04, 0.04], size=(200, 3))
    path = tmp_path_factory.mktemp("gmm") / "gmm.json"
    ReachGmm.fit(pts, k_max=2, seed=0).save(path)
    return str(path)


def _cfg(method: str, gmm_file: str, **kw) -> EpisodeConfig:
    return EpisodeConfig(
        method=method, gmm_path=gmm_file if method == "gmm" else None, t_thresh_s=0.1, **kw
    )


@pytest.mark.parametrize("method", ["plane", "min-distance", "gmm"])
def test_one_episode_per_method(method, gmm_file):
    r = run_episode(_cfg(method, gmm_file), seed=1)
    d = r.to_dict()
    json.dumps(d, allow_nan=False)
    for key in ("success", "reason", "mean_power_w", "mean_power_mech_w", "target_err_at_close_m"):
        assert key in d
    assert d["method"] == method
    assert d["success"] == (d["reason"] is None)
    assert d["reason"] is None or d["reason"] in REASONS
    assert d["t_close_s"] is not None, "a centre throw must at least close the feet"
    assert d["target_err_at_close_m"] < 0.06
    # the headline is the mechanical mean (CONTRACT "Power"); the electrical estimate adds losses
    assert d["mean_power_w"] == d["mean_power_mech_w"] >= 0
    assert d["mean_power_elec_w"] >= d["mean_power_mech_w"]
    assert d["timings"]["ticks"] > 500


#: Aligned, spin-free centre throws whose outcome is far from a threshold: the same at physics
#: steps of 0.125, 0.2 and 0.25 ms on the sourced contact (seed 2 flipped between steps on the
#: earlier contact and stays out, since an outcome near a threshold can flip between CPUs too).
#: With the friction rows' own time constant (``mindlin``, the default) seeds 0–7 are all caught
#: at the three steps; with MuJoCo's (``normal``, the default until 2026-12-24) and the ``catch``
#: preset (the default controller until then) 1 and 5 are not.
PINNED_OUTCOMES = {0: None, 1: None, 3: None, 4: None, 5: None}
PINNED_OUTCOMES_NORMAL_ROWS = {1: "knocked_away", 5: "knocked_away"}


def test_centre_throws_are_caught_and_held():
    """Aligned, spin-free centre throws (the easiest kind): the pinned outcomes, and the ones
    caught are held ≥ 1 s from the true arrival, with the feet closed before the hold began."""
    cfg = EpisodeConfig(
        method="min-distance", orientation_sigma_deg=0.0, backspin_rev_s=0.0, spin_sigma_rev_s=0.0
    )
    results = [run_episode(cfg, seed=s) for s in PINNED_OUTCOMES]
    assert {r.seed: r.reason for r in results} == PINNED_OUTCOMES
    old = dataclasses.replace(cfg, friction_response="normal", controller="catch")
    lost = {s: run_episode(old, seed=s).reason for s in PINNED_OUTCOMES_NORMAL_ROWS}
    assert lost == PINNED_OUTCOMES_NORMAL_ROWS
    caught = [r for r in results if r.success]
    for r in caught:
        assert r.held_fraction is not None and r.held_fraction >= 0.95
        assert r.first_held_t_s is not None and r.t_close_s is not None
        assert r.t_close_s < r.first_held_t_s < r.t_close_s + 0.5
        assert r.mean_power_w is not None
        assert r.power_window_coverage == pytest.approx(1.0, abs=0.01)


def test_no_target_before_the_first_capture_plus_latency(gmm_file):
    proc = 0.02
    r = run_episode(_cfg("min-distance", gmm_file, processing_time_s=proc), seed=0)
    assert r.first_capture_t_s is not None and r.first_target_t_s is not None
    assert r.first_target_t_s >= r.first_capture_t_s + DEFAULT_LATENCY_S + proc - 1e-9
    # and more: the first target needs 3 points after the release
    assert r.first_target_t_s >= r.release_t_s + DEFAULT_LATENCY_S + proc


def test_latency_delays_the_first_target(gmm_file):
    fast = run_episode(_cfg("plane", gmm_file, camera_latency_s=0.0), seed=2)
    slow = run_episode(_cfg("plane", gmm_file, camera_latency_s=0.1), seed=2)
    assert fast.first_target_t_s is not None and slow.first_target_t_s is not None
    assert slow.first_target_t_s - fast.first_target_t_s == pytest.approx(0.1, abs=0.0011)


def test_same_seed_same_episode_bit_for_bit(gmm_file):
    a = run_episode(_cfg("min-distance", gmm_file), seed=3).to_dict()
    get_world(_cfg("min-distance", gmm_file)).reset(123)  # disturb the cached world
    b = run_episode(_cfg("min-distance", gmm_file), seed=3).to_dict()
    a.pop("timings")
    b.pop("timings")
    assert a == b
    c = run_episode(_cfg("min-distance", gmm_file), seed=4).to_dict()
    c.pop("timings")
    assert c["throw"] != a["throw"]


@pytest.mark.parametrize("method", ["min-distance", "gmm"])
def test_replay_reproduces_the_logged_targets_exactly(method, gmm_file, tmp_path):
    log_path = tmp_path / "ep.jsonl"
    r = run_episode(_cfg(method, gmm_file), seed=5, log_path=str(log_path))
    log = read_log(log_path)
    assert log.result is not None and log.result["success"] == r.success
    assert len(log.frames) == r.n_frames and len(log.ticks) == int(r.timings["ticks"])
    rep = replay(log)
    assert rep.exact, rep.to_dict()
    assert rep.n_targets_logged > 0 and rep.max_position_diff_m == 0.0
    frozen = np.asarray(rep.final_logged["position_m"])
    assert r.target_at_close_C_m is not None
    # the controller's frozen centre is the last logged target (clipped if it had to be)
    assert np.linalg.norm(frozen - np.asarray(r.target_at_close_C_m)) <= (
        (r.clip_distance_m or 0.0) + 1e-12
    )
    other = replay(log, method="plane")
    assert not other.exact and other.settings["method"] == "plane"
    assert math.isfinite(other.max_position_diff_m)


def test_bad_episode_configs_are_refused():
    with pytest.raises(ConfigError, match="unknown catch method"):
        EpisodeConfig(method="closest")
    with pytest.raises(ConfigError, match="unknown object"):
        EpisodeConfig(object_name="Z")
    with pytest.raises(ConfigError, match="perception"):
        EpisodeConfig(perception="lidar")
    with pytest.raises(ConfigError):
        EpisodeConfig(t_thresh_s=-1.0)
    with pytest.raises(ConfigError, match="seed"):
        run_episode(EpisodeConfig(method="plane"), seed=-1)


def test_start_from_the_standup():
    """start="standup": the shipped stand-up runs first on the same world, then the throw — at
    the robot where it knelt: the stand-up ends ≈ 0.3 m behind the keyframe's trunk, and C (so
    the aim, the catch points, the workspace) is set from the knelt pose, as on a kneel start."""
    from quadcatch.sim.episode import TickObserver

    class Start(TickObserver):
        def on_start(self, world, pipeline, thrower):
            T = world.truth(contacts=False).T_world_trunk
            self.T_C_trunk = world.catch_frame.T_C_world @ T

    kneel, stood = Start(), Start()
    run_episode(EpisodeConfig(method="min-distance"), seed=5, observer=kneel)
    r = run_episode(EpisodeConfig(method="min-distance", start="standup"), seed=5, observer=stood)
    np.testing.assert_allclose(stood.T_C_trunk[:3, 3], kneel.T_C_trunk[:3, 3], atol=0.01)
    np.testing.assert_allclose(stood.T_C_trunk[:3, :3], kneel.T_C_trunk[:3, :3], atol=0.03)
    su = r.extra["standup"]
    assert su["success"], su
    assert r.reason != "standup_failed"
    assert r.first_capture_t_s is not None and r.first_capture_t_s > 1.0
    assert r.release_t_s > r.first_capture_t_s
    assert r.t_close_s is not None and r.t_close_s > r.release_t_s


def test_episode_video_has_both_views(tmp_path):
    import imageio.v2 as imageio

    from quadcatch.sim.episode_video import EpisodeVideo

    path = tmp_path / "ep.mp4"
    video = EpisodeVideo(path, width=320, height=240)
    try:
        run_episode(EpisodeConfig(method="plane", max_time_s=0.5), seed=1, observer=video,
                    render_scene=True)  # fmt: skip
    finally:
        video.close()
    frames = [f for f in imageio.get_reader(str(path))]  # list() fails: its len is inf
    assert len(frames) == video.frames_written >= 14  # 30 fps of ≥ 0.5 s
    assert frames[0].shape == (240, 640, 3)  # external | onboard, side by side


def test_controller_presets_carry_their_tuned_thresholds():
    """The default controller is ``width`` at ``catch``'s searched threshold; ``paper`` stays
    selectable with the threshold tuned for it; an explicit t_thresh_s wins; unknown names are
    refused."""
    from quadcatch.catching.controller_config import T_THRESH_PAPER_CONTROLLER_S
    from quadcatch.catching.presets import DEFAULT_CONTROLLER, T_THRESH_TUNED_S

    assert EpisodeConfig().controller == DEFAULT_CONTROLLER == "width"
    assert EpisodeConfig().t_thresh_value_s == T_THRESH_TUNED_S
    assert EpisodeConfig(controller="paper").t_thresh_value_s == T_THRESH_PAPER_CONTROLLER_S
    assert EpisodeConfig(controller="paper", t_thresh_s=0.15).t_thresh_value_s == 0.15
    with pytest.raises(ConfigError, match="squeeze"):
        EpisodeConfig(controller="velvet")
    r = run_episode(EpisodeConfig(controller="paper", method="plane"), seed=1)
    assert r.t_thresh_s == T_THRESH_PAPER_CONTROLLER_S


def test_each_throw_draws_its_contact_sets_it_on_the_cached_world_and_replays(gmm_file):
    from quadcatch.seeds import episode_streams
    from quadcatch.sim.contact import DEFAULT_RANGES, ContactSample
    from quadcatch.sim.contact_pairs import solref_for
    from quadcatch.sim.episode_world import _PAIRS

    cfg = _cfg("plane", gmm_file)
    a = run_episode(cfg, seed=5)
    mats = a.extra["contact"]["materials"]
    assert a.extra["contact"]["model"] == "ensemble"
    assert ContactSample.from_dict(mats) == DEFAULT_RANGES.draw(episode_streams(5)[3])
    world = get_world(cfg)
    foot = _PAIRS[world].ids["foot"]
    expect = solref_for(ContactSample.from_dict(mats).foot, 0.17, world.model.opt.timestep)
    np.testing.assert_allclose(world.model.pair_solref[foot], [expect] * len(foot))
    b = run_episode(cfg, seed=6)
    assert b.extra["contact"]["materials"] != mats
    again = run_episode(cfg, seed=5)  # the cached world carries seed 6's contact until reset
    d1, d2 = a.to_dict(), again.to_dict()
    d1.pop("timings")
    d2.pop("timings")
    assert d1 == d2
    nominal = run_episode(_cfg("plane", gmm_file, contact="nominal"), seed=5)
    assert ContactSample.from_dict(nominal.extra["contact"]["materials"]) == (
        DEFAULT_RANGES.nominal()
    )
    assert a.extra["contact"]["friction_response"] == "mindlin"  # the default, recorded
    normal = run_episode(_cfg("plane", gmm_file, friction_response="normal"), seed=5)
    assert "friction_response" not in normal.extra["contact"]  # as every record before it read
    assert normal.extra["contact"]["materials"] == mats  # the same draw, another friction
    legacy = run_episode(_cfg("plane", gmm_file, contact="legacy"), seed=5)
    assert legacy.extra["contact"] == {"model": "legacy"}
    assert legacy.extra["max_penetration_m"] >= 0.0


def test_a_physics_step_that_would_clamp_the_contact_is_refused():
    with pytest.raises(ConfigError, match="physics step ≤"):
        EpisodeConfig(sim_dt_s=0.002)
    with pytest.raises(ConfigError, match="contact model"):
        EpisodeConfig(contact="soft")
    with pytest.raises(ConfigError, match="friction_response"):
        EpisodeConfig(friction_response="coulomb")
    with pytest.raises(ConfigError, match="friction_time_scale"):
        EpisodeConfig(friction_time_scale=-1.0)
