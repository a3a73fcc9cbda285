"""Configuration checks of the stand-up transcription and its cold start (the solve itself runs
in tests/integration/test_standup.py and benchmarks/bench_standup.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from quadcatch.errors import ConfigError, ModelError
from quadcatch.standup.artifact import load_artifact
from quadcatch.standup.optimize import StandupOptConfig, initial_guess, solve_standup
from quadcatch.standup.planar_model import PlanarModel


def test_defaults_follow_the_paper_grid() -> None:
    cfg = StandupOptConfig()
    assert cfg.dt_s == 0.010
    assert cfg.n_intervals == cfg.n_all_feet + cfg.n_rear_feet + cfg.n_knees


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("t_all_feet_s", 0.405, "whole number"),
        ("friction_mu", 0.0, "friction_mu"),
        ("min_normal_force_n", -1.0, "min_normal_force_n"),
        ("torque_fraction", 1.2, "torque_fraction"),
        ("max_iter", 0, "max_iter"),
    ],
)
def test_bad_settings_are_refused(field: str, value: float, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        dataclasses.replace(StandupOptConfig(), **{field: value})


def test_cold_start_goes_from_standing_to_kneeling() -> None:
    model = PlanarModel()
    cfg = StandupOptConfig(foot_sink_m=0.0)
    g = initial_guess(model, cfg)
    np.testing.assert_allclose(g["q"][0], model.home_pose())
    assert g["q"].shape == (cfg.n_intervals + 1, 7)
    assert g["f_front"][cfg.n_all_feet :].sum() == 0


def test_warm_start_with_another_grid_is_refused() -> None:
    traj = load_artifact().trajectory
    cfg = dataclasses.replace(traj.config, t_rear_feet_s=traj.config.t_rear_feet_s + 0.1)
    with pytest.raises(ModelError, match="same t_all_feet_s"):
        solve_standup(cfg, PlanarModel(), warm_start=traj)
