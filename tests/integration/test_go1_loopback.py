"""The loopback episode: a throw whose every command goes through the real SDK binding, UDP on
loopback and the simulated board, with the live run's safety layer, arming and guard
(``quadcatch run --camera sim --robot go1 --go1-ip 127.0.0.1``). What is checked here is the
plumbing (every command crossed the wire and was applied; the run ended by the episode's own
rule; the result is judged like a direct run's); how its outcome and timing compare with the
direct run is measured by ``scripts/loopback_episodes.py`` — timing-dependent, not a test."""

from __future__ import annotations

import json

import numpy as np
import pytest

from quadcatch.cli.main import main
from quadcatch.errors import ConfigError
from quadcatch.experiments.go1_loopback import (
    LoopbackConfig,
    command_latencies,
    run_loopback_episode,
    tick_periods,
)
from quadcatch.hardware.go1_lowlevel import LinkTiming
from quadcatch.robot.safety import SafetyConfig
from quadcatch.sim.episode import REASONS, EpisodeConfig

pytestmark = pytest.mark.integration

#: two shared CI cores hiccup for 10 ms often enough to stop a run; the default watchdog is
#: what the script measures with
RELAXED = SafetyConfig(require_arming=True, stale_state_timeout_s=1.0, max_tick_gap_s=1.0)


def test_a_throw_over_the_wire_is_judged_like_a_direct_one():
    res = run_loopback_episode(
        EpisodeConfig(), 3, LoopbackConfig(safety=RELAXED, power_protect_level=10)
    )
    live, board, r = res.live, res.board, res.result
    assert live.stop_reason == "end of run", live.stop_reason  # the episode's own stop rule
    # every command sent was received and applied (+1: close()'s damping, after the summary)
    assert live.link["sent"] + 1 == board["applied"] == board["received"]
    assert sum(board["malformed"].values()) == 0
    # the judge saw every tick up to its stop rule (the physics ran on for the damped stop)
    assert board["ticks"] - 5 <= r.timings["ticks"] <= board["ticks"] and board["ticks"] > 500
    assert r.success or r.reason in REASONS
    if r.success:
        assert r.mean_power_mech_w is not None and np.isfinite(r.mean_power_mech_w)
    t = res.timing.summary(0.001)
    assert t["ticks"] == live.ticks and np.isfinite(t["latency_median_ms"])
    assert 0.0 < t["latency_median_ms"] < 50.0


def test_latencies_pair_each_command_with_the_first_state_that_reflects_it():
    timing = LinkTiming(
        sent=[(1, 0.000), (2, 0.001), (3, 0.002), (4, 0.003)],
        fresh=[(0.0005, 10, 0), (0.0021, 11, 2), (0.0022, 12, 2), (0.0041, 13, 4)],
    )
    np.testing.assert_allclose(command_latencies(timing), [0.0021, 0.0011, 0.0021, 0.0011])


def test_the_stand_up_start_is_refused():
    with pytest.raises(ConfigError, match="starts kneeling"):
        run_loopback_episode(EpisodeConfig(start="standup"), 0)


def test_quadcatch_run_on_loopback(capsys, tmp_path):
    log = tmp_path / "cmds.jsonl"
    rc = main(["run", "--camera", "sim", "--robot", "go1", "--go1-ip", "127.0.0.1", "--seed",
               "3", "--power-protect", "10", "--command-log", str(log), "--json"])  # fmt: skip
    out = capsys.readouterr().out
    assert rc == 0
    (d,) = [json.loads(line) for line in out.splitlines()]  # stdout: the JSON object only
    assert (d["camera"], d["robot"], d["go1_ip"]) == ("sim", "go1", "127.0.0.1")
    lb = d["loopback"]
    assert lb["live"]["link"]["sent"] + 1 == lb["board"]["applied"] > 10
    assert {"latency_median_ms", "latency_p99_ms", "missed_cycles"} <= set(lb["timing"])
    assert "success" in d and "reason" in d
    n = sum(1 for _ in log.open())
    assert n >= lb["live"]["ticks"]  # every command the safety layer filtered, logged


def test_tick_periods_are_the_gaps_between_the_loops_sends():
    timing = LinkTiming(
        sent=[(1, 0.0100), (2, 0.0110), (3, 0.0125), (4, 0.0135), (5, 0.0900)],
        fresh=[],
    )  # sent[0]: before the loop; sent[4]: close()'s damping, after the loop's stop
    np.testing.assert_allclose(tick_periods(timing, 1, 2), [0.0015, 0.0010])
    assert tick_periods(timing, 1, 0).size == 0
