"""Argument types that check numbers where they are parsed, and the shared ``--force`` option.

Each factory returns an ``argparse`` ``type=`` callable; a bad value raises
:class:`argparse.ArgumentTypeError`, which argparse reports as ``argument --flag: …`` with exit
status 2 before any work starts. Bounds are physical or practical limits, stated in the message.
"""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from quadcatch.config import milli_hint
from quadcatch.errors import InputError
from quadcatch.fileio import check_input_dir, check_input_file, check_output_file

#: the most worker processes or threads a command accepts: a sane multiple of this machine's cores
MAX_THREADS = 4 * (os.cpu_count() or 1)
#: the largest seed (numpy's SeedSequence takes any non-negative int; we keep them in 64 bits)
MAX_SEED = 2**63 - 1


def _fmt(v: float) -> str:
    return f"{v:g}"


def real(
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    unit: str = "",
) -> Callable[[str], float]:
    """A finite float in [lo, hi] (``lo_open``: (lo, hi]); in ``unit`` s or m, a value whose
    thousandth fits is named as the likely unit mistake ("did you mean 0.021 s (21 ms)?")."""
    u = f" {unit}" if unit else ""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if lo is not None and (v <= lo if lo_open else v < lo):
            rel = ">" if lo_open else "≥"
            raise argparse.ArgumentTypeError(f"must be {rel} {_fmt(lo)}{u}, got {text}")
        if hi is not None and v > hi:
            raise argparse.ArgumentTypeError(
                f"must be ≤ {_fmt(hi)}{u}, got {text}{u}" + milli_hint(v, lo, hi, unit)
            )
        return v

    parse.__name__ = "number"
    return parse


def integer(lo: int = 0, hi: int | None = None, *, what: str = "") -> Callable[[str], int]:
    """An integer in [lo, hi]."""
    extra = f" ({what})" if what else ""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"must be ≥ {lo}{extra}, got {v}")
        if hi is not None and v > hi:
            raise argparse.ArgumentTypeError(f"must be ≤ {hi}{extra}, got {v}")
        return v

    parse.__name__ = "integer"
    return parse


#: a seed: 0 ≤ seed < 2⁶³
seed = integer(0, MAX_SEED)
#: worker processes or threads: 1 … 4 × the cores
workers = integer(1, MAX_THREADS, what=f"4 × this machine's {os.cpu_count() or 1} cores")


def size_wh(max_px: int = 4096, min_px: int = 16) -> Callable[[str], tuple[int, int]]:
    """``WxH`` in pixels, each in [min_px, max_px]."""

    def parse(text: str) -> tuple[int, int]:
        parts = text.lower().replace("×", "x").split("x")
        try:
            w, h = (int(p) for p in parts)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be WIDTHxHEIGHT like 640x480, got {text!r}"
            ) from None
        for name, v in (("width", w), ("height", h)):
            if not min_px <= v <= max_px:
                raise argparse.ArgumentTypeError(
                    f"{name} must be in {min_px}…{max_px} px, got {text!r}"
                )
        return w, h

    parse.__name__ = "size"
    return parse


def add_backend(parser: argparse.ArgumentParser) -> None:
    """``--backend local|ray`` and ``--ray-address``: where the throws run
    (:mod:`quadcatch.experiments.backends`); ``--workers`` stays the local default."""
    from quadcatch.experiments.backends import BACKENDS

    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="local: --workers processes here (default); ray: each throw a Ray task",
    )
    parser.add_argument(
        "--ray-address",
        type=nonempty,
        help="with --backend ray: an existing cluster (auto, HOST:PORT or ray://HOST:PORT); "
        "default: a private Ray instance with --workers CPUs on this machine",
    )


def backend(args: argparse.Namespace) -> Any:
    """The :class:`~quadcatch.experiments.backends.BackendConfig` of ``--backend``,
    ``--workers`` and ``--ray-address``."""
    from quadcatch.experiments.backends import BackendConfig

    return BackendConfig(args.backend, args.workers, args.ray_address)


def names(text: str, option: str, example: str) -> tuple[str, ...]:
    """A comma-separated list of at least one name (which ones a command allows, it checks)."""
    out = tuple(o.strip() for o in text.split(",") if o.strip())
    if not out:
        raise InputError(f"{option} {text!r}: give at least one, e.g. {example}")
    return out


def objects(text: str, option: str = "--objects") -> tuple[str, ...]:
    """``--objects A,B,C``: at least one name."""
    return names(text, option, "A,B,C")


