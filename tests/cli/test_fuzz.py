"""Fuzz every command with generated argument lists (hypothesis).

Each case calls ``quadcatch``'s ``main`` in this process with one command and a few of its
options set to values drawn from a pool of the mistakes users make (NaN, inf, negatives, huge
numbers, text for numbers, unsupported formats, existing files, folders, unwritable places,
plugins that are no plugins). The expensive work behind each command (an episode, a campaign,
rendering, training…) is stubbed at its entry point, *after* the command's own validation: a
stub raises :class:`Reached`, which counts as "validated, work would start".

Asserted for every case: the exit status is 0 or 2 (or the work was reached); no exception
escapes (no traceback); an exit 2 prints one ``error:`` message that names one of the options
or values given, and leaves nothing behind (no file or folder is new in the case's folder: every
check comes before anything is made); no file outside the case's folder is touched and no
existing file changes.

Issue 30's classes are in the pool and the draw: paths of every kind (a FIFO, links to
``/dev/zero``, to a folder and to nothing, a name longer than the file system allows), numbers in
the wrong unit (ms for s, mm for m), ``-q``/``-v`` after the command (which must parse as before
it), options abbreviated (which must be refused, never reached), and a stdout that is a full disk
or a pipe whose reader is gone (one line and exit 2; silence and 141).
"""

from __future__ import annotations

import argparse
import errno
import os
import re
import sys
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from quadcatch.cli.main import build_parser, main

#: (module, attribute) of every entry point where the real work starts
ENTRY_POINTS = (
    ("quadcatch.sim.episode", "run_episode"),
    ("quadcatch.sim.episode", "get_world"),
    ("quadcatch.cli.campaign", "run_campaign"),
    ("quadcatch.cli.reproduce", "reproduce"),
    ("quadcatch.cli.demo", "run_demo"),
    ("quadcatch.cli.run", "_run_hardware"),
    ("quadcatch.sim.standup_run", "run_standup"),
    ("quadcatch.sim.standup_run", "solve_standup_measured"),
    ("quadcatch.experiments.tuning", "sweep_t_thresh"),
    ("quadcatch.experiments.strategy_search", "search"),
    ("quadcatch.detector_tools.dataset", "make_dataset"),
    ("quadcatch.experiments.demonstrations", "collect_demos"),
    ("quadcatch.detector_tools.training", "train"),
    ("quadcatch.detector_tools.onnx_model", "quantize_int8"),
    ("quadcatch.detector_tools.onnx_model", "checkpoint_from_onnx"),
    ("quadcatch.detector_tools.evaluate", "evaluate"),
    ("quadcatch.sim.throw_run", "run_throw"),
    ("quadcatch.sim.world", "World"),
    ("quadcatch.cli.predict", "plot"),
    ("quadcatch.perception.detector", "OnnxYoloDetector"),
)

#: the values users get wrong ($T: the case's folder, $RO: a folder nobody may write to)
NASTY = (
    "", "nan", "inf", "-inf", "-1", "0", "1e9", "1e308", "abc", "1,2", "1,2,3", "0.5,nan,0",
    "100,0,0", "0x0", "99999x99999", "640x480", "0.05", "3", "D", "E", "os:system",
    "nosuch.mod:Foo", "$T/x.xyz", "$T/exists.txt", "$T/dir", "$T/new/out.json", "$T/x.mp4",
    "$T/x.png", "$T/x.csv", "$T/x.jsonl", "$T/binary.bin", "$T/missing.json", "$RO/x.json",
    "$RO/sub",
    # issue 30: kinds of path, names too long, units typed wrong, a valid track
    "$T/fifo", "$T/link_zero", "$T/link_dir", "$T/dangling", f"$T/{'x' * 300}.json",
    f"$T/new/{'y' * 300}", "21", "450", "250", "215,0,-67", "0.021", "$T/track.csv",
)  # fmt: skip

ROOT = Path(__file__).resolve().parents[2]


