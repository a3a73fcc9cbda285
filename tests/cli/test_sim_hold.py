"""``quadcatch sim hold``: JSON output, bad input → exit 2, video (integration)."""

from __future__ import annotations

import json

import pytest

from quadcatch.cli.main import main


def test_hold_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim", "hold", "--seconds", "0.3", "--json"]) == 0
    out = capsys.readouterr().out
    data = json.loads(out)  # exactly one JSON object on stdout
    for key in ("trunk_pitch_drift_deg", "max_slip_m", "max_torque_ratio", "fell"):
        assert key in data
    assert data["seconds"] == pytest.approx(0.3)
    assert data["max_torque_ratio"] < 1.0
    assert data["fell"] is False


def test_hold_human_output(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim", "hold", "--seconds", "0.1", "--delay-ms", "0", "--lag-ms", "0"]) == 0
    assert "pitch drift" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--seconds", "-1"], "--seconds"),
        (["--seconds", "0"], "--seconds"),
        (["--delay-ms", "0.5"], "whole number of physics steps"),
        (["--lag-ms", "-2"], "--lag-ms"),
    ],
)
def test_bad_input_exits_2(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["sim", "hold", *argv]) == 2
    assert message in capsys.readouterr().err


def test_viewer_without_display_is_refused(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["sim", "hold", "--seconds", "0.1", "--viewer"]) == 2
    assert "needs a display" in capsys.readouterr().err


@pytest.mark.integration
def test_hold_video(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    import imageio.v2 as imageio

    path = tmp_path / "hold.mp4"
    assert main(["sim", "hold", "--seconds", "0.5", "--video", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["video_frames"] == 16  # 30 fps of simulated time: t = 0, 1/30, …, 15/30 s
    reader = imageio.get_reader(str(path))
    frames = [f for f in reader]
    assert len(frames) == 16
    assert frames[0].shape == (480, 640, 3)
    assert frames[0].std() > 5  # a rendered scene, not a blank image


@pytest.mark.integration
def test_video_and_viewer_together_both_see_every_tick(
    tmp_path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """As on the other commands, ``--video`` and ``--viewer`` go together (a stand-in viewer:
    there is no display here)."""
    import quadcatch.cli.sim_hold as sim_hold

    class StandInViewer:
        def __init__(self) -> None:
            self.ticks = 0
            self.closed = False

        def __call__(self, world: object) -> None:
            self.ticks += 1

        def close(self) -> None:
            self.closed = True

    viewer = StandInViewer()
    monkeypatch.setattr(sim_hold, "open_viewer", lambda args: viewer if args.viewer else None)
    path = tmp_path / "hold.mp4"
    argv = ["sim", "hold", "--seconds", "0.2", "--video", str(path), "--viewer", "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["video_frames"] == 7 and path.is_file()  # t = 0, 1/30, …, 6/30 s
    assert viewer.ticks == 199 and viewer.closed  # after each of the 199 steps to t = 0.2 s
