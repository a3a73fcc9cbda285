"""``quadcatch run``: the simulated run equals ``quadcatch catch``; the real robot is refused
without confirmation; bad combinations and missing hardware are explained."""

from __future__ import annotations

import json

import pytest

from quadcatch.cli.main import main


def run_json(capsys, argv: list[str]) -> tuple[int, list[dict]]:
    rc = main(argv)
    out = capsys.readouterr().out
    return rc, [json.loads(line) for line in out.splitlines() if line.strip()]


def test_sim_run_equals_quadcatch_catch_for_the_same_seed(capsys):
    common = ["--method", "plane", "--seed", "5", "--aim", "center", "--json"]
    rc1, (run,) = run_json(capsys, ["run", "--camera", "sim", "--robot", "sim", *common])
    rc2, (catch,) = run_json(capsys, ["catch", *common])
    assert rc1 == rc2 == 0
    assert (run["camera"], run["robot"]) == ("sim", "sim")
    for d in (run, catch):
        d.pop("timings")  # wall-clock seconds
    run.pop("camera")
    run.pop("robot")
    assert run == catch


def test_sim_without_robot_control_prints_frames_then_the_result(capsys):
    rc, recs = run_json(capsys, ["run", "--camera", "sim", "--robot", "none", "--method", "plane"])
    assert rc == 0
    frames = [r for r in recs if r["type"] == "frame"]
    assert recs[-1]["type"] == "result" and len(frames) == recs[-1]["n_frames"]
    assert all({"measurement", "prediction", "target", "t_s"} <= set(f) for f in frames)
    assert any(f["target"]["position_m"] is not None for f in frames)
    assert all(f["t_s"] >= f["measurement"]["t_available_s"] for f in frames)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--camera", "realsense", "--robot", "go1"], "--i-understand-the-risks"),
        (["--camera", "sim", "--robot", "go1"], "add --go1-ip 127.0.0.1"),
        (
            ["--camera", "sim", "--robot", "go1", "--go1-ip", "127.0.0.1", "--dry-run"],
            "--dry-run sends nothing",
        ),
        (["--camera", "bag:/no/such.bag", "--robot", "none"], "no recording at"),
        (["--camera", "sim", "--robot", "sim", "--dry-run"], "for the real robot"),
        (["--camera", "realsense", "--robot", "none", "--perception", "oracle"], "ground truth"),
        (["--camera", "realsense", "--robot", "none"], "--calibration"),
        (["--camera", "sim", "--robot", "sim", "--seed", "-1"], "--seed"),
        (
            ["--camera", "sim", "--robot", "sim", "--delay-calibration", "c.toml"],
            "--delay-calibration is for the live robot",
        ),
    ],
)
def test_refusals_and_bad_combinations_exit_2(capsys, argv, message):
    assert main(["run", *argv]) == 2
    assert message in capsys.readouterr().err


def test_no_camera_connected_is_a_clear_hardware_error(capsys, tmp_path):
    cal = tmp_path / "cal.toml"
    cal.write_text("[mount]\ntilt_deg = 10.0\nposition_C_m = [0.05, 0.0, 0.3]\n")
    rc = main(["run", "--camera", "realsense", "--robot", "none", "--calibration", str(cal)])
    err = capsys.readouterr().err
    assert rc == 2  # a missing device is the user's to fix, not a bug
    assert "RealSense" in err and "rs-enumerate-devices" in err


def test_delay_calibration_reaches_the_live_controller(tmp_path, capsys):
    """`calibrate delay --out` → `run --delay-calibration`: the live controller closes earlier by
    the identified amount; a file without the value is refused naming the fix."""
    import argparse

    from quadcatch.cli import run as run_cli
    from quadcatch.errors import InputError

    calib = tmp_path / "calib.toml"
    argv = ["calibrate", "delay", "--delay-ms", "6", "--pulses", "2", "--out", str(calib)]
    assert main(argv) == 0
    capsys.readouterr()
    ns = argparse.Namespace(
        delay_calibration=calib, t_thresh=None, method="gmm", predictor="paper",
        processing=0.0, gmm=None, perception="yolo", controller=None,
    )  # fmt: skip
    ccfg = run_cli._catch_settings(ns).controller_config
    assert ccfg.delay_compensation_s == pytest.approx(0.004, abs=4e-4)
    bad = tmp_path / "bad.toml"
    bad.write_text("[episode]\nactuator_delay_s = 0.01\n")
    with pytest.raises(InputError, match="calibrate delay"):
        run_cli._delay_compensation_s(argparse.Namespace(delay_calibration=bad))
