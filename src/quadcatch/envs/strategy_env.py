"""``quadcatch/CatchStrategy-v0``: the closing strategy's parameters, chosen once per throw.

A one-step episode: ``reset(seed=…)`` picks the throw (and, with several ``objects``, which
object is thrown — the observation says which); the action is a point of the strategy search's
space (:data:`quadcatch.experiments.strategy_search.SPACE`: the open and closed gains, the
closing threshold, the opening, the closed feet's height offset, in their physical units), set
on top of the ``squeeze`` preset exactly as the search does
(:func:`~quadcatch.experiments.strategy_search.overrides`); the step runs the whole throw with the
shipped controller so configured (:func:`~quadcatch.sim.episode.run_episode`) and ends. The
shipped ``catch`` preset is the point :meth:`CatchStrategyEnv.shipped_action` — through this
environment it gives the campaign's outcome of the same seed with ``controller="catch"``. The
default ``width`` preset adds the measured width's opening and close to that point, which this
space does not include.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from quadcatch.catching.presets import CATCH_STRATEGY_PATH
from quadcatch.config import require
from quadcatch.conventions import OBJECTS
from quadcatch.envs._common import (
    check_shaping,
    checked_action,
    episode_config,
    result_info,
    terminal_reward,
    throw_seed,
)
from quadcatch.experiments.strategy_search import SPACE, overrides
from quadcatch.sim.episode import EpisodeConfig, run_episode
from quadcatch.sim.episode_result import EpisodeResult

#: The action's entries: the strategy search's parameter names, in :data:`SPACE` order.
STRATEGY_NAMES: tuple[str, ...] = tuple(p.name for p in SPACE)
#: The observation: a one-hot of the thrown object, in this order.
OBJECT_NAMES: tuple[str, ...] = tuple(sorted(OBJECTS))


class CatchStrategyEnv(gymnasium.Env[np.ndarray, np.ndarray]):
    """One throw per episode, one step: the action sets the closing strategy (module docstring).

    Args:
        config: the episode's settings (an :class:`EpisodeConfig` or a mapping of its fields);
            its ``controller`` is replaced by ``squeeze`` + the action's overrides.
        objects: the objects a throw draws from (uniformly, from the reset's generator);
            ``None`` = the episode's ``object_name`` alone.
        shaping: weight of the held fraction in the reward (0 = the success alone).
        render_mode: only ``None``.
        **fields: :class:`EpisodeConfig` fields on top of ``config``.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 - gymnasium's own type

    def __init__(
        self,
        config: EpisodeConfig | Mapping[str, Any] | None = None,
        *,
        objects: Sequence[str] | None = None,
        shaping: float = 0.0,
        render_mode: str | None = None,
        **fields: Any,
    ) -> None:
        require(render_mode is None, f"render_mode must be None, got {render_mode!r}")
        self.episode_config = episode_config(config, **fields)
        names = tuple(objects) if objects is not None else (self.episode_config.object_name,)
        require(
            len(names) > 0 and all(n in OBJECTS for n in names),
            f"objects must be among {', '.join(OBJECT_NAMES)}, got {objects!r}",
        )
        self.objects = names
        self.shaping = check_shaping(shaping)
        self.render_mode = render_mode
        self.observation_space = spaces.Box(0.0, 1.0, shape=(len(OBJECT_NAMES),), dtype=np.float64)
        self._box = spaces.Box(
            low=np.array([p.low for p in SPACE]),
            high=np.array([p.high for p in SPACE]),
            dtype=np.float64,
        )
        self.action_space = self._box
        self._object: str | None = None
        self.throw_seed: int | None = None
        self.result: EpisodeResult | None = None

    @staticmethod
    def shipped_action() -> np.ndarray:
        """The shipped ``catch`` preset as an action (its record's chosen parameters)."""
        record = json.loads(CATCH_STRATEGY_PATH.read_text(encoding="utf-8"))
        params = record["chosen"]["params"]
        return np.array([float(params[n]) for n in STRATEGY_NAMES])

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Pick the throw: ``seed`` is its seed (as for ``run_episode``; without one, drawn),
        then the object (with several ``objects``)."""
        super().reset(seed=seed)
        self.throw_seed = throw_seed(seed, self.np_random)
        i = int(self.np_random.integers(len(self.objects))) if len(self.objects) > 1 else 0
        self._object = self.objects[i]
        self.result = None
        return self._observe(), {"throw_seed": self.throw_seed, "object": self._object}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._object is None or self.throw_seed is None:
            raise RuntimeError("CatchStrategyEnv.step before reset")
        if self.result is not None:
            raise RuntimeError("CatchStrategyEnv.step after the episode ended; call reset")
        a = checked_action(action, self._box, STRATEGY_NAMES)
        params = {name: float(v) for name, v in zip(STRATEGY_NAMES, a, strict=True)}
        cfg = episode_config(
            self.episode_config,
            object_name=self._object,
            controller="squeeze",
            t_thresh_s=params["t_thresh"],  # the threshold the result reports
            controller_overrides=overrides(params),
        )
        self.result = result = run_episode(cfg, self.throw_seed)
        info = {**result_info(result), "params": params}
        return self._observe(), terminal_reward(result, self.shaping), True, False, info

    def _observe(self) -> np.ndarray:
        obs = np.zeros(len(OBJECT_NAMES))
        if self._object is not None:
            obs[OBJECT_NAMES.index(self._object)] = 1.0
        return obs
