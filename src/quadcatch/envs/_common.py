"""What the two environments share: their episode settings, the throw's seed, the action's
check, the reward."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from quadcatch.config import require, to_dict
from quadcatch.errors import InvalidAction
from quadcatch.sim.episode import EpisodeConfig
from quadcatch.sim.episode_result import EpisodeResult

#: The largest throw seed :func:`throw_seed` draws when ``reset`` is given none (campaign
#: throw seeds are below 2³²).
_SEED_HIGH = 2**32 - 1


def episode_config(
    config: EpisodeConfig | Mapping[str, Any] | None, **fields: Any
) -> EpisodeConfig:
    """The episode's settings: ``config`` (an :class:`EpisodeConfig` or a mapping of its
    fields; ``None`` = the defaults) with ``fields`` on top; unknown names and bad values raise
    :class:`~quadcatch.errors.ConfigError`."""
    if isinstance(config, EpisodeConfig):
        base: dict[str, Any] = to_dict(config)
    else:
        base = dict(config or {})
    return EpisodeConfig.from_mapping({**base, **fields})


def throw_seed(seed: int | None, rng: np.random.Generator) -> int:
    """The throw's seed for ``reset(seed=…)``: the given seed itself — the same seed
    :func:`~quadcatch.sim.episode.run_episode` (and so a campaign) takes per throw — or, without
    one, the next draw of the environment's generator (seeded by the last seeded reset)."""
    if seed is not None:
        return int(seed)
    return int(rng.integers(0, _SEED_HIGH))


def checked_action(action: Any, box: spaces.Box, names: Sequence[str]) -> np.ndarray:
    """``action`` as a float64 array in ``box``: the wrong shape, or a NaN or ±inf entry, is
    refused (:class:`~quadcatch.errors.InvalidAction`, the entry's index and name given); finite
    values outside the box are clipped into it, as the space says."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape != box.shape:
        raise InvalidAction(f"the action must have shape {box.shape}, got {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        i = int(bad[0])
        raise InvalidAction(
            f"action[{i}] ({names[i]}) is {a[i]}: every entry must be a finite number (the "
            f"space is {box.low[i]:g} … {box.high[i]:g})"
        )
    return np.clip(a, box.low, box.high)


def check_shaping(shaping: float) -> float:
    s = float(shaping)
    require(0.0 <= s <= 1.0, f"shaping must be in [0, 1], got {shaping!r}")
    return s


def terminal_reward(result: EpisodeResult, shaping: float) -> float:
    """1 for a throw caught and held by the campaign's success rule, else 0; plus ``shaping`` ×
    the held fraction of the judged window (``EpisodeResult.held_fraction``, the success rule's
    own number; 0 when the feet never closed), so that a drop scores above a knock-away."""
    held = result.held_fraction or 0.0
    return float(result.success) + shaping * float(held)


def result_info(result: EpisodeResult) -> dict[str, Any]:
    """The terminal step's ``info``: the outcome, its reason and the whole result but its
    wall-clock timings (so that the same seed and actions give the same info; the environment's
    ``result`` attribute keeps them)."""
    d = result.to_dict()
    d.pop("timings", None)
    return {"success": bool(result.success), "reason": result.reason, "result": d}
