"""quadcatch/CatchStrategy-v0: one-step episodes whose action is the closing strategy."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
import pytest

import quadcatch.envs as qe
from quadcatch.envs.strategy_env import OBJECT_NAMES, STRATEGY_NAMES
from quadcatch.errors import ConfigError
from quadcatch.experiments.strategy_search import SPACE


def test_spaces_are_the_search_space() -> None:
    env = gymnasium.make("quadcatch/CatchStrategy-v0", objects=("A", "B", "C"))
    assert STRATEGY_NAMES == tuple(p.name for p in SPACE)
    assert np.array_equal(env.action_space.low, [p.low for p in SPACE])
    assert np.array_equal(env.action_space.high, [p.high for p in SPACE])
    assert env.action_space.contains(qe.CatchStrategyEnv.shipped_action())
    drawn = set()
    for s in range(12):
        obs, info = env.reset(seed=s)
        assert obs.sum() == 1.0 and OBJECT_NAMES[int(np.argmax(obs))] == info["object"]
        drawn.add(info["object"])
    assert drawn == {"A", "B", "C"}
    with pytest.raises(ConfigError, match="objects"):
        qe.CatchStrategyEnv(objects=("Z",))


@pytest.mark.filterwarnings("ignore:.*Box.*:UserWarning")  # the parameters in physical units
def test_check_env() -> None:
    from gymnasium.utils.env_checker import check_env

    # check_env steps random strategies on whole throws; cut them short (the API is the test)
    check_env(qe.CatchStrategyEnv(max_time_s=0.5), skip_render_check=True)


def test_shipped_strategy_gives_the_campaign_result(
    catch_campaign_results: dict[int, dict[str, Any]],
) -> None:
    env = gymnasium.make("quadcatch/CatchStrategy-v0", object_name="B")
    seed = next(s for s, r in catch_campaign_results.items() if r["success"])
    env.reset(seed=seed)
    _, reward, terminated, truncated, info = env.step(qe.CatchStrategyEnv.shipped_action())
    assert terminated and not truncated and reward == 1.0
    assert info["result"] == catch_campaign_results[seed]


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_a_non_finite_strategy_is_refused_with_its_index(bad: float) -> None:
    from quadcatch.errors import InvalidAction

    env = qe.CatchStrategyEnv()
    env.reset(seed=1)
    a = qe.CatchStrategyEnv.shipped_action()
    a[6] = bad
    with pytest.raises(InvalidAction, match=rf"action\[6\] \({STRATEGY_NAMES[6]}\) is {bad}"):
        env.step(a)
