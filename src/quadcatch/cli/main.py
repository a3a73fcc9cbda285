"""``quadcatch`` — the command-line entry point.

Each module in :mod:`quadcatch.cli` that defines ``register(subparsers)`` adds its command
group; the module's handlers are thin shells over library functions. Errors map to the exit
statuses of :mod:`quadcatch.conventions`: what the user can fix — an
:class:`~quadcatch.errors.InputError`, a missing device (:class:`~quadcatch.errors.HardwareError`),
a full or read-only disk (:class:`~quadcatch.errors.StorageError`) — prints one line and exits 2;
any other :class:`~quadcatch.errors.QuadcatchError` exits 1, and anything else is a bug and keeps
its traceback. Inputs are checked where they enter (the argument types of
:mod:`quadcatch.cli._args`, the output checks of :mod:`quadcatch.fileio`), not by a catch-all.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import sys

# Headless offscreen rendering by default (EGL); must be set before any module imports MuJoCo.
# The interactive viewer (`--viewer`) opens its own GLFW window and is unaffected.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
from collections.abc import Sequence

import quadcatch.cli as cli_pkg
from quadcatch import __version__
from quadcatch.conventions import EXIT_BAD_INPUT, EXIT_INTERNAL
from quadcatch.errors import HardwareError, InputError, QuadcatchError, StorageError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="quadcatch",
        description="A Go1 on its rear legs catches a thrown object with its front feet.",
    )
    parser.add_argument("--version", action="version", version=f"quadcatch {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(cli_pkg.__path__), key=lambda m: m.name):
        if info.name.startswith("_") or info.name == "main":
            continue
        module = importlib.import_module(f"quadcatch.cli.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: a bad argument (its message printed, status 2) or --help
        return int(exc.code) if isinstance(exc.code, int) else EXIT_BAD_INPUT
    try:
        return int(args.func(args) or 0)
    except (InputError, HardwareError, StorageError) as exc:
        print(f"quadcatch {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except QuadcatchError as exc:
        print(f"quadcatch {args.command}: internal error: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    except KeyboardInterrupt:
        print(f"quadcatch {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
