"""Helpers shared by the command modules: JSON output on stdout only, messages through
:mod:`logging` (which :func:`quadcatch.cli.main.main` sends to stderr), progress bars on stderr,
parsing of vectors like ``X,Y,Z``."""

from __future__ import annotations

import logging
import sys
from typing import TYPE_CHECKING, Any

import numpy as np

from quadcatch.errors import InputError
from quadcatch.jsonio import dumps, plain

if TYPE_CHECKING:
    from tqdm import tqdm

_log = logging.getLogger("quadcatch.cli")


def print_json(obj: Any) -> None:
    """Print exactly one JSON object on stdout; a non-finite float (a timing with no samples,
    a power over no window) is written as ``null`` — JSON has no NaN, and a run must not end in
    a traceback after its work is done."""
    sys.stdout.write(dumps(plain(obj, nonfinite_to_none=True)) + "\n")
    sys.stdout.flush()


def log(message: str) -> None:
    """A human-readable note (logged at INFO: stderr, so that ``--json`` stdout stays clean;
    ``quadcatch -q`` hides it)."""
    _log.info(message)


def show_progress() -> bool:
    """Whether a command draws progress bars: stderr is a terminal and ``-q`` was not given."""
    return _log.isEnabledFor(logging.INFO) and sys.stderr.isatty()


def progress_bar(total: int, desc: str, unit: str, **kwargs: Any) -> tqdm:
    """A tqdm bar on stderr, off (a no-op) where :func:`show_progress` says so."""
    from tqdm import tqdm

    return tqdm(
        total=total, desc=desc, unit=unit, file=sys.stderr, disable=not show_progress(), **kwargs
    )


def parse_vector(text: str, n: int = 3, *, what: str = "vector") -> np.ndarray:
    """Parse ``"x,y,z"`` into a float array, or raise :class:`InputError` saying what is wrong."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != n:
        raise InputError(
            f"{what} must be {n} comma-separated numbers like 0.25,0,-0.05, got {text!r}"
        )
    try:
        v = np.array([float(p) for p in parts])
    except ValueError:
        raise InputError(f"{what} must be numbers, got {text!r}") from None
    if not np.all(np.isfinite(v)):
        raise InputError(f"{what} must be finite, got {text!r}")
    return v


class ProgressBars:
    """tqdm bars on stderr, one per name, fed by the ``progress(done, total)`` callbacks of the
    library functions (which draw nothing themselves); a context manager closes them all.
    Off where :func:`show_progress` says so (``-q``, or stderr not a terminal)."""

    def __init__(self, unit: str) -> None:
        self.unit = unit
        self._bars: dict[str, tqdm] = {}

    def update(self, name: str, done: int, total: int, **postfix: Any) -> None:
        bar = self._bars.get(name)
        if bar is None:
            bar = self._bars[name] = progress_bar(total, name, self.unit)
        if postfix:
            bar.set_postfix(postfix, refresh=False)
        bar.update(done - bar.n)

    def __enter__(self) -> ProgressBars:
        return self

    def __exit__(self, *exc: object) -> None:
        for bar in self._bars.values():
            bar.close()
