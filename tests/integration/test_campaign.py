"""``quadcatch campaign`` end to end: kill -9 and resume, workers = serial, JSON lines, bad input.

The machinery runs here on the deterministic test double ``tests/experiments/fake_episode.py``
(named by --episode-fn), so these tests check the command and not the physics; the campaign on
the real MuJoCo episode is checked at the end of the file.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[2]
DOUBLE_DIR = ROOT / "tests" / "experiments"
FAKE = "fake_episode:fake_episode"


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = os.pathsep.join([str(DOUBLE_DIR), e.get("PYTHONPATH", "")])
    e.setdefault("MUJOCO_GL", "egl")
    e["OMP_NUM_THREADS"] = "1"
    return e


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    """Run the command in this process (the CLI's own main), capturing stdout/stderr."""
    import contextlib
    import io

    from quadcatch.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    sys.path.insert(0, str(DOUBLE_DIR))
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = main(list(args))
    finally:
        sys.path.remove(str(DOUBLE_DIR))
    return subprocess.CompletedProcess(list(args), rc, out.getvalue(), err.getvalue())


def base(out: Path, *extra: str) -> list[str]:
    return [
        "campaign",
        "--perception",
        "oracle",
        "--throws",
        "6",
        "--seed",
        "3",
        "--episode-fn",
        FAKE,
        "--out",
        str(out),
        "--no-progress",
        *extra,
    ]


def results(out: Path) -> list[dict]:
    return [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines()]


def stable(records: list[dict]) -> list[dict]:
    drop = {"wall_s", "type"}
    return sorted(
        ({k: v for k, v in r.items() if k not in drop} for r in records),
        key=lambda r: (r["index"], r["method"]),
    )


def test_json_lines_then_a_summary_recomputed_from_them(tmp_path: Path) -> None:
    res = cli(*base(tmp_path / "o", "--json"))
    assert res.returncode == 0, res.stderr
    out = [json.loads(x) for x in res.stdout.splitlines()]
    throws, summary = out[:-1], out[-1]
    assert [o["type"] for o in throws] == ["throw"] * 18 and summary["type"] == "summary"
    assert stable(throws) == stable(results(tmp_path / "o"))
    for m in ("plane", "min-distance", "gmm"):
        mine = [t["result"] for t in throws if t["method"] == m]
        ok = [r for r in mine if r["success"]]
        s = summary["methods"][m]
        assert s["success_rate"] == pytest.approx(len(ok) / len(mine))
        lo, hi = s["ci95"]
        assert 0 <= lo <= s["success_rate"] <= hi <= 1
        assert s["mean_power_w"] == pytest.approx(sum(r["mean_power_w"] for r in ok) / len(ok))


def test_kill_9_mid_campaign_then_resume_gives_exactly_n_distinct_throws(
    tmp_path: Path,
) -> None:
    cfg = tmp_path / "slow.toml"
    cfg.write_text("[episode]\nsleep_s = 0.15\n")
    out = tmp_path / "o"
    proc = subprocess.Popen(
        [sys.executable, "-m", "quadcatch.cli.main", *base(out, "--config", str(cfg))],
        env=env(),
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            p = out / "results.jsonl"
            if p.exists() and p.read_text().count("\n") >= 5:
                break
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    n_before = (out / "results.jsonl").read_text().count("\n")
    assert 5 <= n_before < 18
    res = cli(*base(out, "--config", str(cfg)))
    assert res.returncode == 0, res.stderr
    recs = results(out)
    assert len(recs) == 18
    assert len({(r["index"], r["method"]) for r in recs}) == 18
    ref = cli(*base(tmp_path / "ref", "--config", str(cfg)))
    assert ref.returncode == 0, ref.stderr
    assert stable(recs) == stable(results(tmp_path / "ref"))


def test_two_workers_give_the_serial_results(tmp_path: Path) -> None:
    serial = cli(*base(tmp_path / "s"))
    parallel = cli(*base(tmp_path / "p", "--workers", "2"))
    assert serial.returncode == 0 and parallel.returncode == 0, parallel.stderr
    assert stable(results(tmp_path / "s")) == stable(results(tmp_path / "p"))
    s = json.loads((tmp_path / "s" / "summary.json").read_text())
    p = json.loads((tmp_path / "p" / "summary.json").read_text())
    assert s == p


def test_a_user_method_by_import_path(tmp_path: Path) -> None:
    res = cli(
        *base(tmp_path / "o", "--methods", "plane,user_method:Lucky", "--json", "--workers", "2")
    )
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout.splitlines()[-1])
    assert summary["methods"]["user_method:Lucky"]["success_rate"] == 1.0


def test_a_configuration_mismatch_on_resume_is_refused(tmp_path: Path) -> None:
    assert cli(*base(tmp_path / "o")).returncode == 0
    res = cli(*base(tmp_path / "o", "--aim", "low"))
    assert res.returncode == 2
    assert "another configuration (aim: 'center' → 'low')" in res.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--methods", "plane,teleport"], "unknown method 'teleport'"),
        (["--aim", "behind"], "unknown aim 'behind'"),
        (["--object", "Q"], "unknown object 'Q'"),
        (["--methods", "nowhere.mod:Cls"], "cannot import module 'nowhere.mod'"),
        (["--throws", "0"], "argument --throws: must be ≥ 1"),
        (["--config", "/nonexistent.toml"], "--config /nonexistent.toml: no such file"),
    ],
)
def test_bad_input_exits_2_with_a_clear_message(tmp_path: Path, args, message) -> None:
    res = cli(*base(tmp_path / "o", *args))
    assert res.returncode == 2
    assert message in res.stderr
    assert res.stdout == ""


