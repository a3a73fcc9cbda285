"""``scripts/evaluate_catch_report.py --before``: every figure paired by seed against the tree
before, on hand-made campaign folders with known discordant throws."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from quadcatch.experiments.campaign import RESULTS_NAME
from script_loading import load_script


def _campaign(folder: Path, outcomes: list[bool]) -> None:
    folder.mkdir(parents=True)
    lines = [
        json.dumps({"method": "gmm", "seed": 100 + i, "result": {
            "success": ok, "reason": None if ok else "knocked_away"}})
        for i, ok in enumerate(outcomes)
    ]  # fmt: skip
    (folder / RESULTS_NAME).write_text("\n".join(lines) + "\n")


def test_the_rebaseline_pairs_each_figure_by_seed(tmp_path: Path) -> None:
    report = load_script("evaluate_catch_report")
    before, after = tmp_path / "before", tmp_path / "after"
    # D-center: 2 caught only before, 1 only after, of 10; A-center identical
    _campaign(before / "D-center", [True] * 8 + [False, True])
    _campaign(after / "D-center", [True] * 6 + [False, False, True, True])
    _campaign(before / "A-center", [True, False] * 5)
    _campaign(after / "A-center", [True, False] * 5)
    rows = {r["figure"]: r for r in report.rebaseline(after, before)}
    d = rows["D-center"]
    assert (d["before_only"], d["after_only"], d["throws"]) == (2, 1, 10)
    assert d["diff_points"] == pytest.approx(-10.0)
    assert d["before"].startswith("9/10") and d["after"].startswith("8/10")
    assert not d["within_5"]  # ten throws cannot bound the difference within 5 points
    a = rows["A-center"]
    assert (a["before_only"], a["after_only"], a["mcnemar_p"]) == (0, 0, 1.0)
    assert a["failures_before"] == a["failures_after"] == "knocked away 5"
    assert rows["D-low"]["throws"] == 0  # not run on either tree: reported, not left out
    table = report._rebaseline_markdown(list(rows.values()))
    assert "| D-low | not run |" in table and "| D-center | 9/10" in table
