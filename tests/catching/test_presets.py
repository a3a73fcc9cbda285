"""The controller presets (catching/presets.py): ``paper`` is the paper's law, ``catch`` the
strategy search's versioned record, ``width`` the default, a user's preset by import path; and
the named closing thresholds (catching/settings.py's parser, checked at the command line)."""

from __future__ import annotations

import pytest

from quadcatch.catching.controller_config import CatchControllerConfig
from quadcatch.catching.presets import controller_config, is_controller
from quadcatch.catching.settings import T_THRESH_PRESETS, parse_t_thresh
from quadcatch.conventions import T_THRESH_PAPER_S
from quadcatch.errors import ConfigError


def test_t_thresh_presets_and_numbers():
    assert parse_t_thresh("published") == 0.15
    with pytest.raises(ConfigError, match="ambiguous.*published.*--controller paper"):
        parse_t_thresh("paper")
    assert parse_t_thresh("tuned") == T_THRESH_PRESETS["tuned"]
    assert parse_t_thresh("0.1") == 0.1
    assert parse_t_thresh(0.09) == 0.09
    with pytest.raises(ConfigError, match="published"):
        parse_t_thresh("soon")
    with pytest.raises(ConfigError):
        parse_t_thresh(-0.1)


def test_paper_preset_is_the_default_config():
    assert controller_config("paper") == CatchControllerConfig()
    assert controller_config("Paper", t_thresh_s=0.12).t_thresh_s == 0.12
    with pytest.raises(ConfigError, match="paper"):
        controller_config("gentle-hands")


def test_the_catch_preset_is_the_searched_record(tmp_path):
    import json

    from quadcatch.catching.presets import (
        CATCH_STRATEGY_PATH,
        CONTROLLER_PRESETS,
        DEFAULT_CONTROLLER,
        _catch_preset,
    )
    from quadcatch.errors import ArtifactError

    record = json.loads(CATCH_STRATEGY_PATH.read_text())
    cfg = controller_config("catch")
    # the default is `catch` closing on the measured width: the searched settings underneath
    assert DEFAULT_CONTROLLER == "width"
    width = controller_config(DEFAULT_CONTROLLER)
    assert width.open_margin_m == 0.02 and width.contact_lead_s == 0.0
    assert width == controller_config(
        "catch", open_margin_m=0.02, contact_lead_s=0.0, approach_deadline_s=0.06
    )  # fmt: skip
    assert cfg.kp_n_m == record["overrides"]["kp_n_m"]
    assert cfg.kp_closed_n_m == tuple(record["overrides"]["kp_closed_n_m"])
    assert cfg.gravity_compensation and cfg.approach_speed_m_s == 1.0
    # the record says where it came from: the chosen trial is one of the validated candidates
    chosen = record["chosen"]["trial"]
    assert chosen in [c["trial"] for c in record["validation"]["candidates"]]
    assert set(record["validation"]["objects"]) <= {"A", "B", "C"}
    assert CONTROLLER_PRESETS["catch"]["t_thresh_s"] == record["overrides"]["t_thresh_s"]
    bad = tmp_path / "broken.json"
    bad.write_text("{not json")
    with pytest.raises(ArtifactError, match="tune strategy"):
        _catch_preset(bad)


def test_the_published_threshold_is_the_papers():
    assert T_THRESH_PRESETS["published"] == T_THRESH_PAPER_S == 0.15


def test_a_users_preset_by_import_path():
    cfg = controller_config("quadcatch.catching.controller:CatchControllerConfig", kp_n_m=500.0)
    assert cfg == CatchControllerConfig(kp_n_m=500.0)
    assert is_controller("width") and is_controller("pkg.module:make") and not is_controller("x")
    with pytest.raises(ConfigError, match="unknown key"):  # a mapping, but not of its fields
        controller_config("quadcatch.catching.presets:catch_strategy_record")
    with pytest.raises(ConfigError, match="must return a CatchControllerConfig"):
        controller_config("fractions:Fraction")
