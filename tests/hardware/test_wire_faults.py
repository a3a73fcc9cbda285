"""Faults on the wire, through the real SDK binding and UDP on loopback: the simulated board
(realtime) drops, delays, corrupts, freezes or withholds its LowStates, or stops; the adapter and
the safety layer react as they would on the robot. The robot holds its kneel through SafeRobot
throughout.

The watchdog here is 50 ms (``STALE_S``), not the default 10 ms: two shared CI cores hiccup for
10 ms often enough to trip it for no wire reason; every reaction below is the same at any
timeout, and ``scripts/loopback_episodes.py`` measures them with the defaults."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pytest
from go1_link import board_and_robot, is_damping, wait_for

from quadcatch.robot.safety import SafeRobot, SafetyConfig
from quadcatch.sim.go1_board import BoardConfig, BoardCounts, WireFault
from quadcatch.sim.world import World

STALE_S = 0.05
SAFETY = SafetyConfig(stale_state_timeout_s=STALE_S, max_tick_gap_s=0.25)
#: for the faults that must not stop the loop: twice the margin against a CI hiccup
TOLERANT = SafetyConfig(stale_state_timeout_s=2 * STALE_S, max_tick_gap_s=0.25)
KD_STOP = SAFETY.kd_stop_nms_rad


@pytest.fixture(scope="module")
def world() -> World:
    return World()


def hold(robot: SafeRobot, world: World, seconds: float) -> float | None:
    """Command the kneel hold for ``seconds`` of wall time or until the safety layer stops;
    the wall time of the stop after the start [s] (None: no stop)."""
    t0 = time.monotonic()
    cmd = world.kneel_hold_command()
    while time.monotonic() - t0 < seconds:
        robot.command(cmd)
        robot.step()
        if robot.stopped:
            robot.step()  # the damped stop goes out
            return time.monotonic() - t0
    return None


@dataclass
class Outcome:
    """What a hold against a faulty board gave."""

    t_stop: float | None  # when the safety layer stopped, after the start [s]
    why: str  # its stop reason
    applied: list  # the commands the board applied
    counts: dict  # the adapter's link counts
    board: BoardCounts


def run_with(world: World, *faults: WireFault, seconds: float = 0.6, safety=SAFETY):
    """The hold against a board with ``faults``."""
    world.reset(0)
    cfg = BoardConfig(max_run_s=30.0, record=True, faults=faults)
    with board_and_robot(world, cfg) as (board, raw, clock):
        robot = SafeRobot(raw, safety, wall_clock=clock)
        t_stop = hold(robot, world, seconds)
        time.sleep(0.02)  # what was sent reaches the board
        applied = list(board.applied)
        counts = raw.link_counts()
    return Outcome(t_stop, robot.stop_reason or "", applied, counts, board.counts)


def damped(applied) -> bool:
    return is_damping(applied[-1].command, KD_STOP)


def test_single_dropped_states_are_tolerated(world):
    o = run_with(world, WireFault("drop", 0.1, 0.4, every=2), safety=TOLERANT)
    assert o.t_stop is None, o.why
    # counts, not rates: a loaded machine's board runs behind (its slipped ticks send nothing)
    assert o.board.states_withheld > 10
    assert o.counts["recv_nothing"] > 10  # the cycles that found no new state
    assert not damped(o.applied)


def test_a_burst_of_drops_trips_the_stale_state_watchdog(world):
    o = run_with(world, WireFault("drop", 0.1, 0.5))
    assert o.t_stop is not None and "stale state" in o.why
    assert damped(o.applied)  # the board, still listening, got the damped stop


def test_a_small_constant_delay_is_invisible_to_the_watchdog(world):
    """States 5 ms late still arrive every millisecond: the state's time is its arrival, so the
    watchdog cannot see a constant latency (documented); the loop acts on older states."""
    o = run_with(world, WireFault("delay", 0.1, 0.5, delay_s=0.005), safety=TOLERANT)
    assert o.t_stop is None, o.why
    assert o.board.states_delayed > 20


def test_a_long_delay_trips_the_watchdog(world):
    o = run_with(world, WireFault("delay", 0.1, 0.5, delay_s=4 * STALE_S))
    assert o.t_stop is not None and "stale state" in o.why
    assert damped(o.applied)


def test_a_stale_tick_trips_the_watchdog(world):
    """The board keeps answering, always the same LowState (a hung controller): the adapter
    takes an unchanged tick for no news, the state ages, the watchdog trips."""
    o = run_with(world, WireFault("stale_tick", 0.1))
    assert o.t_stop is not None and "stale state" in o.why
    assert o.counts["repeated_tick"] > 0
    assert damped(o.applied)


def test_crc_errors_are_rejected_by_the_binding_and_trip_the_watchdog(world):
    o = run_with(world, WireFault("bad_crc", 0.1))
    assert o.t_stop is not None and "stale state" in o.why
    assert o.counts["recv_rejected"] > 5  # Recv() returned −3: the binding's own CRC check
    assert o.board.states_corrupted > 5
    assert damped(o.applied)


def test_a_silent_board_gets_the_damped_stop(world):
    """The board goes mute (still receiving): the damped stop arrives within the stale timeout
    plus a few ticks (bound: 1 s, a loaded CI machine); measured by the loopback script."""
    o = run_with(world, WireFault("mute", 0.2))
    assert o.t_stop is not None and "stale state" in o.why
    first = next(a for a in o.applied if is_damping(a.command, KD_STOP))
    took = first.t_s - 0.2
    # the watchdog ages the state from the last one received, up to a tick (1 ms) before the mute
    # began, and acts on a control tick: the stop comes at least STALE_S − 2 ticks after it
    assert STALE_S - 0.002 <= took < 1.0


def test_a_board_that_stops_leaves_the_loop_stopped(world):
    world.reset(0)
    with board_and_robot(world) as (board, raw, clock):
        robot = SafeRobot(raw, SAFETY, wall_clock=clock)
        assert hold(robot, world, 0.1) is None
        board.stop()  # the board process is gone: nothing answers, nothing is heard
        t_stop = hold(robot, world, 2.0)
    assert t_stop is not None and t_stop < 1.0  # the stale timeout after the last state
    assert "stale state" in robot.stop_reason
    last = robot.last_sent  # the damped stop was sent all the same (it reaches nobody)
    assert last is not None and np.all(last.kp_nm_rad == 0.0) and np.all(last.kd_nms_rad == KD_STOP)


def test_the_guard_damps_a_hung_loop_through_the_wire(world):
    world.reset(0)
    with board_and_robot(world, BoardConfig(max_run_s=30.0, record=True)) as (board, raw, clock):
        robot = SafeRobot(raw, SAFETY, wall_clock=clock)
        assert hold(robot, world, 0.1) is None
        t_hang = board.clock() - board.t_start_s  # Python stops calling step()
        wait_for(lambda: any(is_damping(a.command, 2.0) for a in board.applied))
        first = next(a for a in board.applied if is_damping(a.command, 2.0))
    took = first.t_s - t_hang
    assert raw.cfg.guard_timeout_s <= took < 1.0
    assert raw.n_guard_stops >= 1
    np.testing.assert_array_equal(first.command.kp_nm_rad, 0.0)
