"""The aim of a throw in the catch frame C: a preset or an explicit point near the robot.

The presets resolve against the robot's workspace where a throw is planned
(:func:`quadcatch.sim.thrower.plan.aim_point`); :func:`check_aim` checks an aim where it enters —
a campaign's configuration, an episode's, the command line — before anything is made, with a
point typed in millimetres named as such.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from quadcatch.config import require, require_point_near
from quadcatch.conventions import AIM_DISTANCE_MAX_M, AIM_PRESETS


def check_aim_near(p_C_m: Iterable[float], *, name: str = "aim") -> None:
    """An explicit aim point in C [m] lies within
    :data:`~quadcatch.conventions.AIM_DISTANCE_MAX_M` of C's origin (mm typed for m named)."""
    require_point_near(name, p_C_m, AIM_DISTANCE_MAX_M, "the front feet reach ≈ 0.2 m")


def check_aim(aim: str, *, name: str = "aim") -> list[float] | None:
    """An aim: a preset of :data:`~quadcatch.conventions.AIM_PRESETS` or ``x,y,z`` in C [m] —
    three finite numbers within :data:`~quadcatch.conventions.AIM_DISTANCE_MAX_M` of C's origin.

    Returns:
        ``None`` for a preset, the parsed ``[x, y, z]`` for an explicit point.

    Raises:
        ConfigError: an unknown preset, a malformed point, or one too far (mm typed for m named).
    """
    require(isinstance(aim, str), f"{name} must be a preset or 'x,y,z', got {aim!r}")
    if aim in AIM_PRESETS:
        return None
    parts = aim.split(",")
    try:
        v = [float(x) for x in parts]
    except ValueError:
        v = []
    require(
        len(v) == 3 and all(math.isfinite(x) for x in v),
        f"unknown {name} {aim!r}; choose from {', '.join(AIM_PRESETS)} or give an explicit point "
        "in the catch frame C as x,y,z in metres",
    )
    check_aim_near(v, name=name)
    return v
