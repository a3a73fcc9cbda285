"""``quadcatch demo``: a missing part fails clearly; one full episode writes its video and plot."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v2 as imageio
import pytest

from quadcatch.cli.main import main

pytestmark = pytest.mark.integration


@pytest.mark.parametrize(
    ("target", "args", "message"),
    [
        (
            "quadcatch.catching.reach_gmm.DEFAULT_GMM_PATH",
            ["--perception", "oracle"],
            "quadcatch demos fit",
        ),
        (
            "quadcatch.perception.detector.shipped_model_path",
            ["--method", "plane"],
            "the shipped detector",
        ),
    ],
)
def test_a_missing_part_is_an_error_naming_how_to_make_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys, target: str, args, message: str
) -> None:
    missing = tmp_path / "nothing-here"
    if target.endswith("shipped_model_path"):
        monkeypatch.setattr(target, lambda: missing / "model.onnx")
    else:
        monkeypatch.setattr(target, missing / "gmm.json")
    rc = main(["demo", "--out", str(tmp_path / "out"), "--no-standup", *args])
    assert rc == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()  # nothing ran


def test_one_full_episode_with_the_stand_up_writes_video_plot_and_outcome(
    tmp_path: Path, capsys
) -> None:
    out = tmp_path / "demo"
    rc = main(
        [
            "demo",
            "--out",
            str(out),
            "--method",
            "plane",
            "--perception",
            "oracle",
            "--json",
            "--view-size",
            "320x240",
        ]
    )
    assert rc == 0
    printed = capsys.readouterr()
    outcome = json.loads(printed.out)
    assert isinstance(outcome["success"], bool) and outcome["standup_success"] is not None
    reader = imageio.get_reader(out / "demo.mp4")
    frame = reader.get_data(0)
    n = reader.count_frames()
    assert frame.shape[1] == 2 * 320 and n > 30  # two views side by side, stand-up + catch
    assert (out / "prediction.png").stat().st_size > 10_000
    saved = json.loads((out / "result.json").read_text())
    assert saved["episode"]["success"] == outcome["success"]
    # one continuous episode: the throw is released after the stand-up, on the same clock (no
    # reset to the kneeling keyframe in between)
    ep = saved["episode"]
    assert ep["extra"]["standup"]["success"] is True
    assert ep["release_t_s"] > 2.0  # the stand-up and its hold came first
    assert ep["t_arrival_s"] > ep["release_t_s"]
    # the episode is the one `quadcatch catch ... --start standup` runs (the replay hint)
    from quadcatch.sim.episode import EpisodeConfig, run_episode

    again = run_episode(
        EpisodeConfig(method="plane", aim="center", object_name="D", start="standup"), ep["seed"]
    ).to_dict()
    assert (again["reason"], again["t_close_s"]) == (ep["reason"], ep["t_close_s"])
