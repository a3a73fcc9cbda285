"""The catching settings (catching/settings.py): the closing threshold's three forms parsed once,
the controller's config made exactly as the preset with its overrides and the threshold, the
pipeline's config with the trigger's settings, a round trip through JSON, and the episode
config's flat names mapped onto them."""

from __future__ import annotations

import dataclasses
import json

import pytest
from hypothesis import given
from hypothesis import strategies as st

from quadcatch.catching.presets import CONTROLLER_PRESETS, DEFAULT_CONTROLLER, controller_config
from quadcatch.catching.settings import T_THRESH_PRESETS, CatchSettings, parse_t_thresh
from quadcatch.conventions import T_THRESH_PAPER_S
from quadcatch.errors import ConfigError
from quadcatch.sim.episode_config import CATCH_FIELDS, EpisodeConfig


def test_the_threshold_forms():
    assert CatchSettings(t_thresh_s="published").t_thresh_s == T_THRESH_PAPER_S == 0.15
    assert CatchSettings(t_thresh_s="tuned").t_thresh_s == T_THRESH_PRESETS["tuned"]
    assert CatchSettings(t_thresh_s=" 0.05 ").t_thresh_s == 0.05
    assert CatchSettings(t_thresh_s=0.05).t_thresh_s == 0.05
    # None: the preset's own (each preset carries the threshold tuned for it)
    for name in CONTROLLER_PRESETS:
        s = CatchSettings(controller=name)
        assert s.t_thresh_s is None
        assert s.t_thresh_value_s == controller_config(name).t_thresh_s
    assert T_THRESH_PRESETS["tuned"] == controller_config(DEFAULT_CONTROLLER).t_thresh_s


@pytest.mark.parametrize(
    ("value", "match"),
    [("paper", "ambiguous"), ("soon", "number of seconds"), (-0.1, "> 0"), (50.0, "ms"),
     (True, "number of seconds"), (float("nan"), "> 0")],
)  # fmt: skip
def test_bad_thresholds_name_what_was_wrong(value, match):
    with pytest.raises(ConfigError, match=match):
        CatchSettings(t_thresh_s=value)
    with pytest.raises(ConfigError, match=match):
        parse_t_thresh(value)


@given(
    name=st.sampled_from(sorted(CONTROLLER_PRESETS)),
    t=st.one_of(st.none(), st.floats(0.001, 1.0)),
    lead=st.one_of(st.none(), st.floats(-0.02, 0.02)),
)
def test_the_controller_config_is_the_preset_with_overrides_and_threshold(name, t, lead):
    """Exactly what the episode built before the settings existed: the preset, the threshold in
    effect, the overrides on top (so campaign ids and records stay the same)."""
    over = {} if lead is None else {"contact_lead_s": lead}
    s = CatchSettings(controller=name, t_thresh_s=t, controller_overrides=over)
    t_eff = controller_config(name).t_thresh_s if t is None else t
    assert s.controller_config == controller_config(name, **{"t_thresh_s": t_eff, **over})
    assert s.controller_config is s.controller_config  # made once


def test_an_override_of_the_threshold_wins():
    s = CatchSettings(t_thresh_s=0.05, controller_overrides={"t_thresh_s": 0.07})
    assert s.t_thresh_value_s == 0.07


def test_the_pipeline_config_carries_the_trigger_and_the_plane():
    s = CatchSettings(method="plane", predictor="ols", processing_time_s=0.01,
                      throw_start_confirm_pairs=2, x_offset_m=0.3,
                      arrival_offset_s=0.002)  # fmt: skip
    p = s.pipeline
    assert (p.method, p.predictor, p.processing_time_s) == ("plane", "ols", 0.01)
    assert (p.throw_start_confirm_pairs, p.x_offset_m, p.arrival_offset_s) == (2, 0.3, 0.002)
    with pytest.raises(ConfigError, match="unknown catch method"):
        CatchSettings(method="nearest")
    with pytest.raises(ConfigError, match="unknown controller"):
        CatchSettings(controller="grab")
    with pytest.raises(ConfigError, match="controller_overrides"):
        CatchSettings(controller_overrides=[1, 2])  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="kp_n_m"):
        CatchSettings(controller_overrides={"kp_n_m": -1.0})


def test_a_json_round_trip_gives_the_same_settings():
    s = CatchSettings(method="plane", controller="catch", t_thresh_s="published",
                      controller_overrides={"kp_closed_n_m": (900.0, 1500.0, 900.0)})  # fmt: skip
    back = CatchSettings.from_mapping(json.loads(json.dumps(s.to_dict())))
    assert back == s and back.controller_config == s.controller_config
    with pytest.raises(ConfigError, match="catch.methods"):
        CatchSettings.from_mapping({"methods": "plane"})


def test_the_episode_config_maps_its_flat_names_onto_the_settings():
    fields = {f.name for f in dataclasses.fields(CatchSettings)}
    assert set(CATCH_FIELDS) <= fields
    assert set(CATCH_FIELDS) <= {f.name for f in dataclasses.fields(EpisodeConfig)}
    cfg = EpisodeConfig(method="plane", controller="paper", t_thresh_s="published",
                        controller_overrides={"contact_lead_s": 0.001})  # fmt: skip
    assert cfg.catch_settings == CatchSettings(
        method="plane", controller="paper", t_thresh_s=0.15,
        controller_overrides={"contact_lead_s": 0.001},
    )  # fmt: skip
    assert cfg.t_thresh_s == 0.15  # stored parsed: the same campaign id as 0.15 typed
    assert cfg.controller_cfg() is cfg.controller_cfg()  # made once, not once a call
    assert cfg.pipeline_config() == cfg.catch_settings.pipeline
    assert EpisodeConfig.from_mapping({"t_thresh_s": "published"}) == EpisodeConfig(t_thresh_s=0.15)
