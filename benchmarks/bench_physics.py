"""Physics speed: simulated seconds per wall second of MuJoCo + the 1 kHz Python joint-PD loop,
and the leg-kinematics call times the catch controller relies on.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_physics.py [--seconds 5] [--repeats 5]``.
Prints medians over the repeats (and the machine's load average, since the 2 cores are shared).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
import timeit

import mujoco
import numpy as np

from quadcatch.robot import go1_constants as c
from quadcatch.robot.interface import JointCommand
from quadcatch.robot.kinematics import (
    foot_jacobian,
    foot_position,
    foot_position_and_jacobian,
    inverse_kinematics,
)
from quadcatch.sim.actuator import ActuatorConfig
from quadcatch.sim.world import World, WorldConfig


def physics_rate(world: World, seconds: float, python_pd: bool) -> tuple[float, float]:
    """(simulated s per wall s, simulated s per CPU s of this process) of a kneel hold; with
    ``python_pd`` a fresh JointCommand is computed in numpy every tick (a controller's cost),
    else the constant hold command is reused. The CPU-time figure is what an uncontended core
    would give; the wall figure is what this (shared) machine gave."""
    world.reset()
    hold = world.kneel_hold_command()
    q_des, ff = hold.q_des_rad, hold.tau_ff_nm
    n = round(seconds / world.cfg.control_dt_s)
    robot = world.robot
    t0 = time.perf_counter()
    c0 = time.process_time()
    for _ in range(n):
        if python_pd:
            st = robot.state()
            # joint PD evaluated in Python and sent as a pure torque command
            tau = 60.0 * (q_des - st.q_rad) - 2.0 * st.dq_rad_s + ff
            robot.command(JointCommand.torque(tau))
        else:
            robot.command(hold)
        robot.step()
    return seconds / (time.perf_counter() - t0), seconds / (time.process_time() - c0)


def raw_rate(world: World, seconds: float) -> tuple[float, float]:
    """The feasibility study's loop for comparison (≈ 30× there): a numpy joint PD written
    straight to ``data.ctrl`` and ``mj_step`` — no actuator model, no Robot protocol."""
    world.reset()
    m, d = world.model, world.data
    hold = world.kneel_hold_command()
    q_des, ff = hold.q_des_rad, hold.tau_ff_nm
    lim = c.TORQUE_LIMITS_NM
    qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
    n = round(seconds / world.cfg.sim_dt_s)
    t0 = time.perf_counter()
    c0 = time.process_time()
    for _ in range(n):
        tau = 60.0 * (q_des - qpos[7:19]) - 2.0 * qvel[6:18] + ff
        np.clip(tau, -lim, lim, out=tau)
        ctrl[:] = tau
        mujoco.mj_step(m, d)
    return seconds / (time.perf_counter() - t0), seconds / (time.process_time() - c0)


def us_per_call(stmt, number: int = 20000, repeat: int = 5) -> float:
    return min(timeit.repeat(stmt, number=number, repeat=repeat)) / number * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds per repeat")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    out: dict[str, object] = {"load_average_1min": os.getloadavg()[0]}
    for name, cfg in (
        ("default_actuator", WorldConfig()),
        ("ideal_actuator", WorldConfig(actuator=ActuatorConfig(delay_s=0.0, lag_tau_s=0.0))),
    ):
        world = World(cfg)
        for pd in (False, True):
            rates = [physics_rate(world, args.seconds, pd) for _ in range(args.repeats)]
            key = f"{name}_{'python_pd' if pd else 'hold_cmd'}"
            out[f"{key}_realtime_x_wall"] = statistics.median(r[0] for r in rates)
            out[f"{key}_realtime_x_cpu"] = statistics.median(r[1] for r in rates)
        if name == "ideal_actuator":
            raw = [raw_rate(world, args.seconds) for _ in range(args.repeats)]
            out["raw_numpy_pd_mj_step_realtime_x_wall"] = statistics.median(r[0] for r in raw)
            out["raw_numpy_pd_mj_step_realtime_x_cpu"] = statistics.median(r[1] for r in raw)

    q = c.kneel_q()[3:6].copy()
    p = foot_position("FL", q)
    out["fk_us"] = us_per_call(lambda: foot_position("FL", q))
    out["jacobian_us"] = us_per_call(lambda: foot_jacobian("FL", q))
    out["fk_and_jacobian_us"] = us_per_call(lambda: foot_position_and_jacobian("FL", q))
    out["ik_us"] = us_per_call(lambda: inverse_kinematics("FL", p, q))
    world = World()
    ws = world.workspace
    centre = ws.nominal_center_C
    far = centre + np.array([0.3, 0.2, 0.3])
    out["workspace_reachable_us"] = us_per_call(lambda: ws.reachable(centre, True), number=5000)
    out["workspace_nearest_reachable_us"] = us_per_call(
        lambda: ws.nearest_reachable(far, True), number=50, repeat=3
    )
    out["load_average_1min_end"] = os.getloadavg()[0]
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:45s} {v:10.2f}")


if __name__ == "__main__":
    main()
