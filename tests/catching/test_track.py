"""Track CSVs: parsing with row numbers in every error, the writer round trip, the replay."""

from __future__ import annotations

import numpy as np
import pytest

from quadcatch.catching.estimator import build_estimator
from quadcatch.catching.pipeline import PipelineConfig
from quadcatch.catching.track import parse_track, read_track, replay_track, write_track
from quadcatch.errors import DataError


def test_header_comments_and_blank_lines(tmp_path):
    tr = parse_track("# a comment\n\nt,x,y,z\n0.0,2.0,0.0,0.5\n0.033,1.85,0.0,0.53\n")
    assert len(tr) == 2 and tr.lines == (4, 5)
    np.testing.assert_allclose(tr.p_C_m[1], [1.85, 0.0, 0.53])
    p = write_track(tmp_path / "t.csv", tr.t_s, tr.p_C_m, header="two rows")
    back = read_track(p)
    np.testing.assert_allclose(back.p_C_m, tr.p_C_m)
    assert back.path == str(p)


@pytest.mark.parametrize(
    ("text", "row", "what"),
    [
        ("t,x,y,z\n0,1,2,3\n0.1,1,2\n", 3, "4 comma-separated"),
        ("0,1,2,3\n0.1,1,abc,3\n", 2, "must be numbers"),
        ("0,1,2,3\n0.1,1,nan,3\n", 2, "finite"),
        ("0,1,2,3\n0.2,1,2,3\n0.1,1,2,3\n", 3, "does not increase"),
        ("t,x,y,z\n0,1,2,3\nt,x,y,z\n", 3, "must be numbers"),
    ],
)
def test_malformed_rows_name_their_row(text, row, what):
    with pytest.raises(DataError, match=what) as exc:
        parse_track(text, "track.csv")
    assert exc.value.line == row
    assert f"row {row}" in str(exc.value) and str(exc.value).startswith(f"track.csv:{row}")


def test_empty_and_missing_files(tmp_path):
    with pytest.raises(DataError, match="no data rows"):
        parse_track("# nothing\nt,x,y,z\n")
    with pytest.raises(DataError, match="does not exist"):
        read_track(tmp_path / "nope.csv")


def test_replay_skips_the_hand_phase_and_reports_final_membership():
    taus = np.arange(12) / 30
    rows_t = np.concatenate([-0.2 + np.arange(5) / 30, 0.05 + taus])
    hand = np.array([[2.1 - 0.3 * t, 0.0, 0.45 + 0.2 * t] for t in np.arange(5) / 30])
    fly = np.stack([2.0 - 4.4 * taus, 0 * taus, 0.5 + 1.0 * taus - 4.905 * taus**2], axis=1)
    fly[0] = [2.0, 0.0, 0.5]
    text = "\n".join(
        f"{t},{p[0]},{p[1]},{p[2]}" for t, p in zip(rows_t, np.vstack([hand, fly]), strict=True)
    )
    est = build_estimator(PipelineConfig(method="plane"), (0.2, 0.0, 0.0), None)
    rep = replay_track(parse_track(text), est)
    assert rep.used[:6] == [False] * 6  # the hand phase and the release row before the trigger
    assert all(rep.used[6:])
    # the pipeline's trigger: three fast pairs (rows 5→6, 6→7, 7→8), the confirming rows 6 and 7
    # fed to the fit when it fires at row 8
    assert rep.throw_start_t_s == pytest.approx(rows_t[8])
    assert [r.started for r in rep.rows] == [False] * 8 + [True] * 9
    assert rep.target and rep.target.position_m[0] == pytest.approx(0.25)
    first3 = rep.first_points_predictor(3)
    assert first3 is not None and first3.n_used == 3
