"""``quadcatch reproduce`` end to end: every study on the test double, then a small real run on
the simulator with the paper's figures."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from quadcatch.experiments.report import ReproduceConfig, campaign_dir, reproduce
from quadcatch.experiments.studies import ALL_STUDIES, make_study

pytestmark = pytest.mark.integration

DOUBLE_DIR = Path(__file__).resolve().parents[1] / "experiments"


@pytest.fixture
def double_on_path():
    sys.path.insert(0, str(DOUBLE_DIR))
    yield
    sys.path.remove(str(DOUBLE_DIR))


def test_reproduce_quick_runs_every_study_into_one_report_and_resumes(
    tmp_path: Path, double_on_path: None
) -> None:
    cfg = ReproduceConfig(
        quick=True,
        perception="oracle",
        episode_fn="fake_episode:fake_episode",
        extra_figures=False,
        seed=5,
    )
    res = reproduce(tmp_path, cfg, progress=False)
    text = res.report_md.read_text()
    for name in ALL_STUDIES:
        study = make_study(name, quick=True, perception="oracle", seed=5)
        assert f"## {study.title}" in text
        assert (tmp_path / "figures" / f"{name}.png").stat().st_size > 10_000
        for c in study.campaigns:
            folder = campaign_dir(tmp_path, name, c.name)
            on_disk = json.loads((folder / "summary.json").read_text())
            assert res.summaries[name][c.name] == on_disk
    assert json.loads((tmp_path / "report.json").read_text())["summaries"] == res.summaries
    assert "| center: success [%] (95 % CI) |" in text and "Fisher p" in text
    sizes = {p: p.stat().st_size for p in tmp_path.rglob("results.jsonl")}
    again = reproduce(tmp_path, cfg, progress=False)  # resumes: runs nothing new
    assert again.summaries == res.summaries
    assert {p: p.stat().st_size for p in tmp_path.rglob("results.jsonl")} == sizes


def test_reproduce_cli_on_the_simulator_with_the_paper_figures(tmp_path: Path) -> None:
    from quadcatch.cli.main import main

    rc = main(
        [
            "reproduce",
            "--quick",
            "--perception",
            "oracle",
            "--studies",
            "table1",
            "--throws",
            "1",
            "--out",
            str(tmp_path),
            "--no-progress",
            "--json",
        ]
    )
    assert rc == 0
    text = (tmp_path / "report.md").read_text()
    assert "## Table I" in text and "## Fig. 5" in text and "## Fig. 6" in text
    for fig in ("table1.png", "fig5_prediction.png", "fig6_reach_gmm.png"):
        assert (tmp_path / "figures" / fig).stat().st_size > 10_000
    recs = [
        json.loads(x)
        for x in (tmp_path / "table1" / "center" / "results.jsonl").read_text().splitlines()
    ]
    assert sorted(r["method"] for r in recs) == ["gmm", "min-distance", "plane"]
    assert len({json.dumps(r["result"]["throw"], sort_keys=True) for r in recs}) == 1


def test_reproduce_with_two_workers_shares_one_pool_and_equals_serial(
    tmp_path: Path, double_on_path: None
) -> None:
    base = {
        "quick": True,
        "perception": "oracle",
        "episode_fn": "fake_episode:fake_episode",
        "extra_figures": False,
        "studies": ("table1", "limits", "sweep-noise"),
    }
    serial = reproduce(tmp_path / "s", ReproduceConfig(**base), progress=False)
    parallel = reproduce(tmp_path / "p", ReproduceConfig(**base, workers=2), progress=False)
    assert parallel.summaries == serial.summaries