def nonempty(text: str) -> str:
    """A text argument (``type=``) that must not be empty or blank."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty")
    return text.strip()


def ipv4(text: str) -> str:
    """An IPv4 address argument (``type=``), normalised."""
    import ipaddress

    try:
        return str(ipaddress.IPv4Address(text))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be an IPv4 address like 192.168.123.10, got {text!r}"
        ) from None


#: the Go1's low-level address on its own network (Unitree's documented default)
GO1_IP = "192.168.123.10"


def add_go1_link(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    *,
    ip_help: str,
    ip_default: str | None = GO1_IP,
) -> None:
    """The Go1 link's options (``--go1-ip``, ``--go1-port``, ``--go1-local-port``,
    ``--power-protect``), declared once for every command that talks to a Go1."""
    parser.add_argument("--go1-ip", type=ipv4, default=ip_default, help=ip_help)
    parser.add_argument(
        "--go1-port", type=integer(1, 65535), default=8007, help="its UDP port (8007)"
    )
    parser.add_argument(
        "--go1-local-port",
        type=integer(0, 65535),
        default=8080,
        help="our UDP port (8080, the SDK's; 0: any free port)",
    )
    parser.add_argument(
        "--power-protect",
        type=integer(1, 10),
        default=1,
        help="SDK PowerProtect level 1 … 10 (1, the most conservative; a refused command is "
        "not applied)",
    )


def go1_config(args: argparse.Namespace, **extra: Any) -> Any:
    """The :class:`~quadcatch.hardware.go1_lowlevel.Go1Config` of :func:`add_go1_link`'s options
    (``extra``: its other fields)."""
    from quadcatch.hardware.go1_lowlevel import Go1Config

    return Go1Config(
        robot_ip=args.go1_ip,
        robot_port=args.go1_port,
        local_port=args.go1_local_port,
        power_protect_level=args.power_protect,
        **extra,
    )


def add_actuator(parser: argparse.ArgumentParser, *, what: str = "actuator") -> None:
    """``--delay-ms`` / ``--lag-ms``: the simulated actuator's command delay and torque lag
    (the modelled 2 ms and 3 ms when not given; :mod:`quadcatch.sim.actuator`)."""
    ms = real(0.0, 200.0, unit="ms")
    parser.add_argument(
        "--delay-ms", type=ms, default=None, help=f"{what} command delay [ms] (2; ≤ 200)"
    )
    parser.add_argument(
        "--lag-ms", type=ms, default=None, help=f"{what} torque lag τ [ms] (3; ≤ 200)"
    )


def actuator_config(args: argparse.Namespace) -> Any:
    """The :class:`~quadcatch.sim.actuator.ActuatorConfig` of :func:`add_actuator`'s options."""
    import dataclasses

    from quadcatch.sim.actuator import ActuatorConfig

    act = ActuatorConfig()
    if args.delay_ms is not None:
        act = dataclasses.replace(act, delay_s=args.delay_ms / 1000.0)
    if args.lag_ms is not None:
        act = dataclasses.replace(act, lag_tau_s=args.lag_ms / 1000.0)
    return act


def add_force(parser: argparse.ArgumentParser) -> None:
    """``--force``: replace existing output files (never done without it)."""
    parser.add_argument(
        "--force", action="store_true", help="replace existing output files or folders"
    )


#: formats by kind of output file
VIDEO = (".mp4",)
PLOT = (".png", ".pdf", ".svg")
PNG = (".png",)
CSV = (".csv",)
JSON = (".json",)
LOG = (".jsonl",)
NPZ = (".npz",)
RRD = (".rrd",)


def add_rerun(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--rerun FILE.rrd``: write a Rerun recording (the optional extra ``viz``)."""
    parser.add_argument(
        "--rerun",
        type=path,
        default=None,
        metavar="FILE.rrd",
        help="write a Rerun recording (open it with `rerun FILE.rrd`; needs pip install "
        '"quadcatch[viz]")',
    )


def rerun_file(args: argparse.Namespace) -> Path | None:
    """``--rerun``'s file checked before any work (format, folder, ``--force``), and the Rerun
    SDK's presence (:class:`~quadcatch.errors.ConfigError` naming the extra to install)."""
    rrd = output_file(args, "rerun", RRD)
    if rrd is not None:
        from quadcatch.catching.recording import import_rerun

        import_rerun()
    return rrd


def output_file(args: argparse.Namespace, dest: str, suffixes: tuple[str, ...]) -> Path | None:
    """Check the output file of option ``--dest`` (``args.<dest>``; None = not asked for)
    before any work; ``args.force`` (if the command has ``--force``) allows replacing it."""
    value = getattr(args, dest)
    if value is None:
        return None
    option = "--" + dest.replace("_", "-")
    if str(value) == "":
        raise InputError(f"{option}: an empty path; give a file name")
    return check_output_file(
        value, option=option, suffixes=suffixes, force=bool(getattr(args, "force", False))
    )


def input_file(
    value: str | os.PathLike[str] | None, *, option: str, what: str, hint: str = ""
) -> Path | None:
    """An existing, readable regular file given to ``option`` (None passes): links followed;
    folders, FIFOs, devices and names too long refused (:func:`~quadcatch.fileio.
    check_input_file`)."""
    if value is None:
        return None
    return check_input_file(value, option=option, what=what, hint=hint)


def input_dir(value: str | os.PathLike[str] | None, *, option: str, what: str) -> Path | None:
    """An existing, readable folder given to ``option`` (None passes)."""
    if value is None:
        return None
    return check_input_dir(value, option=option, what=what)


def path(text: str) -> Path:
    """A path argument (``type=``): an empty string is refused, not read as ``.``."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty path; give a file or folder name")
    return Path(text)
