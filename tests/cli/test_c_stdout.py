"""``quadcatch run/calibrate --robot go1``: the SDK binding's C-level prints on file descriptor 1
go to stderr while the command's own output still goes, guarded, to stdout — a reader that
closes the pipe early (``--json | head``) still ends the command with 141, not a traceback."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

SRC = Path(__file__).resolve().parents[2] / "src"

#: what cli/main.py does around a command, with a command that prints like the SDK binding
CHILD = textwrap.dedent(
    """
    import errno, os, sys
    from quadcatch.cli import _streams

    lines = int(sys.argv[1])
    with _streams.guarded_stdout() as out:
        try:
            with _streams.c_stdout_to_stderr():
                os.write(1, b"UDP Initialized\\n")  # the binding's C++, on fd 1
                for i in range(lines):
                    sys.stdout.write(f'{{"i": {i}}}\\n')
                    sys.stdout.flush()
            os.write(1, b"after\\n")  # fd 1 is stdout again
            sys.stdout.flush()
            rc = 0
        except _streams.StdoutFailed as exc:
            _streams.silence_stdout(out.stream)
            rc = _streams.EXIT_CLOSED_PIPE if exc.errno == errno.EPIPE else 2
    sys.exit(rc)
    """
)


def _child(lines: int, **kw: Any) -> subprocess.Popen[bytes]:
    env = dict(os.environ, PYTHONPATH=str(SRC))
    return subprocess.Popen(
        [sys.executable, "-c", CHILD, str(lines)], env=env, stderr=subprocess.PIPE, **kw
    )


def test_c_prints_go_to_stderr_and_python_output_to_stdout() -> None:
    p = _child(3, stdout=subprocess.PIPE)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    assert out.decode().splitlines() == ['{"i": 0}', '{"i": 1}', '{"i": 2}', "after"]
    assert err.decode() == "UDP Initialized\n"


def test_a_closed_pipe_still_ends_with_141() -> None:
    p = _child(10**7, stdout=subprocess.PIPE)
    assert p.stdout is not None
    assert p.stdout.readline() == b'{"i": 0}\n'
    p.stdout.close()  # what `head -1` does
    err = p.stderr.read().decode() if p.stderr else ""
    assert p.wait(timeout=60) == 141, err
    assert err == "UDP Initialized\n"  # no traceback
