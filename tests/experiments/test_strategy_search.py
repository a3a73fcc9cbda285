"""The strategy search: its parameter map, its guards, and a tiny real search end to end."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from quadcatch.catching.presets import controller_config
from quadcatch.errors import ConfigError, InputError
from quadcatch.experiments import strategy_search as ss


def _mid() -> dict[str, float]:
    return {
        p.name: math.sqrt(p.low * p.high) if p.log else 0.5 * (p.low + p.high) for p in ss.SPACE
    }


def test_overrides_are_a_valid_controller_with_the_stated_damping_ratios() -> None:
    p = _mid()
    over = ss.overrides(p)
    cfg = controller_config("squeeze", **over)
    assert cfg.kd_n_s_m == pytest.approx(2 * p["zeta_open"] * math.sqrt(p["kp_open"] * 0.45))
    assert cfg.kp_closed_n_m == (p["kp_closed_xz"], p["kp_closed_y"], p["kp_closed_xz"])
    assert cfg.kd_closed_n_s_m is not None and cfg.kd_closed_n_s_m[1] == p["kd_closed_y"]
    assert cfg.t_thresh_s == p["t_thresh"] and cfg.y_opened_m == p["y_opened"]
    assert cfg.gravity_compensation and cfg.approach_speed_m_s == ss.APPROACH_SPEED_M_S
    with pytest.raises(ConfigError, match="missing"):
        ss.overrides({"kp_open": 1000.0})


def test_the_search_refuses_the_test_object_and_odd_throws() -> None:
    with pytest.raises(InputError, match="D is the test object"):
        ss.SearchConfig(objects=("A", "D"))
    with pytest.raises(ConfigError, match="even"):
        ss.SearchConfig(throws_per_object=3)


def test_independent_objects_get_disjoint_throws_split_into_two_stages() -> None:
    shared = ss.SearchConfig(throws_per_object=4).stage_throws()
    assert shared[0]["A"] == shared[0]["B"] == shared[0]["C"]  # one draw for every object
    first, second = ss.SearchConfig(throws_per_object=4, independent_objects=True).stage_throws()
    seeds = [s for stage in (first, second) for o in "ABC" for s in stage[o]]
    assert len(seeds) == 12 and len(set(seeds)) == 12
    assert all(len(first[o]) == len(second[o]) == 2 for o in "ABC")
    assert first["A"] == shared[0]["A"]  # A's throws are the shared ones: the same seed stream


def test_the_offsets_and_the_start_point_are_checked() -> None:
    with pytest.raises(ConfigError, match="arrival_offsets_ms"):
        ss.SearchConfig(arrival_offsets_ms=())
    with pytest.raises(ConfigError, match="arrival_offsets_ms"):
        ss.SearchConfig(arrival_offsets_ms=(0.0, 150.0))
    with pytest.raises(ConfigError, match="exactly the SPACE"):
        ss.SearchConfig(start_params={"kp_open": 1000.0})
    with pytest.raises(ConfigError, match="outside its range"):
        ss.SearchConfig(start_params={**_mid(), "t_thresh": 0.5})


def test_the_shipped_point_reproduces_the_shipped_preset() -> None:
    over = ss.overrides(ss.shipped_params())
    shipped, found = controller_config("catch"), controller_config("squeeze", **over)
    assert found == shipped


def test_tuning_and_evaluation_seeds_are_disjoint() -> None:
    assert ss.seeds_disjoint(1900, 2026, 200)


@pytest.mark.integration
def test_a_tiny_search_runs_resumes_and_records_every_trial(tmp_path: Path) -> None:
    cfg = ss.SearchConfig(trials=1, throws_per_object=2, objects=("B",), workers=1,
                          episode={"method": "plane"})  # fmt: skip
    study = ss.search(cfg, tmp_path / "study.db")
    assert len(study.trials) == 1
    again = ss.search(cfg, tmp_path / "study.db")  # resumes: the one trial is there already
    assert len(again.trials) == 1
    summary = ss.summarize(again, cfg)
    t = summary["trials"][0]
    assert t["episodes"] == 2 and 0 <= t["successes"] <= 2
    assert summary["best"]["overrides"] == ss.overrides(summary["best"]["params"])
    assert summary["search"]["episodes_spent"] == 2


@pytest.mark.integration
def test_a_window_search_catches_each_throw_at_each_offset(tmp_path: Path) -> None:
    start = ss.shipped_params()
    cfg = ss.SearchConfig(trials=1, throws_per_object=2, objects=("B",), workers=1,
                          episode={"method": "plane"}, arrival_offsets_ms=(-10.0, 10.0),
                          start_params=start)  # fmt: skip
    study = ss.search(cfg, tmp_path / "study.db")
    assert study.trials[0].params == pytest.approx(start)  # the enqueued point ran first
    summary = ss.summarize(study, cfg)
    assert summary["trials"][0]["episodes"] == 4  # 2 throws × 2 offsets
    assert summary["search"]["arrival_offsets_ms"] == [-10.0, 10.0]
