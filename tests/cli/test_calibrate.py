"""``quadcatch calibrate delay``: the simulated actuator identified, its compensation written as
a config the episode reads; refusals exit 2."""

from __future__ import annotations

import json

import pytest

from quadcatch.cli.main import main
from quadcatch.config import load_toml


def test_sim_delay_written_as_a_config_the_episode_reads(tmp_path, capsys) -> None:
    out = tmp_path / "calib.toml"
    argv = ["calibrate", "delay", "--delay-ms", "10", "--pulses", "2", "--out", str(out), "--json"]
    assert main(argv) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["delay_s"] == pytest.approx(0.010, abs=3e-4)
    assert d["delay_compensation_s"] == pytest.approx(0.008, abs=4e-4)
    over = load_toml(out)["episode"]["controller_overrides"]
    assert over == {"delay_compensation_s": d["delay_compensation_s"]}
    from quadcatch.sim.episode import EpisodeConfig

    cfg = EpisodeConfig(controller_overrides=over)
    assert cfg.controller_cfg().delay_compensation_s == d["delay_compensation_s"]
    assert main(argv) == 2  # the file exists: --force replaces it
    assert "--force" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--robot", "go1"], "needs --go1-ip"),
        (["--robot", "go1", "--go1-ip", "127.0.0.1"], "--i-understand-the-risks"),
        (["--robot", "go1", "--go1-ip", "127.0.0.1", "--delay-ms", "3"], "simulated actuator"),
        (["--go1-ip", "127.0.0.1"], "are for --robot go1"),
        (["--joint", "RR_hip_joint"], "front joint"),
        (["--torque", "15"], "--torque"),
        (["--out", "x.json"], ".toml"),
    ],
)
def test_refusals_exit_2(argv, message, capsys) -> None:
    assert main(["calibrate", "delay", *argv]) == 2
    assert message in capsys.readouterr().err
