"""``quadcatch predict`` and the pipeline agree on the same track: a simulated episode's logged
measurements, written as a t,x,y,z track, start the throw at the same frame in ``predict`` as
they did in the episode (the same trigger: three fast pairs, the confirming points fed to the
fit) and fit the same first three points. Before the one estimator builder,
``predict`` fired on a single fast pair and fed no confirming points."""

from __future__ import annotations

import json

import numpy as np
import pytest

from quadcatch.catching.episode_log import read_log
from quadcatch.catching.track import write_track
from quadcatch.cli.main import main
from quadcatch.sim.episode import EpisodeConfig, run_episode

pytestmark = pytest.mark.integration


@pytest.mark.parametrize("seed", [0, 3])
def test_predict_starts_the_throw_where_the_pipeline_did(tmp_path, capsys, seed):
    log_path = tmp_path / "ep.jsonl"
    run_episode(EpisodeConfig(method="plane", object_name="D", max_time_s=1.2), seed,
                log_path=str(log_path))  # fmt: skip
    frames = [f for f in read_log(log_path).frames if f["measurement"]["p_C_m"] is not None]
    t = np.array([f["measurement"]["t_capture_s"] for f in frames])
    p = np.array([f["measurement"]["p_C_m"] for f in frames])
    track = write_track(tmp_path / "track.csv", t, p)
    assert main(["predict", str(track), "--method", "plane", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    i_fire = next(i for i, f in enumerate(frames) if f["throw_started"])
    first = frames[i_fire]["prediction"]
    # the same frame fired the trigger (the CSV keeps µs: the times agree to that)
    assert d["throw_start_t"] == pytest.approx(t[i_fire], abs=1e-6)
    row = d["rows"][i_fire]
    assert row["started"] and not d["rows"][i_fire - 1]["started"]
    assert first["n_used"] == row["n_used"] == 3  # the confirming points fed, in both
    assert first["t0"] == pytest.approx(t[i_fire - 2], abs=1e-9)  # the first confirming point
    # (later frames may differ: the pipeline gates outliers with each measurement's
    # covariance, which a t,x,y,z track does not carry)
