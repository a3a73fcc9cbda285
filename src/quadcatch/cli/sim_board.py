"""``quadcatch sim board`` — a simulated Go1 controller board on loopback.

A thin shell over :class:`quadcatch.sim.go1_board.Go1Board`: the kneeling (or standing) MuJoCo
Go1 behind the SDK's low-level UDP wire format on 127.0.0.1, for ``quadcatch run --robot go1
--go1-ip 127.0.0.1`` (or any program using Unitree's SDK) to talk to. It stops by itself after
``--duration`` seconds or ``--max-packets`` datagrams, or on Ctrl-C, and prints what it did
(``--json``: one object: received, applied, malformed by reason, ticks, late ticks, states sent).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING

from quadcatch.cli import _args
from quadcatch.cli._common import log, print_json
from quadcatch.cli._options import add_option
from quadcatch.errors import InputError

if TYPE_CHECKING:
    from quadcatch.sim.go1_board import WireFault


def add_parser(simsub: argparse._SubParsersAction) -> None:
    p = simsub.add_parser(
        "board",
        help="a simulated Go1 board speaking the SDK's UDP on loopback",
        description=(
            "Serve the simulated Go1 over the Unitree legged SDK's low-level UDP wire format "
            "on 127.0.0.1 (LowCmd in, LowState out, 1 kHz). Binds loopback only and stops by "
            "itself."
        ),
    )
    p.add_argument(
        "--port", type=_args.integer(0, 65535), default=8007, help="UDP port (8007; 0: any)"
    )
    p.add_argument(
        "--host", default="127.0.0.1", help="loopback address to bind (127.0.0.1; nothing else)"
    )
    p.add_argument(
        "--peer-port",
        type=_args.integer(1, 65535),
        default=8080,
        help="where states go on 127.0.0.1 before a command arrives (8080, the SDK's port)",
    )
    p.add_argument(
        "--duration",
        type=_args.real(0.0, 3600.0, lo_open=True, unit="s"),
        default=60.0,
        help="stop after this many seconds [s] (60; at most 3600)",
    )
    p.add_argument(
        "--max-packets",
        type=_args.integer(1),
        default=None,
        help="stop after this many received datagrams",
    )
    p.add_argument(
        "--pace",
        choices=("realtime", "command"),
        default="realtime",
        help="realtime: 1 kHz on the wall clock, like the robot (default); command: one tick "
        "per command",
    )
    p.add_argument(
        "--fault",
        action="append",
        default=[],
        metavar="KIND[:START[:END[:ARG]]]",
        help="a wire fault over [START, END) s of board time: drop, delay, mute, stale_tick, "
        "bad_crc; ARG: every n-th state (drop, bad_crc) or the delay [s]; repeatable",
    )
    p.add_argument(
        "--keyframe", choices=("kneel", "home"), default="kneel", help="start pose (kneel)"
    )
    add_option(p, "--seed", default=0, help="world seed (0)")
    add_option(p, "--json", help="print one JSON object on stdout")
    p.set_defaults(func=handle)


def parse_fault(text: str) -> WireFault:
    """``KIND[:START[:END[:ARG]]]`` → a :class:`~quadcatch.sim.go1_board.WireFault`."""
    from quadcatch.errors import ConfigError
    from quadcatch.sim.go1_board import WireFault

    parts = text.split(":")
    try:
        nums = [float(x) for x in parts[1:]]
    except ValueError:
        raise InputError(f"--fault {text!r}: START, END and ARG must be numbers") from None
    if len(nums) > 3:
        raise InputError(f"--fault {text!r}: at most KIND:START:END:ARG")
    start = nums[0] if nums else 0.0
    end = nums[1] if len(nums) > 1 else math.inf
    every, delay = 1, 0.0
    if len(nums) > 2:
        if parts[0] == "delay":
            delay = nums[2]
        elif nums[2] != int(nums[2]):
            raise InputError(f"--fault {text!r}: every n-th must be a whole number")
        else:
            every = int(nums[2])
    try:
        return WireFault(parts[0], start_s=start, end_s=end, every=every, delay_s=delay)
    except ConfigError as exc:
        raise InputError(f"--fault {text!r}: {exc}") from None


def handle(args: argparse.Namespace) -> int:
    from quadcatch.sim.go1_board import BoardConfig, Go1Board
    from quadcatch.sim.world import World

    faults = tuple(parse_fault(f) for f in args.fault)
    cfg = BoardConfig(
        pace=args.pace,
        host=args.host,
        port=args.port,
        peer=("127.0.0.1", args.peer_port),
        max_run_s=args.duration,
        max_packets=args.max_packets,
        faults=faults,
    )
    world = World()
    world.reset(args.seed, keyframe=args.keyframe)
    board = Go1Board(world, cfg)
    log(f"sim board: the simulated Go1 on udp://{args.host}:{board.port}, for {args.duration} s")
    try:
        board.run()
    except KeyboardInterrupt:
        log("sim board: stopped (Ctrl-C)")
    d = {"host": args.host, "port": board.port, "t_s": float(world.t_s), **board.counts.to_dict()}
    if args.json:
        print_json(d)
    else:
        m = sum(board.counts.malformed.values())
        sys.stdout.write(
            f"sim board: {board.counts.received} datagrams ({board.counts.applied} applied, "
            f"{m} malformed), {board.counts.ticks} ticks ({board.counts.late_ticks} late), "
            f"{board.counts.states_sent} states sent\n"
        )
    return 0
