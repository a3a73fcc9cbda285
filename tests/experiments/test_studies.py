"""The study presets: the paper's counts, shared seeds, sweeps that name real episode settings."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quadcatch.errors import ConfigError
from quadcatch.experiments.studies import (
    ALL_STUDIES,
    SWEEPS,
    episode_settings,
    make_study,
)
from quadcatch.robot.workspace import CatchFrame, Workspace
from quadcatch.sim.episode import EpisodeConfig


def test_table1_is_50_centre_throws_per_method_with_object_d() -> None:
    st = make_study("table1")
    (c,) = st.campaigns
    assert c.config.throws == 50 and c.config.aim == "center" and c.config.object_name == "D"
    assert c.config.methods == ("plane", "min-distance", "gmm")
    assert c.config.perception == "yolo"  # the default perception of the reported numbers


def test_low_throws_are_at_least_50_per_method() -> None:
    (c,) = make_study("low").campaigns
    assert c.config.aim == "low" and c.config.throws >= 50


def test_limits_are_right_left_and_up() -> None:
    st = make_study("limits")
    assert [c.config.aim for c in st.campaigns] == ["right", "left", "up"]
    assert all(c.config.throws == 50 for c in st.campaigns)


@pytest.mark.parametrize("name", ALL_STUDIES)
def test_every_campaign_of_a_study_shares_the_seed_and_quick_is_small(name: str) -> None:
    full = make_study(name, seed=11, perception="oracle")
    quick = make_study(name, quick=True, seed=11, perception="oracle")
    assert {c.config.seed for c in full.campaigns} == {11}
    assert {c.config.perception for c in quick.campaigns} == {"oracle"}
    assert quick.n_episodes < full.n_episodes
    assert quick.n_episodes <= 30
    assert len({c.name for c in full.campaigns}) == len(full.campaigns)
    assert len({c.config.campaign_id for c in full.campaigns}) == len(full.campaigns)


@pytest.mark.parametrize("name", list(SWEEPS))
def test_each_sweep_sets_a_real_episode_setting(name: str) -> None:
    sweep = SWEEPS[name]
    fields = {f.name for f in dataclasses.fields(EpisodeConfig)}
    assert sweep.setting in fields
    st = make_study(name, perception="oracle")
    values = [c.config.episode[sweep.setting] for c in st.campaigns]
    assert values == list(sweep.values)
    for c in st.campaigns:  # each builds a valid episode configuration
        EpisodeConfig(**c.config.episode_config("plane"))
    assert [c.x for c in st.campaigns] == pytest.approx([v * sweep.scale for v in sweep.values])


def test_aim_offsets_move_the_aim_from_the_nominal_centre() -> None:
    centre = Workspace(CatchFrame.from_kneel_keyframe()).nominal_center_C
    st = make_study("aim-offset")
    for c in st.campaigns:
        aim = np.array([float(v) for v in c.config.aim.split(",")])
        axis = 1 if c.series == "lateral (y)" else 2
        expected = centre.copy()
        expected[axis] += c.x / 100.0
        assert aim == pytest.approx(expected, abs=1e-4)


def test_throws_override_and_base_episode_settings_reach_every_campaign() -> None:
    st = make_study("sweep-noise", throws=3, episode={"t_thresh_s": 0.1})
    assert all(c.config.throws == 3 for c in st.campaigns)
    assert all(c.config.episode["t_thresh_s"] == 0.1 for c in st.campaigns)


def test_episode_settings_nests_dotted_paths_without_touching_the_base() -> None:
    base = {"a": {"b": 1}}
    assert episode_settings("a.c", 2, base) == {"a": {"b": 1, "c": 2}}
    assert base == {"a": {"b": 1}}
    assert episode_settings("x", 3) == {"x": 3}
    with pytest.raises(ConfigError, match="crosses the value"):
        episode_settings("a.b.c", 1, base)


def test_an_unknown_study_names_the_valid_ones() -> None:
    with pytest.raises(ConfigError, match="unknown study 'tableI'; choose from table1, low"):
        make_study("tableI")
