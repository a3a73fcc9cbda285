"""Gymnasium environments of the catch (an optional extra: ``pip install "quadcatch[gym]"``).

Importing this module registers

* ``quadcatch/Catch-v0`` (:class:`~quadcatch.envs.catch_env.CatchEnv`): one seeded throw at the
  kneeling Go1 per episode; each step is one 1 kHz control tick (or ``frame_skip`` of them);
  the observation is what the robot knows at that tick (the latest measurement, the
  prediction's catch point and time, the front feet in C), the action the front feet's targets
  in C and the close command;
* ``quadcatch/CatchStrategy-v0`` (:class:`~quadcatch.envs.strategy_env.CatchStrategyEnv`):
  one-step episodes whose action is the closing strategy's parameters
  (:data:`quadcatch.experiments.strategy_search.SPACE`), chosen once per throw.

Both run the campaign's own episode (:class:`quadcatch.sim.episode.Episode`) and end by its
success rule. ``import quadcatch`` never imports Gymnasium; this module does, and says how to
install it when it is missing. Spaces, units, frames and the reward: docs/envs.md.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError:  # pragma: no cover - exercised by tests/envs with the import blocked
    from quadcatch.errors import InputError

    raise InputError(
        'the Gymnasium environments need gymnasium: pip install "quadcatch[gym]" '
        '(with Stable-Baselines3 for examples/train_sb3.py: pip install "quadcatch[rl]")'
    ) from None

from quadcatch.envs.catch_env import (
    ACTION_NAMES,
    OBS_NAMES,
    CatchEnv,
    ScriptedPolicy,
)
from quadcatch.envs.strategy_env import CatchStrategyEnv

CATCH_ID = "quadcatch/Catch-v0"
STRATEGY_ID = "quadcatch/CatchStrategy-v0"


def register() -> None:
    """Register the two ids with Gymnasium (done on import; idempotent)."""
    if CATCH_ID not in gymnasium.registry:
        gymnasium.register(id=CATCH_ID, entry_point="quadcatch.envs.catch_env:CatchEnv")
    if STRATEGY_ID not in gymnasium.registry:
        gymnasium.register(
            id=STRATEGY_ID, entry_point="quadcatch.envs.strategy_env:CatchStrategyEnv"
        )


register()

__all__ = [
    "ACTION_NAMES",
    "CATCH_ID",
    "OBS_NAMES",
    "STRATEGY_ID",
    "CatchEnv",
    "CatchStrategyEnv",
    "ScriptedPolicy",
    "register",
]
