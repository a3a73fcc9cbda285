"""Replaying an episode log (catching/replay.py): the logged targets reproduced bit for bit from
the settings stored in the header, another method's choice shown, a log written before the
header stored the settings whole still replayed as it ran, and a header without what a replay
needs refused with its line."""

from __future__ import annotations

import pytest
from test_estimator import CENTER, _measurements

from quadcatch.catching.episode_log import EpisodeLog, read_log
from quadcatch.catching.estimator import build_estimator
from quadcatch.catching.replay import replay
from quadcatch.catching.settings import CatchSettings
from quadcatch.config import to_dict
from quadcatch.errors import DataError


def _log(path, header, pcfg):
    est = build_estimator(pcfg, CENTER, -0.3)
    log = EpisodeLog(path, {"center_C_m": list(CENTER), "ground_z_C_m": -0.3, "gmm": None,
                            **header}, ticks=False)  # fmt: skip
    for m in _measurements():
        log.frame(est.process(m, m.t_capture_s))
    log.result({"t_close_s": None})
    log.close()
    return read_log(path)


def test_the_stored_settings_replay_exactly(tmp_path):
    s = CatchSettings(method="plane")
    log = _log(tmp_path / "a.jsonl", {"catch": s.to_dict(), "pipeline": {}}, s.pipeline)
    rep = replay(log)  # the "pipeline" table is not read when the settings are there
    assert rep.exact and rep.n_targets_logged > 0
    assert not replay(log, method="min-distance").exact


def test_an_older_log_replays_as_it_ran(tmp_path):
    """Before the settings were stored whole: the ``pipeline`` table, and before the confirming
    pairs were logged, a trigger on one pair."""
    s = CatchSettings(method="plane", throw_start_confirm_pairs=1)
    pipeline = to_dict(s.pipeline)
    del pipeline["throw_start_confirm_pairs"]
    log = _log(tmp_path / "old.jsonl", {"pipeline": pipeline}, s.pipeline)
    assert replay(log).exact


def test_a_header_without_the_settings_is_refused(tmp_path):
    s = CatchSettings(method="plane")
    log = _log(tmp_path / "b.jsonl", {"pipeline": {"method": "plane"}}, s.pipeline)
    log.header.pop("pipeline")
    with pytest.raises(DataError, match="header lacks replay settings"):
        replay(log)
    log.header["catch"] = {"method": "nearest"}
    with pytest.raises(DataError, match="unknown catch method"):
        replay(log)
