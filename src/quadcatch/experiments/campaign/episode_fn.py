"""The default episode function of a campaign: one MuJoCo episode of
:mod:`quadcatch.sim.episode` per (throw, method), and the validation of its settings."""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any

from quadcatch.errors import QuadcatchError


# --- the default episode function -----------------------------------------------------------
def simulate_episode(config: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """One simulated throw and catch: :func:`quadcatch.sim.episode.run_episode`.

    ``config`` is :meth:`CampaignConfig.episode_config`; its keys are
    :class:`quadcatch.sim.episode.EpisodeConfig` fields (unknown keys are named).
    """

    try:
        episode = importlib.import_module("quadcatch.sim.episode")
    except ImportError as exc:
        raise QuadcatchError(
            f"the simulated episode quadcatch.sim.episode is missing: {exc}"
        ) from exc
    cfg = episode.EpisodeConfig.from_mapping(dict(config))
    result = episode.run_episode(cfg, seed)
    out = result.to_dict() if hasattr(result, "to_dict") else result
    return dict(out)


def validate_sim_config(config: Mapping[str, Any] | Any) -> None:
    """Check one method's episode settings (a mapping, or an
    :class:`~quadcatch.sim.episode_config.EpisodeConfig` already made) before a campaign
    starts: a valid config and, where needed, the reach GMM and the detector model present — so
    a missing part fails at once with its fix, not at throw 1."""
    episode = importlib.import_module("quadcatch.sim.episode")
    cfg = (
        config
        if isinstance(config, episode.EpisodeConfig)
        else episode.EpisodeConfig.from_mapping(dict(config))
    )
    if cfg.method == "gmm":
        from quadcatch.catching.reach_gmm import load_gmm

        load_gmm(cfg.gmm_path)
    if cfg.perception == "yolo":
        from quadcatch.perception.detector import require_shipped_model

        require_shipped_model()
