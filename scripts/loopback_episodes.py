"""Loopback episodes against the same seeds run directly, the loop's timing, and the time to
damping after the board stops answering or the loop hangs.

    MUJOCO_GL=egl .venv/bin/python scripts/loopback_episodes.py [--seeds 0 1 2 3 4]
        [--power-protect 10] [--watchdog-ms 10] [--repeats 5] [--json]

For each seed: ``run_episode`` (the simulator driven directly); the same episode with every
command and state passed through the wire codec (fixed-point commands, float32 states — what the
wire changes, without its timing); and ``run_loopback_episode`` (every command through the real
SDK binding, UDP on loopback and the simulated board, behind the live run's safety layer, arming
and guard): outcome, failure reason, mean mechanical power over the catch window, how the
loopback run ended, the board's compute per tick. Over all loopback episodes: the command-to-state
latency (median, p99, max), missed 1 kHz cycles (a period over 1.5 ms), the period's jitter;
the board's ticks per command (below 1 when answers came late and commands were coalesced).

Then, on the kneeling robot alone (the realtime board, the default safety layer): the time from
the board going silent to the damped stop reaching it (the stale-state watchdog), and from the
control loop hanging to the guard thread's damping reaching it, each ``--repeats`` times.

The figures depend on the machine: the script prints its CPU count and load average beside them.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any

import numpy as np

from quadcatch.cli._streams import c_stdout_to_stderr
from quadcatch.experiments.go1_loopback import LoopbackConfig, run_loopback_episode
from quadcatch.hardware.clock import EpisodeClock
from quadcatch.hardware.go1_lowlevel import Go1Config, Go1LowLevelRobot
from quadcatch.robot import go1_wire as wire
from quadcatch.robot.interface import JointCommand, RobotState
from quadcatch.robot.safety import SafeRobot, SafetyConfig
from quadcatch.sim.episode import Episode, EpisodeConfig, run_episode
from quadcatch.sim.go1_board import (
    BoardConfig,
    Go1Board,
    WireFault,
    command_from_packet,
    free_udp_port,
)
from quadcatch.sim.world import World


class ThroughTheCodec:
    """A robot whose commands and states pass the wire codec (no socket, no timing)."""

    def __init__(self, robot: Any) -> None:
        self.robot = robot
        self.control_dt_s = robot.control_dt_s

    def command(self, cmd: JointCommand) -> None:
        p = wire.LowCmdPacket.passive()
        i = wire.SDK_MOTOR_INDEX
        p.kp_nm_rad[i], p.kd_nms_rad[i], p.tau_nm[i] = cmd.kp_nm_rad, cmd.kd_nms_rad, cmd.tau_ff_nm
        p.q_rad[i] = np.where(cmd.kp_nm_rad > 0, cmd.q_des_rad, wire.POS_STOP_F)
        p.dq_rad_s[i] = cmd.dq_des_rad_s
        got = wire.decode_low_cmd(wire.encode_low_cmd(p))
        self.robot.command(command_from_packet(got, 2.0)[0])

    def _through(self, st: RobotState) -> RobotState:
        s = wire.LowStatePacket(
            q_rad=_slots(st.q_rad), dq_rad_s=_slots(st.dq_rad_s), tau_est_nm=_slots(st.tau_nm),
            imu_quat_wxyz=st.imu_quat_wxyz, imu_gyro_rad_s=st.imu_gyro_rad_s,
            imu_acc_m_s2=st.imu_acc_m_s2,
        )  # fmt: skip
        b = wire.decode_low_state(wire.encode_low_state(s))
        i = wire.SDK_MOTOR_INDEX
        return RobotState(st.t_s, b.q_rad[i], b.dq_rad_s[i], b.tau_est_nm[i], b.imu_quat_wxyz,
                          b.imu_gyro_rad_s, b.imu_acc_m_s2)  # fmt: skip

    def state(self) -> RobotState:
        return self._through(self.robot.state())

    def step(self) -> RobotState:
        return self._through(self.robot.step())


def _slots(x: np.ndarray) -> np.ndarray:
    out = np.zeros(wire.N_MOTOR_SLOTS)
    out[wire.SDK_MOTOR_INDEX] = x
    return out


def run_through_the_codec(cfg: EpisodeConfig, seed: int) -> Any:
    """The episode with the codec between the safety layer and the simulated robot."""
    ep = Episode(cfg, seed)
    ep.robot = SafeRobot(ThroughTheCodec(ep.world.robot))
    ep.state = ep.robot.state()
    while not ep.done:
        ep.tick()
    return ep.finish()


def _episode_row(seed: int, cfg: EpisodeConfig, lcfg: LoopbackConfig) -> dict[str, Any]:
    direct = run_episode(cfg, seed)
    codec = run_through_the_codec(cfg, seed)
    lb = run_loopback_episode(cfg, seed, lcfg)
    r = lb.result
    per, lat = lb.timing.periods_s, lb.timing.latency_s
    return {
        "seed": seed,
        "direct": {"success": direct.success, "reason": direct.reason,
                   "power_w": direct.mean_power_mech_w},
        "codec": {"success": codec.success, "reason": codec.reason,
                  "power_w": codec.mean_power_mech_w},
        "loopback": {"success": r.success, "reason": r.reason, "power_w": r.mean_power_mech_w,
                     "stop": lb.live.stop_reason, "power_protect": lb.live.link["power_protect"]},
        "timing": lb.timing.summary(lb.control_dt_s),
        "board_ticks_per_command": lb.board["ticks"] / max(1, lb.board["applied"]),
        "board_ms_per_tick": 1e3 * lb.board["step_s"] / max(1, lb.board["ticks"]),
        "_periods": per, "_latency": lat,
    }  # fmt: skip


def _damping(applied: list[Any], kd: float, after_s: float) -> float:
    for a in applied:
        c = a.command
        if (
            a.t_s >= after_s
            and np.all(c.kp_nm_rad == 0)
            and np.allclose(c.kd_nms_rad, kd, atol=0.07)
        ):
            return float(a.t_s - after_s)
    return float("nan")


def _time_to_damping(kind: str, safety: SafetyConfig) -> float:
    """``mute``: the board goes silent at 0.3 s; ``hang``: the loop stops calling step()."""
    world = World()
    world.reset(0)
    local = free_udp_port()
    faults = (WireFault("mute", 0.3),) if kind == "mute" else ()
    board = Go1Board(world, BoardConfig(port=0, peer=("127.0.0.1", local), max_run_s=20,
                                        record=True, faults=faults)).start()  # fmt: skip
    clock = EpisodeClock()
    go1 = Go1LowLevelRobot(
        Go1Config(robot_ip="127.0.0.1", robot_port=board.port, local_port=local), clock=clock
    )
    robot = SafeRobot(go1, safety, wall_clock=clock)
    cmd = world.kneel_hold_command()
    t_hang = float("nan")
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.5:
        if kind == "hang" and time.monotonic() - t0 > 0.3:
            t_hang = board.clock() - board.t_start_s
            time.sleep(0.5)  # the loop hangs
            break
        robot.command(cmd)
        robot.step()
    time.sleep(0.05)
    go1_kd = go1.cfg.kd_close_nms_rad if kind == "hang" else safety.kd_stop_nms_rad
    took = _damping(board.applied, go1_kd, 0.3 if kind == "mute" else t_hang)
    go1.close()
    board.stop()
    return took


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--power-protect", type=int, default=10, help="the SDK's level (10)")
    p.add_argument("--watchdog-ms", type=float, default=10.0, help="stale state / late tick [ms]")
    p.add_argument("--repeats", type=int, default=5, help="time-to-damping repeats (5)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    wd = args.watchdog_ms * 1e-3
    safety = SafetyConfig(require_arming=True, stale_state_timeout_s=wd, max_tick_gap_s=wd)
    lcfg = LoopbackConfig(safety=safety, power_protect_level=args.power_protect)
    cfg = EpisodeConfig()
    rows = []
    with c_stdout_to_stderr():
        for seed in args.seeds:
            rows.append(_episode_row(seed, cfg, lcfg))
            print(f"seed {seed} done", file=sys.stderr, flush=True)
        hold_safety = SafetyConfig(stale_state_timeout_s=wd, max_tick_gap_s=max(wd, 0.05))
        mute = [_time_to_damping("mute", hold_safety) for _ in range(args.repeats)]
        hang = [_time_to_damping("hang", hold_safety) for _ in range(args.repeats)]
    per = np.concatenate([r.pop("_periods") for r in rows])
    lat = np.concatenate([r.pop("_latency") for r in rows])
    dt = 0.001
    out = {
        "machine": {"cpus": os.cpu_count(), "load_avg_1m": round(os.getloadavg()[0], 2)},
        "settings": {"power_protect": args.power_protect, "watchdog_ms": args.watchdog_ms,
                     "episode": "EpisodeConfig() (oracle, gmm, object B, aim center)"},
        "episodes": rows,
        "all": {
            "ticks": int(per.size),
            "latency_median_ms": round(float(np.median(lat)) * 1e3, 3),
            "latency_p99_ms": round(float(np.percentile(lat, 99)) * 1e3, 3),
            "latency_max_ms": round(float(np.max(lat)) * 1e3, 3),
            "missed_cycles": int(np.sum(per > 1.5 * dt)),
            "missed_fraction": round(float(np.mean(per > 1.5 * dt)), 4),
            "jitter_std_ms": round(float(np.std(per)) * 1e3, 3),
            "period_p99_ms": round(float(np.percentile(per, 99)) * 1e3, 3),
            "same_outcome": sum(r["direct"]["success"] == r["loopback"]["success"]
                                and r["direct"]["reason"] == r["loopback"]["reason"]
                                for r in rows),
            "codec_same_outcome": sum(r["direct"]["success"] == r["codec"]["success"]
                                      and r["direct"]["reason"] == r["codec"]["reason"]
                                      for r in rows),
        },
        "time_to_damping_ms": {
            "board_silent": [round(x * 1e3, 1) for x in mute],
            "loop_hangs": [round(x * 1e3, 1) for x in hang],
        },
    }  # fmt: skip
    if args.json:
        print(json.dumps(out, default=float))
        return 0
    m = out["machine"]
    print(f"machine: {m['cpus']} CPUs, load average {m['load_avg_1m']} (1 min)")
    print(f"settings: PowerProtect level {args.power_protect}, watchdog {args.watchdog_ms} ms")
    print("seed | direct: outcome, power [W] | through the codec | loopback: outcome, power "
          "[W], stop, PowerProtect refusals | latency median/p99 [ms] | missed/ticks | "
          "board ticks per command, board ms per tick")  # fmt: skip
    for r in rows:
        d, c, lb, t = r["direct"], r["codec"], r["loopback"], r["timing"]
        print(f"{r['seed']:>4} | {_outcome(d)}, {_w(d['power_w'])} | {_outcome(c)}, "
              f"{_w(c['power_w'])} | {_outcome(lb)}, {_w(lb['power_w'])}, {lb['stop']}, "
              f"PowerProtect refused {lb['power_protect']} | "
              f"{t['latency_median_ms']}/{t['latency_p99_ms']} | "
              f"{t['missed_cycles']}/{t['ticks']} | {r['board_ticks_per_command']:.2f}, "
              f"{r['board_ms_per_tick']:.2f}")  # fmt: skip
    a = out["all"]
    print(f"all {a['ticks']} ticks: command→state latency median {a['latency_median_ms']} ms, "
          f"p99 {a['latency_p99_ms']} ms, max {a['latency_max_ms']} ms; missed 1 kHz cycles "
          f"{a['missed_cycles']} ({100 * a['missed_fraction']:.1f} %); period std "
          f"{a['jitter_std_ms']} ms, p99 {a['period_p99_ms']} ms; same outcome as direct: "
          f"through the codec {a['codec_same_outcome']}/{len(rows)}, over loopback "
          f"{a['same_outcome']}/{len(rows)}")  # fmt: skip
    td = out["time_to_damping_ms"]
    print(f"time to damping [ms]: board silent {td['board_silent']}; loop hangs {td['loop_hangs']}")
    return 0


def _outcome(d: dict[str, Any]) -> str:
    return "caught" if d["success"] else f"missed ({d['reason']})"


def _w(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


if __name__ == "__main__":
    sys.exit(main())
