"""Paths checked where they enter, and output files never left half-written.

Every command that reads or writes a user's file goes through here:

- :func:`check_input_file` / :func:`check_input_dir` — a file (or folder) to read: the name fits
  the file system (:func:`check_path_length`), links are followed and what they point at is
  checked, and it is of the kind expected — a regular file, not a folder, FIFO, device or socket
  (a FIFO would block the read, ``/dev/zero`` never end it);
- :func:`check_output_file` / :func:`check_output_dir` — before the work: the format is one the
  writer supports, the name fits, the path is of the right kind, its nearest existing folder is
  writable (probed by creating a file there, which also works for root, whom file modes do not
  stop), and an existing file is not replaced unless the user said ``--force``. Checks make
  nothing: a refused run leaves no folder or file behind;
- :func:`atomic_path` — during the write: the folder is made, the writer writes a temporary
  sibling with the same suffix (so writers that pick the format from the name still work),
  which is renamed onto the final name only when the write completed; on failure the temporary
  file is removed and an existing file keeps its old contents.

Errors are :class:`~quadcatch.errors.InputError` (exit 2) naming the option and the path, or
:class:`~quadcatch.errors.StorageError` when the disk fails mid-write.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import stat
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

from quadcatch.errors import InputError, StorageError

#: errno values that mean "the storage refused", not "the program is wrong"
STORAGE_ERRNOS = frozenset(
    {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO, errno.EFBIG}
)


#: errno values of a full disk: what ``quadcatch`` reports in one line (exit 2) wherever it writes
DISK_FULL_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG})

#: the limits assumed where the file system cannot be asked (Linux's NAME_MAX and PATH_MAX) [bytes]
NAME_MAX_B = 255
PATH_MAX_B = 4096


def _where(option: str, path: Path) -> str:
    return f"{option} {path}" if option else str(path)


def _short(path: Path | str, keep: int = 60) -> str:
    text = str(path)
    return text if len(text) <= keep else f"{text[: keep // 2]}…{text[-keep // 2 :]}"


def _exists(p: Path) -> bool:
    try:
        os.stat(p)
    except OSError:  # nothing there, or a name too long to look up
        return False
    return True


def _existing_ancestor(path: Path) -> Path:
    probe = Path(os.path.abspath(path))
    while not _exists(probe) and probe != probe.parent:
        probe = probe.parent
    return probe if probe.is_dir() else probe.parent


def _limits(path: Path) -> tuple[int, int]:
    """(longest name, longest path) [bytes] of the file system ``path`` would be on."""
    probe = _existing_ancestor(path)
    try:
        return int(os.pathconf(probe, "PC_NAME_MAX")), int(os.pathconf(probe, "PC_PATH_MAX"))
    except (OSError, ValueError):
        return NAME_MAX_B, PATH_MAX_B


def _length_problem(p: Path) -> str | None:
    name_max, path_max = _limits(p)
    for part in p.parts:
        n = len(os.fsencode(part))
        if n > name_max:
            return (
                f"the name {_short(part, 30)!r} is {n} bytes long; this file system allows "
                f"{name_max} per name — choose a shorter name"
            )
    n = len(os.fsencode(os.path.abspath(p)))
    if n > path_max:
        return f"the path is {n} bytes long; this file system allows {path_max}"
    return None


def check_path_length(path: str | os.PathLike[str], *, option: str = "") -> Path:
    """Refuse, naming the part, a path with a name longer than its file system allows (the
    kernel's "File name too long") or longer than a whole path may be.

    Raises:
        InputError: a name or the whole path too long.
    """
    p = Path(path)
    problem = _length_problem(p)
    if problem:
        raise InputError(f"{_where(option, Path(_short(p)))}: {problem}")
    return p


def _kind(mode: int) -> str:
    """What a file of ``st_mode`` is, in words."""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "a regular file" if stat.S_ISREG(mode) else "not a regular file"


def _target(p: Path, folder: bool) -> str | None:
    """What keeps ``p`` from being the existing file (``folder``: folder) a reader wants, in
    words, links followed and named; None when it is one and can be read."""
    link = f"is a link to {os.path.realpath(p)}, " if p.is_symlink() else ""
    try:
        st = os.stat(p)
    except FileNotFoundError:
        return f"{link}which does not exist" if link else "does not exist"
    except OSError as exc:  # a loop of links, a file where a folder should be
        return f"{link}which cannot be reached ({exc.strerror})" if link else exc.strerror
    is_ = link or "is "
    if folder and not stat.S_ISDIR(st.st_mode):
        return f"{is_}{_kind(st.st_mode)}, not a folder"
    if not folder and stat.S_ISDIR(st.st_mode):
        return f"{is_}a folder"
    if not folder and not stat.S_ISREG(st.st_mode):
        return f"{is_}{_kind(st.st_mode)}, not a regular file"
    if not os.access(p, os.R_OK | (os.X_OK if folder else 0)):
        return "cannot be read (permission denied)"
    return None


def input_problem(path: str | os.PathLike[str], *, folder: bool = False) -> str | None:
    """What keeps ``path`` from being read as a regular file (``folder``: as a folder), in
    words — "does not exist", "is a folder", "is a FIFO (named pipe), not a regular file",
    "is a link to …, which does not exist", a name too long — or None when it can be read: for
    the library's readers, which word their own errors around it."""
    p = Path(path)
    return _length_problem(p) or _target(p, folder)


def _check_input(
    path: str | os.PathLike[str], option: str, what: str, hint: str, folder: bool
) -> Path:
    if str(path) == "":
        raise InputError(f"{option or 'path'}: an empty path; give the {what}")
    p = check_path_length(path, option=option)
    problem = _target(p, folder)
    if problem is not None:
        missing = problem == "does not exist"
        problem = "no such file or folder (it does not exist)" if missing else problem
        fix = f"give an existing {what}" if missing else f"give the {what}"
        raise InputError(
            f"{_where(option, p)}: {problem}; {fix}" + (f" ({hint})" if hint and missing else "")
        )
    return p


def check_input_file(
    path: str | os.PathLike[str], *, option: str = "", what: str = "file", hint: str = ""
) -> Path:
    """An existing, readable regular file (links followed and what they point at checked).

    Args:
        path: the file.
        option: the option or argument that gave it (named in messages).
        what: what the file is, for messages ("track CSV").
        hint: how to make one, added to the message of a missing file.

    Raises:
        InputError: an empty or too long name; nothing there; a folder, FIFO, device or socket
            (or a link to one); a file that cannot be read.
    """
    return _check_input(path, option, what, hint, folder=False)


def check_input_dir(
    path: str | os.PathLike[str], *, option: str = "", what: str = "folder"
) -> Path:
    """An existing, readable folder (a link to one is followed).

    Raises:
        InputError: an empty or too long name, nothing there, a file or device, unreadable.
    """
    return _check_input(path, option, what, "", folder=True)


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
    file of one of ``suffixes`` (lower-case, with the dot; empty = any). Makes nothing (the
    writer's :func:`atomic_path` makes the folder).

    Returns:
        where to write: ``path``, or what it links to (so the link stays a link).

    Raises:
        InputError: an unsupported format, a name too long, a folder, FIFO, device or socket
            where a file is wanted (or a link to one), a parent that is a file, an unwritable
            folder, or an existing file without ``force``.
    """
    if str(path) == "":
        raise InputError(f"{option}: an empty path; give a file name")
    p = check_path_length(path, option=option)
    if suffixes and p.suffix.lower() not in suffixes:
        raise InputError(
            f"{_where(option, p)}: unsupported format {p.suffix or '(none)'}; use "
            f"{', '.join(suffixes)}"
        )
    link = f" (a link to {os.path.realpath(p)})" if p.is_symlink() else ""
    target = Path(os.path.realpath(p)) if link else p  # write through a link, keep the link
    try:
        st: os.stat_result | None = os.stat(target)
    except (FileNotFoundError, NotADirectoryError):  # nothing there; a file as a parent (below)
        st = None
    except OSError as exc:  # a loop of links, no permission
        raise InputError(f"{_where(option, p)}{link}: {exc.strerror}; give a file name") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise InputError(f"{_where(option, p)}{link}: is a folder; give a file name")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise InputError(
            f"{_where(option, p)}{link}: is {_kind(st.st_mode)}; give the name of a regular file"
        )
    for parent in target.parents:
        if parent.exists():
            if not parent.is_dir():
                raise InputError(f"{_where(option, p)}: {parent} is a file, not a folder")
            break
    if st is not None and not force:
        raise InputError(
            f"{_where(option, p)}: the file exists; pass --force to replace it, or choose a new "
            "name"
        )
    folder = target.parent if str(target.parent) else Path(".")
    ensure_writable_dir(folder, option=option, create=False, shown=p)
    return target


def check_output_dir(
    path: str | os.PathLike[str],
    *,
    option: str,
    force: bool = False,
    reusable: bool | Callable[[Path], bool] = False,
) -> Path:
    """Check, before any work, that ``path`` can be an output folder: new, empty, ``reusable``
    (the caller resumes into it after checking its manifest: a flag, or a test of the existing
    folder, called only once the path is known to be a folder), or replaced with ``force``.
    Nothing is created (the run makes the folder when it starts writing).

    Raises:
        InputError: a file in the way, an unwritable place, or a non-empty folder.
    """
    if str(path) == "":
        raise InputError(f"{option}: an empty path; give a folder")
    p = check_path_length(path, option=option)
    problem = _target(p, folder=True)
    new = problem is not None and problem == "does not exist"  # made when the run starts
    if problem is not None and not new and "permission" not in problem:
        problem = problem.replace("a regular file, not a folder", "a file")
        raise InputError(f"{_where(option, p)}: {problem}; give a folder path")
    if callable(reusable):
        reusable = p.is_dir() and reusable(p)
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
        final.parent.mkdir(parents=True, exist_ok=True)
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
    with _flock(os.open(out / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644), what, out):
        yield


@contextlib.contextmanager
def file_lock(path: str | os.PathLike[str], *, what: str = "run") -> Iterator[None]:
    """Hold an exclusive lock on the output file ``path`` for one run, leaving nothing beside
    it: the lock is taken on its folder (made if needed) itself, not on a lock file there, so
    a second run writing into the same folder is refused at once and no ``.lock`` is left next
    to the user's file. Like :func:`folder_lock`, it dies with the process.

    Raises:
        InputError: another process holds the lock.
    """
    folder = Path(path).parent if str(Path(path).parent) else Path(".")
    folder.mkdir(parents=True, exist_ok=True)
    with _flock(os.open(folder, os.O_RDONLY | os.O_DIRECTORY), what, folder):
        yield


@contextlib.contextmanager
def _flock(fd: int, what: str, folder: Path) -> Iterator[None]:
    """Hold ``flock`` on ``fd`` (closed after) or refuse at once, naming the other run."""
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise InputError(
                f"another {what} is writing to {folder}; wait for it or choose another folder"
            ) from None
        yield
    finally:
        os.close(fd)