def _commands() -> list[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    """Every leaf command (``("sim", "throw")``, …) with its parser."""
    out: list[tuple[tuple[str, ...], argparse.ArgumentParser]] = []

    def visit(prefix: tuple[str, ...], parser: argparse.ArgumentParser) -> None:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            out.append((prefix, parser))
            return
        for name, sub in subs[0].choices.items():
            visit((*prefix, name), sub)

    visit((), build_parser())
    return [(p, parser) for p, parser in out if p]


COMMANDS = _commands()


def _options(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [
        a for a in parser._actions
        if a.option_strings and not isinstance(a, argparse._HelpAction)
        and "--viewer" not in a.option_strings
        and "--i-understand-the-risks" not in a.option_strings
    ]  # fmt: skip


def _positionals(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in parser._actions if not a.option_strings]


def _abbreviation(flag: str, parser: argparse.ArgumentParser) -> str | None:
    """A strict prefix of ``flag`` that argparse's abbreviation matching would have taken."""
    from quadcatch.cli._parser import option_strings

    if not flag.startswith("--") or len(flag) < 6:
        return None
    short = flag[: max(4, len(flag) - 2)]
    others = [o for o in option_strings(parser) if o.startswith(short) and o != flag]
    return short if not others and short != flag else None


@st.composite
def command_lines(draw: Any) -> list[str]:
    prefix, parser = draw(st.sampled_from(COMMANDS))
    argv = list(prefix)
    opts = [a for a in _options(parser) if "--verbose" not in a.option_strings
            and "--quiet" not in a.option_strings]  # fmt: skip
    required = [a for a in opts if a.required]
    chosen = required + draw(
        st.lists(st.sampled_from(opts), max_size=3, unique_by=id) if opts else st.just([])
    )
    for a in chosen:
        flag = a.option_strings[-1]
        if a not in required and draw(st.integers(0, 9)) == 0:  # typed short: must be refused
            flag = _abbreviation(flag, parser) or flag
        if a.nargs == 0:
            argv.append(flag)
        else:
            argv += [flag, draw(st.sampled_from(NASTY))]
    for _ in _positionals(parser):
        argv.append(draw(st.sampled_from(NASTY)))
    talk = draw(st.sampled_from(["", "", "", "-q", "-v"]))  # after the command, as a user types
    if talk:
        argv.insert(draw(st.integers(len(prefix), len(argv))), talk)
    return argv


class _BadStdout:
    """A stdout that fails: a full disk (ENOSPC) or a reader that is gone (EPIPE)."""

    def __init__(self, code: int) -> None:
        self.code = code
        self.written = False

    def write(self, text: str) -> int:
        self.written = True
        raise OSError(self.code, os.strerror(self.code))

    def flush(self) -> None:
        if self.written:
            raise OSError(self.code, os.strerror(self.code))

    def isatty(self) -> bool:
        return False


class Reached(Exception):
    """Raised by a stubbed entry point: the command validated its inputs and would now work."""


def _stub(*_a: Any, **_k: Any) -> Any:
    raise Reached


@pytest.fixture(scope="module")
def stubs() -> Any:
    import importlib

    mp = pytest.MonkeyPatch()
    for module, attr in ENTRY_POINTS:
        mp.setattr(importlib.import_module(module), attr, _stub)
    yield
    mp.undo()


def _snapshot(root: Path) -> dict[str, tuple[float, int]]:
    """(mtime, size) of every regular file (links and FIFOs left alone: stat would follow a link
    to /dev/zero, and a FIFO has no content to keep)."""
    out = {}
    for folder, _, files in os.walk(root):
        for name in files:
            p = Path(folder) / name
            if p.is_file() and not p.is_symlink():
                out[str(p)] = (p.stat().st_mtime, p.stat().st_size)
    return out


#: the command lines issue 30 quotes, run on every draw as regression cases (fixtures below)
ISSUE_30 = (
    (["catch", "--log", f"$T/{'x' * 300}.jsonl"], "ok"),  # File name too long
    (["campaign", "--out", f"$T/{'x' * 300}"], "ok"),
    (["predict", "--method", "gmm", "--gmm", "$T/link_dir", "$T/track.csv"], "ok"),
    (["catch", "--gmm", "$T/fifo"], "ok"),
    (["demos", "fit", "--csv", "$T/link_zero"], "ok"),
    (["predict", "--method", "plane", "$T/track.csv"], "full"),  # ENOSPC on stdout
    (["predict", "--method", "plane", "--json", "$T/track.csv"], "closed"),  # BrokenPipeError
    (["catch", "--t-thresh", "21"], "ok"),  # ms typed for s
    (["predict", "--method", "min-distance", "--center", "215,0,-67", "$T/track.csv"], "ok"),
    (["sim", "throw", "--flight-time", "1e-9"], "ok"),  # LinAlgError
    (["campaign", "--aim", "100,0,0", "--out", "$T/c"], "ok"),  # refused only at throw 0
    (["catch", "-q"], "ok"),  # -q after the command
    (["catch", "--obj", "B"], "ok"),  # an abbreviation accepted silently
)


def _with_issue_30(test: Any) -> Any:
    for argv, out in ISSUE_30:
        test = example(argv=argv, out=out)(test)
    return test


@_with_issue_30
@settings(
    max_examples=400,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(argv=command_lines(), out=st.sampled_from(["ok", "ok", "ok", "full", "closed"]))
def test_no_command_line_crashes(
    argv: list[str], out: str, stubs: Any, tmp_path_factory: pytest.TempPathFactory, capsys: Any
) -> None:
    t = tmp_path_factory.mktemp("fuzz")
    (t / "exists.txt").write_text("keep me\n")
    (t / "dir").mkdir()
    (t / "dir" / "f").write_text("x")
    (t / "binary.bin").write_bytes(bytes(range(256)))
    (t / "track.csv").write_text((ROOT / "data" / "sample_track.csv").read_text())
    os.mkfifo(t / "fifo")
    for name, target in (("link_zero", "/dev/zero"), ("link_dir", "dir"), ("dangling", "no")):
        (t / name).symlink_to(target)
    ro = "/sys/kernel" if os.geteuid() == 0 else str(_readonly(t))
    abbreviated = [a for a in argv if a.startswith("--") and _is_abbreviation(a, argv)]
    argv = [a.replace("$T", str(t)).replace("$RO", ro) for a in argv]
    repo = Path(__file__).resolve().parents[2]
    before_repo = sorted(os.listdir(repo))
    before = _snapshot(t)
    before_paths = _paths(t)
    cwd = os.getcwd()
    os.chdir(t)
    stdout = sys.stdout
    bad = None if out == "ok" else _BadStdout(errno.ENOSPC if out == "full" else errno.EPIPE)
    if bad is not None:
        sys.stdout = bad  # type: ignore[assignment]
    try:
        rc = main(argv)
    except Reached:
        rc = None
    finally:
        sys.stdout = stdout
        os.chdir(cwd)
    _, err = capsys.readouterr()
    assert "Traceback" not in err
    if bad is not None and bad.written:  # the command printed: the stream's failure decides
        if out == "closed":
            assert rc == 141 and err == "", f"exit {rc} for a closed pipe, {argv}: {err[-300:]}"
            return
        assert rc == 2 and "cannot write the output to stdout" in err, f"{argv}: {err[-300:]}"
        return
    assert rc in (None, 0, 2), f"exit {rc} for {argv}: {err[-500:]}"
    if abbreviated:  # refused (by it, or by an earlier mistake on the line), never reached
        assert rc == 2, f"{abbreviated} accepted in {argv}"
    if rc == 2:
        assert "error" in err, f"exit 2 without a message for {argv}"
        tokens = {a for a in argv[1:] if a} | {a.lstrip("-") for a in argv if a.startswith("--")}
        tokens |= {part for a in argv[1:] for part in a.split(",") if part}  # one item of a list
        tokens |= {a.lstrip("-").replace("-", "_") for a in argv if a.startswith("--")}
        # one of the inputs given, or (for a default) an option or a file by name
        named = (
            any(tok in err for tok in tokens)
            or ("" in argv and "empty" in err)
            or re.search(r"--[a-z]|\S/\S|\.\w{2,5}\b", err)
        )
        assert named or "required" in err, f"the message names none of {argv}: {err[-300:]}"
    if rc == 2:  # refused: every check came before anything was made
        made = sorted(_paths(t) - before_paths)
        assert not made, f"{argv} was refused but made {made[:3]}: {err[-300:]}"
    after = _snapshot(t)
    for path, stamp in before.items():  # existing files unchanged (nothing given --force here)
        if "--force" not in argv:
            assert after.get(path) == stamp, f"{path} changed by {argv}"
    assert sorted(os.listdir(repo)) == before_repo, f"{argv} wrote into the repository"


def _is_abbreviation(flag: str, argv: list[str]) -> bool:
    """Whether ``flag`` is a strict prefix of an option of the command (typed short)."""
    from quadcatch.cli._parser import option_strings

    for prefix, parser in COMMANDS:
        if list(prefix) == argv[: len(prefix)]:
            known = option_strings(parser)
            return flag not in known and any(o.startswith(flag) for o in known)
    return False


def _paths(root: Path) -> set[str]:
    """Every path under ``root``, links not followed (a link to a folder is one entry)."""
    out: set[str] = set()
    for folder, dirs, files in os.walk(root):
        out |= {os.path.join(folder, n) for n in dirs + files}
    return out


def _readonly(t: Path) -> Path:
    ro = t / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    return ro
