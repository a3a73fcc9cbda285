"""``--rerun FILE.rrd`` on ``catch`` and ``run``: the file is checked before any work, written
only once complete, and reads back with the Rerun SDK holding the episode on one timeline."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from quadcatch.cli.main import main
from rrd_reading import read_rrd


def test_catch_writes_a_recording_of_the_episode(tmp_path: Path, capsys) -> None:
    rrd = tmp_path / "catch.rrd"
    argv = ["catch", "--method", "plane", "--seed", "3", "--json", "--rerun", str(rrd)]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["rerun"] == str(rrd)
    assert [p.name for p in tmp_path.iterdir()] == ["catch.rrd"]  # no partial file left
    rows, timelines = read_rrd(rrd)
    assert timelines == {"episode_time"}
    ticks = int(d["timings"]["ticks"])
    assert rows["/world/robot/closed"] == ticks
    for entity in ("feet/true", "feet/desired"):
        assert rows[f"/world/robot/{entity}"] == ticks + 1  # + the static style
    assert rows["/world/object/position"] == rows["/world/contacts"] == ticks + 1
    n_measured = rows["/world/object/measurements"]
    assert 0 < n_measured <= d["n_frames"]
    assert rows["/world/object/covariance"] == n_measured
    assert rows["/world/prediction/path"] >= 1 and rows["/world/prediction/catch_point"] >= 1
    assert rows["/world/object/true_path"] == 1
    assert rows["/world/camera"] == d["n_frames"]  # every frame's pose
    assert rows["/notes"] == 1  # oracle perception: what is logged instead of an image
    assert (rows.get("/world/robot/feet/catch_target") == 1) == (d["t_close_s"] is not None)


def test_the_recording_file_is_checked_before_any_work(tmp_path: Path, capsys) -> None:
    assert main(["catch", "--rerun", str(tmp_path / "x.mp4")]) == 2
    assert ".rrd" in capsys.readouterr().err
    (tmp_path / "old.rrd").write_text("keep me")
    assert main(["catch", "--rerun", str(tmp_path / "old.rrd")]) == 2
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "old.rrd").read_text() == "keep me"


def test_run_on_the_simulator_records_without_changing_the_episode(tmp_path: Path, capsys):
    rrd = tmp_path / "run.rrd"
    argv = ["--method", "plane", "--seed", "4", "--json"]
    assert main(["run", "--camera", "sim", "--robot", "sim", *argv, "--rerun", str(rrd)]) == 0
    recorded = json.loads(capsys.readouterr().out)
    assert main(["catch", *argv]) == 0
    plain = json.loads(capsys.readouterr().out)
    rows, timelines = read_rrd(rrd)
    assert timelines == {"episode_time"}
    assert rows["/world/robot/closed"] == int(recorded["timings"]["ticks"])
    assert rows["/world/object/measurements"] >= 1
    for d in (recorded, plain):
        d.pop("timings")
    for k in ("camera", "robot", "rerun"):
        recorded.pop(k)
    assert recorded == plain  # the recording only reads


@pytest.mark.integration
def test_the_demo_records_into_its_folder_and_replaces_its_own_recording(tmp_path, capsys):
    out = tmp_path / "demo"
    argv = [
        "demo",
        "--out",
        str(out),
        "--no-standup",
        "--perception",
        "oracle",
        "--method",
        "plane",
        "--view-size",
        "64x64",
        "--json",
        "--rerun",
        str(out / "demo.rrd"),
    ]
    for _ in range(2):  # the second run replaces the demo's own folder, recording included
        assert main(argv) == 0
        d = json.loads(capsys.readouterr().out)
    assert d["rerun"] == str(out / "demo.rrd")
    rows, timelines = read_rrd(out / "demo.rrd")
    assert timelines == {"episode_time"}
    assert rows["/world/object/measurements"] >= 3 and rows["/world/prediction/path"] >= 1
    assert rows["/world/robot/feet/true"] == rows["/world/robot/closed"] + 1
