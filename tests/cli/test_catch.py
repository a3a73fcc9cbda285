"""``quadcatch catch``, ``replay``, ``demos`` and ``tune``: bad inputs give exit 2 with a message
naming the problem; one end-to-end smoke run of catch → log → replay."""

from __future__ import annotations

import json

import numpy as np
import pytest

from quadcatch.catching.demonstrations import Demo, write_csv
from quadcatch.cli.main import main


def _run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.mark.parametrize(
    "argv, msg",
    [
        (["catch", "--method", "nearest"], "unknown catch method"),
        (["catch", "--method", "gmm", "--gmm", "/nonexistent/gmm.json"], "does not exist"),
        (["catch", "--t-thresh", "soon"], "t_thresh"),
        (["catch", "--object", "Z"], "unknown object"),
        (["catch", "--video", "out.avi"], ".mp4"),
        (["catch", "--seed", "-3"], "seed"),
        (["catch", "--predictor", "kalman"], "unknown predictor"),
        (["tune", "t-thresh", "--objects", "A,D", "--throws", "1"], "test object"),
        (["tune", "t-thresh", "--values", "fast"], "t_thresh values"),
        (["tune", "strategy", "--out", "o", "--arrival-offsets-ms", "early"], "milliseconds"),
        (["tune", "strategy", "--out", "o", "--arrival-offsets-ms=0,200"], "±100 ms"),
        (["demos", "fit", "--csv", "/nonexistent/demos.csv"], "does not exist"),
        (["demos", "collect", "--n", "0"], "--n"),
        (["replay", "/nonexistent/log.jsonl"], "does not exist"),
    ],
)
def test_bad_inputs_exit_2_with_a_message(capsys, argv, msg, tmp_path, monkeypatch):
    # in a folder of its own: `demos fit` makes its default output's folder (out/demos) before
    # it finds the CSV missing, which would land in the repository and trip the fuzz test's
    # "wrote into the repository" check when the two run side by side
    monkeypatch.chdir(tmp_path)
    rc, out, err = _run(capsys, *argv)
    assert rc == 2
    assert msg in err
    assert out == ""


def test_malformed_gmm_file(capsys, tmp_path):
    bad = tmp_path / "gmm.json"
    bad.write_text('{"format": "quadcatch.reach_gmm", "version": 1, "weights": [1.0]}')
    rc, _, err = _run(capsys, "catch", "--method", "gmm", "--gmm", str(bad))
    assert rc == 2 and str(bad) in err


def test_corrupt_log(capsys, tmp_path):
    p = tmp_path / "log.jsonl"
    p.write_text('{"type": "header", "format": "quadcatch-episode-log", "version": 1}\n{oops\n')
    rc, _, err = _run(capsys, "replay", str(p))
    assert rc == 2 and f"{p}:2" in err


def test_demos_fit_writes_the_gmm_and_prints_the_bic_table(capsys, tmp_path):
    rng = np.random.default_rng(0)
    pts = np.array([0.22, 0.0, -0.07]) + rng.normal(0, 0.03, (60, 3))
    csv = write_csv([Demo(i, i, "A", (0.2, 0.0, 0.0), tuple(p), tuple(p), tuple(p))
                     for i, p in enumerate(pts)], tmp_path / "d.csv")  # fmt: skip
    out_json = tmp_path / "gmm.json"
    rc, out, _ = _run(capsys, "demos", "fit", "--csv", str(csv), "--out", str(out_json),
                      "--k-max", "3", "--json")  # fmt: skip
    assert rc == 0
    d = json.loads(out)
    assert d["selected_k"] == 1 and [r["k"] for r in d["bic"]] == [1, 2, 3]
    assert json.loads(out_json.read_text())["format"] == "quadcatch.reach_gmm"


@pytest.mark.integration
def test_catch_json_log_and_replay(capsys, tmp_path):
    log = tmp_path / "ep.jsonl"
    rc, out, _ = _run(capsys, "catch", "--method", "min-distance", "--seed", "1", "--json",
                      "--log", str(log))  # fmt: skip
    assert rc == 0
    d = json.loads(out)
    for key in ("success", "reason", "mean_power_w", "mean_power_mech_w", "target_err_at_close_m"):
        assert key in d
    rc, out, _ = _run(capsys, "replay", str(log), "--json")
    assert rc == 0 and json.loads(out)["exact"] is True
    rc, out, _ = _run(capsys, "replay", str(log), "--method", "plane", "--json")
    assert rc == 0 and json.loads(out)["settings"]["method"] == "plane"
