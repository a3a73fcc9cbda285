"""Output files that are checked before any work starts and never left half-written.

Every command that writes a user's file goes through here:

- :func:`check_output_file` / :func:`check_output_dir` — before the work: the format is one the
  writer supports, the path is of the right kind, its folder exists (or is made) and is
  writable (probed by creating a file there, which also works for root, whom file modes do not
  stop), and an existing file is not replaced unless the user said ``--force``;
- :func:`atomic_path` — during the write: the writer writes a temporary sibling with the same
  suffix (so writers that pick the format from the name still work), which is renamed onto the
  final name only when the write completed; on failure the temporary file is removed and an
  existing file keeps its old contents.

Errors are :class:`~quadcatch.errors.InputError` (exit 2) naming the option and the path, or
:class:`~quadcatch.errors.StorageError` when the disk fails mid-write.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

from quadcatch.errors import InputError, StorageError

#: errno values that mean "the storage refused", not "the program is wrong"
STORAGE_ERRNOS = frozenset(
    {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO, errno.EFBIG}
)


def _where(option: str, path: Path) -> str:
    return f"{option} {path}" if option else str(path)


def ensure_writable_dir(
    folder: Path, *, option: str = "", create: bool = True, shown: Path | None = None
) -> None:
    """Prove a file can be created in ``folder``: made first (with its parents) when
    ``create``, else its nearest existing ancestor is probed and nothing is made. Messages name
    ``shown`` (the file the user gave) where given."""
    if folder.exists() and not folder.is_dir():
        raise InputError(f"{_where(option, folder)}: is a file, not a folder; give a folder path")
    name = _where(option, shown if shown is not None else folder)
    probe = folder
    if create:
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(
                f"{name}: cannot create the folder {folder} ({exc.strerror}); choose a folder "
                "you can write to"
            ) from None
    else:
        while not probe.exists():
            probe = probe.parent
        if not probe.is_dir():
            raise InputError(f"{_where(option, folder)}: {probe} is a file, not a folder")
    try:
        with tempfile.NamedTemporaryFile(dir=probe, prefix=".quadcatch-probe-"):
            pass
    except OSError as exc:
        raise InputError(
            f"{name}: cannot write in {probe} ({exc.strerror}); choose a folder you can write to"
        ) from None


def check_output_file(
    path: str | os.PathLike[str],
    *,
    option: str,
    suffixes: Sequence[str] = (),
    force: bool = False,
) -> Path:
    """Check, before any work, that ``path`` can be written as a new (or ``force``-replaced)
    file of one of ``suffixes`` (lower-case, with the dot; empty = any). Makes its folder.

    Raises:
        InputError: an unsupported format, a folder where a file is wanted, a parent that is a
            file, an unwritable folder, or an existing file without ``force``.
    """
    if str(path) == "":
        raise InputError(f"{option}: an empty path; give a file name")
    p = Path(path)
    if suffixes and p.suffix.lower() not in suffixes:
        raise InputError(
            f"{_where(option, p)}: unsupported format {p.suffix or '(none)'}; use "
            f"{', '.join(suffixes)}"
        )
    if p.is_dir():
        raise InputError(f"{_where(option, p)}: is a folder; give a file name")
    for parent in p.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError(f"{_where(option, p)}: {parent} is a file, not a folder")
            break
    if p.exists() and not force:
        raise InputError(
            f"{_where(option, p)}: the file exists; pass --force to replace it, or choose a new "
            "name"
        )
    ensure_writable_dir(p.parent if str(p.parent) else Path("."), option=option, shown=p)
    return p


def check_output_dir(
    path: str | os.PathLike[str],
    *,
    option: str,
    force: bool = False,
    reusable: bool = False,
) -> Path:
    """Check, before any work, that ``path`` can be an output folder: new, empty, ``reusable``
    (the caller resumes into it after checking its manifest), or replaced with ``force``.
    Nothing is created (the run makes the folder when it starts writing).

    Raises:
        InputError: a file in the way, an unwritable place, or a non-empty folder.
    """
    if str(path) == "":
        raise InputError(f"{option}: an empty path; give a folder")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(f"{_where(option, p)}: is a file; give a folder path")
    # the lock file alone (a run stopped before it wrote anything) is not the user's data
    if p.is_dir() and not (force or reusable) and any(c.name != LOCK_NAME for c in p.iterdir()):
        raise InputError(
            f"{_where(option, p)}: the folder is not empty; pass --force to write into it, or "
            "choose a new folder"
        )
    ensure_writable_dir(p, option=option, create=False)
    return p


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary sibling of ``path`` to write; rename it onto ``path`` on success.

    The temporary name keeps the suffix (``.x.partial-123.mp4``) for writers that choose the
    format by it. On an exception it is removed and ``path`` is untouched. An ``OSError`` of the
    storage (disk full, read-only) becomes :class:`StorageError` naming ``path``.
    """
    final = Path(path)
    tmp = partial_name(final)
    try:
        yield tmp
        if not tmp.exists():  # the writer wrote nothing (e.g. nothing to record)
            return
        os.replace(tmp, final)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if exc.errno in STORAGE_ERRNOS:
            raise StorageError(f"{final}: {exc.strerror}; free space or choose another place, "
                               "then run again") from exc  # fmt: skip
        raise
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def partial_name(path: str | os.PathLike[str]) -> Path:
    """The temporary sibling :func:`atomic_path` writes for ``path``."""
    final = Path(path)
    return final.with_name(f".{final.stem}.partial-{os.getpid()}{final.suffix}")


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` through :func:`atomic_path`, fsync'ed."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.flush()
        os.fsync(fh.fileno())
    return Path(path)


#: the lock file every long-running writer holds in its output folder
LOCK_NAME = ".lock"


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike[str], *, what: str = "run") -> Iterator[None]:
    """Hold an exclusive lock on ``folder`` (made if needed) for one run: a second run on the
    same folder is refused at once instead of interleaving its writes. The lock dies with the
    process (``flock``), so a killed run never leaves the folder locked.

    Raises:
        InputError: another process holds the lock.
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    fd = os.open(out / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InputError(
                f"another {what} is writing to {out}; wait for it or choose another folder"
            ) from None
        yield
    finally:
        os.close(fd)
