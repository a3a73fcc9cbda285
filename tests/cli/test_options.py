"""The one option table (cli/_options.py): a command says what a shared option means for it,
never how it is parsed; every entry is used; and no flag is declared twice except the named
options that only share a name (a file or a folder, other bounds) — a new duplicate fails here."""

from __future__ import annotations

import argparse
import ast
from collections import defaultdict
from pathlib import Path

import pytest

from quadcatch.cli import _args
from quadcatch.cli._options import OPTIONS, add_option
from quadcatch.cli.main import build_parser

CLI = Path(__file__).resolve().parents[2] / "src" / "quadcatch" / "cli"

#: flags declared in more than one command because they are different options under one name
SAME_NAME_OTHER_OPTION = {
    "--out": "a folder (campaign, reproduce, dataset, detector, demo) or a file (the others)",
    "--throws": "tune's sweeps have their own bounds (1 or 2 … 10 000)",
    "--robot": "calibrate: sim or go1; run: sim, go1 or none",
    "--n": "demonstrations vs dataset images: other bounds",
    "--imgsz": "dataset render size vs training size: other defaults",
    "--csv": "demonstrations reads one, sim throw writes one",
    "--conf": "detect's threshold vs detector eval's optional override",
    "--input-hw": "detector quantize vs checkpoint: optional vs required shape",
    "--calib": "detector quantize's calibration images vs checkpoint's",
    "--duration": "run's default 10 s vs sim board's 60 s and their meaning",
}


def _declarations() -> dict[str, list[str]]:
    out: dict[str, list[str]] = defaultdict(list)
    for p in sorted(CLI.glob("*.py")):
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if not (isinstance(node, ast.Call) and node.args):
                continue
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            first = node.args[0]
            flag = str(first.value) if isinstance(first, ast.Constant) else ""
            if name in ("add_argument", "Option") and flag.startswith("--"):
                out[flag].append(p.stem)
    return out


def test_no_flag_is_declared_twice_but_the_named_ones():
    twice = {f for f, where in _declarations().items() if len(where) > 1}
    assert twice == set(SAME_NAME_OTHER_OPTION)


def test_every_shared_option_is_used():
    used = {a.option_strings[0] for a in _walk(build_parser()) if a.option_strings}
    assert set(OPTIONS) <= used


def _walk(parser: argparse.ArgumentParser):
    for a in parser._actions:
        yield a
        if isinstance(a, argparse._SubParsersAction):
            for sub in a.choices.values():
                yield from _walk(sub)


def test_a_command_cannot_parse_a_shared_option_its_own_way():
    p = argparse.ArgumentParser()
    with pytest.raises(TypeError, match="not \\['type'\\]"):
        add_option(p, "--seed", type=int)
    add_option(p, "--seed", default=7, help="the seed of this")
    assert p.parse_args([]).seed == 7
    with pytest.raises(SystemExit):
        p.parse_args(["--seed", "-1"])  # the table's type: _args.seed
    assert OPTIONS["--seed"].type is _args.seed
