"""Campaigns on a local Ray instance (``ray.init(num_cpus=2)``, as CI runs it): the same
per-throw records as a serial run, resume, a shared executor, a dead worker."""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from quadcatch.experiments.backends import BackendConfig, RayExecutor
from quadcatch.experiments.campaign import (
    CampaignConfig,
    EpisodeFailed,
    campaign_executor,
    read_results,
    run_campaign,
    throw_seeds,
)

pytestmark = pytest.mark.integration

#: where the campaign test double lives (Ray's workers import it by name)
FAKE_DIR = Path(__file__).resolve().parents[1] / "experiments"
FAKE = "fake_episode:fake_episode"


def _strip(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Records without what the clock measured (wall time, per-tick timings)."""
    out = []
    for r in records:
        r = {k: v for k, v in r.items() if k != "wall_s"}
        if isinstance(r["result"], dict):
            r["result"] = {k: v for k, v in r["result"].items() if k != "timings"}
        out.append(r)
    return out


# --- on a local Ray instance --------------------------------------------------------------------
@pytest.fixture(scope="module")
def ray_local() -> Any:
    import ray  # the [cluster] extra; part of [dev], so CI has it

    sys.path.insert(0, str(FAKE_DIR))  # the driver imports the double too
    path = os.pathsep.join([str(FAKE_DIR), os.environ.get("PYTHONPATH", "")]).strip(os.pathsep)
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        configure_logging=False,
        runtime_env={"env_vars": {"PYTHONPATH": path, "OMP_NUM_THREADS": "1"}},
    )
    yield ray
    ray.shutdown()
    sys.path.remove(str(FAKE_DIR))


def _sim_config(throws: int) -> CampaignConfig:
    return CampaignConfig(throws=throws, seed=31, perception="oracle", methods=("gmm", "plane"))


def test_ray_campaign_matches_a_serial_one_and_resumes(ray_local: Any, tmp_path: Path) -> None:
    cfg = _sim_config(3)
    serial = run_campaign(cfg, tmp_path / "serial", progress=False)
    # a campaign interrupted after its first record, resumed on Ray
    part = tmp_path / "ray"
    part.mkdir()
    shutil.copy(tmp_path / "serial" / "manifest.json", part / "manifest.json")
    first = (tmp_path / "serial" / "results.jsonl").read_text().splitlines()[0]
    (part / "results.jsonl").write_text(first + "\n")
    res = run_campaign(cfg, part, backend=BackendConfig("ray", 2), progress=False)
    assert res.resumed == 1
    assert _strip(res.records) == _strip(serial.records)  # per-throw results identical
    on_disk = read_results(part / "results.jsonl", cfg)
    assert len(on_disk) == 6  # only the driver wrote, each (throw, method) once
    for rec in res.records:
        assert rec["host"]["cpu"] and "mujoco" in rec["host"]["versions"]
    manifest = json.loads((part / "manifest.json").read_text())
    assert manifest["resumes"][0]["records_before"] == 1


def test_ray_executor_shared_by_campaigns(ray_local: Any, tmp_path: Path) -> None:
    fake = FAKE
    cfg = CampaignConfig(throws=4, seed=5, perception="oracle", episode_fn=fake)
    serial = run_campaign(cfg, tmp_path / "serial", progress=False)
    pool = campaign_executor(BackendConfig("ray", 2), fake)
    assert isinstance(pool, RayExecutor)
    try:
        a = run_campaign(cfg, tmp_path / "a", executor=pool, progress=False)
        b = run_campaign(cfg, tmp_path / "b", executor=pool, progress=False)
    finally:
        pool.shutdown()
    assert _strip(a.records) == _strip(b.records) == _strip(serial.records)
    assert ray_local.is_initialized()  # a session the caller started is left running


def test_executor_map_keeps_the_order(ray_local: Any) -> None:
    ex = RayExecutor()
    try:
        assert list(ex.map(abs, [-3, 2, -1])) == [3, 2, 1]
    finally:
        ex.shutdown()
    with pytest.raises(RuntimeError, match="after shutdown"):
        ex.submit(abs, 1)


def test_a_dead_ray_worker_stops_the_campaign_keeping_the_rest(
    ray_local: Any, tmp_path: Path
) -> None:
    fake = FAKE
    die = throw_seeds(9, 3)[2]
    cfg = CampaignConfig(
        throws=3,
        seed=9,
        perception="oracle",
        methods=("gmm",),
        episode_fn=fake,
        episode={"die_seed": die},
    )
    with pytest.raises(EpisodeFailed, match="worker process died"):
        run_campaign(cfg, tmp_path, backend=BackendConfig("ray", 2), progress=False)
    kept = read_results(tmp_path / "results.jsonl", cfg)
    assert all(seed != die for seed in (r["seed"] for r in kept.values()))
    # the campaign's stop force-cancels the tasks still running, and Ray kills their workers
    # asynchronously: a task scheduled meanwhile can land on a dying worker (seen once on a
    # loaded 2-core machine). Let the instance settle, so that the order of the tests is free.
    _wait_until_healthy(ray_local)


def _wait_until_healthy(ray: Any, tries: int = 20) -> None:
    ping = ray.remote(num_cpus=1, max_retries=0)(lambda x: abs(x))  # by value: no import
    for _ in range(tries):
        try:
            if ray.get([ping.remote(-1) for _ in range(2)], timeout=30) == [1, 1]:
                return
        except ray.exceptions.RayError:
            time.sleep(0.5)
    raise AssertionError(f"the local Ray instance did not recover in {tries} tries")
