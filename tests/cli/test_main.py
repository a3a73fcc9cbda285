"""The entry point's logging: notes and errors on stderr through :mod:`logging`, ``-q`` / ``-v``,
results on stdout, and nothing left configured once a command returns."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from quadcatch.cli._common import ProgressBars, log, print_json, show_progress
from quadcatch.cli.main import cli_logging, main


def test_notes_go_to_stderr_and_quiet_keeps_only_warnings(capsys):
    with cli_logging():
        log("a note")
        logging.getLogger("quadcatch.sim").debug("a detail")
        logging.getLogger("somepackage").info("another package's chatter")
    out, err = capsys.readouterr()
    assert out == "" and err == "a note\n"
    with cli_logging(quiet=True):
        log("a note")
        logging.getLogger("quadcatch.sim").warning("a warning")
        assert not show_progress()
    assert capsys.readouterr().err == "a warning\n"


def test_verbose_adds_debug_messages_with_their_logger(capsys):
    with cli_logging(verbose=1):
        logging.getLogger("quadcatch.sim").debug("a detail")
        logging.getLogger("somepackage").debug("hidden at -v")
    assert capsys.readouterr().err == "DEBUG quadcatch.sim: a detail\n"
    with cli_logging(verbose=2):
        logging.getLogger("somepackage").debug("shown at -vv")
    assert "somepackage: shown at -vv" in capsys.readouterr().err


def test_logging_is_restored_after_a_command(tmp_path, capsys):
    root = logging.getLogger()
    before = (list(root.handlers), root.level, logging.getLogger("quadcatch").level)
    # an error is still reported with -q, on stderr, with exit status 2
    assert main(["-q", "detect", str(tmp_path / "missing.png")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and "quadcatch detect: error:" in err and "no such file" in err
    after = (list(root.handlers), root.level, logging.getLogger("quadcatch").level)
    assert after == before


def test_quiet_and_verbose_exclude_each_other(capsys):
    assert main(["-q", "-v", "detect", "x.png"]) == 2
    assert "not allowed with" in capsys.readouterr().err


def test_progress_bars_are_off_without_a_terminal(capsys):
    with cli_logging(), ProgressBars("item") as bars:  # pytest's stderr is no terminal
        for i in range(1, 4):
            bars.update("work", i, 3, extra=i)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("quiet", [False, True])
def test_progress_bars_follow_quiet_on_a_terminal(quiet, monkeypatch, capsys):
    import sys

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    with cli_logging(quiet=quiet), ProgressBars("item") as bars:
        bars.update("work", 2, 2)
    err = capsys.readouterr().err
    assert ("work: 100%" in err) != quiet


def test_json_output_writes_a_non_finite_number_as_null(capsys):
    print_json({"latency_ms": float("nan"), "power_w": np.float64(np.inf), "ok": [1.5, 2]})
    assert json.loads(capsys.readouterr().out) == {"latency_ms": None, "power_w": None,
                                                   "ok": [1.5, 2]}  # fmt: skip
