"""The episode options every simulating command shares, declared once.

:func:`add_episode_options` adds the named options to a command's parser (a command may change a
default); :func:`episode_settings` turns the parsed values into
:class:`~quadcatch.sim.episode.EpisodeConfig` keyword arguments, leaving out what was not given
(so the episode's own defaults apply).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from quadcatch.catching.presets import CONTROLLER_PRESETS, DEFAULT_CONTROLLER
from quadcatch.cli import _args
from quadcatch.conventions import (
    DEFAULT_THROW_STYLE,
    EPISODE_STARTS,
    PERCEPTION_MODES,
    THROW_STYLES,
)

#: the help text of ``--throw-style`` (campaign, reproduce and sim throw declare it with their own
#: help or default: there it sets every campaign's, every study's, or the one throw's style)
THROW_STYLE_HELP = (
    "how the box leaves the hand: lab (aligned, ±10°, ≈ 0.5 rev/s backspin), casual (±30°, "
    f"livelier spin) or tumbling (random orientation, 2 rev/s about a random axis); default "
    f"{DEFAULT_THROW_STYLE}"
)


@dataclass(frozen=True)
class Option:
    """One shared option: its flag, the EpisodeConfig field it sets, how to read it."""

    flag: str
    field: str
    default: Any
    help: str
    type: Callable[[str], Any] | None = None
    choices: tuple[str, ...] | None = None
    convert: Callable[[Any], Any] | None = None  # parsed value → the field's value
    dest: str | None = None  # the parsed attribute; default: the flag's name


def _controller_help() -> str:
    others = ", ".join(k for k in CONTROLLER_PRESETS if k != DEFAULT_CONTROLLER)
    return (
        f"catching controller preset: {DEFAULT_CONTROLLER} (the default), {others}, or a user's "
        "as pkg.module:factory"
    )


OPTIONS: dict[str, Option] = {
    o.flag: o
    for o in (
        Option("--method", "method", "gmm",
               "catch method: plane, min-distance, gmm, or pkg.module:Class (default %(default)s)"),
        Option("--predictor", "predictor", "paper",
               "paper, ols, known-g, weighted, or pkg.module:Class (default %(default)s)"),
        Option("--aim", "aim", "center",
               "center, low, left, right, up, or x,y,z in C [m] (default %(default)s)"),
        Option("--object", "object_name", "B", "object A–D (default %(default)s)",
               dest="object_name"),
        Option("--perception", "perception", "oracle",
               "oracle (no rendering) or yolo (default %(default)s)", choices=PERCEPTION_MODES),
        Option("--controller", "controller", None, _controller_help()),
        Option("--t-thresh", "t_thresh_s", None,
               "closing threshold [s], published (the paper's 0.15 s) or tuned (default: the "
               "controller's own)", type=_args.t_thresh),
        Option("--gmm", "gmm_path", None, "reach GMM JSON (default: the shipped one)",
               type=_args.nonempty),
        Option("--latency", "camera_latency_s", None, "camera latency [s] (0 … 0.5)",
               type=_args.real(0.0, 0.5, unit="s")),
        Option("--processing", "processing_time_s", None, "perception time [s] (0 … 0.5)",
               type=_args.real(0.0, 0.5, unit="s")),
        Option("--contact", "contact", "ensemble",
               "robot–object contact: this seed's draw from the calibrated ranges (ensemble, "
               "the default), their middle (nominal), or the earlier non-physical soft contact "
               "(legacy)", choices=("ensemble", "nominal", "legacy")),
        Option("--start", "start", "kneel",
               "start kneeling, or stand up from four legs first (default %(default)s)",
               choices=EPISODE_STARTS),
        Option("--throw-style", "throw_style", None, THROW_STYLE_HELP,
               choices=tuple(THROW_STYLES)),
    )
}  # fmt: skip


def _dest(flag: str) -> str:
    return OPTIONS[flag].dest or flag.lstrip("-").replace("-", "_")


def add_episode_options(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *flags: str,
    **defaults: Any,
) -> None:
    """Add the shared options ``flags`` (e.g. ``"--method"``) to ``parser``; ``defaults`` change
    a default by destination name (``object_name="D"``, ``method="min-distance"``)."""
    for flag in flags:
        o = OPTIONS[flag]
        dest = _dest(flag)
        kw: dict[str, Any] = {"dest": dest, "help": o.help}
        kw["default"] = defaults.pop(dest, o.default)
        if o.type is not None:
            kw["type"] = o.type
        if o.choices is not None:
            kw["choices"] = o.choices
        parser.add_argument(flag, **kw)
    if defaults:
        raise TypeError(f"defaults for options not added: {sorted(defaults)}")


def episode_settings(args: argparse.Namespace, *flags: str) -> dict[str, Any]:
    """EpisodeConfig keyword arguments from the parsed ``flags`` that have a value."""
    out: dict[str, Any] = {}
    for flag in flags:
        o = OPTIONS[flag]
        value = getattr(args, _dest(flag))
        if value is None:
            continue
        out[o.field] = o.convert(value) if o.convert is not None else value
    return out
