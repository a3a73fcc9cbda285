"""The episode log (catching/episode_log.py): a corrupt or truncated file is refused naming its
line; the result line stays a result whatever its own ``type``."""

from __future__ import annotations

import pytest

from quadcatch.catching.episode_log import EpisodeLog, read_log
from quadcatch.errors import DataError


@pytest.mark.parametrize(
    "text, msg",
    [
        ("", "empty episode log"),
        ("not json\n", "not a JSON line"),
        ('{"type": "frame"}\n', "header"),
        ('{"type": "header", "format": "quadcatch-episode-log", "version": 99}\n', "version"),
        ('{"type": "header", "format": "quadcatch-episode-log", "version": 1}\n'
         '{"type": "frame", "t_processed_s": 0.1}\n', "malformed frame"),
        ('{"type": "header", "format": "quadcatch-episode-log", "version": 1}\n'
         '{"type": "weird"}\n', "unknown record type"),
    ],
)  # fmt: skip
def test_corrupt_logs_are_refused_with_their_line(tmp_path, text, msg):
    p = tmp_path / "bad.jsonl"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(DataError, match=msg):
        read_log(p)
    with pytest.raises(DataError, match="does not exist"):
        read_log(tmp_path / "missing.jsonl")


def test_a_result_with_its_own_type_stays_the_result(tmp_path):
    """A live run's summary (``type: summary``) is the log's result line, readable again (it
    once replaced the record's type and made the log unreadable)."""
    p = tmp_path / "live.jsonl"
    log = EpisodeLog(p, {"pipeline": {}})
    log.result({"type": "summary", "frames": 3})
    log.close()
    back = read_log(p)
    assert back.result == {"type": "result", "kind": "summary", "frames": 3}
    assert back.header["format"] == "quadcatch-episode-log"
