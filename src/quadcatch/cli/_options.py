"""The command line's options, each declared once: :data:`OPTIONS`.

An option used by more than one command is declared here — its flag, its type or action, its
choices, a default help — and a command adds it by name: :func:`add_episode_options` for the
episode's settings (``--method``, ``--controller``, ``--t-thresh``, …; a command may change a
default), :func:`add_option` for one option with the command's own help (``--json``, ``--seed``,
``--workers``, …). A command states *what* an option means for it (its help, its default, whether
it is required), never *how* it is parsed. :func:`episode_settings` turns the parsed episode
options into :class:`~quadcatch.sim.episode_config.EpisodeConfig` (or
:class:`~quadcatch.catching.settings.CatchSettings`) keyword arguments, leaving out what was not
given (so the settings' own defaults apply).

Options that only one command has are declared in that command's module.
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Callable, Iterator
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
from quadcatch.errors import ConfigError, InputError
from quadcatch.experiments.campaign import MAX_THROWS

#: the help text of ``--throw-style`` (campaign, reproduce and sim throw declare it with their own
#: help or default: there it sets every campaign's, every study's, or the one throw's style)
THROW_STYLE_HELP = (
    "how the box leaves the hand: lab (aligned, ±10°, ≈ 0.5 rev/s backspin), casual (±30°, "
    f"livelier spin) or tumbling (random orientation, 2 rev/s about a random axis); default "
    f"{DEFAULT_THROW_STYLE}"
)


@dataclass(frozen=True)
class Option:
    """One shared option: its flag, the settings field it sets (``None``: not a setting), how to
    read it."""

    flag: str
    field: str | None
    default: Any
    help: str
    type: Callable[[str], Any] | None = None
    choices: tuple[str, ...] | None = None
    convert: Callable[[Any], Any] | None = None  # parsed value → the field's value
    dest: str | None = None  # the parsed attribute; default: the flag's name
    action: str | None = None  # e.g. "store_true" (then no type)
    metavar: str | None = None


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
               "controller's own)"),  # parsed once, by CatchSettings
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
        # the options every command of a kind has, not episode settings
        Option("--json", None, False, "print one JSON object on stdout", action="store_true"),
        Option("--seed", None, 0, "the seed", type=_args.seed),
        Option("--workers", None, 1, "parallel processes (default %(default)s)",
               type=_args.workers),
        Option("--threads", None, 2, "CPU threads (default %(default)s)", type=_args.workers),
        Option("--no-progress", None, False, "no progress bar on stderr", action="store_true"),
        Option("--log", None, None, "write the episode log (JSON lines)", type=_args.path),
        Option("--objects", None, "A,B,C", "comma-separated objects (default %(default)s)"),
        Option("--methods", None, None, "comma-separated catch methods"),
        Option("--data", None, None, "the dataset's data.yaml"),
        Option("--model", None, None, "the detector model"),
        Option("--throws", None, None, "throws per method", type=_args.integer(1, MAX_THROWS)),
        Option("--video", None, None, "write an MP4 here", type=_args.path, metavar="FILE"),
        Option("--plot", None, None, "write a plot here (PNG/PDF/SVG)", type=_args.path,
               metavar="FILE"),
    )
}  # fmt: skip


def _dest(flag: str) -> str:
    return OPTIONS[flag].dest or flag.lstrip("-").replace("-", "_")


Parser = argparse.ArgumentParser | argparse._ArgumentGroup

#: what a command may say of a shared option: what it means for it, not how it is parsed
_COMMAND_SAYS = frozenset({"help", "default", "required", "metavar", "dest"})


def add_option(parser: Parser, flag: str, **says: Any) -> None:
    """Add the shared option ``flag`` to ``parser``, with the command's own ``help``, ``default``,
    ``required``, ``metavar`` or ``dest``; its type, action and choices are the table's.

    Raises:
        TypeError: anything else (a command that parses an option its own way declares its own
            option, under its own flag).
    """
    wrong = sorted(set(says) - _COMMAND_SAYS)
    if wrong:
        raise TypeError(f"{flag}: a command may set {sorted(_COMMAND_SAYS)}, not {wrong}")
    o = OPTIONS[flag]
    kw: dict[str, Any] = {"dest": _dest(flag), "help": o.help, "default": o.default}
    if o.action is not None:
        kw["action"] = o.action
    if o.type is not None:
        kw["type"] = o.type
    if o.choices is not None:
        kw["choices"] = o.choices
    if o.metavar is not None:
        kw["metavar"] = o.metavar
    kw.update(says)
    if "required" in says and "default" not in says:
        kw.pop("default")
    parser.add_argument(flag, **kw)


def add_episode_options(parser: Parser, *flags: str, **defaults: Any) -> None:
    """Add the shared options ``flags`` (e.g. ``"--method"``) to ``parser``; ``defaults`` change
    a default by destination name (``object_name="D"``, ``method="min-distance"``)."""
    for flag in flags:
        dest = _dest(flag)
        add_option(parser, flag, **({"default": defaults.pop(dest)} if dest in defaults else {}))
    if defaults:
        raise TypeError(f"defaults for options not added: {sorted(defaults)}")


@contextlib.contextmanager
def flags_named() -> Iterator[None]:
    """Around the making of the settings from the options: a :class:`ConfigError` about a field
    an option sets (``t_thresh_s must be ≤ 1 s …``) names the option, as argparse would
    (``argument --t-thresh: t_thresh_s must be ≤ 1 s …``). The value itself goes down as typed;
    only a refusal comes back up."""
    try:
        yield
    except ConfigError as exc:
        msg = str(exc)
        for o in OPTIONS.values():
            if o.field is not None and msg.startswith(
                (o.field + " ", o.field.removesuffix("_s") + " ")
            ):
                raise InputError(f"argument {o.flag}: {msg}") from None
        raise


def episode_settings(args: argparse.Namespace, *flags: str) -> dict[str, Any]:
    """EpisodeConfig keyword arguments from the parsed ``flags`` that have a value."""
    out: dict[str, Any] = {}
    for flag in flags:
        o = OPTIONS[flag]
        if o.field is None:
            raise TypeError(f"{flag} is not an episode setting")
        value = getattr(args, _dest(flag))
        if value is None:
            continue
        out[o.field] = o.convert(value) if o.convert is not None else value
    return out
