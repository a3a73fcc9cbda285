"""``quadcatch predict`` end to end on the bundled sample track: every method, JSON shape,
the plot, and exit status 2 with the row number on bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quadcatch.catching.reach_gmm import ReachGmm
from quadcatch.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "data" / "sample_track.csv"
CENTER = "0.215,0,-0.067"


def run_json(capsys, *args):
    rc = main(["predict", str(SAMPLE), *args, "--json"])
    out = capsys.readouterr().out
    assert rc == 0
    return json.loads(out)  # stdout is exactly one JSON object


@pytest.fixture(scope="module")
def gmm_file(tmp_path_factory):
    rng = np.random.default_rng(0)
    pts = rng.multivariate_normal([0.22, 0.0, -0.07], np.diag([0.02, 0.04, 0.03]) ** 2, 100)
    return ReachGmm.fit(pts, k_max=3, seed=0).save(tmp_path_factory.mktemp("gmm") / "gmm.json")


@pytest.mark.parametrize("method", ["plane", "min-distance", "gmm"])
def test_every_method_gives_a_catch(capsys, method, gmm_file):
    extra = {"plane": [], "min-distance": ["--center", CENTER], "gmm": ["--gmm", str(gmm_file)]}
    d = run_json(capsys, "--method", method, *extra[method])
    n_rows = len(SAMPLE.read_text().strip().splitlines()) - 4  # 3 comment lines + header
    assert len(d["used"]) == n_rows == len(d["rows"])
    assert d["used"][0] is False and d["used"][-1] is True  # hand phase first, then the flight
    assert set(d["coefficients"]) == {"x", "y", "z"} and len(d["coefficients"]["z"]) == 3
    # the pipeline's trigger fires on the third fast row pair; its two confirming rows are in the
    # fit, so the fit starts two rows before the trigger fired
    first_used = next(r["t"] for r, u in zip(d["rows"], d["used"], strict=True) if u)
    assert d["t0"] == pytest.approx(first_used) and d["throw_start_t"] > d["t0"]
    assert sum(r["started"] for r in d["rows"]) == sum(d["used"]) - 2
    c = d["catch"]
    assert c is not None and len(c["position"]) == 3 and c["t"] > d["now"]
    # the sample throw is aimed at the nominal centre and arrives at t = 0.75 s
    assert c["t"] == pytest.approx(0.75, abs=0.03)
    np.testing.assert_allclose(c["position"], [0.22, 0.0, -0.07], atol=0.06)
    if method == "plane":
        assert c["position"][0] == pytest.approx(0.25)


@pytest.mark.parametrize("predictor", ["paper", "ols", "known-g", "weighted"])
def test_every_predictor(capsys, predictor):
    d = run_json(capsys, "--method", "plane", "--predictor", predictor, "--x-offset", "0.3")
    assert d["predictor"] == predictor and d["catch"]["position"][0] == pytest.approx(0.3)


def test_default_center_comes_from_the_robot(capsys):
    d = run_json(capsys, "--method", "min-distance")
    assert d["catch"] is not None


def test_human_output_and_plot(capsys, tmp_path):
    png = tmp_path / "fig" / "pred.png"
    rc = main(
        ["predict", str(SAMPLE), "--method", "min-distance", "--center", CENTER, "--plot", str(png)]
    )
    out = capsys.readouterr()
    assert rc == 0
    assert "coefficients" in out.out and "catch (now =" in out.out
    assert png.exists() and png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_not_enough_rows_is_a_result_not_an_error(capsys, tmp_path):
    p = tmp_path / "short.csv"
    p.write_text("0.0,2.0,0,0.5\n0.033,1.85,0,0.53\n")
    rc = main(["predict", str(p), "--method", "plane", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["catch"] is None and d["catch_reason"] == "no_prediction"
    assert d["coefficients"] is None and d["t0"] is None


@pytest.mark.parametrize(
    ("text", "row"),
    [
        ("t,x,y,z\n0.0,2.0,0,0.5\n0.033,1.85,0\n", 3),
        ("0.0,2.0,0,0.5\n0.033,1.85,zero,0.5\n", 2),
        ("0.0,2.0,0,0.5\n0.033,1.85,0,0.5\n0.02,1.8,0,0.5\n", 3),
    ],
)
def test_malformed_row_exits_2_with_its_row_number(capsys, tmp_path, text, row):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    rc = main(["predict", str(p), "--method", "plane"])
    err = capsys.readouterr().err
    assert rc == 2
    assert f"row {row}" in err and str(p) in err


@pytest.mark.parametrize(
    ("args", "what"),
    [
        (["--method", "min-distance", "--center", "1,2"], "--center"),
        (["--method", "plane", "--x-offset", "-1"], "body plane"),
        (["--method", "plane", "--start-speed", "0"], "--start-speed"),
    ],
)
def test_bad_arguments_exit_2(capsys, args, what):
    rc = main(["predict", str(SAMPLE), *args])
    assert rc == 2 and what in capsys.readouterr().err


def test_gmm_defaults_to_the_shipped_mixture(capsys):
    d = run_json(capsys, "--method", "gmm")
    assert d["catch"] is not None


def test_bad_gmm_file_exits_2(capsys, tmp_path):
    p = tmp_path / "g.json"
    p.write_text("{}")
    rc = main(["predict", str(SAMPLE), "--method", "gmm", "--gmm", str(p)])
    assert rc == 2 and "reach GMM" in capsys.readouterr().err
    rc = main(["predict", str(SAMPLE), "--method", "gmm", "--gmm", str(tmp_path / "no.json")])
    assert rc == 2 and "does not exist" in capsys.readouterr().err


def test_missing_track_exits_2(capsys, tmp_path):
    assert main(["predict", str(tmp_path / "none.csv"), "--method", "plane"]) == 2
    assert "no such file" in capsys.readouterr().err


def test_sample_track_is_reproducible(tmp_path):
    out = tmp_path / "again.csv"
    subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "make_sample_track.py"), "--out", str(out)],
        check=True,
        capture_output=True,
    )
    assert out.read_bytes() == SAMPLE.read_bytes()
