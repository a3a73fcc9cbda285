"""``quadcatch calibrate delay`` — identify the actuators' command latency from the robot's own
response, and write the closing rule's compensation.

A thin shell over :mod:`quadcatch.robot.delay_id`: torque pulses on one front joint of the
kneeling robot, the joint-velocity response fitted (dead time, torque lag, the leg's own
decay), the effective latency compared with the one every shipped threshold was tuned with. The
``--out`` file is a campaign/episode config fragment::

    [episode.controller_overrides]
    delay_compensation_s = 0.0081

so ``quadcatch catch|campaign|run … --config FILE`` closes that much earlier.

``--robot sim`` identifies the simulated Go1 (``--delay-ms`` / ``--lag-ms`` set the actuator it
identifies: a check of the routine against a known answer); ``--robot go1 --go1-ip IP`` the
real one, over Unitree's SDK behind the safety layer, armed only when kneeling (or the simulated
board of ``quadcatch sim board`` on 127.0.0.1). docs/hardware.md has the procedure.
"""

from __future__ import annotations

import argparse
import contextlib
from typing import Any

from quadcatch.cli import _args
from quadcatch.cli._common import log, print_json
from quadcatch.cli._options import add_option
from quadcatch.cli._streams import c_stdout_to_stderr

RISK_FLAG = "--i-understand-the-risks"
TOML = (".toml",)


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("calibrate", help="identify robot parameters (the actuator delay)")
    calsub = parser.add_subparsers(dest="calibrate_command", metavar="WHAT")
    calsub.required = True
    p = calsub.add_parser(
        "delay",
        help="identify the command → joint response latency; write the close's compensation",
        description=(
            "Pulse one front joint of the kneeling robot with a torque step, fit the joint "
            "velocity's response (dead time + first-order torque lag + the leg's decay) and "
            "print the effective latency and how much earlier than tuned the closing rule "
            "must fire (delay_compensation_s)."
        ),
    )
    p.add_argument("--robot", choices=("sim", "go1"), default="sim", help="which robot (sim)")
    _args.add_actuator(p, what="sim: the simulated actuator's")
    p.add_argument(
        "--joint",
        default="FL_hip_joint",
        help="the front joint pulsed (FL_hip_joint: the abduction, which closes the pinch)",
    )
    p.add_argument(
        "--torque",
        type=_args.real(0.0, 10.0, lo_open=True, unit="N m"),
        default=4.0,
        help="the pulse's torque step [N m] (4; at most half the joint's limit)",
    )
    p.add_argument(
        "--pulses", type=_args.integer(1, 100), default=6, help="pulses averaged (6; ≤ 100)"
    )
    _args.add_go1_link(
        p,
        ip_help="go1: the board's address (the robot's 192.168.123.10, or 127.0.0.1 for "
        "`quadcatch sim board`)",
        ip_default=None,
    )
    p.add_argument(
        RISK_FLAG,
        dest="risks_accepted",
        action="store_true",
        help="go1: you have gone through the safety checklist in docs/hardware.md (the front "
        "leg moves)",
    )
    p.add_argument(
        "--out",
        type=_args.path,
        default=None,
        metavar="FILE.toml",
        help="write the compensation as an [episode.controller_overrides] config",
    )
    _args.add_force(p)
    add_option(p, "--json", help="print one JSON object on stdout")
    p.set_defaults(func=handle_delay)


