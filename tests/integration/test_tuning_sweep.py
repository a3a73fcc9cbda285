"""The t_thresh sweep runs real episodes: the same rows serially and on local workers."""

from __future__ import annotations

import pytest

from quadcatch.experiments.backends import BackendConfig
from quadcatch.experiments.tuning import sweep_t_thresh

pytestmark = pytest.mark.integration


def test_sweep_rows_do_not_depend_on_the_backend() -> None:
    kw = {"throws_per_object": 2, "seed": 4, "objects": ["A"], "episode": {"perception": "oracle"}}
    seen: list[tuple[int, int]] = []
    serial = sweep_t_thresh(
        [0.06, 0.1],
        progress=lambda d, t: seen.append((d, t)),
        **kw,  # type: ignore[arg-type]
    )
    assert seen == [(i, 4) for i in range(1, 5)]
    pooled = sweep_t_thresh([0.06, 0.1], backend=BackendConfig("local", 2), **kw)  # type: ignore[arg-type]
    assert serial.to_dict() == pooled.to_dict()
    assert [r.n for r in serial.rows] == [2, 2]
