"""The dataset / detector / detect commands: --help works, bad input exits 2 with a message that
names the problem (no model, torch or rendering needed)."""

from __future__ import annotations

import pytest

from quadcatch.cli.main import main


@pytest.mark.parametrize(
    "argv",
    [
        ["dataset", "make", "--help"],
        ["detector", "train", "--help"],
        ["detector", "eval", "--help"],
        ["detect", "--help"],
    ],
)
def test_help(argv, capsys):
    assert main(argv) == 0
    assert "usage" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["dataset", "make", "--out", "{tmp}/d", "--frame-size", "640by480"], "frame-size"),
        (["dataset", "make", "--out", "{tmp}/d", "--objects", "A,X"], "--objects"),
        (["dataset", "make", "--out", "{tmp}/d", "--objects", "A,D"], "both training and test"),
        (["dataset", "make", "--out", "{tmp}/d", "--backgrounds", "grid,rings"], "held out"),
        (["dataset", "make", "--out", "{tmp}/d", "--object-camouflage", "2"], "camouflage"),
        (["dataset", "make", "--out", "{tmp}/d", "--moving-empty", "-1"], "--moving-empty"),
        (["dataset", "make", "--out", "{tmp}/d", "--empty-fraction", "1"], "room for the object"),
        (["detector", "train", "--data", "{tmp}/missing"], "dataset yaml"),
        (["detector", "train", "--data", "{tmp}", "--model", "yolov8n.pt"], "cannot be downloaded"),
        (["detector", "eval", "--data", "{tmp}/missing"], "not a dataset"),
        (["detect", "{tmp}/missing.png"], "no such file"),
        (["detect", "{tmp}/junk.png"], "not a readable image"),
    ],
)
def test_bad_input_exits_2(argv, message, tmp_path, capsys):
    (tmp_path / "junk.png").write_bytes(b"not a png")
    (tmp_path / "data.yaml").write_text("path: x\n")
    code = main([a.replace("{tmp}", str(tmp_path)) for a in argv])
    assert code == 2
    assert message in capsys.readouterr().err
