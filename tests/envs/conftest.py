"""The campaign's outcomes of the throws the environment tests replay (computed once)."""

from __future__ import annotations

from typing import Any

import pytest

#: The throws: a campaign on object B, campaign seed 2026, oracle perception, GMM, the default
#: controller (``width``); its first 3 throws include catches and misses.
CAMPAIGN = {
    "methods": ("gmm",),
    "throws": 3,
    "seed": 2026,
    "object_name": "B",
    "perception": "oracle",
}


def _strip(result: dict[str, Any]) -> dict[str, Any]:
    """A result without its wall-clock timings (the only part that differs run to run; the
    environments' ``info`` leaves them out)."""
    return {k: v for k, v in result.items() if k != "timings"}


def _results(**extra: Any) -> dict[int, dict[str, Any]]:
    from quadcatch.experiments.campaign import CampaignConfig, simulate_episode, throw_seeds

    config = CampaignConfig(**CAMPAIGN, **extra)  # type: ignore[arg-type]
    return {
        s: _strip(simulate_episode(config.episode_config("gmm"), s))
        for s in throw_seeds(config.seed, config.throws)
    }


@pytest.fixture(scope="session")
def campaign_results() -> dict[int, dict[str, Any]]:
    """seed → the campaign's episode function's result (``simulate_episode``), for each throw."""
    return _results()


@pytest.fixture(scope="session")
def catch_campaign_results() -> dict[int, dict[str, Any]]:
    """The same throws with the ``catch`` preset (the strategy search's space, without the
    measured width the default ``width`` closes on)."""
    return _results(episode={"controller": "catch"})
