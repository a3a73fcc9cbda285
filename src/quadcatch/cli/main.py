"""``quadcatch`` — the command-line entry point.

Each module in :mod:`quadcatch.cli` that defines ``register(subparsers)`` adds its command
(or command group) with ``subparsers.add_parser``; its handler is ``handle`` (one command) or
``handle_<subcommand>`` (a group), a thin shell over library functions. An option more than one
command has is declared once, in :mod:`quadcatch.cli._options`. Errors map to the exit
statuses of :mod:`quadcatch.conventions`: what the user can fix — an
:class:`~quadcatch.errors.InputError`, a missing device (:class:`~quadcatch.errors.HardwareError`),
a robot the safety layer refuses or stops (:class:`~quadcatch.errors.SafetyError`: not kneeling,
a limit, the e-stop), a full or read-only disk (:class:`~quadcatch.errors.StorageError`) —
prints one line and exits 2; any other :class:`~quadcatch.errors.QuadcatchError` exits 1, and
anything else is a bug and keeps its traceback. Inputs are checked where they enter (the argument
types of :mod:`quadcatch.cli._args`, the output checks of :mod:`quadcatch.fileio`), not by a
catch-all.

Results go to stdout; everything else — progress, notes, warnings, errors — goes through
:mod:`logging` to stderr. The entry point is the only place that configures logging (library
modules only call ``logging.getLogger(__name__)``): the ``quadcatch`` loggers at INFO, other
packages' at WARNING; ``-q`` keeps only warnings and errors (and turns the progress bars off),
``-v`` adds quadcatch's debug messages, ``-vv`` every package's — before or after the command
(:mod:`quadcatch.cli._parser`: also no abbreviated options, and "did you mean" on a near miss).

Before a command runs, the environment variables it reads are checked
(:mod:`quadcatch.cli._env`). While it runs, stdout is guarded (:mod:`quadcatch.cli._streams`):
a reader that closes the pipe ends it silently with exit 141, a full disk — on stdout or on a
file — with one line and exit 2.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import importlib
import logging
import os
import pkgutil
import sys

# Headless offscreen rendering by default (EGL); must be set before any module imports MuJoCo.
# The interactive viewer (`--viewer`) opens its own GLFW window and is unaffected.
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])
from collections.abc import Iterator, Sequence

import quadcatch.cli as cli_pkg
from quadcatch import __version__
from quadcatch.cli import _parser, _streams
from quadcatch.cli._args import MAX_THREADS
from quadcatch.cli._env import check_environment
from quadcatch.conventions import EXIT_BAD_INPUT, EXIT_INTERNAL
from quadcatch.errors import (
    HardwareError,
    InputError,
    QuadcatchError,
    SafetyError,
    StorageError,
)
from quadcatch.fileio import DISK_FULL_ERRNOS


def build_parser() -> argparse.ArgumentParser:
    parser = _parser.Parser(
        prog="quadcatch",
        description="A Go1 on its rear legs catches a thrown object with its front feet.",
    )
    parser.add_argument("--version", action="version", version=f"quadcatch {__version__}")
    talk = parser.add_mutually_exclusive_group()
    talk.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        help="more messages on stderr: -v quadcatch's debug messages, -vv every package's",
    )
    talk.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="only warnings and errors on stderr, no progress bars (results still on stdout)",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(cli_pkg.__path__), key=lambda m: m.name):
        if info.name.startswith("_") or info.name == "main":
            continue
        module = importlib.import_module(f"quadcatch.cli.{info.name}")
        register = getattr(module, "register", None)
        if register is not None:
            register(sub)
    _parser.add_global_options(parser)
    return parser


class _StderrHandler(logging.Handler):
    """Writes to the ``sys.stderr`` of the moment (not the one at set-up), so that a caller that
    swaps it — pytest's capture, a redirect — gets the messages."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            sys.stderr.write(self.format(record) + "\n")
            sys.stderr.flush()
        except Exception:  # pragma: no cover - a closed stream: logging's own policy
            self.handleError(record)


@contextlib.contextmanager
def cli_logging(verbose: int = 0, quiet: bool = False) -> Iterator[None]:
    """Route log records to stderr for one command, as ``-v``/``-q`` ask; restore on exit."""
    root, ours = logging.getLogger(), logging.getLogger("quadcatch")
    saved = (root.level, ours.level)
    handler = _StderrHandler()
    fmt = "%(levelname)s %(name)s: %(message)s" if verbose else "%(message)s"
    handler.setFormatter(logging.Formatter(fmt))
    root.addHandler(handler)
    root.setLevel(logging.DEBUG if verbose >= 2 else logging.WARNING)
    ours.setLevel(logging.WARNING if quiet else logging.DEBUG if verbose else logging.INFO)
    try:
        yield
    finally:
        root.removeHandler(handler)
        root.setLevel(saved[0])
        ours.setLevel(saved[1])


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args, extras = parser.parse_known_args(argv)
        leaf = _parser.leaf_parser(args, parser)
        if extras:  # reported by the command's own parser: its name, its options' "did you mean"
            leaf.error(f"unrecognized arguments: {' '.join(extras)}")
        verbose, quiet = _parser.talk_level(args, parser)
    except SystemExit as exc:  # argparse: a bad argument (its message printed, status 2) or --help
        return int(exc.code) if isinstance(exc.code, int) else EXIT_BAD_INPUT
    with cli_logging(verbose, quiet):
        return _run(args, leaf.prog)  # the whole command's name: "quadcatch sim throw"


def _run(args: argparse.Namespace, name: str) -> int:
    log = logging.getLogger("quadcatch.cli")
    with _streams.guarded_stdout() as out:
        try:
            check_environment(max_threads=MAX_THREADS)
            rc = int(args.func(args) or 0)
            sys.stdout.flush()  # what is still buffered fails here, inside the handlers below
            return rc
        except (InputError, HardwareError, SafetyError, StorageError) as exc:
            log.error("%s: error: %s", name, exc)
            return EXIT_BAD_INPUT
        except QuadcatchError as exc:
            log.error("%s: internal error: %s", name, exc)
            return EXIT_INTERNAL
        except KeyboardInterrupt:
            log.error("%s: interrupted", name)
            return 130
        except _streams.StdoutFailed as exc:
            _streams.silence_stdout(out.stream)
            if exc.errno == errno.EPIPE:  # the reader is gone: end quietly, as `yes | head` does
                return _streams.EXIT_CLOSED_PIPE
            log.error("%s: error: %s", name, _streams.stdout_message(exc))
            return EXIT_BAD_INPUT
        except OSError as exc:
            if exc.errno not in DISK_FULL_ERRNOS:
                raise
            where = f"{exc.filename}: " if exc.filename else ""
            log.error("%s: error: %s%s; free space, then run the command again",
                      name, where, exc.strerror)  # fmt: skip
            return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
