"""Reading a Rerun recording back (shared by the recording tests)."""

from __future__ import annotations

import collections
from pathlib import Path


def read_rrd(path: Path) -> tuple[dict[str, int], set[str]]:
    """Rows per entity and the timelines of a recording file, through the SDK's RRD reader."""
    from rerun.chunk import RrdReader

    rows: collections.Counter[str] = collections.Counter()
    timelines: set[str] = set()
    for chunk in RrdReader(path).stream().to_chunks():
        rows[chunk.entity_path] += chunk.num_rows
        timelines |= set(chunk.timeline_names)
    return dict(rows), timelines