def handle_delay(args: argparse.Namespace) -> int:
    from quadcatch.errors import InputError
    from quadcatch.robot.delay_id import (
        REFERENCE_LATENCY_S,
        DelayProbeConfig,
        delay_compensation_s,
        identify_delay,
        per_pulse_fits,
        summarize,
    )

    out = _args.output_file(args, "out", TOML)
    pcfg = DelayProbeConfig(joint=args.joint, torque_step_nm=args.torque, pulses=args.pulses)
    if args.robot == "sim":
        if args.go1_ip is not None or args.risks_accepted:
            raise InputError(f"--go1-ip and {RISK_FLAG} are for --robot go1")
        record, where = _probe_sim(args, pcfg)
    else:
        if args.delay_ms is not None or args.lag_ms is not None:
            raise InputError("--delay-ms and --lag-ms set the simulated actuator (--robot sim)")
        if args.go1_ip is None:
            raise InputError(
                "--robot go1 needs --go1-ip (the board's address, e.g. 192.168.123.10)"
            )
        if not args.risks_accepted:
            raise InputError(
                f"--robot go1 moves a front leg: go through the safety checklist in "
                f"docs/hardware.md, then add {RISK_FLAG}"
            )
        record, where = _probe_go1(args, pcfg)
    fit = identify_delay(record, pcfg)
    spread = summarize(per_pulse_fits(record, pcfg))
    comp = delay_compensation_s(fit)
    d: dict[str, Any] = {
        "robot": where,
        "joint": pcfg.joint,
        "pulses": pcfg.pulses,
        "torque_step_nm": pcfg.torque_step_nm,
        **fit.to_dict(),
        **spread,
        "reference_latency_s": REFERENCE_LATENCY_S,
        "delay_compensation_s": comp,
        "out": None if out is None else str(out),
    }
    if out is not None:
        from quadcatch.fileio import atomic_write_text

        atomic_write_text(out, _toml(d))
    if args.json:
        print_json(d)
    else:
        if out is not None:
            log(f"wrote {out}")
        print(
            f"{where}: dead time {fit.delay_s * 1e3:.2f} ms + torque lag "
            f"{fit.lag_tau_s * 1e3:.2f} ms = latency {fit.latency_s * 1e3:.2f} ms (pulses "
            f"spread {spread['latency_spread_s'] * 1e3:.2f} ms); tuned at "
            f"{REFERENCE_LATENCY_S * 1e3:.2f} ms: close {comp * 1e3:+.2f} ms earlier "
            f"(delay_compensation_s = {comp:.4f})"
        )
    return 0


def _toml(d: dict[str, Any]) -> str:
    mech = d["mech_tau_s"]
    return (
        f"# quadcatch calibrate delay --robot {d['robot']} ({d['pulses']} pulses of "
        f"{d['torque_step_nm']:g} N m on {d['joint']})\n"
        f"# dead time {d['delay_s']:.5f} s, torque lag {d['lag_tau_s']:.5f} s, latency "
        f"{d['latency_s']:.5f} s (tuned at {d['reference_latency_s']:.5f} s); leg decay "
        f"{'none' if mech is None else f'{mech:.4f} s'}\n"
        "[episode.controller_overrides]\n"
        f"delay_compensation_s = {d['delay_compensation_s']!r}\n"
    )


def _probe_sim(args: argparse.Namespace, pcfg: Any) -> tuple[Any, str]:
    from quadcatch.robot.delay_id import run_delay_probe
    from quadcatch.sim.world import World, WorldConfig

    act = _args.actuator_config(args)
    world = World(WorldConfig(actuator=act, seed=0))
    world.reset(keyframe="kneel")
    rec = run_delay_probe(world.robot, world.kneel_hold_command, pcfg)
    return rec, f"sim (delay {act.delay_s * 1e3:g} ms, lag {act.lag_tau_s * 1e3:g} ms)"


def _probe_go1(args: argparse.Namespace, pcfg: Any) -> tuple[Any, str]:
    """The real Go1 (or a board on loopback) behind the safety layer, armed when kneeling."""
    import signal

    from quadcatch.hardware.clock import EpisodeClock
    from quadcatch.hardware.go1_lowlevel import Go1LowLevelRobot
    from quadcatch.hardware.live import arm_when_kneeling
    from quadcatch.robot.delay_id import run_delay_probe
    from quadcatch.robot.rig import load_rig
    from quadcatch.robot.safety import EmergencyStop, SafeRobot, SafetyConfig, SafetyLayer

    rig = load_rig()
    clock = EpisodeClock()
    estop = EmergencyStop()
    with c_stdout_to_stderr(), contextlib.ExitStack() as stack:  # the SDK prints on fd 1
        raw = Go1LowLevelRobot(_args.go1_config(args), clock=clock, send_enabled=True)
        stack.callback(raw.close)
        layer = SafetyLayer(
            SafetyConfig(require_arming=True), control_dt_s=raw.control_dt_s, estop=estop
        )
        robot = SafeRobot(raw, layer, wall_clock=clock)
        stack.callback(robot.close)
        estop.install_signal_handlers((signal.SIGINT, signal.SIGUSR1))
        stack.callback(estop.restore_signal_handlers)
        arm_when_kneeling(raw, robot)  # not kneeling: a SafetyError, one line and exit 2
        log(f"armed: pulsing {pcfg.joint} ({pcfg.pulses} × ±{pcfg.torque_step_nm:g} N m)")
        rec = run_delay_probe(robot, rig.kneel_hold_command, pcfg)
        if raw.n_power_protect:
            log(f"the SDK's PowerProtect refused {raw.n_power_protect} commands (level "
                f"{args.power_protect}); a refused pulse has no response: raise --power-protect "
                "or lower --torque")  # fmt: skip
    return rec, f"go1 at {args.go1_ip}:{args.go1_port}"