def test_a_corrupt_results_line_is_quarantined_and_the_run_completes(tmp_path: Path) -> None:
    out = tmp_path / "o"
    assert cli(*base(out)).returncode == 0
    path = out / "results.jsonl"
    lines = path.read_text().splitlines(keepends=True)
    n = len(lines)
    lines[2] = "garbage\n"
    path.write_text("".join(lines))
    res = cli(*base(out))
    assert res.returncode == 0, res.stderr
    assert "1 corrupt line(s) (3) moved to" in res.stderr
    assert "garbage" in (out / "results.quarantine.jsonl").read_text()
    assert len(path.read_text().splitlines()) == n  # the lost throw ran again


def test_a_toml_config_file_sets_the_campaign(tmp_path: Path) -> None:
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        '[campaign]\nmethods = ["gmm"]\naim = "low"\nobject = "B"\n[episode]\nsleep_s = 0.0\n'
    )
    res = cli(*base(tmp_path / "o", "--config", str(cfg), "--json"))
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout.splitlines()[-1])
    assert list(summary["methods"]) == ["gmm"]
    assert summary["config"]["aim"] == "low" and summary["config"]["object_name"] == "B"
    bad = tmp_path / "bad.toml"
    bad.write_text("[campain]\n")
    res = cli(*base(tmp_path / "o2", "--config", str(bad)))
    assert res.returncode == 2 and "unknown table(s) campain" in res.stderr


# --- on the real simulator ---------------------------------------------------------------------
def without_timings(records: list[dict]) -> list[dict]:
    out = []
    for r in stable(records):
        res = {k: v for k, v in r["result"].items() if k != "timings"}
        out.append({**r, "result": res})
    return out


def test_real_episodes_two_workers_equal_serial_and_a_user_class_sees_the_same_throws(
    tmp_path: Path,
) -> None:
    args = [
        "campaign",
        "--perception",
        "oracle",
        "--throws",
        "2",
        "--seed",
        "9",
        "--methods",
        "plane,min-distance,user_method:PaperPlane",
        "--no-progress",
    ]
    serial = cli(*args, "--out", str(tmp_path / "s"))
    assert serial.returncode == 0, serial.stderr
    parallel = cli(*args, "--out", str(tmp_path / "p"), "--workers", "2")
    assert parallel.returncode == 0, parallel.stderr
    s, p = results(tmp_path / "s"), results(tmp_path / "p")
    assert len(s) == 6 and without_timings(s) == without_timings(p)
    for i in range(2):
        throws = [r["result"]["throw"] for r in s if r["index"] == i]
        assert len(throws) == 3 and all(t == throws[0] for t in throws)
    user = [r["result"] for r in s if r["method"] == "user_method:PaperPlane"]
    assert all(r["method"] == "user_method:PaperPlane" and r["reason"] != "error" for r in user)
    assert all(isinstance(r["success"], bool) for r in user)


def test_quadcatch_catch_with_a_records_seed_replays_that_throw_exactly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from quadcatch.cli.main import main

    res = cli(
        "campaign",
        "--perception",
        "oracle",
        "--throws",
        "1",
        "--seed",
        "21",
        "--methods",
        "min-distance",
        "--no-progress",
        "--out",
        str(tmp_path / "o"),
    )
    assert res.returncode == 0, res.stderr
    (rec,) = results(tmp_path / "o")
    capsys.readouterr()
    rc = main(
        [
            "catch",
            "--method",
            "min-distance",
            "--aim",
            "center",
            "--object",
            "D",
            "--perception",
            "oracle",
            "--seed",
            str(rec["seed"]),
            "--json",
        ]
    )
    assert rc == 0
    replay = json.loads(capsys.readouterr().out)
    for key in ("success", "reason", "mean_power_w", "target_err_at_close_m", "t_close_s"):
        assert replay[key] == rec["result"][key], key


def test_a_dying_worker_stops_the_campaign_with_a_clear_error_and_keeps_the_file_valid(
    tmp_path: Path,
) -> None:
    from quadcatch.experiments.campaign import (
        CampaignConfig,
        EpisodeFailed,
        read_results,
        run_campaign,
        throw_seed,
    )

    sys.path.insert(0, str(DOUBLE_DIR))
    try:
        cfg = CampaignConfig(
            throws=6,
            seed=3,
            perception="oracle",
            episode_fn=FAKE,
            episode={"die_seed": throw_seed(3, 4), "sleep_s": 0.05},
        )
        with pytest.raises(EpisodeFailed, match="a worker process died"):
            run_campaign(cfg, tmp_path, workers=2, progress=False)
        done = read_results(tmp_path / "results.jsonl", cfg)
    finally:
        sys.path.remove(str(DOUBLE_DIR))
    assert 0 < len(done) < 18
    assert all(idx != 4 for idx, _ in done)
