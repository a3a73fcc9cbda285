"""Every long-running writer refuses a folder another run is writing to (issue 21 §4): the lock
that campaigns hold, extended to ``reproduce``, ``dataset make``, ``demos collect`` and both
``tune`` commands. Each case holds the lock from this process (``flock``, as a second run would)
and checks that the command exits 2 at once, naming the other run and the folder, and that
nothing was written beside the lock."""

from __future__ import annotations

import fcntl
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from quadcatch.cli.main import main
from quadcatch.fileio import LOCK_NAME


@contextmanager
def held(folder: Path) -> Iterator[None]:
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        yield
    finally:
        os.close(fd)


# (argv given the temporary folder, the folder the command locks, the run it names)
Case = tuple[Callable[[Path], list[str]], Callable[[Path], Path], str]
CASES: dict[str, Case] = {
    "reproduce": (
        lambda d: ["reproduce", "--out", str(d / "rep"), "--quick", "--no-progress"],
        lambda d: d / "rep",
        "reproduce run",
    ),
    "dataset make": (
        lambda d: ["dataset", "make", "--out", str(d / "data"), "--n", "4"],
        lambda d: d / ".data.partial",  # it renders into the partial folder, renamed when done
        "dataset make",
    ),
    "demos collect": (
        lambda d: ["demos", "collect", "--n", "2", "--out", str(d / "demos" / "demos.csv")],
        lambda d: d / "demos",
        "demos collect",
    ),
    "tune t-thresh": (
        lambda d: [
            *["tune", "t-thresh", "--values", "0.1,0.12", "--throws", "1", "--out"],
            f"{d}/tune/s.json",
        ],
        lambda d: d / "tune",
        "tune",
    ),
    "tune strategy": (
        lambda d: ["tune", "strategy", "--trials", "1", "--throws", "2", "--out", str(d / "st")],
        lambda d: d / "st",
        "strategy search",
    ),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_second_run_on_a_locked_folder_is_refused(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv, locked, what = CASES[name]
    folder = locked(tmp_path)
    with held(folder):
        status = main(argv(tmp_path))
    err = capsys.readouterr().err
    assert status == 2, err
    assert f"another {what} is writing to {folder}" in err
    assert "Traceback" not in err
    assert sorted(p.name for p in folder.iterdir()) == [LOCK_NAME]
