"""What happens when stdout, or a file, cannot take the output.

* A reader that closes the pipe early (``quadcatch campaign --json | head``) ends the command
  silently with exit status 141 (128 + SIGPIPE), as Unix tools do: Python ignores SIGPIPE and
  raises :class:`BrokenPipeError` instead, which would otherwise be a traceback.
* A full disk — stdout redirected to a full file system, or any file written outside
  :func:`quadcatch.fileio.atomic_path` (which raises :class:`~quadcatch.errors.StorageError`
  itself) — ends it with one line and exit status 2, naming the stream or the file.

:class:`StdoutGuard` stands in for ``sys.stdout`` during a command, so that a failure there is
told apart from one on a file (:class:`StdoutFailed`); :func:`silence_stdout` points file
descriptor 1 at ``/dev/null`` after such a failure, so that the interpreter's last flush at exit
does not raise again. :func:`c_stdout_to_stderr` sends what C code writes to file descriptor 1
(the Go1 SDK binding's prints) to stderr while Python's output still goes, guarded, to stdout.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import sys
from collections.abc import Iterator
from typing import Any, TextIO, cast

from quadcatch.fileio import DISK_FULL_ERRNOS

#: exit status of a command whose reader closed the pipe (128 + SIGPIPE)
EXIT_CLOSED_PIPE = 141


class StdoutFailed(OSError):
    """Writing to (or flushing) stdout failed; ``errno`` is the original one."""


class _Closed:
    """The stdout of a process started with file descriptor 1 closed (``sys.stdout is None``)."""

    def write(self, text: str) -> int:
        raise OSError(errno.EBADF, "stdout is closed")

    def flush(self) -> None:
        return None

    def isatty(self) -> bool:
        return False


class StdoutGuard:
    """``sys.stdout`` for one command: a failed write or flush raises :class:`StdoutFailed`;
    everything else is the stream's own (``stream``)."""

    def __init__(self, stream: TextIO | _Closed) -> None:
        self.stream = stream
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except OSError as exc:
            raise StdoutFailed(exc.errno, exc.strerror) from exc

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as exc:
            raise StdoutFailed(exc.errno, exc.strerror) from exc

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


@contextlib.contextmanager
def guarded_stdout() -> Iterator[StdoutGuard]:
    """Install a :class:`StdoutGuard` for the duration; restore the stream after."""
    saved = sys.stdout
    guard = StdoutGuard(saved if saved is not None else _Closed())
    sys.stdout = guard
    try:
        yield guard
    finally:
        sys.stdout = saved


class _FdWriter:
    """A text stream writing straight to a file descriptor: nothing is buffered, so a failure
    surfaces at the write that met it and nothing is left to flush once the descriptor is
    closed."""

    def __init__(self, fd: int, encoding: str, errors: str) -> None:
        self._fd = fd
        self.encoding, self.errors = encoding, errors

    def write(self, text: str) -> int:
        data = memoryview(text.encode(self.encoding, self.errors))
        while data:
            data = data[os.write(self._fd, data) :]
        return len(text)

    def flush(self) -> None:
        return None

    def fileno(self) -> int:
        return self._fd

    def isatty(self) -> bool:
        return os.isatty(self._fd)


@contextlib.contextmanager
def c_stdout_to_stderr() -> Iterator[None]:
    """While open, file descriptor 1 is stderr's, so that what C code prints there (the SDK
    binding's "UDP Initialized…", "End Safety.") goes to stderr; what Python writes to
    ``sys.stdout`` still reaches the real stdout, through the :class:`StdoutGuard` when one is
    installed (a closed pipe then raises :class:`StdoutFailed`, as anywhere else). A stdout
    without a file descriptor (a test's capture) is left as it is."""
    out = sys.stdout
    guard = out if isinstance(out, StdoutGuard) else None
    stream: Any = guard._stream if guard is not None else out
    try:
        fd_out = stream.fileno()
        fd_err = sys.stderr.fileno()
    except (AttributeError, ValueError, io.UnsupportedOperation):
        yield
        return
    out.flush()
    _flush_c_stdio()  # what C wrote before still goes to stdout
    saved = os.dup(fd_out)
    real = _FdWriter(
        saved,
        getattr(stream, "encoding", None) or "utf-8",
        getattr(stream, "errors", None) or "strict",
    )
    os.dup2(fd_err, fd_out)
    if guard is not None:
        guard._stream = cast(TextIO, real)
    else:
        sys.stdout = cast(TextIO, real)
    try:
        yield
    finally:
        _flush_c_stdio()  # what C buffered for fd 1 still goes to stderr
        if guard is not None:
            guard._stream = stream
        else:
            sys.stdout = out
        os.dup2(saved, fd_out)
        os.close(saved)


def _flush_c_stdio() -> None:
    """``fflush(NULL)``: C's own stdout buffer (full when fd 1 is not a terminal), where the
    C library has one to flush."""
    import ctypes

    with contextlib.suppress(OSError, AttributeError, TypeError):
        ctypes.CDLL(None).fflush(None)


def silence_stdout(stream: object) -> None:
    """Point the process's file descriptor 1 at /dev/null when ``stream`` (the stdout that
    failed) is the process's own, so that what is still buffered for a dead reader is dropped
    instead of raising again at exit; a stand-in stream (a test's capture) is left alone."""
    if stream is not sys.__stdout__ or sys.__stdout__ is None:
        return
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.__stdout__.fileno())
        os.close(devnull)


def stdout_message(exc: OSError) -> str:
    """The one line for a failed stdout (not a closed pipe)."""
    if exc.errno in DISK_FULL_ERRNOS:
        return (
            f"cannot write the output to stdout: {exc.strerror}; free space where stdout goes, "
            "or redirect it elsewhere"
        )
    return f"cannot write the output to stdout: {exc.strerror}; give the command a stdout"
